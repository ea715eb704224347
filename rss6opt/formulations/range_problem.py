"""``max_range`` problem files: build the spec and samples, solve a formulation, verify."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..config.max_range import FORMULATIONS, MaxRangeProblem
from ..robot import Robot
from ..solve import Result, Status
from . import max_range as mr
from .certificate_problem import CertificateOptions, certify_box
from .direct_kinematics import continuation_step_evaluator
from .max_range import limits as mr_limits


@dataclass
class RangeProblem:
    """A built max-range problem."""

    config: MaxRangeProblem
    spec: mr.RangeSpec
    samples: np.ndarray  # unit-cube samples of the NLP
    bisection_samples: np.ndarray


def build(config: MaxRangeProblem, robot: Robot | None = None) -> RangeProblem:
    """The build step of ``kind: max_range``: the robot (its home pose found, so a robot that
    cannot assemble is reported before any work), the bounds, the :class:`RangeSpec` and the
    sample set ``u_k ∈ [0, 1]⁶``; nothing is solved."""
    robot = robot or Robot.from_config(config.robot)
    robot.home  # noqa: B018 - a robot that cannot assemble is bad input: say so before any work
    lower, upper, _ = config.bounds()
    spec = mr.RangeSpec(
        robot=robot, common=config.range == "common", weights=np.array(config.weights),
        lower=lower, upper=upper, j1_margin=config.margins.j1,
        det_margin=config.margins.det_j2, initial_range=config.initial_range,
        ipopt=config.ipopt.model_dump(), evaluation=config.evaluation,
        min_side=config.min_side, tolerance=config.margins.tolerance)
    s = config.sampling
    U = mr.unit_samples(s.corners, s.faces, s.sobol, s.seed)
    Ub = mr.unit_samples(True, True, config.bisection.sobol, s.seed)
    return RangeProblem(config, spec, U, Ub)


def run_formulation(problem: RangeProblem, formulation: str,
                    progress: bool = False) -> mr.RangeSolution:
    """Solve with one formulation (no verification)."""
    cfg, spec = problem.config, problem.spec
    if formulation == "sampled_nlp":
        return mr.solve_sampled(spec, problem.samples)
    if formulation == "reduced":
        return mr.solve_reduced(spec, problem.samples, **mr.reduced_options(cfg.reduced))
    if formulation == "exchange":
        ex = cfg.exchange
        inner = (mr.ExchangeInner(**mr.reduced_options(cfg.reduced)) if ex.inner == "reduced"
                 else None)
        return mr.solve_exchange(spec, problem.samples, max_rounds=ex.max_rounds, scan=ex.scan,
                                 starts=ex.starts, add_per_round=ex.add_per_round,
                                 progress=progress, solve_round=inner)
    if formulation == "bisection":
        return mr.solve_bisection(spec, problem.bisection_samples,
                                  tolerance=cfg.bisection.tolerance, progress=progress)
    raise ValueError(formulation)  # unreachable: the schema restricts the name


def off_branch_samples(spec: mr.RangeSpec, sol: mr.RangeSolution) -> int:
    """NLP samples whose pose is not the home-branch DK pose at the solution (a 'cheat')."""
    if sol.samples is None or sol.sample_poses is None:
        return 0
    out = spec.paths(sol.box.theta(sol.samples))
    far = np.max(np.abs(out["pose"] - sol.sample_poses), axis=1) > 1e-6
    return int(np.sum(~out["success"] | far))


def solve_and_verify(problem: RangeProblem, formulation: str,
                     progress: bool = False) -> tuple[mr.RangeSolution, Result]:
    """One formulation, then :func:`~rss6opt.formulations.max_range.verify` of its box."""
    cfg, spec = problem.config, problem.spec
    t0 = time.perf_counter()
    try:
        sol = run_formulation(problem, formulation, progress)
    except mr.InfeasibleRange as exc:
        values = {"formulation": formulation, "verified": False}
        if exc.margins_at_home is not None:
            values["margins_at_home"] = dict(zip(mr.MARGIN_NAMES, exc.margins_at_home.tolist(),
                                                 strict=True))
        if exc.theta is not None:
            values["failed_at_theta"] = exc.theta
        return None, Result(Status.INFEASIBLE, str(exc), values, {},
                            {"solve": time.perf_counter() - t0})
    t_solve = time.perf_counter() - t0
    verification = None
    # Every box a formulation returns from a solved NLP is verified, also one it returns
    # unconverged (exchange at max_rounds), so its figures are its own.
    nlp_ok = sol.last_nlp is None or sol.last_nlp.success
    if sol.status.success or nlp_ok:
        v = cfg.verification
        verification = mr.verify(spec, sol.box, sobol=v.sobol, seed=v.seed, max_step=v.max_step,
                                 refine=v.refine, refine_starts=v.refine_starts,
                                 progress=progress)
    sol.verification = verification
    t_verify = time.perf_counter() - t0 - t_solve
    status, reason = sol.status, sol.reason
    if sol.status.success and not verification.verified:
        status, reason = Status.NOT_VERIFIED, f"{formulation}: {verification.reason}"
    elif sol.status.success:
        reason = f"{formulation}: {sol.reason}; {verification.reason}"
    elif verification is not None:
        reason = f"{sol.reason}; its box: {verification.reason}"
    n_off = off_branch_samples(spec, sol) if formulation != "bisection" else 0
    values = solution_values(problem, sol, n_off)
    timings = {"solve": t_solve, "verify": t_verify,
               **{f"solve.{k}": v for k, v in sol.timings.items()}}
    if cfg.verification.method == "certificate" and status.success:
        status, reason = certify_solution(problem, values, reason, progress)
        timings["certify"] = values["certificate"]["wall_s"]
    return sol, Result(status, reason, values,
                       {"nlp": sol.nlp, "ipopt": sol.last_nlp.stats() if sol.last_nlp else {}},
                       timings)


def certify_solution(problem: RangeProblem, values: dict, reason: str,
                     progress: bool = False) -> tuple[Status, str]:
    """``verification.method: certificate``: prove the sampled box, else the largest
    certified ``s·box``, which then becomes the reported range (the optimiser's box stays in
    ``sampled_optimum``). Updates ``values`` in place; returns the status and reason."""
    spec, c = problem.spec, problem.config.verification.certificate
    options = CertificateOptions(initial_h=c.initial_h, cpu_limit=c.cpu_limit,
                                 shrink_tolerance=c.shrink_tolerance, recheck=c.recheck,
                                 seed=c.seed, min_width=c.min_width)
    lo, hi = np.asarray(values["theta_min"]), np.asarray(values["theta_max"])
    doc, cert, _ = certify_box(spec.robot, lo, hi, spec.j1_margin, spec.det_margin, options,
                               progress)
    values["certificate"] = doc
    if cert is None:
        return Status.NOT_VERIFIED, (f"{reason}; no shrink of the box could be certified "
                                     f"({doc['probes'][-1]['reason']})")
    values["sampled_optimum"] = {"theta_min": lo, "theta_max": hi,
                                 "objective": values["objective"]}
    theta0 = spec.robot.geometry.theta0
    values.update({
        "theta_min": cert.lo, "theta_max": cert.hi,
        "theta_min_abs": theta0 + cert.lo, "theta_max_abs": theta0 + cert.hi,
        "objective": float(np.sum(spec.weights * (cert.hi - cert.lo))),
        "verified": "certified",
    })
    if "paper_comparison" in values:
        values["paper_comparison"]["found_common_range"] = float(cert.hi[0])
        values["paper_comparison"]["difference"] = float(cert.hi[0] - mr.PAPER_COMMON_RANGE)
    rc = doc["recheck"]
    what = ("the whole box" if doc["certified_whole_box"] else
            f"s = {doc['factor']:.4f} times the sampled box (bracket {doc['factor_bracket']})")
    return Status.SOLVED, (f"{reason}; certified {what}: {len(cert.leaves)} leaves, "
                           f"arb re-check {rc['agreed']}/{rc['checked']} agree")


def solution_values(problem: RangeProblem, sol: mr.RangeSolution, n_off: int = 0) -> dict:
    """The ``result.json`` values of a range solution."""
    spec, cfg = problem.spec, problem.config
    theta0 = spec.robot.geometry.theta0
    box = sol.box
    v = sol.verification
    values = {
        "formulation": sol.formulation,
        "range": "common" if spec.common else "per_chain",
        "theta_min": box.lo, "theta_max": box.hi,
        "theta_min_abs": theta0 + box.lo, "theta_max_abs": theta0 + box.hi,
        "theta0": theta0,
        "weights": spec.weights,
        "objective": sol.objective,
        "margins_required": {"j1": spec.j1_margin, "det_j2": spec.det_margin,
                             "tolerance": spec.tolerance},
        "bounds": {"lower": spec.lower, "upper": spec.upper, "min_side": spec.min_side,
                   "source": cfg.bounds()[2]},
        "motor_limits": motor_limit_figures(spec, box),
        "verified": "sampled" if v and v.verified else False,
        "verification": v.as_dict() if v else None,
        "binding": sol.binding,
        "binding_summary": binding_summary(spec, sol),
        "history": sol.history,
        "nlp": {**sol.nlp, "samples_off_home_branch": n_off},
        "evaluation": continuation_step_evaluator(spec.robot, evaluation=spec.evaluation
                                                  ).describe(),
        "units": "rad; theta_min/theta_max relative to theta0, *_abs are crank angles "
                 "phi = theta0 + theta measured from u_i about w_i",
    }
    if cfg.reference is not None:
        values["reference_comparison"] = reference_figures(cfg.reference, box)
    return values


def binding_summary(spec: mr.RangeSpec, sol: mr.RangeSolution, limit: int = 6) -> list[dict]:
    """The NLP's binding constraints, largest multiplier first, one row per (constraint, θ):
    where in the box it binds (θ, corner or not) and the home-branch pose there (mm, rad; and
    deg). Active: a multiplier and the margin within 1e-4 of the required value (IPOPT's
    interior point ends a few 1e-6 inside)."""
    rows, seen = [], set()
    req = dict(zip(mr.MARGIN_NAMES, spec.required, strict=True))
    for b in sol.binding:
        key = (b["constraint"], tuple(np.round(b["theta"], 9)))
        if key in seen or b["value"] - req[b["constraint"]] > 1e-4:
            continue
        seen.add(key)
        path = spec.path(np.asarray(b["theta"], float))
        rows.append({"constraint": b["constraint"], "theta": b["theta"],
                     "is_corner": b["is_corner"], "multiplier": b["multiplier"],
                     "value": b["value"], "pose": path.pose,
                     "pose_deg": np.r_[path.pose[:3], np.degrees(path.pose[3:])],
                     "pose_reached": path.success})
        if len(rows) >= limit:
            break
    return rows


def motor_limit_figures(spec: mr.RangeSpec, box: mr.Box) -> dict:
    """The box against the robot's motor limits: inside them per chain, and the share of the
    motor-limit box's volume (and of each chain's span) that the proper box covers."""
    lim = spec.robot.theta_limits
    span = lim[:, 1] - lim[:, 0]
    width = box.hi - box.lo
    return {
        "theta_limits": lim,
        "limited": bool(np.any(span < 2 * np.pi - 1e-9)),
        "box_within_limits": (box.lo >= lim[:, 0] - 1e-12) & (box.hi <= lim[:, 1] + 1e-12),
        "span_fraction": width / span,
        "volume_fraction": float(np.prod(width / span)),
    }


def reference_figures(ref, box: mr.Box) -> dict:
    """The found box beside a reference range from the problem file."""
    ref_hi = np.array(ref.theta_max, float)
    ref_lo = -ref_hi if ref.theta_min is None else np.array(ref.theta_min, float)
    out = {"source": ref.source, "theta_min": ref_lo, "theta_max": ref_hi,
           "difference_theta_min": box.lo - ref_lo, "difference_theta_max": box.hi - ref_hi}
    if ref.note:
        out["note"] = ref.note
    return out


def solve(problem: RangeProblem, progress: bool = False) -> Result:
    """``solve``: the file's formulation, verified; then the limits analysis, if asked for."""
    sol, result = solve_and_verify(problem, problem.config.formulation, progress)
    if problem.config.limits_analysis is not None:
        t0 = time.perf_counter()
        result.values["limits_analysis"] = limits_analysis(problem, sol)
        result.timings["limits_analysis"] = time.perf_counter() - t0
    return result


def limits_analysis(problem: RangeProblem, sol: mr.RangeSolution | None) -> dict:
    """The motor-limit box and the pose boxes classified (:mod:`.max_range.limits`), each
    beside the solution's box when it is verified."""
    la, spec = problem.config.limits_analysis, problem.spec
    box = sol.box if sol is not None and sol.verification and sol.verification.verified \
        else None
    out: dict = {"proper_box": None if box is None else {"theta_min": box.lo,
                                                         "theta_max": box.hi}}
    if la.theta_box is not None:
        out["theta_box"] = mr_limits.classify_theta_box(
            spec, spec.lower, spec.upper, la.theta_box.sobol, la.theta_box.seed, box)
    out["pose_boxes"] = []
    for pb in la.pose_boxes:
        res = mr_limits.classify_pose_box(spec, pb.half_widths(), la.pose_sobol, la.pose_seed,
                                          la.path_points, box)
        out["pose_boxes"].append({"label": pb.label, **res})
    return out


def compare(problem: RangeProblem, progress: bool = False) -> Result:
    """``compare``: every applicable formulation, each verified, side by side."""
    names = problem.config.formulations or [
        f for f in FORMULATIONS if problem.spec.common or f != "bisection"]
    rows, results = [], {}
    for name in names:
        sol, res = solve_and_verify(problem, name, progress)
        results[name] = res.values
        v = res.values.get("verification") or {}
        rows.append({
            "formulation": name,
            "status": res.status.value,
            "verified": res.values.get("verified", False),
            "objective": res.values.get("objective"),
            "theta_max_mean": float(np.mean(res.values["theta_max"])) if sol else None,
            "theta_min_mean": float(np.mean(res.values["theta_min"])) if sol else None,
            "min_j1_margin": v.get("min_j1_margin"),
            "min_det_margin": v.get("min_det_margin"),
            "samples": (sol.nlp.get("samples") if sol else None),
            "variables": (sol.nlp.get("variables") if sol else None),
            "constraints": (sol.nlp.get("constraints") if sol else None),
            "solve_s": res.timings.get("solve"),
            "verify_s": res.timings.get("verify"),
        })
    objs = [r["objective"] for r in rows if r["objective"] is not None]
    spread = (max(objs) - min(objs)) if objs else float("nan")
    all_ok = all(r["verified"] for r in rows)
    # For a common range the objective is 12 r (Σλ = 6): the spread in r is spread / (2 Σλ).
    scale = 2 * float(np.sum(problem.spec.weights))
    status = Status.SOLVED if all_ok else Status.NOT_VERIFIED
    reason = (f"{len(rows)} formulations; {'all verified' if all_ok else 'not all verified'}; "
              f"objective spread {spread:.3g} (= {spread / scale:.3g} rad of mean half-width)")
    values = {"rows": rows, "results": results, "objective_spread": spread,
              "half_width_spread": spread / scale}
    if problem.config.sample_study is not None:
        values["sample_study"] = sample_study(problem, progress)
        agree = values["sample_study"]["max_bound_difference"]
        reason += f"; sample study: full space and reduced agree to {agree:.2g} rad"
    return Result(status, reason, values, {}, {})


def sample_study(problem: RangeProblem, progress: bool = False) -> dict:
    """``sampled_nlp`` and ``reduced`` by sample count (no verification): the box, IPOPT
    iterations, wall and CPU seconds of the whole call (start poses, build and solve)."""
    cfg, spec = problem.config, problem.spec
    st = cfg.sample_study
    rows = []
    for n in st.sobol:
        U = mr.unit_samples(st.corners, st.faces, n, cfg.sampling.seed)
        boxes = {}
        for name in st.formulations:
            if name == "sampled_nlp" and n > st.full_space_max:
                continue
            t0, c0 = time.perf_counter(), time.process_time()
            sol = (mr.solve_sampled(spec, U) if name == "sampled_nlp"
                   else mr.solve_reduced(spec, U, **mr.reduced_options(cfg.reduced)))
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            boxes[name] = sol.box
            rows.append({
                "formulation": name, "sobol": n, "samples": len(U),
                "status": sol.status.value, "objective": sol.objective,
                "theta_max_mean": float(np.mean(sol.box.hi)),
                "theta_min_mean": float(np.mean(sol.box.lo)),
                "ipopt_iterations": sol.nlp["iterations"],
                "constraints_in_ipopt": sol.nlp.get("constraints_in_ipopt", sol.nlp["constraints"]),
                "wall_s": wall, "cpu_s": cpu, "us_per_sample": 1e6 * wall / len(U),
            })
        if len(boxes) == 2:
            a, b = boxes.values()
            diff = float(max(np.max(np.abs(a.lo - b.lo)), np.max(np.abs(a.hi - b.hi))))
            for row in rows[-2:]:
                row["bound_difference"] = diff
    diffs = [r["bound_difference"] for r in rows if "bound_difference" in r]
    parts = ["64 corners"] * st.corners + ["12 facet centres"] * st.faces + ["K Sobol points"]
    out = {"rows": rows, "max_bound_difference": max(diffs) if diffs else float("nan"),
           "full_space_max": st.full_space_max, "sample_set": " + ".join(parts)}
    for name in st.formulations:
        pts = [(r["samples"], r["wall_s"]) for r in rows if r["formulation"] == name]
        if len(pts) > 1:
            n_, t_ = np.log(np.array(pts)).T
            out[f"growth_exponent_{name}"] = float(np.polyfit(n_, t_, 1)[0])
    return out

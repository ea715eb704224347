"""The ``kind: theta0`` build and solve steps: initial crank angles θ0 (paper Eq. 15–16).

``build`` resolves the robot and the pose set, ``solve`` collects the crank angles over the
pose set, runs the grid traversal and the IPOPT refinement per chain
(:mod:`rss6opt.formulations.theta0`) and checks the ranges over the whole sampled workspace;
:mod:`rss6opt.reports.theta0` writes ``result.json``, ``objective.csv`` and the PNGs.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..config import problem_source
from ..errors import ProblemFileError, UnreachablePoseError
from ..progress import progress as progress_bar
from ..robot import Robot
from ..solve import Result, Status
from . import theta0 as t0
from .workspace.boundary import boundary_of_orientation
from .workspace.margins import BufferedMap
from .workspace.problem import build_spec

# Occupancy bins over the circle for the whole-workspace check of the ranges.
CHECK_BINS = 1 << 16


@dataclass
class Theta0Built:
    """A θ0 problem ready to collect crank angles."""

    problem: object
    robot: Robot
    workspace: tuple | None  # (margins, orientations, grid) for a workspace pose set
    poses: np.ndarray | None  # (N, 6) for trajectories
    angles: Angles | None = None  # filled by the first solve; reused by later ones


def _trajectory_poses(problem) -> np.ndarray:
    rows = []
    for seg in problem.pose_set.trajectories:
        a = np.array(seg.start, float)
        b = a if seg.end is None else np.array(seg.end, float)
        s = np.linspace(0.0, 1.0, seg.count) if seg.count > 1 else np.zeros(1)
        rows.append(a + s[:, None] * (b - a))
    return np.concatenate(rows)


def build(problem) -> Theta0Built:
    """Resolve the robot and the pose set (no angles yet)."""
    robot = Robot.from_config(problem.robot)
    spec = problem.pose_set.workspace
    if spec is not None:
        return Theta0Built(problem, robot, build_spec(spec, robot), None)
    return Theta0Built(problem, robot, None, _trajectory_poses(problem))


# ---------------------------------------------------------------------------- angles
@dataclass
class Angles:
    """Absolute crank angles ``φ = θ + θ0_robot`` (rad) of the pose set, both IK branches."""

    phi_plus: np.ndarray  # (K, 6)
    phi_minus: np.ndarray
    working_mode: np.ndarray
    occupancy: np.ndarray | None  # (6, CHECK_BINS) bool: working-mode φ of inside nodes
    info: dict

    def chain(self, i: int, reading: str):
        if reading == "working_mode":
            return np.where(self.working_mode[i] > 0, self.phi_plus[:, i], self.phi_minus[:, i])
        return self.phi_plus[:, i], self.phi_minus[:, i]


def _bins(phi: np.ndarray) -> np.ndarray:
    return np.minimum((np.mod(phi, t0.TWO_PI) / t0.TWO_PI * CHECK_BINS).astype(np.int64),
                      CHECK_BINS - 1)


def problem_source_str(problem) -> str | None:
    src = problem_source(problem)
    return str(src) if src else None


def collect_angles(built: Theta0Built, progress: bool = False) -> Angles:
    """Crank angles of every pose of the set (and the inside-node occupancy for the check)."""
    theta0 = built.robot.geometry.theta0
    wm = built.robot.working_mode
    if built.workspace is None:
        bm = BufferedMap(built.robot.kinematics.ik, 4096)
        plus, minus, c = bm(built.poses)
        bad = np.flatnonzero(np.any(np.abs(c) > 1 + 1e-12, axis=1))
        if len(bad):
            k = int(bad[0])
            chains = [i + 1 for i in range(6) if abs(c[k, i]) > 1 + 1e-12]
            counts = np.cumsum([seg.count for seg in built.problem.pose_set.trajectories])
            seg = int(np.searchsorted(counts, k, side="right"))
            err = UnreachablePoseError(chains, c[k], built.poses[k])
            raise ProblemFileError(problem_source_str(built.problem),
                                   f"pose_set.trajectories[{seg}]: {err}")
        info = {"source": "trajectories", "poses": len(built.poses)}
        return Angles(plus + theta0, minus + theta0, wm, None, info)
    margins, orientations, grid = built.workspace
    use = built.problem.pose_set.use
    positions = grid.positions()
    detail = BufferedMap(margins.detail, margins.chunk, margins.backend)
    occ = np.zeros((6, CHECK_BINS), bool)
    plus_parts, minus_parts = [], []
    n_boundary = n_inside = 0
    bar = progress_bar(total=len(orientations), desc="orientations", enabled=progress)
    with bar:
        for o in range(len(orientations)):
            arms = margins.arms(orientations.rpy[o])
            m, _ = margins.margin(positions, arms)
            bp = boundary_of_orientation(margins, positions, arms, m, grid.shape, o)
            _, _, tp, tm, _ = detail(bp.inner, arms)
            plus_parts.append(tp)
            minus_parts.append(tm)
            n_boundary += len(bp)
            inside = positions[m >= 0]
            n_inside += len(inside)
            _, _, ip, im, _ = detail(inside, arms)
            wphi = np.where(wm[None, :] > 0, ip, im) + theta0
            for i in range(6):
                occ[i, _bins(wphi[:, i])] = True
            if use == "boundary_and_inside":
                plus_parts.append(ip)
                minus_parts.append(im)
            bar.update(1)
    plus = np.concatenate(plus_parts) + theta0
    minus = np.concatenate(minus_parts) + theta0
    info = {"source": "workspace", "use": use, "orientations": len(orientations),
            "orientation_set": orientations.description, "grid_step_mm": grid.step,
            "grid_nodes": grid.size, "boundary_points": n_boundary,
            "inside_nodes_checked": n_inside, "poses": len(plus)}
    return Angles(plus, minus, wm, occ, info)


# ---------------------------------------------------------------------------- solve
def _coverage(occ: np.ndarray, theta0: float, r_min: float, r_max: float) -> tuple[bool, float]:
    """Do all occupied bins lie in ``[θ0 + r_min, θ0 + r_max]`` (± one bin)? And the worst
    excess (rad)."""
    w = t0.TWO_PI / CHECK_BINS
    centers = (np.flatnonzero(occ) + 0.5) * w
    if len(centers) == 0:
        return True, 0.0
    r = t0.wrap(centers - theta0)
    excess = float(max(np.max(r - r_max), np.max(r_min - r), 0.0))
    return excess <= w, excess


def _reference_comparison(ref, theta0: np.ndarray, chains: list[dict]) -> dict:
    """The result against a published θ0 (the file's ``reference``): differences, the
    objective there, and, with the reference's grid step, the same pose set's answer on that
    grid and whether it is the reference (then a difference is the grid's, not the method's)."""
    out = {"theta0": np.asarray(ref.theta0), "source": ref.source, "note": ref.note,
           "difference_rad": t0.wrap(theta0 - np.asarray(ref.theta0)),
           "objective_at_reference": [r["reference"]["value"] for r in chains],
           "objective_total_at_reference": float(sum(r["reference"]["value"] for r in chains))}
    if ref.grid_step:
        coarse = np.array([r["coarse_grid_theta0"] for r in chains])
        out.update({"coarse_grid_step_rad": ref.grid_step, "coarse_grid_theta0": coarse,
                    "coarse_grid_equals_reference": bool(np.allclose(
                        t0.wrap(coarse - np.asarray(ref.theta0)), 0, atol=1e-12))})
    return out


def _motor_limit_check(limits: np.ndarray, ranges) -> dict:
    """Does the range each chain needs fit its motor limits (relative to θ0, SPEC.md)?

    ``span_fits``: the travel the chain needs is at most its motor's travel (whatever θ0);
    ``range_within_limits``: the needed range relative to the chosen θ0 lies inside the limits
    (read, like θ, relative to θ0).
    """
    lim = np.asarray(limits, float)
    r = np.asarray(ranges, float)
    need, have = r[:, 1] - r[:, 0], lim[:, 1] - lim[:, 0]
    return {"theta_limits": lim, "limited": bool(np.any(have < 2 * np.pi - 1e-9)),
            "required_span": need, "limit_span": have, "span_fits": need <= have + 1e-12,
            "range_within_limits": (r[:, 0] >= lim[:, 0] - 1e-12) & (r[:, 1] <= lim[:, 1] + 1e-12)}


def solve(built: Theta0Built, progress: bool = False) -> Result:
    """Grid traversal and refinement per chain, with the whole-workspace check."""
    p = built.problem
    t_start = time.perf_counter()
    if built.angles is None:
        built.angles = collect_angles(built, progress)
    angles = built.angles
    t_collect = time.perf_counter() - t_start
    reading, lam = p.branch_reading, p.weight
    grid, step = t0.theta0_grid(p.grid_step)
    reference = p.reference
    ref_theta0 = None if reference is None else np.asarray(reference.theta0)
    coarse_grid = (t0.theta0_grid(reference.grid_step)[0]
                   if reference is not None and reference.grid_step else None)
    file_theta0 = np.asarray(built.robot.geometry.theta0, dtype=float)
    chains, curves = [], []
    worst_status = Status.SOLVED
    for i in range(6):
        a = angles.chain(i, reading)
        g = t0.grid_objective(a, grid, lam, reading)
        row = {"chain": i + 1, "grid": {k: g[k] for k in ("theta0", "value", "r_min", "r_max")}}
        if p.refine:
            ref = t0.refine(a, g["theta0"], g["value"], step, lam, reading)
            row["refined"] = {
                "theta0": ref.theta0, "value": ref.value, "r_min": ref.r_min,
                "r_max": ref.r_max, "kept_grid": ref.kept_grid, "ipopt_status": ref.status,
                "ipopt_reason": ref.reason, "iterations": ref.iterations,
                "nlp_theta0": ref.nlp_theta0, "nlp_objective": ref.nlp_objective,
                "cell": ref.bounds}
            if not ref.status.success:
                worst_status = ref.status
            final = row["refined"]
        else:
            final = row["grid"]
        row["theta0"], row["value"] = final["theta0"], final["value"]
        row["range"] = [final["r_min"], final["r_max"]]
        # The same objective at the robot file's θ0, at θ0 = 0 and at the reference's θ0.
        for key, at in (("robot_file", file_theta0[i]), ("theta0_zero", 0.0),
                        ("reference", None if ref_theta0 is None else ref_theta0[i])):
            if at is not None:
                v, lo_, hi_ = t0.evaluate(a, float(at), lam, reading)
                row[key] = {"theta0": float(at), "value": v, "range": [lo_, hi_]}
        if coarse_grid is not None:
            row["coarse_grid_theta0"] = t0.grid_objective(a, coarse_grid, lam, reading)["theta0"]
        if angles.occupancy is not None and reading == "working_mode":
            ok, excess = _coverage(angles.occupancy[i], row["theta0"], *row["range"])
            row["whole_workspace_check"] = {"covered": ok, "excess_rad": excess}
        chains.append(row)
        curves.append(g["objective"])
    theta0 = np.array([r["theta0"] for r in chains])
    checks = [r.get("whole_workspace_check", {}).get("covered", True) for r in chains]
    if angles.occupancy is None:
        how = "the pose set is the whole domain (trajectories); ranges evaluated on every pose"
    elif reading == "working_mode":
        how = (f"every inside grid node at every sampled orientation "
               f"({angles.info['inside_nodes_checked']} node-orientations) has its "
               f"working-mode crank angle within the range ({CHECK_BINS}-bin occupancy of the "
               "circle, to one bin)")
    else:
        how = ("nearest-branch reading: ranges evaluated on the pose set only (the branch at an "
               "inside node depends on theta0)")
    verified = all(checks)
    if not verified:
        status, reason = Status.NOT_VERIFIED, ("not verified: an inside node needs a crank "
                                               "angle outside the range of a chain")
    elif worst_status.success:
        status, reason = Status.SOLVED, (
            "theta0 = [" + ", ".join(f"{v:+.4f}" for v in theta0) + "] rad; total objective "
            f"{sum(r['value'] for r in chains):.4f} rad")
    else:
        status, reason = worst_status, ("IPOPT refinement failed for a chain; its grid value "
                                        "is kept")
    values = {
        "theta0": theta0, "theta0_deg": np.degrees(theta0),
        "objective": [r["value"] for r in chains],
        "objective_total": float(sum(r["value"] for r in chains)),
        "ranges": [r["range"] for r in chains],
        "range_widths": [r["range"][1] - r["range"][0] for r in chains],
        "lambda": lam, "branch_reading": reading,
        "grid_step": {"requested_rad": p.grid_step, "used_rad": step,
                      "used_deg": math.degrees(step), "points": len(grid)},
        "refine": p.refine,
        "robot_file": {
            "theta0": file_theta0,
            "difference_rad": t0.wrap(theta0 - file_theta0),
            "objective": [r["robot_file"]["value"] for r in chains],
            "objective_total": float(sum(r["robot_file"]["value"] for r in chains)),
        },
        "motor_limits": _motor_limit_check(built.robot.theta_limits,
                                           [r["range"] for r in chains]),
        "chains": chains,
        "pose_set": angles.info,
        "verification": {"method": how, "verified": verified},
        "_plot": {"grid": grid, "curves": curves, "chains": chains, "lambda": lam,
                  "reading": reading, "step": step},
    }
    if reference is not None:
        values["reference_comparison"] = _reference_comparison(reference, theta0, chains)
    stats = {"grid_points": len(grid), "poses": angles.info["poses"]}
    if built.workspace is not None:
        stats["margin_evaluations"] = built.workspace[0].evaluations
    timings = {"collect": t_collect, "solve": time.perf_counter() - t_start}
    return Result(status, reason, values, stats, timings)

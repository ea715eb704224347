"""``sampled_nlp``: one IPOPT NLP of Eq. 17 over a fixed set of unit-cube samples."""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ...solve import NLPResult, ipopt_options, solve_nlp
from .spec import (
    MARGIN_NAMES,
    Box,
    InfeasibleRange,
    RangeSolution,
    RangeSpec,
    check_box,
    check_home,
    margins_function,
)

# ---------------------------------------------------------------------------- sampled NLP
CLOSURE_SCALE = 1e3  # closure constraints of the NLP in µm (mm × 1e3)


class SampledNLP:
    """The sampled NLP of Eq. 17 for a fixed sample set ``U`` (K, 6).

    Variables ``x = [range; vec(D)]`` with ``range = r`` (common) or ``[θmin; θmax]`` and
    ``D[:, k] = p_k − p_home``. Constraints per sample: closure (6, = 0), the 7 margins
    (≥ required). The per-sample Function is mapped over K, so IPOPT sees a block-sparse
    Jacobian with the few range columns dense.
    """

    def __init__(self, spec: RangeSpec, U: np.ndarray):
        self.spec, self.U = spec, np.asarray(U, float)
        robot = spec.robot
        K = len(self.U)
        self.K = K
        home = robot.home.pose
        fn = margins_function(robot)
        lo, hi = ca.SX.sym("theta_min", 6), ca.SX.sym("theta_max", 6)
        u, d = ca.SX.sym("u", 6), ca.SX.sym("pose_offset", 6)
        clo, m = fn(home + d, lo + u * (hi - lo))
        sample = ca.Function("range_sample", [lo, hi, u, d], [clo, m],
                             ["theta_min", "theta_max", "u", "pose_offset"],
                             ["closure", "margins"])
        self.n_range = 1 if spec.common else 12
        R = ca.MX.sym("range", self.n_range)
        D = ca.MX.sym("D", 6, K)
        if spec.common:
            lo_x, hi_x = -R * ca.DM.ones(6), R * ca.DM.ones(6)
            f = -R * float(np.sum(spec.weights)) * 2
        else:
            lo_x, hi_x = R[0:6], R[6:12]
            f = -ca.dot(ca.DM(spec.weights), hi_x - lo_x)
        clo_all, m_all = sample.map(K)(lo_x, hi_x, ca.DM(self.U.T), D)
        # Closure rows in µm: IPOPT's constraint-violation tolerance is absolute and set to the
        # margin tolerance, and near a singularity a closure error moves the margins by
        # ~1/σmin(J2) times as much, so the closure must hold far tighter than the margins.
        g = ca.vertcat(CLOSURE_SCALE * ca.vec(clo_all), ca.vec(m_all))
        x = ca.vertcat(R, ca.vec(D))
        opts = ipopt_options(**spec.ipopt_options())
        self.solver = ca.nlpsol("max_range_sampled", "ipopt", {"x": x, "f": f, "g": g}, opts)
        self.n_x, self.n_g = int(x.numel()), int(g.numel())
        req = spec.required
        self.lbg = np.r_[np.zeros(6 * K), np.tile(req, K)]
        self.ubg = np.r_[np.zeros(6 * K), np.full(7 * K, np.inf)]
        self.lbx_range, self.ubx_range = spec.range_bounds()

    def box_of(self, x: np.ndarray) -> Box:
        # IPOPT may leave a bound by its relaxation (~1e-8): clip back into the bounds.
        return self.spec.box_of_range(
            np.clip(x[: self.n_range], self.lbx_range, self.ubx_range))

    def solve(self, box0: Box, poses0: np.ndarray, lam_g0=None) -> tuple[Box, np.ndarray,
                                                                        NLPResult]:
        """Solve from ``box0`` with sample poses ``poses0`` (K, 6); returns box, poses, raw."""
        home = self.spec.robot.home.pose
        x0 = np.r_[self.spec.range_vector(box0), (poses0 - home).ravel()]
        lbx = np.r_[self.lbx_range, np.full(6 * self.K, -np.inf)]
        ubx = np.r_[self.ubx_range, np.full(6 * self.K, np.inf)]
        out = solve_nlp(self.solver, x0, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg,
                        lam_g0=lam_g0)
        box = self.box_of(out.x)
        poses = home + out.x[self.n_range:].reshape(self.K, 6)
        return box, poses, out

    def binding(self, out: NLPResult, box: Box, poses: np.ndarray, limit: int = 12) -> list:
        """Samples whose margin constraints are active (multiplier > 0), largest first."""
        if out.lam_g.size != self.n_g:
            return []
        lam = out.lam_g[6 * self.K:].reshape(self.K, 7)
        val = out.g[6 * self.K:].reshape(self.K, 7)
        rows = []
        for k, j in zip(*np.nonzero(np.abs(lam) > 1e-9), strict=True):
            rows.append({
                "constraint": MARGIN_NAMES[j], "sample": int(k), "u": self.U[k],
                "theta": box.theta(self.U[k])[0], "value": float(val[k, j]),
                "multiplier": float(abs(lam[k, j])),
                "is_corner": bool(np.all((self.U[k] == 0) | (self.U[k] == 1))),
            })
        rows.sort(key=lambda r: -r["multiplier"])
        return rows[:limit]


# Below this half-width (rad) a start box that is still not proper is an error, not halved.
TINY_RANGE = 1e-3


def start_box(spec: RangeSpec, U: np.ndarray) -> tuple[Box, np.ndarray, list]:
    """The box the NLP starts from and the home-branch DK poses at its samples.

    Half-width ``initial_range`` clipped to the bounds (a common range to :attr:`max_common`),
    halved until every sample of the box is reached from home by continuation with the
    margins met — but never below ``min_side`` (every admissible box contains ``[−min_side,
    min_side]⁶``) nor below :data:`TINY_RANGE`. Returns the box, the poses and the half-widths
    tried.

    Raises
    ------
    InfeasibleRange
        When the ``min_side`` box or the tiny box is not proper (what failed and where).
    """
    r = min(spec.initial_range, spec.max_common) if spec.common else spec.initial_range
    r = max(r, spec.min_side)
    floor = max(spec.min_side, TINY_RANGE)
    tried = []
    while True:
        box = Box(np.minimum(np.maximum(-r, spec.lower), -spec.min_side),
                  np.maximum(np.minimum(r, spec.upper), spec.min_side))
        check = check_box(spec, box, U)
        tried.append(float(r))
        if check.proper:
            return box, check.poses, tried
        if r <= floor * (1 + 1e-12):
            where = np.round(check.theta, 4).tolist()
            if spec.min_side > 0 and r <= spec.min_side * (1 + 1e-12):
                raise InfeasibleRange(
                    f"min_side = {spec.min_side:.4g} rad cannot be met: the box "
                    f"[-{spec.min_side:.4g}, {spec.min_side:.4g}] rad on every chain, which "
                    f"every admissible box contains, is not proper: at theta = {where} "
                    f"{check.what}; lower min_side (or the margins)", theta=check.theta)
            raise InfeasibleRange(
                f"no proper start box: even the box of half-width {r:.3g} rad around home "
                f"(initial_range {spec.initial_range:.4g} rad halved {len(tried) - 1} times) "
                f"fails: at theta = {where} {check.what}; home is at or next to a "
                "bifurcation or singularity for these margins (lower margins.j1 / "
                "margins.det_j2, or check the robot)", theta=check.theta)
        r = max(r / 2, floor)


def solve_sampled(spec: RangeSpec, U: np.ndarray, box0: Box | None = None,
                  poses0: np.ndarray | None = None) -> RangeSolution:
    """``sampled_nlp``: one NLP over the samples ``U``; no whole-box check (see :func:`verify`)."""
    t0 = time.perf_counter()
    check_home(spec)
    tried = None
    if box0 is None:
        box0, poses0, tried = start_box(spec, U)
    elif poses0 is None:
        poses0 = spec.paths(box0.theta(U))["pose"]
    t_init = time.perf_counter() - t0
    nlp = SampledNLP(spec, U)
    t_build = time.perf_counter() - t0 - t_init
    box, poses, out = nlp.solve(box0, poses0)
    status = out.status
    reason = f"IPOPT: {out.reason}"
    sol = RangeSolution(
        "sampled_nlp", status, reason, box, box.objective(spec.weights), None,
        nlp.binding(out, box, poses), [],
        {"samples": nlp.K, "variables": nlp.n_x, "constraints": nlp.n_g,
         "iterations": out.iterations, "return_status": out.return_status,
         **({"start_half_widths": tried} if tried else {})},
        {"initial_poses": t_init, "build": t_build, "solve": out.time_s}, out,
        np.asarray(U), poses)
    return sol

"""Eq. 17 in reduced space: the DK pose of every sample is an implicit function of the bounds.

The sampled NLP (:class:`~rss6opt.formulations.max_range.SampledNLP`) carries one pose (6
variables, 6 closure equations) per sample. Here IPOPT sees only the range, ``r`` (common) or
``[θmin; θmax]`` (12), and the seven margins of the samples; each sample's home-branch DK root
``x_k(θ_k)``, ``θ_k = θmin + u_k ∘ (θmax − θmin)``, is solved inside the function evaluation.

Pieces (:mod:`.implicit`; named ``casadi.Function``, one robot's numbers)
    ``range_dk_residual`` (:func:`dk_residual_function`): the closure ``F(x, θ)`` and its
    Jacobians ``F_x``, ``F_θ``; ``range_margin_sensitivity``
    (:func:`margin_sensitivity_function`): the margins and, by the implicit-function theorem,
    ``dx/dθ = −F_x⁻¹ F_θ`` and ``dm/dθ = ∂m/∂x · dx/dθ + ∂m/∂θ``; ``range_track_step``
    (:func:`track_step_function`): the IFT predictor ``x + dx/dθ Δθ``, four masked Newton
    steps, the margins and ``dx/dθ`` at the new root; ``range_margin_hessian``
    (:func:`margin_hessian_function`, for ``hessian="exact"``): the second-order IFT
    ``Zᵀ∇²(λᵀm + μᵀF) Z``, ``Z = [dx/dθ; I]``, ``μ = −F_x⁻ᵀ ∂(λᵀm)/∂x``. All compiled with
    gcc and mapped over samples (:func:`rss6opt.evaluation.compiled_functions`, SX fallback;
    gcc takes ~5 s per robot, cached; SX costs ~0.7 ms per sample and solve against ~0.1 ms),
    called through CasADi's ``Function.buffer`` straight on numpy memory.

Home branch (:class:`SampleTracker`)
    Every sample keeps its last accepted root. An evaluation moves it to its new θ by
    predictor-corrector steps of at most ``max_step`` (0.05 rad, the continuation's step),
    refusing a step whose Newton does not converge (1e-10 mm), whose corrector moves more
    than half the predictor (a jump towards another root), or that changes ``sign(J1)`` or
    ``sign(det J2)`` from the home pattern (a margin below ``-tolerance``, the continuation's
    sign test); refused steps are halved down to 1e-6 rad. A
    sample that cannot be moved is reached again by the same march from home along
    ``s·θ_k`` (the definition of the home branch, as in ``dk_paths``). A sample that cannot be
    reached from home either lies beyond a bifurcation or parallel singularity for these
    bounds: its margins are extrapolated to first order from the stop point,
    ``q_stop + dq/dθ|_stop (θ_k − s*θ_k)``, with that slope as its derivative, and the margin
    that vanishes at the stop is capped at ``−|dq_j/dθ · (θ_k − s*θ_k)|`` (≤ 0). The value
    is continuous where the sample leaves the proper region, below the required margin
    beyond it, and its gradient points back, so IPOPT's filter line search backs off as from
    any violated constraint (a NaN would make IPOPT cut the step but leave it no derivative
    at an accepted infeasible point). No sample ever returns a root of another mode, and a
    sample beyond the proper region is never feasible.

det J2 squared, and folds (Reachy Mini)
    The paper robot's range ends at J1 bifurcations, where the DK is smooth. Reachy Mini's
    ends at folds of the DK: det J2 falls like the square root of the distance, so it and
    ``dx/dθ`` have unbounded slopes there (~1e5 per rad measured). The NLP therefore sees the
    det J2 margin ``d`` as ``d|d|/m_det ≥ m_det`` (the same set), which falls linearly at a
    fold; with the plain margin IPOPT ran out of 500 iterations on Reachy Mini's per-chain
    range, with it it needs 20. The cap above is the safety net there: a march stops a
    little before a fold (its smallest step), and with the plain margin the straight line from
    the stop point crossed the required margin beyond the fold (measured: 5e-7 rad past the
    full-space answer without the cap); squared, the line is exact to first order at the
    fold. Feasibility is asked of IPOPT in absolute terms (``constr_viol_tol`` =
    ``margins.tolerance``, no bound relaxation: :meth:`RangeSpec.ipopt_options`): its
    defaults left such steep margins 1e-5 short.

IPOPT sees all samples, or a working set (default)
    Measured on this machine (paper robot, common range, Sobol samples, one core): with
    all ``7 K`` margin constraints the Jacobian is dense in the range columns and MUMPS's
    factorisation dominates (IPOPT's own time 2.8 s of 3.6 s at K = 4096, 21 s of 24 s at
    K = 16384; per-chain K = 4096 15.7 s). So :func:`solve_reduced` gives IPOPT a working set:
    the 128 samples predicted to bind first (linear prediction of the margins along a uniform
    growth of the box), solves, evaluates *all* K samples at the new box with the tracker,
    adds the violators (by more than the margin tolerance) and re-solves until none is left
    (1–2 rounds on the benchmarks); a box short of the working set's own margins is an error.
    The result meets all K samples' margins and is a KKT point of the NLP
    over all of them (outside samples have zero multipliers): the same box as the full
    sample set (to 2e-8 rad on the benchmarks). ``working_set=False`` keeps the
    all-samples NLP for comparison.

Hessian
    Limited-memory (IPOPT's L-BFGS) by default: with 1 or 12 variables it needs as few
    iterations as the exact Hessian (10 against 14 on the paper robot's common range, 17–19
    against 16–17 per chain, 20 against 24 on Reachy Mini per chain) and no further
    library: the exact reduced Hessian (``hessian="exact"``, :func:`margin_hessian_function`,
    41k instructions) takes gcc ~22 s per robot.

Callback vs ``rootfinder``
    CasADi's ``rootfinder`` mapped over the samples inside an MX graph (the simplest form:
    exact derivatives by CasADi's IFT, start guesses fixed at the initial box) needs no
    code here but cannot keep samples on the home branch (no sign checks, no warm start, no
    fallback) and measured 0.48 s (limited-memory; 1.25 s with its exact Hessian) against
    0.16–0.22 s for this callback with all samples at K = 256 and 1.80 s against 0.86 s at
    K = 1024 (``max_range_design`` in benchmarks/bench_max_range.py re-measures it). The
    callback is kept.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ...solve import NLPResult, Status, ipopt_options, solve_nlp
from .implicit import (
    SampleTracker,
    TrackStats,
    dk_residual_function,
    margin_hessian_function,
    margin_sensitivity_function,
    track_step_function,
)
from .sampled_nlp import start_box
from .spec import MARGIN_NAMES, Box, RangeSolution, RangeSpec, check_home

__all__ = [
    "dk_residual_function", "margin_sensitivity_function", "margin_hessian_function",
    "track_step_function", "SampleTracker", "TrackStats", "ReducedNLP", "solve_reduced",
    "ExchangeInner", "reduced_options",
]


# ---------------------------------------------------------------------------- NLP
class _MarginsCallback(ca.Callback):
    """``g(range) -> margins of the working samples`` (7 per sample), with its Jacobian."""

    def __init__(self, owner: ReducedNLP, name: str, jacobian: bool = False):
        ca.Callback.__init__(self)
        self.owner, self.is_jacobian = owner, jacobian
        self._jac = None
        self.construct(name, {"enable_fd": False})

    def get_n_in(self):
        return 2 if self.is_jacobian else 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        n = self.owner.n_range if i == 0 else self.owner.n_g
        return ca.Sparsity.dense(n, 1)

    def get_sparsity_out(self, i):
        o = self.owner
        return ca.Sparsity.dense(o.n_g, o.n_range if self.is_jacobian else 1)

    def eval(self, arg):
        g, J = self.owner.evaluate(np.array(arg[0]).ravel())
        return [J if self.is_jacobian else g]

    def has_jacobian(self):
        return not self.is_jacobian

    def get_jacobian(self, name, inames, onames, opts):
        self._jac = _MarginsCallback(self.owner, name, jacobian=True)
        return self._jac


class _HessianCallback(ca.Callback):
    """``hess_lag(range, p, lam_f, lam_g) -> triu ∇²(λᵀg)`` (the objective is linear)."""

    def __init__(self, owner: ReducedNLP, name: str):
        ca.Callback.__init__(self)
        self.owner = owner
        self.construct(name, {"enable_fd": False})

    def get_n_in(self):
        return 4

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        o = self.owner
        return ca.Sparsity.dense([o.n_range, 0, 1, o.n_g][i], 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.upper(self.owner.n_range)

    def eval(self, arg):
        H = self.owner.hessian(np.array(arg[0]).ravel(), np.array(arg[3]).ravel())
        return [ca.triu(ca.DM(H))]


class ReducedNLP:
    """Eq. 17 over the range bounds only, for the samples ``idx`` of a :class:`SampleTracker`.

    Variables: ``r`` (common) or ``[θmin; θmax]`` (12). Constraints: the 7 margins of every
    sample in ``idx`` (≥ required), each an implicit function of the bounds through the
    sample's home-branch DK root. Derivatives by the chain rule
    ``dm_k/dbounds = dm/dθ · dθ_k/dbounds`` with ``θ_k = θmin + u_k ∘ (θmax − θmin)``:
    ``dθ_k/dr = 2u_k − 1`` (common), ``dθ_k/dθmin = diag(1 − u_k)``, ``dθ_k/dθmax =
    diag(u_k)``.
    """

    def __init__(self, spec: RangeSpec, tracker: SampleTracker, idx=None,
                 hessian: str = "limited-memory"):
        self.spec, self.tracker = spec, tracker
        self.idx = np.arange(tracker.K) if idx is None else np.asarray(idx, int)
        self.n_range = 1 if spec.common else 12
        self.n_g = 7 * len(self.idx)
        U = tracker.U[self.idx]
        self._dtheta = (2 * U - 1) if spec.common else np.concatenate([1 - U, U], axis=1)
        self._memo: tuple | None = None
        self.evaluations = 0
        self.callback = _MarginsCallback(self, "range_reduced_margins")
        R = ca.MX.sym("range", self.n_range)
        if spec.common:
            f = -R * float(np.sum(spec.weights)) * 2
        else:
            f = -ca.dot(ca.DM(spec.weights), R[6:12] - R[0:6])
        self.hessian_approximation = hessian
        # The spec's IPOPT options: feasibility to the margin tolerance in absolute terms, no
        # bound relaxation (near a fold a margin's slope is ~1e3-1e4 per rad, and IPOPT's
        # default bound relaxation and projection moved such a margin by 1e-5).
        opts = ipopt_options(**{"hessian_approximation": hessian, **spec.ipopt_options()})
        if hessian == "exact":
            self.hessian_callback = _HessianCallback(self, "range_reduced_hessian")
            opts["hess_lag"] = self.hessian_callback
        self.solver = ca.nlpsol("max_range_reduced", "ipopt",
                                {"x": R, "f": f, "g": self.callback(R)}, opts)
        self.lbg = np.tile(tracker.required, len(self.idx))
        self.ubg = np.full(self.n_g, np.inf)
        self.lbx, self.ubx = spec.range_bounds()

    def box(self, x: np.ndarray, clip: bool = False) -> Box:
        """The box of the range variables ``x``, clipped into the bounds when ``clip``."""
        return self.spec.box_of_range(np.clip(x, self.lbx, self.ubx) if clip else x)

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Constraint values (7n) and Jacobian (7n × n_range) at ``x`` (memoised)."""
        if self._memo is not None and np.array_equal(self._memo[0], x):
            return self._memo[1], self._memo[2]
        self.evaluations += 1
        m, G = self.tracker.evaluate(self.box(x), self.idx)
        if self.spec.common:
            J = np.einsum("nji,ni->nj", G, self._dtheta).reshape(-1, 1)
        else:
            J = np.concatenate([G * self._dtheta[:, None, :6], G * self._dtheta[:, None, 6:]],
                               axis=2).reshape(-1, 12)
        self._memo = (x.copy(), m.reshape(-1), J)
        return self._memo[1], J

    def hessian(self, x: np.ndarray, lam_g: np.ndarray) -> np.ndarray:
        """``∇²_range Σ λ_kj m_kj`` (n_range × n_range) at ``x``: each sample's reduced
        Hessian (:func:`~.implicit.margin_hessian_function`) through ``θ_k``'s linear map."""
        self.evaluate(x)  # the samples' roots at x (memoised)
        H = self.tracker.hessian(self.idx, lam_g.reshape(-1, 7))
        D = self._dtheta
        if self.spec.common:
            return np.array([[np.einsum("ni,nij,nj->", D, H, D)]])
        lo, hi = D[:, :6], D[:, 6:]
        blocks = [[np.einsum("ni,nij,nj->ij", a, H, b) for b in (lo, hi)] for a in (lo, hi)]
        return np.block(blocks)

    def solve(self, box0: Box) -> tuple[Box, NLPResult]:
        out = solve_nlp(self.solver, self.spec.range_vector(box0), lbx=self.lbx, ubx=self.ubx,
                        lbg=self.lbg, ubg=self.ubg)
        return self.box(out.x, clip=True), out


# ---------------------------------------------------------------------------- solve
# Samples in the first working set. Measured: 16 needed a second round at K = 16384 (paper
# robot); 64 and 128 one round, as fast. Eq. 17 per chain is non-convex and the working set
# steers IPOPT's path: on Reachy Mini per chain (min_side 10 deg) 128 reaches the full-space
# NLP's optimum, 64 its mirror image (same objective to 8e-7), 16 a better one (3.6144
# against 3.5829 rad, verified).
FIRST_SET = 128


def _first_working_set(spec: RangeSpec, tracker: SampleTracker, size: int) -> np.ndarray:
    """The ``size`` samples predicted to bind first when the box grows uniformly.

    Along ``θmin → θmin − t``, ``θmax → θmax + t`` every sample moves by ``dθ_k/dt = 2u_k − 1``;
    the first-order prediction of the ``t`` at which margin j of sample k reaches its required
    value is ``(m_kj − req_j) / (−dm_kj/dt)`` for the decreasing ones (the margins themselves,
    at the samples' current roots, not the NLP's squared det J2).
    """
    slope = -np.einsum("nji,ni->nj", tracker.G, 2 * tracker.U - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_hit = np.where(slope > 0, (tracker.m - spec.required) / slope, np.inf)
    return np.sort(np.argsort(np.min(t_hit, axis=1), kind="stable")[:size])


def solve_reduced(spec: RangeSpec, U: np.ndarray, box0: Box | None = None,
                  tracker: SampleTracker | None = None, working_set: bool = True,
                  first_set: int | None = None, add_per_round: int = 64,
                  max_rounds: int = 50, tolerance: float | None = None,
                  max_step: float = 0.05, hessian: str = "limited-memory") -> RangeSolution:
    """``reduced``: Eq. 17 over the bounds only, every sample's DK an implicit function.

    With ``working_set`` IPOPT sees the margins of a working set of samples, and after each
    solve the tracker evaluates all samples at the new box; samples violating their margins
    by more than ``tolerance`` (default the spec's, which is also IPOPT's constraint
    tolerance) join the set, until none does. The final box
    then meets every sample's constraints and is a KKT point of the NLP over all samples
    (the samples outside the set have zero multipliers). Without ``working_set`` one IPOPT
    solve sees all ``7 K`` constraints (see the module docstring for the timings).
    """
    t0 = time.perf_counter()
    c0 = time.process_time()
    check_home(spec)
    tolerance = spec.tolerance if tolerance is None else tolerance
    U = np.asarray(U, float)
    K = len(U)
    if tracker is None:
        tracker = SampleTracker(spec, U, max_step=max_step)
    else:  # warm: the tracker's samples are the first rows of U (exchange rounds add rows)
        n = tracker.K
        if n > K or not np.array_equal(tracker.U, U[:n]):
            raise ValueError("solve_reduced: the tracker's samples must be the first rows of U")
        if n < K:
            tracker.add_samples(U[n:])
    t_build = time.perf_counter() - t0
    req = tracker.required
    tried = None
    if box0 is None:  # start_box's first box; if it is not proper, start_box halves it
        r = max(min(spec.initial_range, spec.max_common) if spec.common
                else spec.initial_range, spec.min_side)
        box0 = Box(np.minimum(np.maximum(-r, spec.lower), -spec.min_side),
                   np.maximum(np.minimum(r, spec.upper), spec.min_side))
        m, _ = tracker.evaluate(box0)
        if tracker.beyond[:K].any() or np.min(m - req) < -tolerance:
            box0, _, tried = start_box(spec, U)  # raises InfeasibleRange when none is proper
    tracker.evaluate(box0)
    if working_set:
        size = first_set or FIRST_SET
        W = _first_working_set(spec, tracker, min(size, K))
    else:
        W = np.arange(K)
    history, iterations, box, out, nlp, short_inside = [], 0, box0, None, None, 0.0
    converged = False
    for rnd in range(1, max_rounds + 1):
        nlp = ReducedNLP(spec, tracker, W, hessian=hessian)
        box, out = nlp.solve(box0)
        iterations += out.iterations
        if not out.success:
            break
        m, _ = tracker.evaluate(box)
        slack = np.min(m - req, axis=1)
        outside = np.ones(K, bool)
        outside[W] = False
        viol = np.flatnonzero(outside & (slack < -tolerance))
        short_inside = float(-np.min(slack[W], initial=0.0))
        history.append({"round": rnd, "working_set": len(W), "objective": box.objective(
            spec.weights), "ipopt_iterations": out.iterations, "violations": len(viol),
            "worst_slack": float(np.min(slack))})
        if not len(viol):
            converged = short_inside <= tolerance
            break
        add = viol[np.argsort(slack[viol], kind="stable")[:add_per_round]]
        W = np.sort(np.r_[W, add])
    status, reason = out.status, f"IPOPT: {out.reason}"
    if out.success and not converged and history and not history[-1]["violations"]:
        status = Status.NUMERICAL_ERROR
        reason = (f"reduced: IPOPT's box violates margins of samples it saw by up to "
                  f"{short_inside:.3g} (more than {tolerance:g})")
    elif out.success and not converged:
        status = Status.MAX_ITERATIONS
        reason = (f"reduced: samples still violate their margins after {max_rounds} working-set "
                  "rounds")
    elif converged and working_set:
        reason += (f"; all {K} samples meet their margins after {len(history)} working-set "
                   f"round(s) ({len(W)} samples in the set)")
    binding = _binding(nlp, out, box) if nlp is not None else []
    stats = tracker.stats.as_dict()
    return RangeSolution(
        "reduced", status, reason, box, box.objective(spec.weights), None, binding, history,
        {"samples": K, "variables": nlp.n_range, "constraints": 7 * K,
         "constraints_in_ipopt": nlp.n_g, "working_set": len(W),
         "working_set_rounds": len(history),
         "iterations": iterations, "return_status": out.return_status,
         "hessian": hessian, "tracker": stats,
         "tracker_evaluation": tracker.evaluator.describe(),
         **({"start_half_widths": tried} if tried else {})},
        {"build": t_build, "solve": time.perf_counter() - t0 - t_build,
         "tracker": stats["seconds"], "cpu": time.process_time() - c0},
        out, U, tracker.pose[:K].copy())


def _binding(nlp: ReducedNLP, out: NLPResult, box: Box, limit: int = 12) -> list:
    """Samples whose margin constraints are active (multiplier > 0), largest first."""
    if out.lam_g.size != nlp.n_g:
        return []
    lam = out.lam_g.reshape(-1, 7)
    val = out.g.reshape(-1, 7).copy()
    if nlp.tracker.square_det:  # back to σ det J2 / L_c³
        q = val[:, 6]
        val[:, 6] = np.sign(q) * np.sqrt(np.abs(q) * nlp.tracker.det_scale)
    rows = []
    for i, j in zip(*np.nonzero(np.abs(lam) > 1e-9), strict=True):
        k = int(nlp.idx[i])
        u = nlp.tracker.U[k]
        rows.append({
            "constraint": MARGIN_NAMES[j], "sample": k, "u": u,
            "theta": box.theta(u)[0], "value": float(val[i, j]),
            "multiplier": float(abs(lam[i, j])),
            "is_corner": bool(np.all((u == 0) | (u == 1))),
        })
    rows.sort(key=lambda r: -r["multiplier"])
    return rows[:limit]


def reduced_options(settings) -> dict:
    """:func:`solve_reduced` keyword arguments from a problem file's ``reduced`` block."""
    return {"working_set": settings.working_set, "first_set": settings.first_set,
            "add_per_round": settings.add_per_round, "max_step": settings.max_step,
            "hessian": settings.hessian}


class ExchangeInner:
    """The round solve of ``exchange`` by :func:`solve_reduced`, one tracker for all rounds.

    Each exchange round appends its violators to the sample set; the tracker keeps the roots
    of the earlier samples, so a round only moves them to the new box.
    """

    def __init__(self, **options):
        self.options = options
        self.tracker: SampleTracker | None = None

    def __call__(self, spec: RangeSpec, U: np.ndarray) -> RangeSolution:
        if self.tracker is None:
            self.tracker = SampleTracker(spec, U, max_step=self.options.get("max_step", 0.05))
        return solve_reduced(spec, U, tracker=self.tracker, **self.options)

"""Initial crank angles θ0 (paper Eq. 15–16, SPEC.md "θ0 selection").

For chain i with absolute crank angles ``φ_k`` over a pose set, relative angles
``r_k = wrap(φ_k − θ0) ∈ (−π, π]`` (the angles unwrapped around θ0) give

    f_i(θ0) = (max r − min r) + λ |max r + min r|
            = |θ'max − θ'min| + λ |θ'max + θ'min − 2θ0|

Two readings of the branch (SPEC.md): the robot's working-mode branch at every pose (default),
or at every pose whichever of the two IK branches is nearest θ0. Chains are independent.

* :func:`grid_objective` — the paper's traversal of (−π, π] with step Δθ0 = 2π/n (it contains
  π and not −π, so the 2π period is covered once); exact extremes from sorted angles (working
  mode) or by interval stabbing (nearest branch, :func:`extremes_nearest`);
* :func:`refine` — IPOPT on the epigraph form, branch and unwrapping fixed by the grid's best
  cell: ``min U − L + λ s`` s.t. ``U ≥ φ̃_k``, ``L ≤ φ̃_k``, ``s ≥ ±(U + L − 2θ0)``, θ0 in the cell.
  The result is re-evaluated with the exact objective and kept only if it is not worse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..solve import Status, ipopt_options, solve_nlp

TWO_PI = 2 * math.pi
# Epigraph candidates kept on each side (the largest / smallest unwrapped angles).
EPIGRAPH_CANDIDATES = 16
# Grid points per dense block of the nearest-branch objective.
NEAREST_BLOCK = 64


def wrap(a):
    """Wrap to (−π, π]."""
    return math.pi - np.mod(math.pi - np.asarray(a, float), TWO_PI)


def theta0_grid(step: float) -> tuple[np.ndarray, float]:
    """``(grid, used_step)``: ``−π + k·2π/n``, k = 1..n, with ``n = round(2π/step)``."""
    n = max(1, int(round(TWO_PI / step)))
    used = TWO_PI / n
    return -math.pi + used * np.arange(1, n + 1), used


def extremes_working(phi: np.ndarray, theta0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(r_min, r_max)`` of ``wrap(φ − θ0)`` for each θ0, from the sorted angles (O(log K)).

    With ``b = mod(π − φ, 2π)`` sorted, ``r = π − mod(b + θ0, 2π)``; the elements with
    ``b ≥ 2π − t`` (``t = mod(θ0, 2π)``) wrap, so the extremes sit next to that split.
    """
    b = np.sort(np.mod(math.pi - np.asarray(phi, float), TWO_PI))
    t = np.mod(np.asarray(theta0, float), TWO_PI)
    idx = np.searchsorted(b, TWO_PI - t, side="left")
    K = len(b)
    a_min = np.where(idx < K, b[np.minimum(idx, K - 1)] + t - TWO_PI, b[0] + t)
    a_max = np.where(idx > 0, b[np.maximum(idx - 1, 0)] + t, b[-1] + t - TWO_PI)
    return math.pi - a_max, math.pi - a_min


def relative_nearest(phi_plus: np.ndarray, phi_minus: np.ndarray, theta0: np.ndarray
                     ) -> np.ndarray:
    """``(G, K)`` relative angles of the branch nearest each θ0 (ties: the ``+`` branch)."""
    rp = wrap(phi_plus[None, :] - np.asarray(theta0)[:, None])
    rm = wrap(phi_minus[None, :] - np.asarray(theta0)[:, None])
    return np.where(np.abs(rp) <= np.abs(rm), rp, rm)


def _range_reduce(n: int, starts: np.ndarray, ends: np.ndarray, values: np.ndarray,
                  op) -> np.ndarray:
    """``out[g] = op`` over the values of the index intervals ``[start, end]`` covering g.

    Offline range updates by a sparse table: each interval is two overlapping blocks of length
    2^L, pushed down level by level (O(#intervals + n log n)). Uncovered entries are ±inf.
    """
    fill = -np.inf if op is np.maximum else np.inf
    length = ends - starts + 1
    levels = np.floor(np.log2(np.maximum(length, 1))).astype(np.int64)
    top = int(levels.max()) if len(levels) else 0
    table = np.full((top + 1, n), fill)
    for L in range(top + 1):
        sel = levels == L
        if sel.any():
            op.at(table[L], starts[sel], values[sel])
            op.at(table[L], ends[sel] - (1 << L) + 1, values[sel])
    for L in range(top, 0, -1):
        half = 1 << (L - 1)
        m = n - (1 << L) + 1
        if m > 0:
            table[L - 1, :m] = op(table[L - 1, :m], table[L, :m])
            table[L - 1, half:half + m] = op(table[L - 1, half:half + m], table[L, :m])
    return table[0]


def extremes_nearest(phi_plus: np.ndarray, phi_minus: np.ndarray, theta0: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """``(r_min, r_max)`` of the nearest-branch relative angles for many θ0, without the dense
    ``(G, K)`` array.

    A pose uses its ``+`` angle exactly for θ0 in the half circle of points nearer ``φ+`` than
    ``φ−`` (length π), and its ``−`` angle on the other half. Inside a half circle that holds
    its angle φ, ``wrap(φ − θ0) = φ̂ − θ0`` with φ̂ unwrapped into it, so the extremes are
    ``max/min φ̂`` over the half circles covering θ0 (interval stabbing on the sorted θ0, the
    circle unrolled twice), minus θ0.
    """
    order = np.argsort(theta0)
    T = np.asarray(theta0, float)[order]
    G = len(T)
    T2 = np.r_[T, T + TWO_PI]
    phi_plus = np.asarray(phi_plus, float)
    phi_minus = np.asarray(phi_minus, float)
    delta = wrap(phi_minus - phi_plus)
    c_plus = phi_plus + delta / 2 - np.sign(delta) * (math.pi / 2)
    starts, ends, vals = [], [], []
    # Each half circle in two quarters: where φ+ = φ− (|c| = 1) the − half does not hold φ−
    # and its antipode (the wrap's jump) is the half's midpoint, a quarter boundary.
    for centre, phi in ((c_plus, phi_plus), (c_plus + math.pi, phi_minus)):
        for q in (0.0, math.pi / 2):
            s = wrap(centre - math.pi / 2 + q)
            s = np.where(s <= -math.pi, s + TWO_PI, s)
            i0 = np.searchsorted(T2, s, side="left")
            i1 = np.searchsorted(T2, s + math.pi / 2, side="right") - 1
            mid = s + math.pi / 4
            phat = mid + wrap(phi - mid)
            ok = i0 <= i1
            starts.append(i0[ok])
            ends.append(i1[ok])
            vals.append(phat[ok])
    starts, ends, vals = (np.concatenate(x) for x in (starts, ends, vals))
    mx = _range_reduce(2 * G, starts, ends, vals, np.maximum) - T2
    mn = _range_reduce(2 * G, starts, ends, vals, np.minimum) - T2
    r_max = np.fmax(mx[:G], mx[G:])
    r_min = np.fmin(mn[:G], mn[G:])
    out_lo, out_hi = np.empty(G), np.empty(G)
    out_lo[order], out_hi[order] = r_min, r_max
    return out_lo, out_hi


def extremes(angles, theta0, reading: str) -> tuple[np.ndarray, np.ndarray]:
    """``(r_min, r_max)`` per θ0 for one chain; ``angles`` is ``φ`` (working mode) or
    ``(φ+, φ−)`` (nearest)."""
    theta0 = np.atleast_1d(np.asarray(theta0, float))
    if reading == "working_mode":
        return extremes_working(angles, theta0)
    if len(theta0) > NEAREST_BLOCK:
        return extremes_nearest(angles[0], angles[1], theta0)
    lo = np.empty(len(theta0))
    hi = np.empty(len(theta0))
    for k in range(0, len(theta0), NEAREST_BLOCK):
        r = relative_nearest(angles[0], angles[1], theta0[k:k + NEAREST_BLOCK])
        lo[k:k + NEAREST_BLOCK] = r.min(axis=1)
        hi[k:k + NEAREST_BLOCK] = r.max(axis=1)
    return lo, hi


def objective(r_min, r_max, lam: float):
    """Eq. 16 from the relative extremes: ``(r_max − r_min) + λ |r_max + r_min|``."""
    return (r_max - r_min) + lam * np.abs(r_max + r_min)


def grid_objective(angles, grid: np.ndarray, lam: float, reading: str) -> dict:
    """Eq. 16 on the θ0 grid for one chain: values, best index, extremes there."""
    lo, hi = extremes(angles, grid, reading)
    f = objective(lo, hi, lam)
    k = int(np.argmin(f))  # ties: the first (smallest θ0)
    return {"objective": f, "best": k, "theta0": float(grid[k]), "value": float(f[k]),
            "r_min": float(lo[k]), "r_max": float(hi[k])}


def evaluate(angles, theta0: float, lam: float, reading: str) -> tuple[float, float, float]:
    """Exact ``(f, r_min, r_max)`` at one θ0."""
    lo, hi = extremes(angles, np.array([theta0]), reading)
    return float(objective(lo, hi, lam)[0]), float(lo[0]), float(hi[0])


@lru_cache(maxsize=4)
def epigraph_solver(n_candidates: int = EPIGRAPH_CANDIDATES) -> ca.Function:
    """``nlpsol`` of the epigraph NLP (smooth: linear objective and constraints).

    ``x = [θ0, U, L, s]``, ``p = [λ, φ̃_up (n), φ̃_lo (n)]``;
    ``min U − L + λ s`` s.t. ``U − φ̃_up ≥ 0``, ``φ̃_lo − L ≥ 0``, ``s − (U + L − 2θ0) ≥ 0``,
    ``s + (U + L − 2θ0) ≥ 0``.
    """
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 1 + 2 * n_candidates)
    th, U, L, s = x[0], x[1], x[2], x[3]
    lam = p[0]
    up = p[1:1 + n_candidates]
    lo = p[1 + n_candidates:]
    mid = U + L - 2 * th
    g = ca.vertcat(U - up, lo - L, s - mid, s + mid)
    nlp = {"x": x, "p": p, "f": U - L + lam * s, "g": g}
    return ca.nlpsol("theta0_epigraph", "ipopt", nlp,
                     ipopt_options(tol=1e-12, acceptable_tol=1e-10, max_iter=200))


@dataclass
class Refinement:
    """Outcome of :func:`refine` for one chain."""

    theta0: float
    value: float
    r_min: float
    r_max: float
    kept_grid: bool
    status: Status
    reason: str
    iterations: int
    nlp_theta0: float
    nlp_objective: float
    bounds: tuple[float, float]


def refine(angles, theta0_grid_best: float, grid_value: float, step: float, lam: float,
           reading: str) -> Refinement:
    """IPOPT refinement of the grid's best cell (epigraph form, never worse than the grid).

    The branch (nearest reading) and the 2π unwrapping of every angle are fixed as at the grid's
    best θ0*: ``φ̃_k = θ0* + r_k(θ0*)``. θ0 is bounded to ``[θ0* − Δ, θ0* + Δ]`` and to where
    that unwrapping stays valid (every ``φ̃_k − θ0`` in (−π, π)).
    """
    t_star = float(theta0_grid_best)
    if reading == "working_mode":
        r = wrap(np.asarray(angles) - t_star)
    else:
        r = relative_nearest(angles[0], angles[1], np.array([t_star]))[0]
    phi_t = t_star + r
    n = EPIGRAPH_CANDIDATES
    srt = np.sort(phi_t)
    up = srt[::-1][:n]
    lo = srt[:n]
    up = np.r_[up, np.full(n - len(up), up[0])]
    lo = np.r_[lo, np.full(n - len(lo), lo[0])]
    eps = 1e-9
    lb = max(t_star - step, srt[-1] - math.pi + eps)
    ub = min(t_star + step, srt[0] + math.pi - eps)
    U0, L0 = srt[-1], srt[0]
    x0 = [t_star, U0, L0, abs(U0 + L0 - 2 * t_star) + 1e-3]
    res = solve_nlp(epigraph_solver(n), x0, p=np.r_[lam, up, lo],
                    lbx=[lb, -np.inf, -np.inf, 0.0], ubx=[ub, np.inf, np.inf, np.inf],
                    lbg=0.0, ubg=np.inf)
    th_nlp = float(res.x[0]) if np.all(np.isfinite(res.x)) else t_star
    th = float(wrap(th_nlp))
    value, r_lo, r_hi = evaluate(angles, th, lam, reading)
    kept = (not res.success) or value > grid_value
    if kept:
        th = t_star
        value, r_lo, r_hi = evaluate(angles, th, lam, reading)
    return Refinement(th, value, r_lo, r_hi, kept, res.status, res.reason, res.iterations,
                      th_nlp, float(res.f), (lb, ub))

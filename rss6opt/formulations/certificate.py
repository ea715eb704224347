"""A certificate for a proper motion range: interval branch-and-bound over the crank box.

For a box ``Θ = Π [lo_i, hi_i]`` (rad, relative to θ0, containing θ = 0) the certificate proves,
in outward-rounded interval arithmetic, that for every θ ∈ Θ the DK pose on the branch through
the home pose exists, is unique on that branch and depends continuously on θ, and that along it

    b_i · s_i·sw_i ≥ m_J1  (six chains)   and   σ · det J2 / L_c³ ≥ m_det.

The box is tiled into leaves (a uniform grid, then bisections). Each leaf is checked by the
parametric Krawczyk test of :mod:`rss6opt.intervals.krawczyk` on the closure
``F(p, θ) = (‖A_i − T_i‖² − l_AT,i²) / (2 l_AT,i) = 0``, which also gives lower bounds of the J1
margins along the leaf's solutions and an enclosure of ``det F_p``; ``det J2 = det F_p /
cos(pitch)`` (``F_p = −J2 · diag(I, E)`` with ``det E = cos(pitch)`` for ``R = Rz Ry Rx``) turns
that into the det J2 margin. The leaves are glued by point Krawczyk tests at the centres of
their shared faces, and tied to home by one at θ = 0. ``docs/CERTIFICATE.md`` gives the
argument; :mod:`rss6opt.intervals.krawczyk_arb` re-checks leaves with arb balls.

When a box cannot be proved, :func:`largest_certified` bisects a common shrink factor, and
:meth:`RangeCertifier.find_counterexample` looks for a θ where DK continuation from home (the
sampled check, :func:`~rss6opt.formulations.direct_kinematics.dk_path`) shows a margin below
the requirement or stops.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..intervals.krawczyk import AffineKrawczyk, LeafBatch, affine_model
from ..intervals.ops import cos as icos
from ..intervals.ops import down, sub, up
from ..progress import progress as progress_bar
from ..robot import Robot
from .direct_kinematics import dk_path
from .max_range import MARGIN_NAMES, margins_function

__all__ = ["RangeCertifier", "Certificate", "largest_certified", "METHOD"]

METHOD = (
    "interval branch-and-bound over the crank box: per leaf a parametric Krawczyk test with "
    "an affine solution model (tangent M, affine preconditioner C(theta) = C0 + sum_j C_j T_j, "
    "second-order Taylor forms in theta, and where the inclusion fails on >= 64 leaves of a "
    "batch a third-order form of the residual intersected with it), proving one DK pose in "
    "x(c) + M (theta - c) + Delta "
    "for every theta of the leaf; J1 margins by monotone mean-value forms on that tube; "
    "det J2 = det F_p / cos(pitch) with det F_p from interval elimination of C0 J; leaves glued "
    "by point Krawczyk tests at the centres of shared faces and tied to the home pose at "
    "theta = 0; outward rounding (1 ulp for + - * / sqrt, 16 ulps for sin, cos)")


# ---------------------------------------------------------------------------- results
@dataclass
class Leaves:
    """The certified leaves (arrays with one row per leaf)."""

    lo: np.ndarray
    hi: np.ndarray
    x: np.ndarray
    C: np.ndarray
    M: np.ndarray
    u: np.ndarray
    margin_lo: np.ndarray  # (L, 7): J1 margins of the six chains, then det J2
    path: list  # grid cell and bisections: (cell, "dLdR..." string)

    @classmethod
    def empty(cls) -> Leaves:
        z6 = np.zeros((0, 6))
        return cls(z6, z6, z6, np.zeros((0, 6, 6)), np.zeros((0, 6, 6)), z6, np.zeros((0, 7)),
                   [])

    @classmethod
    def concatenate(cls, parts: list[Leaves]) -> Leaves:
        parts = [cls.empty()] + list(parts)
        return cls(*(np.concatenate([getattr(p, f) for p in parts])
                     for f in ("lo", "hi", "x", "C", "M", "u", "margin_lo")),
                   [q for p in parts for q in p.path])

    def __len__(self) -> int:
        return len(self.lo)

    def containing(self, theta) -> np.ndarray:
        theta = np.asarray(theta, float)
        return np.flatnonzero(np.all((self.lo <= theta) & (theta <= self.hi), axis=1))


@dataclass
class Certificate:
    """Outcome of :meth:`RangeCertifier.certify`."""

    certified: bool
    reason: str
    lo: np.ndarray
    hi: np.ndarray
    required: np.ndarray
    leaves: Leaves
    checks: int
    face_pairs: int
    cpu_s: float
    wall_s: float
    splits: dict
    history: list
    counterexample: dict | None = None
    home: dict = field(default_factory=dict)
    undecided: int = 0

    @property
    def proved_margins(self) -> np.ndarray:
        """The smallest proved lower bound of each margin over the leaves (7)."""
        if not len(self.leaves):
            return np.full(7, -np.inf)
        return np.min(self.leaves.margin_lo, axis=0)

    def as_dict(self) -> dict:
        w = self.leaves.hi - self.leaves.lo
        pm = self.proved_margins
        return {
            "certified": self.certified,
            "reason": self.reason,
            "method": METHOD,
            "theta_min": self.lo, "theta_max": self.hi,
            "margins_required": {"j1": float(self.required[0]), "det_j2": float(self.required[6])},
            "margins_proved": {"j1": float(np.min(pm[:6])), "det_j2": float(pm[6]),
                               **{MARGIN_NAMES[k]: float(pm[k]) for k in range(7)}},
            "leaves": len(self.leaves),
            "checks": self.checks,
            "face_pairs": self.face_pairs,
            "undecided": self.undecided,
            "leaf_width": {"min": float(w.min()) if len(w) else None,
                           "median": float(np.median(w)) if len(w) else None,
                           "max": float(w.max()) if len(w) else None},
            "cpu_s": self.cpu_s, "wall_s": self.wall_s,
            "splits": self.splits,
            "home": self.home,
            "counterexample": self.counterexample,
            "history": self.history,
        }


# ---------------------------------------------------------------------------- certifier
class RangeCertifier:
    """Certificates of crank boxes for one robot and one pair of required margins.

    Parameters
    ----------
    robot
        The robot; its home pose and working mode define the branch (``b``, ``σ``).
    j1_margin, det_margin
        Required ``b_i s_i·sw_i`` and ``σ det J2 / L_c³`` (dimensionless, > 0).
    """

    def __init__(self, robot: Robot, j1_margin: float = 1e-3, det_margin: float = 1e-3,
                 **krawczyk_options):
        if not (j1_margin > 0 and det_margin > 0):
            raise ValueError("the certificate needs positive margins (they prove the signs)")
        self.robot = robot
        self.required = np.r_[np.full(6, j1_margin), det_margin]
        fn = margins_function(robot)
        pose, theta = ca.SX.sym("pose", 6), ca.SX.sym("theta", 6)
        closure, m = fn(pose, theta)
        self.kraw = AffineKrawczyk(
            ca.Function("dk_closure", [pose, theta], [closure], ["pose", "theta"], ["F"]),
            ca.Function("j1_margins", [pose, theta], [m[:6]], ["pose", "theta"], ["m"]),
            **krawczyk_options)
        self.sigma = int(robot.home.assembly_mode)
        self._confirmations, self.max_confirmations = 0, 24
        self.Lc3 = robot.geometry.characteristic_length ** 3
        self._margins = fn

    # ---------------------------------------------------------------- one batch of leaves
    def check(self, lo, hi, guess, x_fixed=None) -> tuple[LeafBatch, np.ndarray, np.ndarray]:
        """Leaf checks: the Krawczyk batch, margin lower bounds (N, 7) and pass flags (N,)."""
        L = self.kraw.check(lo, hi, guess, x_fixed=x_fixed)
        det_j2 = self.det_margin_lower(L)
        margin_lo = np.column_stack([L.margin_lo, det_j2])
        ok = L.inclusion & np.all(margin_lo >= self.required, axis=1)
        return L, margin_lo, ok

    def det_margin_lower(self, L: LeafBatch) -> np.ndarray:
        """Lower bound of ``σ det J2 / L_c³`` over each leaf.

        ``det J2 = det F_p / cos(pitch)``: ``F_p = −J2 diag(I, E)`` with ``det E = cos(pitch)``
        for ``R = Rz(yaw) Ry(pitch) Rx(roll)``; the pitch range is the leaf's tube.
        """
        clo, chi = icos(L.tube_lo[:, 4], L.tube_hi[:, 4])
        ok = clo > 0
        q = [L.det_lo / clo, L.det_lo / chi, L.det_hi / clo, L.det_hi / chi]
        dlo, dhi = down(np.minimum.reduce(q)), up(np.maximum.reduce(q))
        if self.sigma < 0:
            dlo, dhi = -dhi, -dlo
        out = down(dlo / self.Lc3)
        return np.where(ok & L.inclusion & np.isfinite(out), out, -np.inf)

    # ---------------------------------------------------------------- float helpers
    def track(self, thetas: np.ndarray, step: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
        """Home-branch poses at ``thetas`` (n, 6) by Newton continuation from home along
        θ = s θ_k (floats, guesses only); returns ``(poses, ok)``."""
        thetas = np.atleast_2d(thetas)
        n_steps = max(1, int(np.ceil(np.max(np.abs(thetas), initial=0.0) / step)))
        x = np.tile(self.robot.home.pose, (len(thetas), 1))
        ok = np.ones(len(thetas), bool)
        prev = np.zeros_like(thetas)
        for k in range(1, n_steps + 1):
            th = thetas * (k / n_steps)
            _, Fx, Ft, _ = self.kraw.newton(prev, x, iters=0)
            with np.errstate(all="ignore"):
                M = -np.linalg.solve(np.where(np.isfinite(Fx), Fx, np.eye(6)), Ft)
            x, _, _, good = self.kraw.newton(th, x + np.einsum("nij,nj->ni", M, th - prev))
            ok &= good
            prev = th
        return x, ok

    def margins_at(self, poses, thetas) -> np.ndarray:
        """The 7 margins at (pose, θ) pairs (floats)."""
        _, m = self._margins.map(len(poses))(np.asarray(poses).T, np.asarray(thetas).T)
        return np.array(m).T

    def find_counterexample(self, thetas) -> dict | None:
        """The first of ``thetas`` where DK continuation from home (the sampled check) stops
        or shows a margin below the requirement, with what it found; ``None`` if none."""
        robot = self.robot
        for th in np.atleast_2d(thetas):
            path = dk_path(robot, np.zeros(6), th, robot.home.pose, max_step=0.02)
            reached = path.reached * th
            m = self.margins_at(path.pose[None], reached[None])[0]
            short = [MARGIN_NAMES[k] for k in range(7) if m[k] < self.required[k]]
            if not path.success or short:
                return {"theta": th, "reached": reached, "path_success": path.success,
                        "path_reason": path.reason, "margins": m,
                        "below_required": short,
                        "min_j1_margin_on_path": path.min_j1_margin,
                        "min_det_margin_on_path": path.min_det_margin}
        return None

    # ---------------------------------------------------------------- gluing and home
    def _inner_slice(self, x, M, c, u, theta):
        """A box inside ``x + M (θ − c) + [−u, u]`` (the set where a leaf's zero is unique)."""
        elo, ehi = affine_model(x, M, *sub(theta, theta, c, c))
        return up(ehi - u), down(elo + u)

    def point_solution(self, theta, guess):
        """Point Krawczyk at θ (rows): enclosures ``(lo, hi)`` of the zero near ``guess``, ok."""
        return self.kraw.point_check(theta, guess)

    def glue(self, leaves: Leaves, batch: int = 4096) -> tuple[int, np.ndarray]:
        """Check every pair of leaves sharing a 5-dimensional face: the zero proved at the
        centre of the shared face lies in both leaves' uniqueness slices there. Returns the
        pair count and the failed pairs (k, j)."""
        pairs = face_pairs(leaves.lo, leaves.hi)
        bad = []
        for s in range(0, len(pairs), batch):
            k, j = pairs[s:s + batch, 0], pairs[s:s + batch, 1]
            th = 0.5 * (np.maximum(leaves.lo[k], leaves.lo[j])
                        + np.minimum(leaves.hi[k], leaves.hi[j]))
            guess = leaves.x[k] + np.einsum("nij,nj->ni", leaves.M[k], th - _centre(leaves, k))
            zlo, zhi, ok = self.point_solution(th, guess)
            for side in (k, j):
                ilo, ihi = self._inner_slice(leaves.x[side], leaves.M[side],
                                             _centre(leaves, side), leaves.u[side], th)
                ok &= np.all((zlo >= ilo) & (zhi <= ihi), axis=1)
            bad.extend(pairs[s:s + batch][~ok].tolist())
        return len(pairs), np.array(bad, int).reshape(-1, 2)

    def home_check(self, leaves: Leaves) -> dict:
        """The exact home zero (point Krawczyk at θ = 0 from the float home pose) lies in the
        uniqueness slice, at θ = 0, of a leaf containing θ = 0."""
        zero = np.zeros((1, 6))
        zlo, zhi, ok = self.point_solution(zero, self.robot.home.pose[None])
        ks = leaves.containing(np.zeros(6))
        inside = False
        if ok[0] and len(ks):
            k = ks[:1]
            ilo, ihi = self._inner_slice(leaves.x[k], leaves.M[k], _centre(leaves, k),
                                         leaves.u[k], zero)
            inside = bool(np.all((zlo >= ilo) & (zhi <= ihi)))
        return {"ok": bool(ok[0] and inside), "pose_lo": zlo[0], "pose_hi": zhi[0],
                "leaf": int(ks[0]) if len(ks) else None,
                "radius": float(np.max(zhi - zlo) / 2)}

    # ---------------------------------------------------------------- branch and bound
    def certify(self, lo, hi, initial_h: float = 0.2, batch: int = 2048,
                max_checks: int = 2_000_000, cpu_limit: float = np.inf,
                min_width: float = 1e-3, progress: bool = False,
                counterexample_search: bool = True) -> Certificate:
        """Prove the box ``[lo, hi]`` (rad, relative to θ0; must contain θ = 0).

        ``initial_h`` sets the half-width of the initial grid cells; leaves that fail are
        bisected along the direction that matters most (the largest contribution to the
        failing check) down to ``min_width``. Stops at ``max_checks`` leaf checks or
        ``cpu_limit`` seconds of CPU, or at the first confirmed counterexample.
        """
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        if not np.all((lo <= 0) & (0 <= hi) & (lo < hi)):
            raise ValueError(f"the box must contain theta = 0, got [{lo}, {hi}]")
        t_cpu, t_wall = time.process_time(), time.perf_counter()
        q_lo, q_hi = grid_cells(lo, hi, initial_h)
        q_path = [(int(i), "") for i in range(len(q_lo))]
        q_guess, _ = self.track(0.5 * (q_lo + q_hi))
        parts: list[Leaves] = []
        n_leaves = 0
        splits = {"inclusion": 0, "det_j2": 0, **{MARGIN_NAMES[k]: 0 for k in range(6)}}
        history, checks, undecided = [], 0, []
        counterexample = None
        bar = progress_bar(total=None, desc="certificate", enabled=progress, unit="leaf")
        while len(q_lo):
            b_lo, b_hi, b_g, b_p = q_lo[:batch], q_hi[:batch], q_guess[:batch], q_path[:batch]
            q_lo, q_hi, q_guess = q_lo[batch:], q_hi[batch:], q_guess[batch:]
            q_path = q_path[batch:]
            L, mlo, ok = self.check(b_lo, b_hi, b_g)
            checks += len(b_lo)
            bar.update(int(ok.sum()))
            good = np.flatnonzero(ok)
            parts.append(Leaves(b_lo[good], b_hi[good], L.x[good], L.C[good], L.M[good],
                                L.u[good], mlo[good], [b_p[i] for i in good]))
            n_leaves += len(good)
            fail = np.flatnonzero(~ok)
            dims, why = self._split_dims(L, mlo, fail)
            for w in why:
                splits[w] += 1
            width = (b_hi - b_lo)[fail, dims]
            small = width < min_width
            undecided.extend(fail[small].tolist())
            if counterexample_search and len(fail):
                counterexample = self._search(L, mlo, fail)
                if counterexample is not None:
                    break
            fail, dims = fail[~small], dims[~small]
            c_lo, c_hi, c_g, c_p = _bisect(b_lo[fail], b_hi[fail], dims, L, fail,
                                           [b_p[i] for i in fail])
            q_lo, q_hi = np.vstack([q_lo, c_lo]), np.vstack([q_hi, c_hi])
            q_guess, q_path = np.vstack([q_guess, c_g]), q_path + c_p
            history.append({"cpu_s": time.process_time() - t_cpu, "checks": checks,
                            "leaves": n_leaves, "queue": len(q_lo)})
            if checks >= max_checks or time.process_time() - t_cpu > cpu_limit:
                break
        bar.close()
        leaves = Leaves.concatenate(parts)
        n_pairs, home = 0, {}
        if counterexample is not None:
            reason = "not certified: counterexample " + _describe(counterexample)
        elif len(q_lo):
            reason = (f"not certified: stopped after {checks} leaf checks "
                      f"({len(q_lo)} boxes left undecided)")
        elif undecided:
            reason = (f"not certified: {len(undecided)} boxes narrower than {min_width} rad "
                      "could not be proved (and no counterexample was found)")
        else:
            n_pairs, bad = self.glue(leaves)
            home = self.home_check(leaves)
            if len(bad):
                reason = f"not certified: {len(bad)} of {n_pairs} face pairs not glued"
            elif not home["ok"]:
                reason = "not certified: the home pose is not in the leaf containing theta = 0"
            else:
                pm = np.min(leaves.margin_lo, axis=0)
                reason = (f"certified: {len(leaves)} leaves, {n_pairs} face pairs; proved J1 "
                          f"margin >= {np.min(pm[:6]):.4g}, det J2 margin >= {pm[6]:.4g}")
        certified = reason.startswith("certified")
        return Certificate(
            certified, reason, lo, hi, self.required, leaves, checks, n_pairs,
            time.process_time() - t_cpu, time.perf_counter() - t_wall, splits, history,
            counterexample, home, len(undecided) + len(q_lo))

    def _split_dims(self, L: LeafBatch, mlo, fail) -> tuple[np.ndarray, list]:
        """For each failed leaf the direction to bisect, and why it failed.

        A failed inclusion splits the direction of largest model curvature; a failed J1
        margin the direction of its largest non-monotone loss ``|G_kj| h_j``, unless the
        tube's loss ``|m_x| u`` is larger (then the curvature direction, which thins the
        tube); det J2 the widest direction. A direction narrower than a quarter of the widest
        is not split (that would slice the leaf without helping)."""
        w = (L.hi - L.lo)[fail]
        dims = np.argmax(w, axis=1)
        why = []
        for r, i in enumerate(fail):
            s = w[r]
            if not L.inclusion[i]:
                s, tag = L.score_krawczyk[i], "inclusion"
            else:
                short = np.flatnonzero(mlo[i] < self.required)
                k = int(short[np.argmin(mlo[i, short] - self.required[short])])
                tag = MARGIN_NAMES[k]
                if k < 6:
                    s = L.score_margin[i, k]
                    if not np.sum(s) > L.margin_rem[i, k]:
                        s = L.score_krawczyk[i]
            s = np.where(np.isfinite(s), s, 0.0)
            if np.any(s > 0):
                d = int(np.argmax(s * (w[r] > 0)))
                if w[r, d] >= 0.25 * np.max(w[r]):
                    dims[r] = d
            why.append(tag)
        return dims, why

    def _search(self, L: LeafBatch, mlo, rows, limit: int = 4) -> dict | None:
        """Counterexample candidates among failed leaves: their centres and the worst points
        of their failing margins where the float DK solution (Newton from the leaf's tube)
        already misses a margin, confirmed by DK continuation from home."""
        if not len(rows) or self._confirmations >= self.max_confirmations:
            return None
        pts = [L.c[rows]]
        k = np.argmin(np.where(np.isfinite(mlo[rows]), mlo[rows] - self.required, np.inf), 1)
        j1 = k < 6
        pts.append(L.theta_f[rows[j1], k[j1]])
        pts = np.vstack(pts)
        src = np.r_[rows, rows[j1]]
        guess = L.x[src] + np.einsum("nij,nj->ni", L.M[src], pts - L.c[src])
        X, _, _, ok = self.kraw.newton(pts, guess)
        m = self.margins_at(np.where(ok[:, None], X, guess), pts)
        viol = ok & np.any(m < self.required, axis=1)
        order = np.argsort(np.min(m - self.required, axis=1)[viol])[:limit]
        cand = pts[viol][order]
        self._confirmations += len(cand)
        return self.find_counterexample(cand) if len(cand) else None


# ---------------------------------------------------------------------------- tiling
def _centre(leaves: Leaves, k) -> np.ndarray:
    return 0.5 * (leaves.lo[k] + leaves.hi[k])


def _bisect(lo, hi, dims, L: LeafBatch, rows, paths):
    """Children of the boxes split at the midpoint of ``dims``; guesses from the parent's tube."""
    r = np.arange(len(dims))
    mid = 0.5 * (lo[r, dims] + hi[r, dims])
    lo1, hi1, lo2, hi2 = lo.copy(), hi.copy(), lo.copy(), hi.copy()
    hi1[r, dims] = mid
    lo2[r, dims] = mid
    out_g = []
    for a, b in ((lo1, hi1), (lo2, hi2)):
        c = 0.5 * (a + b)
        g = L.x[rows] + np.einsum("nij,nj->ni", L.M[rows], c - L.c[rows])
        out_g.append(np.where(L.newton[rows][:, None], g, L.x[rows]))
    p1 = [(cell, s + f"{d}L") for (cell, s), d in zip(paths, dims, strict=True)]
    p2 = [(cell, s + f"{d}R") for (cell, s), d in zip(paths, dims, strict=True)]
    return (np.vstack([lo1, lo2]), np.vstack([hi1, hi2]), np.vstack(out_g), p1 + p2)


def face_pairs(lo: np.ndarray, hi: np.ndarray, chunk: int = 2_000_000) -> np.ndarray:
    """Pairs (k, j) of boxes with ``hi_k[d] = lo_j[d]`` for some d whose other coordinates
    overlap in an open interval (they share a 5-dimensional piece of face)."""
    out = []
    n_dim = lo.shape[1]
    for d in range(n_dim):
        others = [e for e in range(n_dim) if e != d]
        order_hi = np.argsort(hi[:, d], kind="stable")
        order_lo = np.argsort(lo[:, d], kind="stable")
        vals_hi, vals_lo = hi[order_hi, d], lo[order_lo, d]
        for v in np.intersect1d(vals_hi, vals_lo):
            A = order_hi[np.searchsorted(vals_hi, v, "left"):np.searchsorted(vals_hi, v, "right")]
            B = order_lo[np.searchsorted(vals_lo, v, "left"):np.searchsorted(vals_lo, v, "right")]
            step = max(1, chunk // max(len(B), 1))
            for s in range(0, len(A), step):
                a = A[s:s + step]
                ov = np.ones((len(a), len(B)), bool)
                for e in others:
                    ov &= (lo[a, e][:, None] < hi[B, e][None, :]) & \
                          (lo[B, e][None, :] < hi[a, e][:, None])
                ia, ib = np.nonzero(ov)
                if len(ia):
                    out.append(np.column_stack([a[ia], B[ib]]))
    return np.vstack(out) if out else np.zeros((0, 2), int)


def grid_cells(lo, hi, initial_h: float) -> tuple[np.ndarray, np.ndarray]:
    """The initial grid: each coordinate cut into ``ceil(width / (2 initial_h))`` equal parts
    (shared float edges, exact end points); cells in ``itertools.product`` order."""
    edges = []
    for d in range(len(lo)):
        n = max(1, int(np.ceil((hi[d] - lo[d]) / (2 * initial_h))))
        e = np.linspace(lo[d], hi[d], n + 1)
        e[0], e[-1] = lo[d], hi[d]
        edges.append(e)
    idx = np.array(list(itertools.product(*[range(len(e) - 1) for e in edges])))
    c_lo = np.column_stack([edges[d][idx[:, d]] for d in range(len(lo))])
    c_hi = np.column_stack([edges[d][idx[:, d] + 1] for d in range(len(lo))])
    return c_lo, c_hi


def check_tiling(lo, hi, initial_h: float, leaves: Leaves) -> bool:
    """Independent check that the leaves tile the box ``[lo, hi]``.

    Each leaf is rebuilt from its grid cell and bisection path (the same float midpoints) and
    must equal the stored box; per cell the paths must form a complete binary tree (every
    split has both halves, no leaf inside another). The grid tiles the box (shared edges), a
    bisection tiles its parent, so the leaves cover the box with disjoint interiors.
    """
    c_lo, c_hi = grid_cells(np.asarray(lo, float), np.asarray(hi, float), initial_h)
    by_cell: dict[int, list] = {}
    for i, (cell, path) in enumerate(leaves.path):
        b_lo, b_hi = c_lo[cell].copy(), c_hi[cell].copy()
        tokens = [path[k:k + 2] for k in range(0, len(path), 2)]
        for t in tokens:
            d = int(t[0])
            mid = 0.5 * (b_lo[d] + b_hi[d])
            if t[1] == "L":
                b_hi[d] = mid
            else:
                b_lo[d] = mid
        if not (np.array_equal(b_lo, leaves.lo[i]) and np.array_equal(b_hi, leaves.hi[i])):
            return False
        by_cell.setdefault(cell, []).append(tuple(tokens))
    if set(by_cell) != set(range(len(c_lo))):
        return False

    def complete(paths, depth=0):
        if len(paths) == 1 and len(paths[0]) == depth:
            return True
        if any(len(p) <= depth for p in paths):
            return False
        dims = {p[depth][0] for p in paths}
        if len(dims) != 1:
            return False
        left = [p for p in paths if p[depth][1] == "L"]
        right = [p for p in paths if p[depth][1] == "R"]
        return bool(left) and bool(right) and complete(left, depth + 1) and \
            complete(right, depth + 1)

    return all(complete(p) for p in by_cell.values())


def _describe(ce: dict) -> str:
    th = np.round(np.asarray(ce["theta"]), 4).tolist()
    if not ce["path_success"]:
        return f"at theta = {th}: DK continuation from home {ce['path_reason']}"
    return f"at theta = {th}: {', '.join(ce['below_required'])} below the required margin"


def largest_certified(certifier: RangeCertifier, lo, hi, tolerance: float = 0.002,
                      first: float = 1.0, ladder=(0.99, 0.95, 0.9, 0.75, 0.5, 0.25, 0.1),
                      first_cpu_fraction: float = 0.25, **options) -> dict:
    """The largest certified ``s·[lo, hi]``, s ∈ (0, 1]: probe ``first``, then down the
    ``ladder`` until a box is certified, then bisect between it and the smallest failure.

    Each probe is a full :meth:`RangeCertifier.certify` (with ``options``); a probe that is
    not certified (counterexample, budget or undecided boxes) is an upper bracket. The first
    probe gets ``first_cpu_fraction`` of ``cpu_limit``: a box whose margin binds exactly (the
    optimiser's) can only fail, by a counterexample or by refining forever. Returns the best
    certificate, its factor, the bracket, every probe and the first counterexample.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    s_lo, s_hi, best, probes, counterexample = 0.0, 1.0, None, [], None

    def probe(s, cpu_fraction=1.0):
        nonlocal s_lo, s_hi, best, counterexample
        opts = dict(options)
        if "cpu_limit" in opts:
            opts["cpu_limit"] = cpu_fraction * opts["cpu_limit"]
        cert = certifier.certify(s * lo, s * hi, **opts)
        probes.append({"factor": s, "certified": cert.certified, "reason": cert.reason,
                       "leaves": len(cert.leaves), "checks": cert.checks, "cpu_s": cert.cpu_s,
                       "wall_s": cert.wall_s})
        if cert.certified:
            if s > s_lo:
                s_lo, best = s, cert
        else:
            s_hi = min(s_hi, s)
            counterexample = counterexample or cert.counterexample
        return cert.certified

    if not probe(float(first), first_cpu_fraction):
        for s in ladder:
            if s < s_hi and probe(s * first):
                break
    while best is not None and s_hi - s_lo > tolerance:
        probe(0.5 * (s_lo + s_hi))
    return {"certificate": best, "factor": s_lo, "bracket": [s_lo, s_hi], "probes": probes,
            "counterexample": counterexample}

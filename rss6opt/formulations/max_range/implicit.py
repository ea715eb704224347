"""The home-branch DK root of every range sample as an implicit function of θ.

Used by :mod:`rss6opt.formulations.max_range.reduced` (whose docstring gives the design and the
measurements): the named Functions of one sample (closure residual and its Jacobians, margins
with their implicit-function-theorem sensitivities, one predictor-corrector track step) and
:class:`SampleTracker`, which keeps every sample's root on the home branch as the box changes.
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...evaluation import compiled_functions
from ...kinematics import DK_TOL_MM, rpy_from_rotation
from ...kinematics_export import householder_det
from ...robot import Robot
from .spec import Box, RangeSpec

__all__ = [
    "dk_residual_function", "margin_sensitivity_function", "margin_hessian_function",
    "track_step_function", "SampleTracker", "TrackStats",
]

TRACK_NEWTON_ITER = 4  # masked Newton steps after the IFT predictor (3 reach 1e-10 mm)


# ---------------------------------------------------------------------------- Functions
_FN_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _cached(robot: Robot, key, build):
    cache = _FN_CACHE.setdefault(robot, {})
    if key not in cache:
        cache[key] = build()
    return cache[key]


def dk_residual_function(robot: Robot) -> ca.Function:
    """``range_dk_residual(pose, theta) -> residual, residual_pose, residual_theta``.

    ``F_i = (‖A_i − T_i‖² − l_AT,i²) / (2 l_AT,i)`` (6, mm; ≈ ``‖A_i − T_i‖ − l_AT,i`` near
    a solution), ``F_x = ∂F/∂pose`` (6×6, pose ``[x, y, z, roll, pitch, yaw]``) and
    ``F_θ = ∂F/∂θ`` (6×6, diagonal: chain i's tip moves only with θ_i). The DK pose of a
    sample is the root ``F(x, θ) = 0`` on the home branch.
    """
    def build():
        kin = robot.kinematics
        pose, theta = ca.SX.sym("pose", 6), ca.SX.sym("theta", 6)
        _, sq = kin.closure(pose, theta)
        F = sq / (2 * ca.DM(robot.geometry.rod_lengths))
        return ca.Function("range_dk_residual", [pose, theta],
                           [F, ca.jacobian(F, pose), ca.jacobian(F, theta)],
                           ["pose", "theta"], ["residual", "residual_pose", "residual_theta"])
    return _cached(robot, "residual", build)


def margin_sensitivity_function(robot: Robot) -> ca.Function:
    """``range_margin_sensitivity(pose, theta) -> margins, dmargins_dtheta, dpose_dtheta``.

    At a DK solution ``F(x, θ) = 0`` (see :func:`dk_residual_function`) the implicit-function
    theorem gives ``dx/dθ = −F_x⁻¹ F_θ`` (6×6; F_x is regular away from parallel
    singularities), and the total derivative of the seven margins (6 chains'
    ``b_i · s_i·sw_i``, then ``σ · det J2 / L_c³``) is ``dm/dθ = ∂m/∂x · dx/dθ + ∂m/∂θ``
    (7×6). det J2 is taken by Householder QR (:func:`~rss6opt.kinematics_export.householder_det`,
    ~8k instructions with its derivative against ~28k for SX's expansion by minors).
    """
    def build():
        kin = robot.kinematics
        pose, theta = ca.SX.sym("pose", 6), ca.SX.sym("theta", 6)
        _, Fx, Ft = dk_residual_function(robot)(pose, theta)
        S = -ca.solve(Fx, Ft)
        _, j1s = kin.j1_expr(pose, theta)
        det = householder_det(kin.j2_expr(pose, theta)) / kin.characteristic_length ** 3
        m = ca.vertcat(ca.DM(robot.working_mode) * j1s, robot.home.assembly_mode * det)
        G = ca.jacobian(m, pose) @ S + ca.jacobian(m, theta)
        return ca.Function("range_margin_sensitivity", [pose, theta], [m, G, S],
                           ["pose", "theta"], ["margins", "dmargins_dtheta", "dpose_dtheta"])
    return _cached(robot, "sensitivity", build)


def margin_hessian_function(robot: Robot) -> ca.Function:
    """``range_margin_hessian(pose, theta, lam) -> hessian``: ``∇²_θ (λᵀ m(x(θ), θ))`` (6×6).

    Second-order implicit-function theorem (the reduced Hessian): with ``μ = −F_x⁻ᵀ ∂mᵀ/∂x λ``
    the Lagrangian ``ℓ = λᵀm + μᵀF`` is stationary in ``x`` at the root, and
    ``∇²_θ λᵀm = Zᵀ ∇²_(x,θ) ℓ Z`` with ``Z = [dx/dθ; I]`` (μ held at its value). ``lam`` (7)
    weighs the six J1 margins and the det J2 margin.
    """
    def build():
        pose, theta = ca.SX.sym("pose", 6), ca.SX.sym("theta", 6)
        lam, mu = ca.SX.sym("lam", 7), ca.SX.sym("mu", 6)
        F, Fx, Ft = dk_residual_function(robot)(pose, theta)
        m, _, S = margin_sensitivity_function(robot)(pose, theta)
        z = ca.vertcat(pose, theta)
        H = ca.hessian(ca.dot(lam, m) + ca.dot(mu, F), z)[0]
        mu_star = -ca.solve(Fx.T, ca.jacobian(m, pose).T @ lam)
        Z = ca.vertcat(S, ca.DM.eye(6))
        H = Z.T @ ca.substitute(H, mu, mu_star) @ Z
        return ca.Function("range_margin_hessian", [pose, theta, lam], [0.5 * (H + H.T)],
                           ["pose", "theta", "lam"], ["hessian"])
    return _cached(robot, "hessian", build)


def track_step_function(robot: Robot, newton_iter: int = TRACK_NEWTON_ITER) -> ca.Function:
    """``range_track_step(theta_from, theta_to, pose, dpose_dtheta) -> pose_next, residual,
    predictor, corrector, margins, dmargins_dtheta, dpose_dtheta_next``.

    One step of the implicit function from a known root ``(pose, theta_from)`` with its
    sensitivity ``S = dx/dθ`` to ``theta_to``: the IFT predictor ``x + S Δθ``, then
    ``newton_iter`` masked quasi-Gough Newton steps (Cayley rotation update), then the margins
    and sensitivities at the new root. ``residual`` is ``max_i |‖A_i − T_i‖ − l_AT,i|`` (mm)
    at ``pose_next``; ``predictor`` and ``corrector`` are the sizes of the two moves
    (mm-equivalent, rotations scaled by ``L_c``) so that a caller can refuse a corrector that
    moved further than the predictor (a jump towards another branch).

    The margins' derivative ``dm/dθ`` is not an output: it is three quarters of
    :func:`margin_sensitivity_function` (6.3k of 8.4k instructions) and only the last step of
    a march needs it (the tracker calls ``range_margin_sensitivity`` there).
    """
    def build():
        kin = robot.kinematics
        lc = kin.characteristic_length
        th_a, th_b = ca.SX.sym("theta_from", 6), ca.SX.sym("theta_to", 6)
        pose, S = ca.SX.sym("pose", 6), ca.SX.sym("dpose_dtheta", 6, 6)
        guess = pose + S @ (th_b - th_a)
        t, R = guess[0:3], kin.rotation_expr(guess)
        t0, R0 = t, R
        t, R, _, _ = kin.masked_newton_expr(th_b, t, R, newton_iter, DK_TOL_MM)
        roll, pitch, yaw = rpy_from_rotation(R)
        new = ca.vertcat(t, roll, pitch, yaw)
        res, _ = kin.closure(new, th_b)
        d = guess - pose
        predictor = ca.norm_2(ca.vertcat(d[0:3], lc * d[3:6]))
        corrector = ca.norm_2(ca.vertcat(t - t0, lc * ca.reshape(R - R0, 9, 1) / np.sqrt(2)))
        m, _, S_new = margin_sensitivity_function(robot)(new, th_b)
        return ca.Function(
            "range_track_step", [th_a, th_b, pose, S],
            [new, ca.mmax(ca.fabs(res)), predictor, corrector, m, S_new],
            ["theta_from", "theta_to", "pose", "dpose_dtheta"],
            ["pose_next", "residual", "predictor", "corrector", "margins", "dpose_dtheta_next"])
    return _cached(robot, ("track", int(newton_iter)), build)


# ---------------------------------------------------------------------------- tracking
@dataclass
class TrackStats:
    """Counters of a :class:`SampleTracker` (what a result file reports)."""

    evaluations: int = 0  # calls of evaluate()
    sample_evaluations: int = 0  # samples evaluated (moved ones only)
    batched_calls: int = 0  # calls of the mapped track-step Function
    fallbacks: int = 0  # samples re-reached by continuation from home
    backoffs: int = 0  # samples beyond a singularity: extrapolated from the stop point
    seconds: float = 0.0

    def as_dict(self) -> dict:
        return dict(self.__dict__)


class SampleTracker:
    """Home-branch DK roots of the samples ``U`` (K, 6) as implicit functions of the box.

    State per sample: the last accepted root ``(θ, pose)`` with its sensitivity ``dx/dθ``,
    margins and ``dm/dθ``; every state is a home-branch root (reached from home, or from
    another home-branch root, by steps that kept every sign). :meth:`evaluate` moves the
    samples to a new box; see the module docstring for the fallbacks.
    """

    def __init__(self, spec: RangeSpec, U: np.ndarray, max_step: float = 0.05,
                 min_step: float = 1e-6, jump_ratio: float = 0.5, square_det: bool = True):
        robot = spec.robot
        self.square_det = square_det
        # det J2 enters as σ det |σ det| / s (see margins()): s makes "≥ m_det" read "≥ m_det".
        self.det_scale = max(spec.det_margin, 1e-3)
        self.required = spec.required.copy()
        if square_det:
            self.required[6] = spec.det_margin ** 2 / self.det_scale
        self.robot, self.U = robot, np.array(U, float).reshape(-1, 6)
        self.max_step, self.min_step, self.jump_ratio = max_step, min_step, jump_ratio
        # The continuation's sign test (dk_paths' sign_tol): a sign change is a margin below
        # -tolerance, so zero required margins work.
        self.sign_tol = spec.tolerance
        self._tag = f"{robot.name}_{robot.geometry.parameter_hash}_range_reduced"
        self._backend = "sx" if spec.evaluation is None else spec.evaluation
        self.evaluator = compiled_functions(
            {"track": track_step_function(robot),
             "sensitivity": margin_sensitivity_function(robot)}, self._tag, self._backend)
        self._evaluators = {"track": self.evaluator, "sensitivity": self.evaluator}
        m, G, S = margin_sensitivity_function(robot)(robot.home.pose, np.zeros(6))
        self.home = (np.array(robot.home.pose, float), np.array(S), np.array(m).ravel(),
                     np.array(G))
        self.stats = TrackStats()
        self._bufs: dict[int, tuple] = {}
        K = len(self.U)
        self.theta = np.zeros((K, 6))
        self.pose = np.tile(self.home[0], (K, 1))
        self.S = np.tile(self.home[1], (K, 1, 1))
        self.m = np.tile(self.home[2], (K, 1))
        self.G = np.tile(self.home[3], (K, 1, 1))
        self.beyond = np.zeros(K, bool)  # state is a stop point short of the sample's θ

    @property
    def K(self) -> int:
        return len(self.U)

    def add_samples(self, U_new: np.ndarray) -> np.ndarray:
        """Append samples (their state starts at home); returns their indices."""
        U_new = np.array(U_new, float).reshape(-1, 6)
        n, K = len(U_new), self.K
        self.U = np.vstack([self.U, U_new])
        self.theta = np.vstack([self.theta, np.zeros((n, 6))])
        self.pose = np.vstack([self.pose, np.tile(self.home[0], (n, 1))])
        self.S = np.concatenate([self.S, np.tile(self.home[1], (n, 1, 1))])
        self.m = np.vstack([self.m, np.tile(self.home[2], (n, 1))])
        self.G = np.concatenate([self.G, np.tile(self.home[3], (n, 1, 1))])
        self.beyond = np.r_[self.beyond, np.zeros(n, bool)]
        return np.arange(K, K + n)

    # ------------------------------------------------------------------ batched step
    def _buffers(self, name: str, size: int):
        """The mapped Function ``name`` for ``size`` samples, bound to preallocated arrays.

        CasADi's ``Function.buffer`` evaluates straight from and into numpy memory: a
        conversion through DM costs about twice the compiled evaluation itself (measured:
        16 ms evaluation against 27 ms of conversions for 4096 samples).
        """
        key = (name, size)
        if key not in self._bufs:
            f = self._evaluators[name].map(name, size)
            buf, trigger = f.buffer()
            # Column-major nonzeros of a mapped (r × c·size) matrix are the per-sample blocks
            # one after the other, each column-major: arrays (size, c, r) in C order.
            def block(sp):
                return np.zeros((size, sp.size2() // size, sp.size1()))
            ins = [block(f.sparsity_in(i)) for i in range(f.n_in())]
            outs = [block(f.sparsity_out(i)) for i in range(f.n_out())]
            for i, a in enumerate(ins):
                buf.set_arg(i, memoryview(a.reshape(-1)))
            for i, a in enumerate(outs):
                buf.set_res(i, memoryview(a.reshape(-1)))
            self._bufs[key] = (buf, trigger, ins, outs)
        return self._bufs[key]

    def _call(self, name: str, args: list) -> list:
        """``name`` on n samples: ``args`` (n, c, r) in, outputs (n, c, r) out (copies)."""
        n = len(args[0])
        size = 1 << max(0, int(np.ceil(np.log2(n))))  # powers of two: few maps and buffers
        buf, trigger, ins, outs = self._buffers(name, size)
        for a, x in zip(ins, args, strict=True):
            a[:n] = x.reshape(a[:n].shape)
            a[n:] = a[0]  # padding: a copy of the first sample (a valid root)
        trigger()
        if buf.ret() != 0:
            raise RuntimeError(f"{name}: evaluation failed")
        self.stats.batched_calls += 1
        return [o[:n].copy() for o in outs]

    def _step(self, th_a, th_b, pose, S, sensitivities: bool = True):
        """The track step on n samples (rows).

        Returns ``good`` (n, bool: converged, no jump, home signs) and the new ``pose`` (n, 6),
        ``S`` (n, 6, 6), margins (n, 7) and ``dm/dθ`` (n, 7, 6) of the good ones (``None``
        without ``sensitivities``).
        """
        out = self._call("track", [th_a, th_b, pose, S.transpose(0, 2, 1)])
        new, res, pred, corr, m = (o.reshape(len(th_a), -1) for o in out[:5])
        res, pred, corr = res[:, 0], pred[:, 0], corr[:, 0]
        S_new = out[5].transpose(0, 2, 1)
        good = ((res <= DK_TOL_MM) & np.all(np.isfinite(new), axis=1)
                & (corr <= self.jump_ratio * pred + 1e-7)
                & np.all(m > -self.sign_tol, axis=1))
        G = None
        if sensitivities:
            G = np.zeros((len(th_a), 7, 6))
            if good.any():
                _, G[good], _ = self._sensitivity(new[good], th_b[good])
        return good, new, S_new, m, G

    def margins(self, m: np.ndarray, G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The margins as the NLP sees them (copies): with ``square_det`` the det J2 margin
        ``d = σ det J2 / L_c³`` becomes ``d |d| / s``.

        ``d |d| ≥ m_det s`` holds exactly where ``d ≥ m_det``, but at a fold of the DK, where
        ``d`` falls like the square root of the distance and its slope grows without bound,
        ``d |d|`` falls linearly: its sensitivity stays finite and its first-order
        extrapolation beyond a stop point reaches zero at the fold.
        """
        m, G = m.copy(), G.copy()
        if self.square_det:
            d = m[:, 6].copy()
            m[:, 6] = d * np.abs(d) / self.det_scale
            G[:, 6] = (2 * np.abs(d) / self.det_scale)[:, None] * G[:, 6]
        return m, G

    def hessian(self, idx: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """``∇²_θ (λ_kᵀ q_k)`` (n, 6, 6) of the NLP margins ``q`` (:meth:`margins`) of samples
        ``idx`` at their current roots.

        Zero for a sample beyond its stop point: its values there are the linear model of
        :func:`_backoff`. ``lam`` (n, 7).
        """
        idx = np.asarray(idx, int)
        H = np.zeros((len(idx), 6, 6))
        on = ~self.beyond[idx]
        if on.any():
            k = idx[on]
            lam = lam[on].copy()
            outer = 0.0
            if self.square_det:  # ∇²(d|d|/s) = (2|d| ∇²d + 2 sign(d) ∇d ∇dᵀ) / s
                d, g = self.m[k, 6], self.G[k, 6]
                outer = (2 * np.sign(d) * lam[:, 6] / self.det_scale)[:, None, None] * \
                    np.einsum("ni,nj->nij", g, g)
                lam[:, 6] *= 2 * np.abs(d) / self.det_scale
            if "hessian" not in self._evaluators:  # its own library: 22 s of gcc, on demand
                self._evaluators["hessian"] = compiled_functions(
                    {"hessian": margin_hessian_function(self.robot)}, self._tag + "_hessian",
                    self._backend)
            (h,) = self._call("hessian", [self.pose[k], self.theta[k], lam])
            H[on] = h.transpose(0, 2, 1) + outer
        return H

    def _sensitivity(self, pose, theta):
        """Margins, ``dm/dθ`` and ``dx/dθ`` at roots ``(pose, theta)`` (rows)."""
        m, G, S = self._call("sensitivity", [pose, theta])
        return m.reshape(len(pose), 7), G.transpose(0, 2, 1), S.transpose(0, 2, 1)

    def _march(self, th_from, th_to, pose, S, m, G):
        """Follow every sample's root along ``θ_from + s (θ_to − θ_from)``, s: 0 → 1.

        Adaptive steps per sample (≤ ``max_step`` rad in ∞-norm; doubled after a success,
        halved after a refusal), all samples advanced by one batched call (the step that
        would reach s = 1 with the margins' derivative, the others without). A step is refused
        when Newton does not converge, jumps (corrector > ``jump_ratio`` × predictor) or
        leaves the home signs; below ``min_step`` the sample stops. Returns ``reached`` (n,
        bool) and the state at the last accepted point (s, pose, S, m, G).
        """
        n = len(th_from)
        d = th_to - th_from
        span = np.max(np.abs(d), axis=1)
        safe = np.where(span > 0, span, 1.0)
        ds_max = np.minimum(1.0, self.max_step / safe)
        ds_min = np.minimum(1.0, self.min_step / safe)
        s, ds = np.where(span > 0, 0.0, 1.0), ds_max.copy()
        pose, S, m, G = pose.copy(), S.copy(), m.copy(), G.copy()
        active = span > 0
        stopped = np.zeros(n, bool)
        while active.any():
            a = np.flatnonzero(active)
            step = np.minimum(ds[a], 1.0 - s[a])
            last = 1.0 - (s[a] + step) <= 1e-12
            for sel, full in ((a[last], True), (a[~last], False)):
                if not len(sel):
                    continue
                st = step[last] if full else step[~last]
                th_a = th_from[sel] + s[sel, None] * d[sel]
                th_b = th_from[sel] + (s[sel] + st)[:, None] * d[sel]
                good, new, S_new, m_new, G_new = self._step(th_a, th_b, pose[sel], S[sel], full)
                g, b = sel[good], sel[~good]
                s[g] = 1.0 if full else s[g] + st[good]
                pose[g], S[g], m[g] = new[good], S_new[good], m_new[good]
                if full:
                    G[g] = G_new[good]
                ds[g] = np.minimum(2 * ds[g], ds_max[g])
                ds[b] = st[~good] / 2
                stopped[b[ds[b] < ds_min[b]]] = True
            active = (s < 1.0) & ~stopped
        if stopped.any():  # dm/dθ at the stop points (their last steps had none)
            k = np.flatnonzero(stopped)
            m[k], G[k], S[k] = self._sensitivity(pose[k], th_from[k] + s[k, None] * d[k])
        return ~stopped, s, pose, S, m, G

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, box: Box, idx: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """NLP margins (n, 7; :meth:`margins`) and their ``dq/dθ`` (n, 7, 6) of samples ``idx``
        (default all) in ``box``.

        Each sample is moved from its last accepted root to its θ in ``box``; where that
        fails, it is reached by continuation from home; where that fails too (a bifurcation
        or parallel singularity lies between home and θ), the margins are extrapolated to
        first order from the stop point, ``m_stop + dm/dθ|_stop (θ − θ_stop)`` (continuous
        where the sample leaves the proper region, and negative beyond it).
        """
        t0 = time.perf_counter()
        idx = np.arange(self.K) if idx is None else np.asarray(idx, int)
        theta = box.theta(self.U[idx])
        moved = np.any(theta != self.theta[idx], axis=1)
        out_m, out_G = self.margins(self.m[idx], self.G[idx])
        k = idx[moved]
        self.stats.evaluations += 1
        self.stats.sample_evaluations += len(k)
        if len(k):
            th = theta[moved]
            ok, _, pose, S, m, G = self._march(self.theta[k], th, self.pose[k], self.S[k],
                                               self.m[k], self.G[k])
            if not ok.all():
                f = np.flatnonzero(~ok)
                self.stats.fallbacks += len(f)
                h = self.home
                ok_h, s_h, pose[f], S[f], m[f], G[f] = self._march(
                    np.zeros((len(f), 6)), th[f], np.tile(h[0], (len(f), 1)),
                    np.tile(h[1], (len(f), 1, 1)), np.tile(h[2], (len(f), 1)),
                    np.tile(h[3], (len(f), 1, 1)))
                reached = th.copy()
                reached[f] = s_h[:, None] * th[f]
                back = f[~ok_h]
                self.stats.backoffs += len(back)
                self.beyond[k] = False
                self.beyond[k[back]] = True
                # The state keeps the stop point (a home-branch root); the values returned are
                # extrapolated from it (see _backoff).
                self.theta[k], self.pose[k], self.S[k] = reached, pose, S
                self.m[k], self.G[k] = m, G
                m_out, G_out = self.margins(m, G)
                m_out[back], G_out[back] = _backoff(m_out[back], G_out[back],
                                                    th[back] - reached[back])
                out_m[moved], out_G[moved] = m_out, G_out
            else:
                self.theta[k], self.pose[k], self.S[k], self.m[k], self.G[k] = th, pose, S, m, G
                self.beyond[k] = False
                out_m[moved], out_G[moved] = self.margins(m, G)
        self.stats.seconds += time.perf_counter() - t0
        return out_m, out_G


def _backoff(m: np.ndarray, G: np.ndarray, dtheta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Margins (n, 7) and ``dm/dθ`` (n, 7, 6) of samples ``dtheta`` beyond their stop points.

    First order from the stop point, ``m + G Δθ``, except for the margin that is smallest at
    the stop (the one that vanishes there: a J1 margin at a bifurcation, det J2 at a parallel
    singularity or fold), which is at most ``−|G_j Δθ|``. Exact continuation would stop where
    that margin is 0; a march stops a little before (its smallest step), and near a fold,
    where det J2 falls like the square root of the distance, the linear extrapolation from
    there would cross the required margin beyond the fold, so without the cap a sample with
    no home-branch root could look feasible (measured on Reachy Mini).
    """
    lin = np.einsum("nji,ni->nj", G, dtheta)
    vals, grads = m + lin, G.copy()
    rows, j = np.arange(len(m)), np.argmin(m, axis=1)
    cap = -np.abs(lin[rows, j])
    use = cap < vals[rows, j]
    r, jj = rows[use], j[use]
    vals[r, jj] = cap[use]
    grads[r, jj] = -np.sign(lin[r, jj])[:, None] * G[r, jj]
    return vals, grads

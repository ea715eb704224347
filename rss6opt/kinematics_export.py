"""The SX Functions that rss6opt exports to C: same names, inputs and outputs as
:class:`~rss6opt.kinematics.Kinematics`, written for speed in generated code.

No file IO here (that is :mod:`rss6opt.codegen`); only expressions. Each Function agrees with the
:class:`~rss6opt.kinematics.Kinematics` Function of the same name to rounding
(tests/test_codegen.py checks 1e-12 relative on 10⁴ random inputs). Where the expression differs
it is for a measured reason:

* **IK without inverse trigonometry.** ``φ = ψ ± acos c`` needs only ``cos φ`` and ``sin φ``:
  with ``cos ψ = dc/ρ``, ``sin ψ = ds/ρ``, ``cos α = c``, ``sin α = √(1 − c²)`` the angle sum
  gives them with no ``atan2``/``acos``, the crank direction ``e = cos φ u + sin φ v`` needs no
  ``sin``/``cos`` of θ, and ``θ = wrap(φ − θ0)`` is one ``atan2`` of the rotated pair
  ``(cos(φ−θ0), sin(φ−θ0))`` per chain. The SX form spends ~10 transcendental calls per chain.
* **det J2 by Householder QR.** SX ``det`` expands by minors (~2200 operations for 6×6); five
  Householder reflections cost ~400 and are backward stable. ``det = (−1)⁵ Π r_kk``.
* **DK as pieces for a C loop.** :func:`dk_pieces` gives the start, one Newton step and the
  finish of :meth:`Kinematics.dk_newton_function`, so C can stop at convergence instead of
  running all masked steps (rss6opt.codegen writes the loop; the reason and timings are in its
  docstring).
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from math import comb

import casadi as ca
import numpy as np

from .geometry import Geometry
from .kinematics import (
    CONT_NEWTON_ITER,
    DK_TOL_MM,
    Kinematics,
    cayley,
    rotation_rpy,
    rpy_from_rotation,
)

__all__ = ["ExportKinematics", "householder_det", "atan2_poly", "EXPORTED"]

# The Functions exported to C, in header order. dk_newton is assembled in C from dk_pieces.
EXPORTED = ["rotation", "platform_joints", "crank_tips", "closure", "reachability", "ik",
            "ik_branch", "j1", "j2", "det_j2", "ik_jacobians", "ik_j1_j2", "dk_newton"]


# atan on [0, tan(π/8)]: a polynomial in s = z² of this degree, from the Taylor series
# economised on Chebyshev points (error below 1.2e-18 relative, i.e. rounding-limited).
ATAN_DEGREE = 11
ATAN_S_MAX = Fraction(1716, 10000)  # ≥ tan²(π/8) = 0.171572875...


@lru_cache(maxsize=1)
def atan_coefficients() -> tuple[float, ...]:
    """Coefficients ``c_k`` with ``atan(z) ≈ z Σ c_k z^(2k)`` for ``z² ≤ 0.1716``.

    Exact rational arithmetic: the Taylor series ``atan(z)/z = Σ (−1)^k s^k / (2k + 1)`` to
    degree 40 in ``s`` (truncation error below 1e-33) is written in Chebyshev polynomials on
    ``[0, 0.1716]``, the terms above :data:`ATAN_DEGREE` are dropped (their sum is below
    1.2e-18) and the rest is converted back to powers of ``s``; only the final coefficients
    are rounded to double.
    """
    n, b = 40, ATAN_S_MAX
    # f(s) with s = b (t + 1) / 2, as a polynomial in t on [-1, 1].
    in_t = [Fraction(0)] * (n + 1)
    for k in range(n + 1):
        ck = Fraction((-1) ** k, 2 * k + 1) * (b / 2) ** k
        for j in range(k + 1):
            in_t[j] += ck * comb(k, j)
    # t^m = 2^(1-m) Σ_k C(m, k) T_(m-2k) (half weight on T_0).
    cheb = [Fraction(0)] * (n + 1)
    for m, c in enumerate(in_t):
        for k in range(m // 2 + 1):
            cheb[m - 2 * k] += c * Fraction(comb(m, k), 2**m) * (1 if m == 2 * k else 2)
    # Keep T_0..T_D and return to powers of t, then of s (t = 2 s / b − 1).
    t_prev, t_cur = [Fraction(1)], [Fraction(0), Fraction(1)]
    kept = [Fraction(0)] * (ATAN_DEGREE + 1)
    for m in range(ATAN_DEGREE + 1):
        poly = t_prev if m == 0 else t_cur
        for i, x in enumerate(poly):
            kept[i] += cheb[m] * x
        if m >= 1:
            nxt = [Fraction(0)] + [2 * x for x in t_cur]
            for i, x in enumerate(t_prev):
                nxt[i] -= x
            t_prev, t_cur = t_cur, nxt
    in_s = [Fraction(0)] * (ATAN_DEGREE + 1)
    for j, c in enumerate(kept):
        for i in range(j + 1):
            in_s[i] += c * comb(j, i) * (2 / b) ** i * (-1) ** (j - i)
    return tuple(float(c) for c in in_s)


def atan2_poly(y, x):
    """``atan2(y, x)`` in (−π, π] from a polynomial: no library call, no branch.

    Reduction: ``q = min(|x|, |y|) / max(|x|, |y|) ∈ [0, 1]``; above ``tan(π/8)``,
    ``atan q = π/4 + atan((q − 1)/(q + 1))``; then the octant and quadrant by reflection. The
    error is a few units in the last place (1e-16 rad). ``atan2(0, 0)`` is NaN here (the angle
    is undefined; the library returns 0), NaN inputs give NaN, and ``y = −0`` gives ``+π`` /
    ``+0`` (the (−π, π] convention).
    """
    ax, ay = ca.fabs(x), ca.fabs(y)
    swap = ay > ax
    q = ca.if_else(swap, ax, ay) / ca.if_else(swap, ay, ax)
    tan_pi8 = float(np.tan(np.pi / 8))
    big = q > tan_pi8
    z = ca.if_else(big, (q - 1) / (q + 1), q)
    s = z * z
    coef = atan_coefficients()
    poly = coef[-1]
    for c in reversed(coef[:-1]):
        poly = poly * s + c
    r = z * poly + ca.if_else(big, np.pi / 4, 0)
    r = ca.if_else(swap, np.pi / 2 - r, r)
    r = ca.if_else(x < 0, np.pi - r, r)
    return ca.if_else(y < 0, -r, r)


def householder_det(J: ca.SX) -> ca.SX:
    """Determinant of a square SX matrix by Householder QR (no pivoting needed, stable).

    Reflection ``k`` maps column ``k`` below the diagonal onto ``r_kk e_1`` with
    ``r_kk = −sign(x_0) ‖x‖`` (no cancellation in ``x_0 − r_kk``); each reflection has
    determinant −1. A zero column gives ``r_kk = 0`` and so ``det = 0`` (the reflection is skipped
    rather than dividing by zero).
    """
    n = J.shape[0]
    A = ca.SX(J)
    det = ca.SX(1)
    for k in range(n - 1):
        x = A[k:, k]
        norm = ca.sqrt(ca.sumsqr(x))
        r_kk = ca.if_else(x[0] >= 0, -norm, norm)
        v = ca.vertcat(x[0] - r_kk, x[1:])
        vv = ca.sumsqr(v)
        beta = ca.if_else(vv > 0, 2 / vv, 0)
        sub = A[k:, k + 1:]
        A[k:, k + 1:] = sub - v @ (beta * (v.T @ sub))
        det = -det * r_kk
    return det * A[n - 1, n - 1]


class ExportKinematics:
    """Export forms of the named kinematics Functions of one robot (see the module docstring).

    Parameters
    ----------
    geometry
        The robot's numeric geometry; its numbers are embedded as constants.
    """

    def __init__(self, geometry: Geometry):
        self.geometry = geometry
        self.kin = Kinematics(geometry)
        self.characteristic_length = geometry.characteristic_length

    # ------------------------------------------------------------------ expressions
    def _chain_ik(self, i: int, R, t):
        """Per chain: ``(A_i, R a_i, cos ψ, sin ψ, c, cos α, sin α)``."""
        g = self.geometry
        Ra = R @ ca.DM(g.platform_joints[i])
        A = Ra + t
        d = A - ca.DM(g.base_joints[i])
        dc = ca.dot(d, ca.DM(g.u[i]))
        ds = ca.dot(d, ca.DM(g.v[i]))
        l, L = float(g.crank_lengths[i]), float(g.rod_lengths[i])
        inv_rho = 1 / ca.fmax(ca.sqrt(dc**2 + ds**2), 1e-300)
        K = (ca.sumsqr(d) + (l * l - L * L)) * (1 / (2 * l))
        c = K * inv_rho
        cos_a = ca.fmin(ca.fmax(c, -1), 1)
        sin_a = ca.sqrt(1 - cos_a**2)
        return A, Ra, dc * inv_rho, ds * inv_rho, c, cos_a, sin_a

    def _branch_angle(self, i: int, cos_p, sin_p, cos_a, sin_a, sgn):
        """``(θ_i, cos φ_i, sin φ_i)`` for ``φ = ψ + sgn α`` (``sgn`` is sign(branch))."""
        cos_phi = cos_p * cos_a - sgn * sin_p * sin_a
        sin_phi = sin_p * cos_a + sgn * cos_p * sin_a
        c0, s0 = float(np.cos(self.geometry.theta0[i])), float(np.sin(self.geometry.theta0[i]))
        theta = atan2_poly(sin_phi * c0 - cos_phi * s0, cos_phi * c0 + sin_phi * s0)
        return theta, cos_phi, sin_phi

    def _chain_velocity(self, i: int, A, Ra, cos_phi, sin_phi):
        """``(j1_scaled_i, J2 row i)`` from the crank direction given by ``cos φ, sin φ``."""
        g = self.geometry
        u, v, w = g.u[i], g.v[i], g.axes[i]
        e = cos_phi * ca.DM(u) + sin_phi * ca.DM(v)
        T = ca.DM(g.base_joints[i]) + float(g.crank_lengths[i]) * e
        s = (T - A) * (1 / float(g.rod_lengths[i]))
        # w × e = cos φ (w × u) + sin φ (w × v)
        sw = cos_phi * ca.DM(np.cross(w, u)) + sin_phi * ca.DM(np.cross(w, v))
        return ca.dot(s, sw), ca.horzcat(s.T, ca.cross(Ra, s).T)

    def ik_velocity_expr(self, pose, branch):
        """``(θ, c, j1, j1_scaled, J2)`` on the chosen branches, without inverse trigonometry."""
        R = rotation_rpy(pose[3], pose[4], pose[5])
        t = pose[0:3]
        theta, cs, j1s, rows = [], [], [], []
        for i in range(6):
            A, Ra, cos_p, sin_p, c, cos_a, sin_a = self._chain_ik(i, R, t)
            th, cos_phi, sin_phi = self._branch_angle(i, cos_p, sin_p, cos_a, sin_a,
                                                      ca.sign(branch[i]))
            s_sw, row = self._chain_velocity(i, A, Ra, cos_phi, sin_phi)
            theta.append(th)
            cs.append(c)
            j1s.append(s_sw)
            rows.append(row)
        j1_scaled = ca.vertcat(*j1s)
        j1 = j1_scaled * ca.DM(self.geometry.crank_lengths)
        return ca.vertcat(*theta), ca.vertcat(*cs), j1, j1_scaled, ca.vertcat(*rows)

    # ------------------------------------------------------------------ Functions
    def ik(self) -> ca.Function:
        """``ik(pose) -> theta_plus, theta_minus, c`` (both branches, wrapped to (−π, π])."""
        p = ca.SX.sym("pose", 6)
        R = rotation_rpy(p[3], p[4], p[5])
        plus, minus, cs = [], [], []
        for i in range(6):
            _, _, cos_p, sin_p, c, cos_a, sin_a = self._chain_ik(i, R, p[0:3])
            plus.append(self._branch_angle(i, cos_p, sin_p, cos_a, sin_a, 1)[0])
            minus.append(self._branch_angle(i, cos_p, sin_p, cos_a, sin_a, -1)[0])
            cs.append(c)
        return ca.Function("ik", [p], [ca.vertcat(*plus), ca.vertcat(*minus), ca.vertcat(*cs)],
                           ["pose"], ["theta_plus", "theta_minus", "c"])

    def ik_branch(self) -> ca.Function:
        """``ik_branch(pose, branch) -> theta, c``."""
        p, b = ca.SX.sym("pose", 6), ca.SX.sym("branch", 6)
        theta, c, *_ = self.ik_velocity_expr(p, b)
        return ca.Function("ik_branch", [p, b], [theta, c], ["pose", "branch"], ["theta", "c"])

    def det_j2(self) -> ca.Function:
        """``det_j2(pose, theta) -> det_j2, det_j2_scaled`` by Householder QR."""
        p, th = ca.SX.sym("pose", 6), ca.SX.sym("theta", 6)
        det = householder_det(self.kin.j2_expr(p, th))
        return ca.Function("det_j2", [p, th], [det, det / self.characteristic_length**3],
                           ["pose", "theta"], ["det_j2", "det_j2_scaled"])

    def ik_jacobians(self) -> ca.Function:
        """``ik_jacobians(pose, branch) -> theta, c, j1, j1_scaled, det_j2_scaled``."""
        p, b = ca.SX.sym("pose", 6), ca.SX.sym("branch", 6)
        theta, c, j1, j1s, J2 = self.ik_velocity_expr(p, b)
        det = householder_det(J2) / self.characteristic_length**3
        return ca.Function("ik_jacobians", [p, b], [theta, c, j1, j1s, det],
                           ["pose", "branch"], ["theta", "c", "j1", "j1_scaled", "det_j2_scaled"])

    def ik_j1_j2(self) -> ca.Function:
        """``ik_j1_j2(pose, branch) -> theta, c, j1, J2``: IK and both Jacobians in one call.

        Not one of the :class:`Kinematics` Functions: it equals ``ik_branch`` followed by ``j1``
        and ``j2`` (unscaled ``J2``, 6×6) at the IK solution.
        """
        p, b = ca.SX.sym("pose", 6), ca.SX.sym("branch", 6)
        theta, c, j1, _, J2 = self.ik_velocity_expr(p, b)
        return ca.Function("ik_j1_j2", [p, b], [theta, c, j1, J2],
                           ["pose", "branch"], ["theta", "c", "j1", "J2"])

    def dk_pieces(self) -> dict[str, ca.Function]:
        """The three parts of the Newton DK that C strings together with an early exit.

        * ``dk_start(theta, pose_guess) -> tips, t, R``: crank tips (3×6), position, rotation;
        * ``dk_step(tips, t, R) -> t_next, R_next, residual``: one step of
          :meth:`Kinematics.newton_step_expr` (``residual``, mm, is that of ``(t, R)``);
        * ``dk_finish(t, R) -> pose``.
        """
        kin = self.kin
        th, guess = ca.SX.sym("theta", 6), ca.SX.sym("pose_guess", 6)
        tips_sym, t, R = ca.SX.sym("tips", 3, 6), ca.SX.sym("t", 3), ca.SX.sym("R", 3, 3)
        start = ca.Function(
            "dk_start", [th, guess],
            [kin.crank_tips_expr(th), guess[0:3], kin.rotation_expr(guess)],
            ["theta", "pose_guess"], ["tips", "t", "R"])
        t_new, R_new, res = kin.newton_step_expr(None, t, R, T=tips_sym)
        step = ca.Function("dk_step", [tips_sym, t, R], [t_new, R_new, res],
                           ["tips", "t", "R"], ["t_next", "R_next", "residual"])
        roll, pitch, yaw = rpy_from_rotation(R)
        finish = ca.Function("dk_finish", [t, R], [ca.vertcat(t, roll, pitch, yaw)],
                             ["t", "R"], ["pose"])
        return {"dk_start": start, "dk_step": step, "dk_finish": finish}

    # ------------------------------------------------------------------ tracking DK
    def _config_jacobians(self, tips, t, R):
        """``(j1_scaled, J2)`` of the configuration with crank tips ``tips`` (3×6) and platform
        position ``t``, rotation ``R``: ``s_i = (T_i − A_i)/l_AT,i``, ``e_i = (T_i − B_i)/l_TB,i``,
        ``sw_i = w_i × e_i`` (SPEC.md), so θ enters only through the tips."""
        g = self.geometry
        Ra = R @ ca.DM(g.platform_joints.T)
        A = Ra + ca.repmat(t, 1, 6)
        s = (tips - A) / ca.repmat(ca.DM(g.rod_lengths).T, 3, 1)
        e = (tips - ca.DM(g.base_joints.T)) / ca.repmat(ca.DM(g.crank_lengths).T, 3, 1)
        j1s, rows = [], []
        for i in range(6):
            sw = ca.cross(ca.DM(g.axes[i]), e[:, i])
            j1s.append(ca.dot(s[:, i], sw))
            rows.append(ca.horzcat(s[:, i].T, ca.cross(Ra[:, i], s[:, i]).T))
        return ca.vertcat(*j1s), ca.vertcat(*rows)

    def _predict_expr(self, tips, t, R, dtheta):
        """Predictor of a continuation step: the twist ``ξ = J2⁻¹ J1 Δθ`` at ``(tips, t, R)``
        applied as ``t += v``, ``R ← cayley(ω) R``; its size ``‖(v, L_c ω)‖`` (mm)."""
        j1s, J2 = self._config_jacobians(tips, t, R)
        xi = ca.solve(J2, j1s * ca.DM(self.geometry.crank_lengths) * dtheta)
        size = ca.norm_2(ca.vertcat(xi[0:3], self.characteristic_length * xi[3:6]))
        return t + xi[0:3], cayley(xi[3:6]) @ R, size

    def _check_expr(self, tips, t, R, t_pred, R_pred):
        """Corrector size (mm; the rotation part as ``L_c ‖R − R_pred‖_F / √2 ≈ L_c |δω|``) and
        ``j1_scaled``, ``det_j2_scaled`` (Householder QR) at ``(tips, t, R)``."""
        lc = self.characteristic_length
        corrector = ca.norm_2(ca.vertcat(t - t_pred,
                                         lc * ca.reshape(R - R_pred, 9, 1) / np.sqrt(2)))
        j1s, J2 = self._config_jacobians(tips, t, R)
        return corrector, j1s, householder_det(J2) / lc**3

    def track_pieces(self) -> dict[str, ca.Function]:
        """The parts of one continuation step that C strings together with an early exit.

        With :meth:`dk_pieces`' ``dk_step`` as the corrector (and the exported ``crank_tips``),
        one step from ``θ_from`` to ``θ_to`` is: ``track_predict`` at the tips of ``θ_from``,
        ``dk_step`` at the tips of ``θ_to`` until the residual is at most the tolerance (at most
        :data:`~rss6opt.kinematics.CONT_NEWTON_ITER` steps), then ``track_check``. The same
        step as one masked SX Function is :meth:`track_substep`.

        * ``track_predict(tips, t, R, dtheta) -> t_pred, R_pred, predictor``;
        * ``track_check(tips, t, R, t_pred, R_pred) -> corrector, j1_scaled, det_j2_scaled``.
        """
        tips, t, R = ca.SX.sym("tips", 3, 6), ca.SX.sym("t", 3), ca.SX.sym("R", 3, 3)
        dtheta = ca.SX.sym("dtheta", 6)
        t_pred, R_pred = ca.SX.sym("t_pred", 3), ca.SX.sym("R_pred", 3, 3)
        predict = ca.Function("track_predict", [tips, t, R, dtheta],
                              list(self._predict_expr(tips, t, R, dtheta)),
                              ["tips", "t", "R", "dtheta"], ["t_pred", "R_pred", "predictor"])
        check = ca.Function("track_check", [tips, t, R, t_pred, R_pred],
                            list(self._check_expr(tips, t, R, t_pred, R_pred)),
                            ["tips", "t", "R", "t_pred", "R_pred"],
                            ["corrector", "j1_scaled", "det_j2_scaled"])
        return {"track_predict": predict, "track_check": check}

    def track_substep(self, newton_iter: int = CONT_NEWTON_ITER,
                      tol: float = DK_TOL_MM) -> ca.Function:
        """One continuation step as a single SX Function (the Python side of the tracker).

        ``track_substep(theta_from, theta_to, t, R) -> t_next, R_next, residual, iterations,
        predictor, corrector, j1_scaled, det_j2_scaled``: :meth:`track_pieces` with the
        corrector as ``newton_iter`` masked Newton steps (frozen once the residual is at most
        ``tol``), which gives the iterates of the C loop that stops there.
        """
        kin = self.kin
        th_a, th_b = ca.SX.sym("theta_from", 6), ca.SX.sym("theta_to", 6)
        t, R = ca.SX.sym("t", 3), ca.SX.sym("R", 3, 3)
        tips_a, tips_b = kin.crank_tips_expr(th_a), kin.crank_tips_expr(th_b)
        t_pred, R_pred, predictor = self._predict_expr(tips_a, t, R, th_b - th_a)
        tc, Rc, iters, res = kin.masked_newton_expr(None, t_pred, R_pred, newton_iter, tol,
                                                    T=tips_b)
        corrector, j1s, det = self._check_expr(tips_b, tc, Rc, t_pred, R_pred)
        return ca.Function(
            "track_substep", [th_a, th_b, t, R],
            [tc, Rc, res, iters, predictor, corrector, j1s, det],
            ["theta_from", "theta_to", "t", "R"],
            ["t_next", "R_next", "residual", "iterations", "predictor", "corrector",
             "j1_scaled", "det_j2_scaled"])

    def functions(self) -> dict[str, ca.Function]:
        """Every exported Function except ``dk_newton`` (which is written in C)."""
        kin = self.kin
        out = {name: getattr(kin, name) for name in
               ("rotation", "platform_joints", "crank_tips", "closure", "reachability", "j1",
                "j2")}
        out.update(ik=self.ik(), ik_branch=self.ik_branch(), det_j2=self.det_j2(),
                   ik_jacobians=self.ik_jacobians(), ik_j1_j2=self.ik_j1_j2())
        return {name: out[name] for name in EXPORTED if name in out}



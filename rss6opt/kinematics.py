"""Symbolic kinematics of a 6-RSS robot as named CasADi SX Functions (SPEC.md conventions).

No file IO and no solver here: only expressions. The robot's numbers are embedded as constants,
so every Function is specific to one :class:`~rss6opt.geometry.Geometry` (generated C code is
named by its parameter hash).

Conventions
-----------
* pose ``p = [x, y, z, roll, pitch, yaw]`` (mm, rad), ``R = Rz(yaw) Ry(pitch) Rx(roll)``;
* platform joint ``A_i = R a_i + t``, crank tip ``T_i = B_i + l_TB,i (cos φ_i u_i + sin φ_i v_i)``
  with ``φ_i = θ_i + θ0,i``;
* velocity equation ``J1 θ̇ = J2 [v; ω]`` with ``ω`` the angular velocity in the world frame;
* ``det_j2_scaled`` divides the three rotation columns by ``L_c`` (mean platform-joint radius),
  i.e. ``det J2 / L_c³``, which is dimensionless and comparable across poses and robots.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from .geometry import Geometry

__all__ = [
    "Kinematics", "rotation_rpy", "rpy_from_rotation", "cayley", "wrap_angle", "skew",
]

# Newton DK defaults: the unrolled iteration runs this many masked steps.
DK_MAX_ITER = 20
DK_TOL_MM = 1e-10
# Trust limits of one Newton step (rad for the rotation, fraction of the mean rod length).
DK_MAX_ROT_STEP = 0.5
DK_MAX_TRANS_STEP_FRAC = 0.25
# DK continuation (dk_path, the operator's tracker and check_theta share these rules): steps of
# at most CONT_MAX_STEP rad (∞-norm of Δθ), halved on refusal down to CONT_MIN_STEP; a step is
# refused when its corrector (CONT_NEWTON_ITER Newton steps at most) does not converge, when the
# corrector moves more than CONT_JUMP_RATIO times the predictor plus CONT_JUMP_SLACK (mm: a jump
# towards another branch), or when sign(J1) or sign(det J2) changes.
CONT_MAX_STEP = 0.05
CONT_MIN_STEP = 1e-7
CONT_JUMP_RATIO = 0.5
CONT_JUMP_SLACK = 1e-7
CONT_NEWTON_ITER = 6


def rotation_rpy(roll, pitch, yaw):
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` as a 3×3 SX/MX expression."""
    cr, sr = ca.cos(roll), ca.sin(roll)
    cp, sp = ca.cos(pitch), ca.sin(pitch)
    cy, sy = ca.cos(yaw), ca.sin(yaw)
    return ca.vertcat(
        ca.horzcat(cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        ca.horzcat(sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        ca.horzcat(-sp, cp * sr, cp * cr),
    )


def rpy_from_rotation(R):
    """Inverse of :func:`rotation_rpy` for ``|pitch| < π/2``: returns ``(roll, pitch, yaw)``."""
    roll = ca.atan2(R[2, 1], R[2, 2])
    pitch = ca.atan2(-R[2, 0], ca.sqrt(R[2, 1] ** 2 + R[2, 2] ** 2))
    yaw = ca.atan2(R[1, 0], R[0, 0])
    return roll, pitch, yaw


def skew(w):
    """``[w]×`` such that ``[w]× x = w × x``."""
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]),
        ca.horzcat(w[2], 0, -w[0]),
        ca.horzcat(-w[1], w[0], 0),
    )


def cayley(omega):
    """Rotation from a rotation vector by the Cayley map (agrees with ``exp`` to first order).

    ``R = I + 2/(1 + q·q) ([q]× + [q]×²)`` with ``q = ω/2``: exact rotation, no trigonometry and
    no singularity at ``ω = 0``, so Newton steps on SO(3) have no gimbal lock.
    """
    q = omega / 2
    Q = skew(q)
    return ca.SX.eye(3) + 2 / (1 + ca.dot(q, q)) * (Q + Q @ Q)


def wrap_angle(a):
    """Wrap to (−π, π]."""
    return ca.atan2(ca.sin(a), ca.cos(a))


class Kinematics:
    """Named SX Functions of one robot.

    Every attribute below is a :class:`casadi.Function` with named inputs and outputs; all
    accept SX, MX or numeric arguments, and ``.map(n)`` gives batch versions.

    ``pose`` (6) mm/rad, ``theta`` (6) rad relative to θ0, ``branch`` (6) ±1 per chain.
    """

    def __init__(self, geometry: Geometry):
        self.geometry = geometry
        g = geometry
        self._B = ca.DM(g.base_joints.T)  # 3×6
        self._W = ca.DM(g.axes.T)
        self._U = ca.DM(g.u.T)
        self._V = ca.DM(g.v.T)
        self._a = ca.DM(g.platform_joints.T)
        self._l = ca.DM(g.crank_lengths)
        self._L = ca.DM(g.rod_lengths)
        self._theta0 = ca.DM(g.theta0)
        self.characteristic_length = g.characteristic_length
        self.pose_sym = ca.SX.sym("pose", 6)
        self.theta_sym = ca.SX.sym("theta", 6)
        self.branch_sym = ca.SX.sym("branch", 6)

    # ------------------------------------------------------------------ expressions
    def rotation_expr(self, pose):
        """``R(pose)``."""
        return rotation_rpy(pose[3], pose[4], pose[5])

    def platform_joints_expr(self, pose, R=None):
        """``(A, Ra)``: world platform joints ``A_i`` and moment arms ``R a_i`` (3×6 each)."""
        R = self.rotation_expr(pose) if R is None else R
        Ra = R @ self._a
        A = Ra + ca.repmat(pose[0:3], 1, 6)
        return A, Ra

    def crank_directions_expr(self, theta):
        """Unit crank directions ``e_i = cos φ_i u_i + sin φ_i v_i`` (3×6)."""
        phi = theta + self._theta0
        return self._U * ca.repmat(ca.cos(phi).T, 3, 1) + self._V * ca.repmat(ca.sin(phi).T, 3, 1)

    def crank_tips_expr(self, theta):
        """Crank tips ``T_i(θ)`` (3×6)."""
        e = self.crank_directions_expr(theta)
        return self._B + e * ca.repmat(self._l.T, 3, 1)

    def ik_parts_expr(self, pose):
        """``(ψ, α, c)`` per chain with ``φ = ψ ± α``; ``α = acos(clip(c))``."""
        A, _ = self.platform_joints_expr(pose)
        return self.ik_parts_from_joints_expr(A)

    def ik_parts_from_joints_expr(self, A):
        """``(ψ, α, c)`` from world platform joints ``A`` (3×6, mm), e.g. ``A = R a + t``.

        Lets batch code pass the moment arms ``R a_i`` of a fixed orientation once and only the
        position per pose (SPEC.md, "Inverse kinematics").
        """
        d = A - self._B
        dc = ca.sum1(d * self._U).T
        ds = ca.sum1(d * self._V).T
        rho = ca.sqrt(dc**2 + ds**2)
        psi = ca.atan2(ds, dc)
        dd = ca.sum1(d * d).T
        K = (dd + self._l**2 - self._L**2) / (2 * self._l)
        c = K / ca.fmax(rho, 1e-300)
        alpha = ca.acos(ca.fmin(ca.fmax(c, -1), 1))
        return psi, alpha, c

    def velocity_terms_expr(self, pose, theta):
        """``(s, sw, Ra, A, T)``: rod and crank-velocity unit vectors (3×6), arms, joints."""
        A, Ra = self.platform_joints_expr(pose)
        e = self.crank_directions_expr(theta)
        T = self._B + e * ca.repmat(self._l.T, 3, 1)
        s = (T - A) / ca.repmat(self._L.T, 3, 1)
        sw = ca.horzcat(*[ca.cross(self._W[:, i], e[:, i]) for i in range(6)])
        return s, sw, Ra, A, T

    def j1_expr(self, pose, theta):
        """``diag J1`` (mm) and its scaled form ``s_i·sw_i`` (dimensionless, in [−1, 1])."""
        s, sw, *_ = self.velocity_terms_expr(pose, theta)
        scaled = ca.sum1(s * sw).T
        return scaled * self._l, scaled

    def j2_expr(self, pose, theta, scaled=False):
        """``J2`` (6×6); with ``scaled`` the rotation columns are divided by ``L_c``."""
        s, _, Ra, *_ = self.velocity_terms_expr(pose, theta)
        rows = [ca.horzcat(s[:, i].T, ca.cross(Ra[:, i], s[:, i]).T) for i in range(6)]
        J2 = ca.vertcat(*rows)
        if scaled:
            J2 = ca.horzcat(J2[:, 0:3], J2[:, 3:6] / self.characteristic_length)
        return J2

    # ------------------------------------------------------------------ Functions
    def _fn(self, name, ins, outs, in_names, out_names):
        return ca.Function(name, ins, outs, in_names, out_names)

    @cached_property
    def rotation(self) -> ca.Function:
        """``rotation(pose) -> R`` (3×3)."""
        p = self.pose_sym
        return self._fn("rotation", [p], [self.rotation_expr(p)], ["pose"], ["R"])

    @cached_property
    def platform_joints(self) -> ca.Function:
        """``platform_joints(pose) -> A`` (3×6, world frame, mm)."""
        p = self.pose_sym
        A, _ = self.platform_joints_expr(p)
        return self._fn("platform_joints", [p], [A], ["pose"], ["A"])

    @cached_property
    def crank_tips(self) -> ca.Function:
        """``crank_tips(theta) -> T`` (3×6, world frame, mm)."""
        th = self.theta_sym
        return self._fn("crank_tips", [th], [self.crank_tips_expr(th)], ["theta"], ["T"])

    @cached_property
    def closure(self) -> ca.Function:
        """``closure(pose, theta) -> residual, residual_squared``.

        ``residual_i = ‖A_i − T_i‖ − l_AT,i`` (mm) and ``residual_squared_i = ‖A_i − T_i‖² −
        l_AT,i²`` (mm², the quasi-Gough least-squares residual).
        """
        p, th = self.pose_sym, self.theta_sym
        A, _ = self.platform_joints_expr(p)
        diff = A - self.crank_tips_expr(th)
        sq = ca.sum1(diff * diff).T
        return self._fn(
            "closure", [p, th], [ca.sqrt(sq) - self._L, sq - self._L**2],
            ["pose", "theta"], ["residual", "residual_squared"],
        )

    @cached_property
    def reachability(self) -> ca.Function:
        """``reachability(pose) -> c`` — chain i can reach the pose iff ``|c_i| ≤ 1``."""
        p = self.pose_sym
        _, _, c = self.ik_parts_expr(p)
        return self._fn("reachability", [p], [c], ["pose"], ["c"])

    @cached_property
    def ik(self) -> ca.Function:
        """``ik(pose) -> theta_plus, theta_minus, c``: both IK branches, wrapped to (−π, π].

        The ``+`` branch (``φ = ψ + acos c``) has ``sign(J1_ii) = +1``. Where ``|c| > 1`` the
        angles are those of the clipped ``c`` (the nearest stationary configuration); check
        ``c``.
        """
        p = self.pose_sym
        psi, alpha, c = self.ik_parts_expr(p)
        plus = wrap_angle(psi + alpha - self._theta0)
        minus = wrap_angle(psi - alpha - self._theta0)
        return self._fn("ik", [p], [plus, minus, c], ["pose"], ["theta_plus", "theta_minus", "c"])

    @cached_property
    def ik_branch(self) -> ca.Function:
        """``ik_branch(pose, branch) -> theta, c``: the branch chosen per chain (±1)."""
        p, b = self.pose_sym, self.branch_sym
        psi, alpha, c = self.ik_parts_expr(p)
        theta = wrap_angle(psi + ca.sign(b) * alpha - self._theta0)
        return self._fn("ik_branch", [p, b], [theta, c], ["pose", "branch"], ["theta", "c"])

    @cached_property
    def j1(self) -> ca.Function:
        """``j1(pose, theta) -> j1, j1_scaled``: ``diag J1`` (mm) and ``s_i·sw_i``."""
        p, th = self.pose_sym, self.theta_sym
        j1, scaled = self.j1_expr(p, th)
        return self._fn("j1", [p, th], [j1, scaled], ["pose", "theta"], ["j1", "j1_scaled"])

    @cached_property
    def j2(self) -> ca.Function:
        """``j2(pose, theta) -> J2, J2_scaled`` (6×6)."""
        p, th = self.pose_sym, self.theta_sym
        J2 = self.j2_expr(p, th)
        J2s = ca.horzcat(J2[:, 0:3], J2[:, 3:6] / self.characteristic_length)
        return self._fn("j2", [p, th], [J2, J2s], ["pose", "theta"], ["J2", "J2_scaled"])

    @cached_property
    def det_j2(self) -> ca.Function:
        """``det_j2(pose, theta) -> det_j2, det_j2_scaled`` (mm³ and dimensionless)."""
        p, th = self.pose_sym, self.theta_sym
        det = ca.det(self.j2_expr(p, th))
        return self._fn(
            "det_j2", [p, th], [det, det / self.characteristic_length**3],
            ["pose", "theta"], ["det_j2", "det_j2_scaled"],
        )

    @cached_property
    def cond_j2(self) -> ca.Function:
        """``cond_j2(pose, theta) -> cond_j2``: Frobenius condition number of scaled ``J2``.

        ``κ_F = ‖J‖_F ‖J⁻¹‖_F`` (≥ 6, infinite at a parallel singularity). SX has no symbolic
        SVD; :meth:`rss6opt.robot.Robot.cond_j2` also gives the 2-norm one from numpy.
        """
        p, th = self.pose_sym, self.theta_sym
        J = self.j2_expr(p, th, scaled=True)
        cond = ca.norm_fro(J) * ca.norm_fro(ca.inv(J))
        return self._fn("cond_j2", [p, th], [cond], ["pose", "theta"], ["cond_j2"])

    @cached_property
    def ik_jacobians(self) -> ca.Function:
        """``ik_jacobians(pose, branch) -> theta, c, j1, j1_scaled, det_j2_scaled``.

        IK on the chosen branches and the Jacobian figures there, in one call (for batches).
        """
        p, b = self.pose_sym, self.branch_sym
        psi, alpha, c = self.ik_parts_expr(p)
        theta = wrap_angle(psi + ca.sign(b) * alpha - self._theta0)
        j1, j1s = self.j1_expr(p, theta)
        det = ca.det(self.j2_expr(p, theta)) / self.characteristic_length**3
        return self._fn(
            "ik_jacobians", [p, b], [theta, c, j1, j1s, det],
            ["pose", "branch"], ["theta", "c", "j1", "j1_scaled", "det_j2_scaled"],
        )

    # ------------------------------------------------------------------ direct kinematics
    def newton_step_expr(self, theta, t, R, T=None):
        """One quasi-Gough Newton step on SO(3) × R³.

        The crank tips ``T_i(θ)`` are fixed and the squared closure ``r_i = ‖R a_i + t − T_i‖²
        − l_AT,i²`` is linearised in a twist ``(δt, δω)``: ``∂r_i = 2 (A_i − T_i)·δt +
        2 (R a_i × (A_i − T_i))·δω``. The update is ``t += δt``, ``R ← cayley(δω) R``, with the
        step shortened to the trust limits. Returns ``(t_new, R_new, residual_mm)`` where
        ``residual_mm`` is ``max_i |‖A_i − T_i‖ − l_AT,i|`` before the step. ``T`` (3×6), when
        given, replaces ``T_i(θ)`` (the C export computes the tips once per solve).
        """
        T = self.crank_tips_expr(theta) if T is None else T
        Ra = R @ self._a
        A = Ra + ca.repmat(t, 1, 6)
        diff = A - T
        sq = ca.sum1(diff * diff).T
        r = sq - self._L**2
        rows = [ca.horzcat(2 * diff[:, i].T, 2 * ca.cross(Ra[:, i], diff[:, i]).T)
                for i in range(6)]
        Jr = ca.vertcat(*rows)
        delta = -ca.solve(Jr, r)
        dt, dw = delta[0:3], delta[3:6]
        max_t = DK_MAX_TRANS_STEP_FRAC * float(np.mean(self.geometry.rod_lengths))
        scale = ca.fmin(1, ca.fmin(DK_MAX_ROT_STEP / (ca.norm_2(dw) + 1e-300),
                                   max_t / (ca.norm_2(dt) + 1e-300)))
        residual = ca.mmax(ca.fabs(ca.sqrt(sq) - self._L))
        return t + scale * dt, cayley(scale * dw) @ R, residual

    def masked_newton_expr(self, theta, t, R, n_iter: int, tol: float, T=None):
        """``n_iter`` unrolled :meth:`newton_step_expr` steps, each masked: once the closure
        residual (mm) is at most ``tol`` the state is frozen, so the result is the iterate at
        which a loop that stops there would stop.

        Returns ``(t, R, iterations, residual_mm)``, the residual being that of the final
        state. ``T`` as in :meth:`newton_step_expr`.
        """
        iters = ca.SX(0)
        for _ in range(n_iter):
            t_new, R_new, res = self.newton_step_expr(theta, t, R, T=T)
            active = res > tol
            t = ca.if_else(active, t_new, t)
            R = ca.if_else(active, R_new, R)
            iters = iters + active
        _, _, res = self.newton_step_expr(theta, t, R, T=T)
        return t, R, iters, res

    def dk_newton_function(self, max_iter: int = DK_MAX_ITER, tol: float = DK_TOL_MM,
                           name: str = "dk_newton") -> ca.Function:
        """Unrolled Newton DK: ``dk(theta, pose_guess) -> pose, iterations, residual, success``.

        ``max_iter`` masked steps: once the closure residual (mm) is below ``tol`` the state is
        frozen, so ``iterations`` counts the steps taken. ``success`` is 1 when the final
        residual is below ``tol`` and every output is finite. The result is on whichever
        assembly mode Newton reached: callers check the mode.
        """
        th = ca.SX.sym("theta", 6)
        guess = ca.SX.sym("pose_guess", 6)
        t = guess[0:3]
        R = self.rotation_expr(guess)
        t, R, iters, res = self.masked_newton_expr(th, t, R, max_iter, tol)
        roll, pitch, yaw = rpy_from_rotation(R)
        pose = ca.vertcat(t, roll, pitch, yaw)
        # A NaN anywhere in the state propagates into res, and NaN <= tol is false.
        ok = res <= tol
        return ca.Function(
            name, [th, guess], [pose, iters, res, ok],
            ["theta", "pose_guess"], ["pose", "iterations", "residual", "success"],
        )

    @cached_property
    def dk_newton(self) -> ca.Function:
        """:meth:`dk_newton_function` with the default iteration count and tolerance."""
        return self.dk_newton_function()

    def functions(self) -> dict[str, ca.Function]:
        """Every named Function of this robot (for listing, codegen and tests)."""
        names = ["rotation", "platform_joints", "crank_tips", "closure", "reachability", "ik",
                 "ik_branch", "j1", "j2", "det_j2", "cond_j2", "ik_jacobians", "dk_newton"]
        return {n: getattr(self, n) for n in names}

"""DK by continuation: the θ-space method and following one branch along a θ segment.

:func:`continuation_step_function` is one predictor-corrector step (predictor ``J2⁻¹J1Δθ``,
Newton corrector) as an SX Function; :func:`dk_path` marches one segment with step halving and
mode checks, :func:`dk_paths` many segments in lockstep (batched calls, compiled where
possible), and ``theta_space`` is the paper's normal method (Fig. 7) built on :func:`dk_path`.
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ...errors import InputError
from ...kinematics import (
    CONT_JUMP_RATIO,
    CONT_JUMP_SLACK,
    CONT_MAX_STEP,
    CONT_MIN_STEP,
    CONT_NEWTON_ITER,
    DK_TOL_MM,
    Kinematics,
    cayley,
    rotation_rpy,
    rpy_from_rotation,
)
from ...robot import Robot, register_dk_method
from ...solve import DKResult, Status
from .methods import _finish, mode_of

# ---------------------------------------------------------------------------- θ-space
_STEP_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def continuation_step_function(kin: Kinematics, newton_iter: int = CONT_NEWTON_ITER,
                               tol: float = DK_TOL_MM) -> ca.Function:
    """``step(theta_from, theta_to, pose) -> pose_next, residual, predictor, corrector, j1_scaled,
    det_j2_scaled`` — one predictor-corrector step of the θ-space method.

    Predictor: the twist ``ξ = J2⁻¹ J1 Δθ`` at ``(pose, theta_from)`` applied as ``t += v``,
    ``R ← cayley(ω) R``. Corrector: ``newton_iter`` masked quasi-Gough Newton steps at
    ``theta_to``. ``predictor`` and ``corrector`` are the sizes (mm-equivalent, rotation scaled
    by ``L_c``) of the two moves, so a caller can detect a jump to another branch.
    """
    cache = _STEP_CACHE.setdefault(kin, {})
    key = (int(newton_iter), float(tol))
    if key in cache:
        return cache[key]
    th_a = ca.SX.sym("theta_from", 6)
    th_b = ca.SX.sym("theta_to", 6)
    pose = ca.SX.sym("pose", 6)
    j1, _ = kin.j1_expr(pose, th_a)
    J2 = kin.j2_expr(pose, th_a)
    xi = ca.solve(J2, j1 * (th_b - th_a))
    lc = kin.characteristic_length
    R0 = rotation_rpy(pose[3], pose[4], pose[5])
    t = pose[0:3] + xi[0:3]
    R = cayley(xi[3:6]) @ R0
    t_pred, R_pred = t, R
    t, R, _, res = kin.masked_newton_expr(th_b, t, R, newton_iter, tol)
    roll, pitch, yaw = rpy_from_rotation(R)
    new_pose = ca.vertcat(t, roll, pitch, yaw)
    predictor = ca.norm_2(ca.vertcat(xi[0:3], lc * xi[3:6]))
    # Rotation difference of the corrector, as the Frobenius norm of R − R_pred (≈ √2 |δω|).
    corrector = ca.norm_2(ca.vertcat(t - t_pred, lc * ca.reshape(R - R_pred, 9, 1) / np.sqrt(2)))
    j1s_new = kin.j1_expr(new_pose, th_b)[1]
    det_new = ca.det(kin.j2_expr(new_pose, th_b)) / lc**3
    fn = ca.Function(
        "dk_continuation_step", [th_a, th_b, pose],
        [new_pose, res, predictor, corrector, j1s_new, det_new],
        ["theta_from", "theta_to", "pose"],
        ["pose_next", "residual", "predictor", "corrector", "j1_scaled", "det_j2_scaled"],
    )
    cache[key] = fn
    return fn


def continuation_step_evaluator(robot: Robot, tol: float = DK_TOL_MM, evaluation=None):
    """``{"step": continuation step}`` on the requested backend (an ``Evaluator``, whose
    ``describe()`` says which backend was used and why); ``evaluation=None`` keeps SX."""
    from ...evaluation import compiled_functions

    fn = continuation_step_function(robot.kinematics, tol=tol)
    tag = f"{robot.name}_{robot.geometry.parameter_hash}_{fn.name()}"
    return compiled_functions({"step": fn}, tag, "sx" if evaluation is None else evaluation)


@dataclass
class DKPathResult:
    """Outcome of following one DK branch along ``θ(s) = θ_from + s (θ_to − θ_from)``.

    Attributes
    ----------
    pose
        Pose at the last accepted θ (the target on success).
    success, status, reason
        Whether the target was reached without leaving the start's modes.
    reached
        Fraction ``s`` of the segment covered (1 on success).
    steps, rejected
        Accepted and rejected (halved) steps.
    min_j1_margin
        ``min`` over accepted points and chains of ``b_i · s_i·sw_i`` (dimensionless).
    min_det_margin
        ``min`` over accepted points of ``σ · det_j2_scaled``.
    worst_s
        Where along the segment ``min_det_margin`` occurred.
    thetas, poses
        Accepted points (only when ``record=True``).
    """

    pose: np.ndarray
    status: Status
    reason: str
    reached: float
    steps: int
    rejected: int
    min_j1_margin: float
    min_det_margin: float
    worst_s: float
    time_s: float
    thetas: list = field(default_factory=list)
    poses: list = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.status.success


def dk_path(robot: Robot, theta_from, theta_to, pose_from, max_step: float = CONT_MAX_STEP,
            min_step: float = CONT_MIN_STEP, tol: float = DK_TOL_MM, working_mode=None,
            assembly_mode: int | None = None, record: bool = False,
            jump_ratio: float = CONT_JUMP_RATIO, sign_tol: float = 0.0) -> DKPathResult:
    """Follow the DK branch through ``pose_from`` from ``theta_from`` to ``theta_to``.

    Steps are at most ``max_step`` (rad, ∞-norm of Δθ). A step is refused and halved when the
    corrector does not converge, when the corrector moves more than ``jump_ratio`` times the
    predictor (a jump towards another branch), or when ``sign(J1)`` or ``sign(det J2)`` differs
    from the expected pattern (default: the modes at ``pose_from``). Below ``min_step`` the path
    stops: the segment meets a bifurcation or a parallel singularity (or comes too close).

    The sign test: a sign change means that a margin ``b_i · s_i·sw_i`` or ``σ · det J2 / L_c³``
    went below ``-sign_tol`` (dimensionless). ``sign_tol = 0`` is the strict test; a range
    problem passes its ``margins.tolerance``, so that a box whose margins an NLP met to its
    tolerance (a margin of −1e-8 where 0 is required) is not taken for a crossing.

    Parameters
    ----------
    theta_from, theta_to
        Crank angles (rad, relative to θ0).
    pose_from
        A pose closing the chains at ``theta_from``.
    """
    t0 = time.perf_counter()
    kin = robot.kinematics
    step_fn = continuation_step_function(kin, tol=tol)
    th_a = np.asarray(theta_from, float).ravel()
    th_b = np.asarray(theta_to, float).ravel()
    pose = np.asarray(pose_from, float).ravel()
    wm0, am0, j1s, det = mode_of(robot, pose, th_a)
    wm = wm0 if working_mode is None else np.asarray(working_mode, int)
    am = am0 if assembly_mode is None else int(assembly_mode)
    min_j1 = float(np.min(wm * j1s))
    min_det = float(am * det)
    worst_s = 0.0
    span = float(np.max(np.abs(th_b - th_a)))
    thetas, poses = ([th_a.copy()], [pose.copy()]) if record else ([], [])
    if not _in_mode(j1s, det, wm, am):
        return DKPathResult(pose, Status.WRONG_SOLUTION,
                            "the start pose is not in the requested mode", 0.0, 0, 0, min_j1,
                            min_det, 0.0, time.perf_counter() - t0, thetas, poses)
    s, steps, rejected = 0.0, 0, 0
    ds = 1.0 if span == 0 else min(1.0, max_step / span)
    ds_min = 1.0 if span == 0 else min(1.0, min_step / span)
    reason = ""
    while s < 1.0 - 1e-15:
        ds = min(ds, 1.0 - s)
        th_cur = th_a + s * (th_b - th_a)
        th_new = th_a + (s + ds) * (th_b - th_a)
        out = step_fn(th_cur, th_new, pose)
        new_pose = np.array(out[0]).ravel()
        res, pred, corr = float(out[1]), float(out[2]), float(out[3])
        j1s_new = np.array(out[4]).ravel()
        det_new = float(out[5])
        ok_conv = res <= tol and np.all(np.isfinite(new_pose))
        ok_jump = corr <= jump_ratio * pred + CONT_JUMP_SLACK
        ok_modes = np.all(wm * j1s_new > -sign_tol) and am * det_new > -sign_tol
        if ok_conv and ok_jump and ok_modes:
            s += ds
            pose = new_pose
            steps += 1
            m_j1 = float(np.min(wm * j1s_new))
            min_j1 = min(min_j1, m_j1)
            if am * det_new < min_det:
                min_det, worst_s = am * det_new, s
            if record:
                thetas.append(th_new.copy())
                poses.append(pose.copy())
            ds = min(ds * 2.0, 1.0)
            if span > 0:
                ds = min(ds, max_step / span)
            continue
        rejected += 1
        if not ok_modes:
            bad = [i + 1 for i in range(6) if wm[i] * j1s_new[i] <= -sign_tol]
            # the margins' values say how deep the crossing is (below -sign_tol)
            reason = (f"bifurcation (sign J1 change in chain(s) {bad}: J1 margin "
                      f"{float(np.min(wm * j1s_new)):.3g})" if bad else
                      f"parallel singularity (det J2 changes sign: det J2 margin "
                      f"{float(am * det_new):.3g})")
        elif not ok_jump:
            reason = "corrector jumped towards another branch"
        else:
            reason = f"corrector did not converge (residual {res:.3g} mm)"
        if ds <= ds_min * (1 + 1e-12):
            th_stop = th_a + s * (th_b - th_a)
            return DKPathResult(
                pose, Status.FAILED,
                f"stopped at s = {s:.4f} (theta = {np.round(th_stop, 4).tolist()}): {reason}",
                s, steps, rejected, min_j1, min_det, worst_s, time.perf_counter() - t0,
                thetas, poses)
        ds = max(ds / 2.0, ds_min)
    return DKPathResult(pose, Status.SOLVED, "reached the target in the start's modes", 1.0,
                        steps, rejected, min_j1, min_det, worst_s, time.perf_counter() - t0,
                        thetas, poses)


@register_dk_method("theta_space")
def dk_theta_space(robot: Robot, theta, guess, max_step: float = 0.05, min_step: float = 1e-7,
                   tol: float = DK_TOL_MM, mode="home") -> DKResult:
    """The paper's normal method from ``(IK(guess), guess)`` (see module docstring)."""
    t0 = time.perf_counter()
    try:
        theta_g = robot.ik(guess)
    except InputError as exc:
        raise InputError(f"theta_space needs a reachable guess pose: {exc}") from None
    path = dk_path(robot, theta_g, theta, guess, max_step=max_step, min_step=min_step, tol=tol)
    return _finish(robot, theta, path.pose, path.success, f"theta-space march {path.reason}",
                   path.steps, t0, "theta_space", mode, Status.FAILED, tol)


def _in_mode(j1s, det, working_mode, assembly_mode) -> bool:
    """Whether a configuration with scaled J1 diagonal ``j1s`` and det J2 ``det`` is in the
    working mode (sign(J1) pattern) and assembly mode (sign of det J2) asked for."""
    return (np.array_equal(np.where(np.asarray(j1s) >= 0, 1, -1), working_mode)
            and (1 if det > 0 else -1) == assembly_mode)


def dk_paths(robot: Robot, theta_to: np.ndarray, pose_from, theta_from=None,
             max_step: float = CONT_MAX_STEP, tol: float = DK_TOL_MM,
             jump_ratio: float = CONT_JUMP_RATIO,
             working_mode=None, assembly_mode: int | None = None, fallback: bool = True,
             progress=None, evaluation=None, sign_tol: float = 0.0) -> dict[str, np.ndarray]:
    """:func:`dk_path` for many targets at once, from one start configuration.

    All segments ``θ_from → θ_to[k]`` are marched in lockstep with the same number of equal
    steps (``ceil(max |Δθ| / max_step)``), each step one batched call of the continuation
    Function. Segments that fail a lockstep check are redone by the adaptive :func:`dk_path`
    when ``fallback`` is set. ``sign_tol`` is :func:`dk_path`'s: a margin below ``-sign_tol``
    is a sign change.

    Parameters
    ----------
    theta_to
        Targets, shape (n, 6) (rad, relative to θ0).
    pose_from
        Pose closing the chains at ``theta_from`` (default θ = 0 and the home pose).

    Returns
    -------
    dict
        ``pose`` (n, 6), ``success`` (n,), ``min_j1_margin`` (n,), ``min_det_margin`` (n,),
        ``steps`` (n,), ``adaptive`` (n, bool: redone adaptively), ``reason`` (list of str).
    """
    theta_to = np.atleast_2d(np.asarray(theta_to, float))
    n = theta_to.shape[0]
    # evaluation: None (SX) or a backend / EvaluationConfig for rss6opt.evaluation.
    step = continuation_step_evaluator(robot, tol, evaluation)["step"]
    th_a = np.zeros(6) if theta_from is None else np.asarray(theta_from, float).ravel()
    pose0 = np.asarray(pose_from, float).ravel()
    wm0, am0, j1s0, det0 = mode_of(robot, pose0, th_a)
    wm = wm0 if working_mode is None else np.asarray(working_mode, int)
    am = am0 if assembly_mode is None else int(assembly_mode)
    span = np.max(np.abs(theta_to - th_a), axis=1) if n else np.zeros(0)
    n_steps = max(1, int(np.ceil(np.max(span, initial=0.0) / max_step)))
    step_fn = step.map(n)
    poses = np.tile(pose0[:, None], (1, n))
    ok = np.ones(n, bool)
    min_j1 = np.full(n, float(np.min(wm * j1s0)))
    min_det = np.full(n, float(am * det0))
    if not _in_mode(j1s0, det0, wm, am):   # as dk_path: nothing is marched
        return {"pose": np.tile(pose0, (n, 1)), "success": np.zeros(n, bool),
                "min_j1_margin": min_j1, "min_det_margin": min_det,
                "steps": np.zeros(n, int), "adaptive": np.zeros(n, bool),
                "reason": ["the start pose is not in the requested mode"] * n}
    d_theta = (theta_to - th_a).T
    for k in range(n_steps):
        th_cur = th_a[:, None] + (k / n_steps) * d_theta
        th_new = th_a[:, None] + ((k + 1) / n_steps) * d_theta
        out = step_fn(th_cur, th_new, poses)
        new = np.array(out[0])
        res = np.array(out[1]).ravel()
        pred, corr = np.array(out[2]).ravel(), np.array(out[3]).ravel()
        j1s = np.array(out[4])
        det = np.array(out[5]).ravel()
        good = ((res <= tol) & np.all(np.isfinite(new), axis=0)
                & (corr <= jump_ratio * pred + CONT_JUMP_SLACK)
                & np.all(wm[:, None] * j1s > -sign_tol, axis=0) & (am * det > -sign_tol))
        ok &= good
        poses = np.where(ok[None, :], new, poses)
        min_j1 = np.where(ok, np.minimum(min_j1, np.min(wm[:, None] * j1s, axis=0)), min_j1)
        min_det = np.where(ok, np.minimum(min_det, am * det), min_det)
        if progress is not None:
            progress.update(1)
    reasons = ["" for _ in range(n)]
    adaptive = np.zeros(n, bool)
    steps = np.full(n, n_steps)
    if fallback:
        for k in np.flatnonzero(~ok):
            path = dk_path(robot, th_a, theta_to[k], pose0, max_step=max_step, tol=tol,
                           working_mode=wm, assembly_mode=am, jump_ratio=jump_ratio,
                           sign_tol=sign_tol)
            adaptive[k] = True
            ok[k] = path.success
            poses[:, k] = path.pose
            min_j1[k], min_det[k] = path.min_j1_margin, path.min_det_margin
            steps[k] = path.steps
            reasons[k] = path.reason
    return {"pose": poses.T, "success": ok, "min_j1_margin": min_j1,
            "min_det_margin": min_det, "steps": steps, "adaptive": adaptive, "reason": reasons}

"""The user-facing :class:`Robot`: geometry, its SX kinematics, home pose and numeric wrappers.

Numeric wrappers take and return numpy arrays: poses ``[x, y, z, roll, pitch, yaw]`` (mm, rad)
and crank angles ``θ`` (rad, relative to ``θ0``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .config import RobotConfig, load_file, load_robot_config
from .config.proper_range import (
    DEFAULT_MARGIN,
    ProperRange,
    proper_range_from_mapping,
    read_proper_range,
)
from .errors import CannotAssemble, InputError, SolverFailed, UnreachablePoseError
from .geometry import Geometry
from .kinematics import Kinematics
from .passive import PassiveJoints, PassiveKinematics

if TYPE_CHECKING:  # pragma: no cover
    from .solve import DKResult

# Direct-kinematics methods register here (rss6opt.formulations.direct_kinematics), so that
# Robot.dk can offer them without this module importing the formulations.
DK_METHODS: dict[str, Callable[..., Any]] = {}


def register_dk_method(name: str):
    """Decorator registering ``fn(robot, theta, guess, **options) -> DKResult`` as a DK method."""

    def deco(fn):
        DK_METHODS[name] = fn
        return fn

    return deco


# The control-loop API (rss6opt.operator: check, check_theta, clamp, tracker) and the compiled
# per-call path (rss6opt.fastcall: "fast_calls") register here, so that Robot can offer them
# without this module importing the layers above it (codegen, the operator).
OPERATIONS: dict[str, Callable[..., Any]] = {}


def register_operation(name: str):
    """Decorator registering ``fn(robot, ...)`` as the implementation of ``Robot.<name>``."""

    def deco(fn):
        OPERATIONS[name] = fn
        return fn

    return deco


@dataclass(frozen=True, eq=False)
class Limits:
    """What the control-loop checks compare against (``Robot.limits()``).

    Attributes
    ----------
    theta_limits
        Motor limits ``[θmin,i, θmax,i]`` (6, 2), rad relative to θ0 (``[-π, π]``: none given).
    velocity_limits
        Largest motor speeds (6,), rad/s (``inf``: none given).
    proper_range
        The attached proper range, or ``None``.
    j1_margin, det_margin
        Thresholds of ``near_singularity``: a pose whose ``b_i s_i·sw_i`` or ``σ det J2 / L_c³``
        is below them is near a singularity (or past it). With a range, its required margins
        less the tolerance its verification accepted; else :data:`DEFAULT_MARGIN` (1e-3).
    """

    theta_limits: np.ndarray
    velocity_limits: np.ndarray
    proper_range: ProperRange | None
    j1_margin: float
    det_margin: float

    def as_dict(self) -> dict:
        return {
            "theta_limits": self.theta_limits.tolist(),
            "velocity_limits": [float(v) if np.isfinite(v) else None
                                for v in self.velocity_limits],
            "proper_range": self.proper_range.as_dict() if self.proper_range else None,
            "near_singularity_below": {"j1": self.j1_margin, "det_j2": self.det_margin},
        }
# When Newton from home_guess fails, a search registered here (the formulations' multi-start
# DK enumeration) tells "no pose closes the chains at θ = 0" from "a bad guess", again without
# this module importing the formulations. ``fn(robot) -> (poses (m, 6), how it searched)``.
HOME_SEARCH: list[Callable[[Robot], tuple[np.ndarray, str]]] = []


def register_home_search(fn):
    """Register ``fn(robot) -> (poses, description)``: DK solutions at θ = 0 (may be none)."""
    HOME_SEARCH.append(fn)
    return fn


@dataclass(frozen=True)
class HomePose:
    """The pose at θ = 0, found by Newton DK from the robot's home guess.

    Attributes
    ----------
    pose
        ``[x, y, z, roll, pitch, yaw]`` (mm, rad).
    working_mode
        ``sign(J1)`` at home, (6,) of ±1.
    assembly_mode
        ``sign(det J2)`` at home, ±1.
    det_j2_scaled
        Dimensionless ``det J2 / L_c³`` at home.
    residual
        Closure residual (mm).
    iterations
        Newton iterations from the guess.
    """

    pose: np.ndarray
    working_mode: np.ndarray
    assembly_mode: int
    det_j2_scaled: float
    residual: float
    iterations: int

    def as_dict(self) -> dict:
        return {
            "pose": self.pose.tolist(),
            "working_mode": self.working_mode.tolist(),
            "assembly_mode": int(self.assembly_mode),
            "det_j2_scaled": self.det_j2_scaled,
            "residual_mm": self.residual,
            "iterations": self.iterations,
        }


def _vec(x, n: int = 6, what: str = "pose") -> np.ndarray:
    arr = np.asarray(x, dtype=float).reshape(-1)
    if arr.size != n:
        raise InputError(f"expected {what} with {n} values, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"expected finite {what} values, got {arr.tolist()}")
    return arr


class Robot:
    """A 6-RSS robot.

    Parameters
    ----------
    geometry
        Its numeric geometry.
    config
        The validated robot file it came from, if any (kept for results).

    Examples
    --------
    >>> robot = load_robot("problems/robots/paper.yaml")      # doctest: +SKIP
    >>> theta = robot.ik(robot.home.pose + [1, 0, 0, 0, 0, 0])  # doctest: +SKIP
    """

    def __init__(self, geometry: Geometry, config: RobotConfig | None = None):
        self.geometry = geometry
        self.config = config
        self.proper_range: ProperRange | None = None
        self._limits: Limits | None = None
        # Per-call backend (rss6opt.fastcall): None is $RSS6OPT_FAST, else "auto".
        self.fast_backend: str | None = None

    @classmethod
    def from_config(cls, cfg: RobotConfig) -> Robot:
        """The robot of a validated robot file, with the file's ``proper_range`` attached."""
        robot = cls(Geometry.from_config(cfg), cfg)
        if cfg.proper_range is not None:
            robot._attach_file_range(cfg)
        return robot

    def _attach_file_range(self, cfg: RobotConfig) -> None:
        """Attach the robot file's ``proper_range`` (a result path relative to the file, or a
        mapping); errors name the robot file and the field."""
        src = getattr(cfg, "_source", None)
        where = src or f"robot '{cfg.name}'"
        value = cfg.proper_range
        if isinstance(value, dict):
            self.attach_range(proper_range_from_mapping(value, file=f"{where}: proper_range"))
            return
        path = Path(value)
        if not path.is_absolute() and src:
            path = Path(src).parent / path
        try:
            self.attach_range(path)
        except InputError as exc:
            raise InputError(f"{where}: proper_range: {exc}") from None

    @property
    def name(self) -> str:
        return self.geometry.name

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, hash={self.geometry.parameter_hash})"

    @cached_property
    def kinematics(self) -> Kinematics:
        """The robot's SX Functions (built on first use)."""
        return Kinematics(self.geometry)

    # ------------------------------------------------------------------ home
    @cached_property
    def home(self) -> HomePose:
        """Home pose: DK at θ = 0 by Newton from ``geometry.home_guess``.

        Raises
        ------
        SolverFailed
            If Newton does not converge from the guess.
        """
        kin = self.kinematics
        pose, iters, res, ok = kin.dk_newton(np.zeros(6), self.geometry.home_guess)
        pose = np.array(pose).reshape(6)
        if not bool(ok):
            self._no_home(float(res))
        j1 = np.array(kin.j1(pose, np.zeros(6))[0]).reshape(6)
        det_s = float(kin.det_j2(pose, np.zeros(6))[1])
        return HomePose(
            pose=pose,
            working_mode=np.where(j1 >= 0, 1, -1),
            assembly_mode=1 if det_s > 0 else -1,
            det_j2_scaled=det_s,
            residual=float(res),
            iterations=int(iters),
        )

    def _no_home(self, residual: float) -> None:
        """Raise the right error for a Newton DK at θ = 0 that failed from ``home_guess``."""
        src = getattr(self.config, "_source", None) if self.config is not None else None
        who = f"{src}: robot '{self.name}'" if src else f"robot '{self.name}'"
        guess = self.geometry.home_guess
        newton = (f"Newton DK at theta = 0 from home_guess {np.round(guess, 6).tolist()} "
                  f"stopped at closure residual {residual:.3g} mm")
        for search in HOME_SEARCH:
            poses, how = search(self)
            if len(poses) == 0:
                raise CannotAssemble(
                    f"{who} cannot assemble: no pose closes all six chains at theta = 0 "
                    f"({how} found none; {newton}); check crank_length, rod_length, the "
                    "joints and theta0")
            near = poses[int(np.argmin(np.linalg.norm(poses[:, :3] - guess[:3], axis=1)))]
            raise SolverFailed(
                f"{who}: no home pose: {newton}, but {len(poses)} poses close the chains at "
                f"theta = 0 ({how}); set home_guess in the robot file to the one meant, e.g. "
                f"[{', '.join(f'{x:.6g}' for x in near)}] (nearest the guess)")
        raise SolverFailed(f"{who}: no home pose: {newton}; set home_guess in the robot file "
                           "nearer the pose at theta = 0")

    @property
    def working_mode(self) -> np.ndarray:
        """The robot's sign(J1) pattern: the file's ``working_mode`` or the one at home."""
        if self.geometry.working_mode is not None:
            return self.geometry.working_mode.copy()
        return self.home.working_mode.copy()

    # ------------------------------------------------------------------ limits
    @property
    def theta_limits(self) -> np.ndarray:
        """Motor limits ``[θmin,i, θmax,i]`` (6, 2), rad relative to θ0; ``[-π, π]``: none."""
        return self.geometry.theta_limits.copy()

    @property
    def velocity_limits(self) -> np.ndarray:
        """Largest motor speeds (6,), rad/s; ``inf`` where the file gives none."""
        return self.geometry.velocity_limits.copy()

    def within_theta_limits(self, theta) -> np.ndarray:
        """Per chain, whether ``θ_i`` (rad, relative to θ0) lies in its motor limits."""
        th = _vec(theta, what="theta")
        lim = self.geometry.theta_limits
        return (lim[:, 0] <= th) & (th <= lim[:, 1])

    def attach_range(self, source) -> Robot:
        """Attach a proper motion range, which :meth:`check` and :meth:`limits` then use.

        Parameters
        ----------
        source
            A ``max_range`` ``result.json`` path, a :class:`ProperRange`, a mapping
            ``{theta_min, theta_max, margins: {j1, det_j2}}`` (rad relative to θ0), or ``None``
            to detach.

        Returns
        -------
        Robot
            ``self``, for chaining.

        Raises
        ------
        ProblemFileError
            The file or mapping is not a verified range.
        InputError
            The range was computed for another robot (another parameter hash).
        """
        if source is None:
            rng = None
        elif isinstance(source, ProperRange):
            rng = source
        elif isinstance(source, dict):
            rng = proper_range_from_mapping(source)
        else:
            rng = read_proper_range(source)
        if rng is not None:
            theirs = rng.parameter_hash
            if theirs is None and rng.robot_config is not None:
                try:
                    theirs = Geometry.from_config(
                        load_robot_config(rng.robot_config)).parameter_hash
                except InputError as exc:
                    raise InputError(f"{rng.source}: problem.robot: cannot rebuild the robot "
                                     f"the range was computed for ({exc})") from None
            ours = self.geometry.parameter_hash
            if theirs is not None and theirs != ours:
                who = (rng.robot_config or {}).get("name", "?")
                raise InputError(
                    f"{rng.source}: this range was computed for robot '{who}' (parameter hash "
                    f"{theirs}), not for '{self.name}' (parameter hash {ours}); solve a "
                    "max_range problem for this robot, or attach its own result")
        self.proper_range = rng
        self._limits = None
        return self

    def limits(self) -> Limits:
        """Motor limits, velocity limits, the attached proper range and the margin thresholds."""
        if self._limits is None:
            rng = self.proper_range
            if rng is None:
                j1 = det = DEFAULT_MARGIN
            else:
                j1, det = rng.j1_margin - rng.tolerance, rng.det_margin - rng.tolerance
            self._limits = Limits(self.theta_limits, self.velocity_limits, rng, j1, det)
        return self._limits

    # ------------------------------------------------------------------ control loop
    def _operation(self, name: str) -> Callable[..., Any]:
        try:
            return OPERATIONS[name]
        except KeyError:
            raise InputError(f"Robot.{name} is provided by rss6opt.operator; import rss6opt "
                             "(the package registers it)") from None

    @cached_property
    def fast(self):
        """The compiled per-call path (:class:`rss6opt.fastcall.FastCalls`), or ``None`` (SX).

        Chosen by :attr:`fast_backend`; :attr:`fast_reason` says which and why (e.g. no C
        compiler). The first use compiles the robot's C (once per robot; cached on disk).
        """
        make = OPERATIONS.get("fast_calls")
        fast, self._fast_reason = (None, "rss6opt.fastcall is not imported") if make is None \
            else make(self)
        return fast

    @property
    def fast_reason(self) -> str:
        """Why :attr:`fast` is the compiled path or ``None``."""
        _ = self.fast
        return self._fast_reason

    def use_fast(self, backend: str) -> Robot:
        """Choose the per-call backend: ``"auto"``, ``"compiled"`` or ``"sx"`` (see
        :mod:`rss6opt.fastcall`); returns ``self``."""
        self.fast_backend = backend
        self.__dict__.pop("fast", None)
        _ = self.fast
        return self

    def check(self, pose):
        """Status of a pose, or (n, 6) poses: see :func:`rss6opt.operator.check`."""
        return self._operation("check")(self, pose)

    def check_theta(self, theta):
        """Status of crank angles, or (n, 6) of them: see :func:`rss6opt.operator.check_theta`."""
        return self._operation("check_theta")(self, theta)

    def clamp(self, pose, last_good, **options):
        """The pose nearest ``pose`` along the segment from ``last_good`` that is still ``ok``:
        see :func:`rss6opt.operator.clamp`."""
        return self._operation("clamp")(self, pose, last_good, **options)

    def tracker(self, theta=None, pose=None, **options):
        """A tracking DK for control loops: see :class:`rss6opt.operator.Tracker`."""
        return self._operation("tracker")(self, theta, pose, **options)

    # ------------------------------------------------------------------ kinematics
    def reachability(self, pose) -> np.ndarray:
        """``c_i`` of each chain at ``pose``; chain i reaches it iff ``|c_i| ≤ 1``."""
        return np.array(self.kinematics.reachability(_vec(pose))).reshape(6)

    def ik_both(self, pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Both IK branches ``(theta_plus, theta_minus, c)``; unreachable chains give NaN."""
        plus, minus, c = (np.array(x).reshape(6) for x in self.kinematics.ik(_vec(pose)))
        bad = np.abs(c) > 1
        plus[bad] = np.nan
        minus[bad] = np.nan
        return plus, minus, c

    def ik(self, pose, branch=None) -> np.ndarray:
        """Crank angles ``θ`` (rad, relative to θ0, in (−π, π]) that put the platform at ``pose``.

        Parameters
        ----------
        pose
            ``[x, y, z, roll, pitch, yaw]`` (mm, rad).
        branch
            Six ±1 (``+1``: ``sign(J1_ii) = +1``); default the robot's working mode.

        Raises
        ------
        UnreachablePoseError
            Naming the chains with ``|c_i| > 1``.

        Notes
        -----
        With a C compiler the default branch runs the generated C (``robot.fast``), else the
        SX Function; both give the same angles (tests/test_operator.py).
        """
        if branch is None:
            fast = self.fast
            if fast is not None:
                theta = fast.ik(pose)
                if theta is not None:
                    return theta
        pose = _vec(pose)
        b = self.working_mode if branch is None else np.sign(_vec(branch, what="branch"))
        if np.any(b == 0):
            raise InputError(f"branch must be six values of +1 or -1, got {list(branch)}")
        theta, c = self.kinematics.ik_branch(pose, b)
        c = np.array(c).reshape(6)
        bad = [i + 1 for i in range(6) if not abs(c[i]) <= 1.0]
        if bad:
            raise UnreachablePoseError(bad, c, pose)
        return np.array(theta).reshape(6)

    def closure(self, pose, theta) -> np.ndarray:
        """Closure residuals ``‖A_i − T_i‖ − l_AT,i`` (mm)."""
        out = self.kinematics.closure(_vec(pose), _vec(theta, what="theta"))
        return np.array(out[0]).reshape(6)

    def jacobians(self, pose, theta) -> tuple[np.ndarray, np.ndarray]:
        """``(J1, J2)`` of ``J1 θ̇ = J2 [v; ω]``: J1 diagonal 6×6 (mm), J2 6×6 (rows [s, Ra×s])."""
        p, th = _vec(pose), _vec(theta, what="theta")
        j1 = np.array(self.kinematics.j1(p, th)[0]).reshape(6)
        J2 = np.array(self.kinematics.j2(p, th)[0])
        return np.diag(j1), J2

    def det_j2(self, pose, theta, scaled: bool = True) -> float:
        """``det J2``: dimensionless ``det J2 / L_c³`` (default) or raw (mm³)."""
        out = self.kinematics.det_j2(_vec(pose), _vec(theta, what="theta"))
        return float(out[1] if scaled else out[0])

    def cond_j2(self, pose, theta, norm: str = "2") -> float:
        """Condition number of the scaled J2: 2-norm (numpy SVD) or ``"fro"`` (SX Function)."""
        p, th = _vec(pose), _vec(theta, what="theta")
        if norm == "fro":
            return float(self.kinematics.cond_j2(p, th))
        J2s = np.array(self.kinematics.j2(p, th)[1])
        return float(np.linalg.cond(J2s))

    # ------------------------------------------------------------------ passive joints
    @cached_property
    def passive(self) -> PassiveKinematics:
        """The ``passive_joints`` SX Function of this robot (:mod:`rss6opt.passive`)."""
        return PassiveKinematics(self.kinematics)

    def passive_joints(self, pose, theta=None, tol: float = 1e-6) -> PassiveJoints:
        """Every joint of every chain at ``(pose, theta)``: crank, rod and platform joints.

        Conventions in :mod:`rss6opt.passive` and SPEC.md ("Passive joints").

        Parameters
        ----------
        pose
            ``[x, y, z, roll, pitch, yaw]`` (mm, rad).
        theta
            Crank angles (rad, relative to θ0); default ``ik(pose)`` on the working mode.
        tol
            Largest closure residual ``|‖A_i − T_i‖ − l_AT,i|`` accepted (mm).

        Raises
        ------
        InputError
            If ``(pose, theta)`` does not close every chain to ``tol``.
        """
        p = _vec(pose)
        th = self.ik(p) if theta is None else _vec(theta, what="theta")
        closure = self.closure(p, th)
        bad = [i + 1 for i in range(6) if not abs(closure[i]) <= tol]
        if bad:
            raise InputError(
                f"pose {p.tolist()} and theta {th.tolist()} do not close chain(s) "
                f"{', '.join(map(str, bad))} (closure residual up to "
                f"{np.max(np.abs(closure)):.3g} mm > {tol:g} mm); give theta = robot.ik(pose) "
                "or pose = robot.dk(theta).pose")
        fn = self.passive.passive_joints
        values = dict(zip(fn.name_out(), fn(p, th), strict=True))
        return PassiveJoints.from_outputs(p, th, values, self.geometry.base_joints, closure)

    # ------------------------------------------------------------------ DK
    def dk(self, theta, guess=None, method: str = "quasi_gough_newton", **options) -> DKResult:
        """Direct kinematics: the pose at crank angles ``theta``.

        Parameters
        ----------
        theta
            Crank angles (rad, relative to θ0).
        guess
            Starting pose; default the home pose.
        method
            One of :data:`DK_METHODS` (``quasi_gough_newton``, ``quasi_gough_ipopt``,
            ``theta_space``, ``scipy_least_squares``).
        """
        if method not in DK_METHODS:
            raise InputError(
                f"unknown DK method {method!r}; expected one of {', '.join(sorted(DK_METHODS))}"
            )
        th = _vec(theta, what="theta")
        g = self.home.pose if guess is None else _vec(guess, what="guess")
        return DK_METHODS[method](self, th, g, **options)


def load_robot(path: str | Path) -> Robot:
    """Read a robot file (or the robot of a problem file) and build the :class:`Robot`."""
    cfg = load_file(path)
    if not isinstance(cfg, RobotConfig):
        cfg = cfg.robot
    return Robot.from_config(cfg)


def robot_from_dict(data: dict, proper_range: bool = False) -> Robot:
    """Build a robot from a mapping with the robot-file schema (e.g. the ``problem.robot`` of
    a result file). Its ``proper_range`` is left out unless asked for: a dumped path is
    relative to a robot file that is not known here, and rebuilding the robot a result was
    computed for needs its kinematics, not the range it was operated in."""
    if not proper_range:
        data = {k: v for k, v in data.items() if k != "proper_range"}
    return Robot.from_config(load_robot_config(data))

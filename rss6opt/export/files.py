"""``export``: write a robot's MJCF or URDF (and joint states) to a directory, atomically."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..results import make_output_dir
from .mjcf import SimOptions, mjcf_text
from .model import ModelOptions
from .urdf import joint_states_text, urdf_text

if TYPE_CHECKING:  # pragma: no cover
    from ..passive import PassiveJoints
    from ..robot import Robot

__all__ = ["FORMATS", "ExportResult", "export", "usable_dir", "configuration"]

FORMATS = ("mjcf", "urdf")


@dataclass
class ExportResult:
    """Files written by :func:`export` and the configuration of the joint states."""

    directory: Path
    format: str
    files: list[Path] = field(default_factory=list)
    passive: PassiveJoints | None = None


def usable_dir(out_dir: str | Path, what: str = "-o") -> Path:
    """``out_dir``, created if missing; :class:`InputError` if it is a file or not creatable."""
    return make_output_dir(out_dir, what)


def configuration(robot: Robot, pose=None, theta=None, where: str = "") -> PassiveJoints:
    """The passive joints at the pose and/or crank angles given (home when neither is).

    A pose alone gets θ from the IK on the working mode; θ alone gets the pose from the DK
    on the home branch (continuation from home, ``method="theta_space"``). θ must lie within
    the motor limits (``robot.theta_limits``) because the exported joints' ranges are those.

    Raises
    ------
    InputError
        Unreachable pose, θ without a DK on the home branch, θ outside the motor limits, or a
        pose and θ that do not close the chains. ``where`` prefixes the message (file name).
    """
    prefix = f"{where}: " if where else ""
    try:
        if pose is None and theta is None:
            return robot.passive_joints(robot.home.pose, np.zeros(6))
        if theta is not None:
            th = np.asarray(theta, dtype=float).reshape(-1)
            if th.size != 6 or not np.all(np.isfinite(th)):
                raise InputError(f"--theta: expected 6 finite crank angles (rad), got {theta}")
            inside = robot.within_theta_limits(th)
            if not inside.all():
                out = [i + 1 for i in range(6) if not inside[i]]
                raise InputError(
                    f"--theta: chain(s) {', '.join(map(str, out))} outside the motor limits "
                    f"{robot.theta_limits[~inside].tolist()} (rad, relative to theta0)")
        if pose is None:
            res = robot.dk(th, method="theta_space")
            if not res.success:
                raise InputError(f"--theta: no pose on the home branch at theta {th.tolist()} "
                                 f"({res.reason}); give crank angles the DK reaches from home")
            pose = res.pose
        p = np.asarray(pose, dtype=float).reshape(-1)
        if p.size != 6 or not np.all(np.isfinite(p)):
            raise InputError(f"--pose: expected 6 finite numbers [x, y, z (mm), roll, pitch, "
                             f"yaw (rad)], got {pose}")
        try:
            return robot.passive_joints(p, None if theta is None else th)
        except InputError as exc:
            raise InputError(("--pose: " if theta is None else "") + str(exc)) from None
    except InputError as exc:
        raise InputError(prefix + str(exc)) from None


def export(robot: Robot, out_dir: str | Path, fmt: str, pose=None, theta=None,
           options: ModelOptions | None = None, sim: SimOptions | None = None,
           source: str = "ROBOT") -> ExportResult:
    """Write ``robot`` as ``fmt`` (``"mjcf"`` or ``"urdf"``) into ``out_dir``.

    * ``mjcf``: ``<name>.xml`` with the keyframe ``home`` and, when a pose or θ is given, the
      keyframe ``given`` at that configuration;
    * ``urdf``: ``<name>.urdf`` and ``joint_states.yaml`` at the pose or θ given (home by
      default).

    Every file is written atomically. Bad input (format, directory, configuration) raises
    :class:`InputError` before anything is written.
    """
    from ..results import write_text_atomic

    if fmt not in FORMATS:
        raise InputError(f"{source}: --format: expected one of {', '.join(FORMATS)}, got {fmt!r}")
    given = pose is not None or theta is not None
    pj = configuration(robot, pose, theta, where=source)
    out_dir = usable_dir(out_dir)
    label = ("home (theta = 0)" if not given else
             "pose " + " ".join(f"{x:.9g}" for x in pj.pose) + " (mm, rad), theta "
             + " ".join(f"{x:.9g}" for x in pj.theta) + " (rad)")
    result = ExportResult(directory=out_dir, format=fmt, passive=pj)
    if fmt == "mjcf":
        text, _ = mjcf_text(robot, options, sim, extra=(label, pj) if given else None,
                            source=source)
        result.files.append(write_text_atomic(out_dir / f"{robot.name}.xml", text))
    else:
        text, model = urdf_text(robot, options, source=source)
        name = f"{robot.name}.urdf"
        states = joint_states_text(robot, model, pj, name, label)
        result.files.append(write_text_atomic(out_dir / name, text))
        result.files.append(write_text_atomic(out_dir / "joint_states.yaml", states))
    return result


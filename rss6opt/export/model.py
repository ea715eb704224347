"""The numbers both exported models share: frames at home, shapes, masses, joint values.

rss6opt works in mm and rad; MuJoCo and URDF in metres (and kg, s). Everything here that goes
into a file is already in metres (``*_m``). The exported joints are zero at the home pose
(θ = 0): a viewer that loads a model with every joint at zero shows the assembled robot.

Joint values (rad, wrapped to (−π, π]):

* crank ``i``: ``θ_i`` (relative to θ0, like everywhere in rss6opt), about the crank frame's z
  axis ``w_i``;
* base-side spherical joint of chain ``i``: the rod frame relative to the crank frame is
  ``Rx(α_i) Ry(β_i)`` (:mod:`rss6opt.passive`). URDF: two revolute joints, about x by
  ``α_i − α_i,home`` then about y by ``β_i − β_i,home`` (their origins hold the home angles).
  MuJoCo: one ball joint with quaternion ``q(home)* ⊗ q(Rx(α_i) Ry(β_i))``;
* platform-side spherical joint of chain 1 (the only one in the tree): the platform frame
  relative to rod 1's frame is ``Q_1 = Rx(a) Ry(b) Rz(c)``. URDF: three revolute joints about x,
  y, z by ``a − a_home``, ``b − b_home``, ``c − c_home``. MuJoCo: a ball joint with quaternion
  ``q(Q_1,home)* ⊗ q(Q_1)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..config.robot import rpy_matrix
from ..errors import InputError
from ..passive import PassiveJoints, quat_mul

if TYPE_CHECKING:  # pragma: no cover
    from ..robot import Robot

MM = 1e-3  # metres per millimetre

__all__ = ["MM", "ModelOptions", "ChainModel", "RobotModel", "robot_model", "wrap",
           "rpy_from_matrix", "quat_conj"]


def wrap(a):
    """Angles wrapped to (−π, π]; angles already there are returned unchanged (bit for bit)."""
    a = np.asarray(a, dtype=float)
    return np.where((a > -np.pi) & (a <= np.pi), a, -np.mod(-a + np.pi, 2 * np.pi) + np.pi)


def quat_conj(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_relative(q_ref, q) -> np.ndarray:
    """``q_ref* ⊗ q``, sign chosen with ``w ≥ 0`` (the rotation from ``q_ref`` to ``q``)."""
    out = quat_mul(quat_conj(q_ref), np.asarray(q, dtype=float))
    out = out / np.linalg.norm(out)
    return -out if out[0] < 0 else out


def rpy_from_matrix(R) -> tuple[float, float, float]:
    """``(roll, pitch, yaw)`` with ``R = Rz(yaw) Ry(pitch) Rx(roll)``, exact to rounding.

    Pitch and yaw from the first column ``(cos p cos y, cos p sin y, −sin p)``, then roll from
    what is left, ``Ry(pitch)ᵀ Rz(yaw)ᵀ R = Rx(roll)``. Near gimbal lock (``|pitch| → π/2``) yaw
    is ill-determined, but roll then absorbs its error, so the product is still ``R`` to
    rounding (at the lock itself yaw = atan2(0, 0) = 0).
    """
    R = np.asarray(R, dtype=float)
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    yaw = math.atan2(R[1, 0], R[0, 0])
    rest = rpy_matrix(0.0, pitch, yaw).T @ R
    roll = math.atan2(rest[2, 1], rest[1, 1])
    return roll, pitch, yaw


@dataclass(frozen=True)
class ModelOptions:
    """Shapes and material of the exported models (lengths in mm, as the robot file).

    Defaults scale with the robot: crank radius 7 % of the mean crank length, rod radius 2 % of
    the mean rod length, platform edge radius 4 % of the mean platform-joint radius ``L_c``;
    density 2700 kg/m³ (aluminium). Every link is a solid capsule of that density.
    """

    crank_radius: float | None = None
    rod_radius: float | None = None
    platform_radius: float | None = None
    density: float = 2700.0

    @classmethod
    def of_robot(cls, robot: Robot) -> ModelOptions:
        """The options of the robot file's ``model:`` section (lengths already in mm), the
        defaults for what it leaves out."""
        cfg = getattr(getattr(robot, "config", None), "model", None)
        if cfg is None:
            return cls()
        return cls(crank_radius=cfg.crank_radius, rod_radius=cfg.rod_radius,
                   platform_radius=cfg.platform_radius,
                   density=cfg.density if cfg.density is not None else cls.density)

    def resolved(self, robot: Robot) -> ModelOptions:
        g = robot.geometry
        out = ModelOptions(
            crank_radius=self.crank_radius or 0.07 * float(np.mean(g.crank_lengths)),
            rod_radius=self.rod_radius or 0.02 * float(np.mean(g.rod_lengths)),
            platform_radius=self.platform_radius or 0.04 * g.characteristic_length,
            density=self.density)
        for name in ("crank_radius", "rod_radius", "platform_radius", "density"):
            v = getattr(out, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"{name}: expected a positive number, got {v}")
        return out


@dataclass
class ChainModel:
    """One chain's numbers in metres (frames at home)."""

    index: int
    base_m: np.ndarray           # B_i
    crank_quat: np.ndarray       # world ← crank frame at θ = 0, [w, x, y, z]
    crank_rpy: tuple             # the same as URDF rpy
    crank_length_m: float
    rod_length_m: float
    rod_quat_home: np.ndarray    # crank ← rod frame at home: q(Rx(α0) Ry(β0))
    rod_angles_home: np.ndarray  # (α0, β0)
    platform_joint_m: np.ndarray  # a_i (platform frame)
    theta_limits: tuple[float, float]
    velocity_limit: float | None


@dataclass
class RobotModel:
    """What the templates need, in metres, plus the home passive joints (rss6opt units)."""

    name: str
    chains: list[ChainModel]
    options: ModelOptions
    home: PassiveJoints
    # rod 1 ← platform frame at home: rotation, quaternion, x-y-z angles, position of O'.
    platform_quat_home: np.ndarray
    platform_xyz_home: np.ndarray
    platform_pos_in_rod1_m: np.ndarray
    base_outline_m: list = field(default_factory=list)   # base joints, for the base drawing
    masses: dict = field(default_factory=dict)

    def capsule_mass(self, radius_m: float, length_m: float) -> float:
        r, L = radius_m, length_m
        return self.options.density * math.pi * r * r * (L + 4.0 * r / 3.0)


def _velocity_limits(robot: Robot) -> list[float | None]:
    """The file's motor speed limits (rad/s); ``None`` where it gives none (``inf``)."""
    return [float(v) if np.isfinite(v) else None for v in robot.velocity_limits]


def robot_model(robot: Robot, options: ModelOptions | None = None) -> RobotModel:
    """The shared numbers of the MJCF and URDF export of ``robot``."""
    from ..passive import quaternion_from_matrix

    opts = (options or ModelOptions.of_robot(robot)).resolved(robot)
    g = robot.geometry
    home = robot.passive_joints(robot.home.pose, np.zeros(6))
    lim, vel = robot.theta_limits, _velocity_limits(robot)
    chains = []
    for i in range(6):
        RC = home.crank_frames[i][:3, :3]
        chains.append(ChainModel(
            index=i + 1, base_m=g.base_joints[i] * MM,
            crank_quat=quaternion_from_matrix(RC), crank_rpy=rpy_from_matrix(RC),
            crank_length_m=float(g.crank_lengths[i]) * MM,
            rod_length_m=float(g.rod_lengths[i]) * MM,
            rod_quat_home=home.rod_joint_quaternions[i].copy(),
            rod_angles_home=home.rod_angles[i].copy(),
            platform_joint_m=g.platform_joints[i] * MM,
            theta_limits=(float(lim[i, 0]), float(lim[i, 1])), velocity_limit=vel[i]))
    Q0 = home.platform_joint_rotations[0]
    L1 = chains[0].rod_length_m
    return RobotModel(
        name=robot.name, chains=chains, options=opts, home=home,
        platform_quat_home=home.platform_joint_quaternions[0].copy(),
        platform_xyz_home=home.platform_joint_xyz[0].copy(),
        platform_pos_in_rod1_m=np.array([0.0, 0.0, L1]) - Q0 @ chains[0].platform_joint_m,
        base_outline_m=[c.base_m for c in chains])


# ----------------------------------------------------------------------------- joint values
def mjcf_joint_values(model: RobotModel, pj: PassiveJoints) -> dict[str, np.ndarray]:
    """MuJoCo joint values by joint name: ``crank<i>`` (θ_i), ``rod<i>`` and ``platform``
    (ball quaternions ``[w, x, y, z]`` relative to home)."""
    out: dict[str, np.ndarray] = {}
    for c in model.chains:
        i = c.index - 1
        out[f"crank{c.index}"] = np.array([wrap(pj.theta[i])])
        out[f"rod{c.index}"] = quat_relative(c.rod_quat_home, pj.rod_joint_quaternions[i])
    out["platform"] = quat_relative(model.platform_quat_home, pj.platform_joint_quaternions[0])
    return out


def urdf_joint_values(model: RobotModel, pj: PassiveJoints) -> dict[str, float]:
    """URDF joint values by joint name (rad): ``crank<i>``, ``rod<i>_x``, ``rod<i>_y``,
    ``platform_x``, ``platform_y``, ``platform_z`` (passive ones relative to home)."""
    out: dict[str, float] = {}
    for c in model.chains:
        i = c.index - 1
        out[f"crank{c.index}"] = float(wrap(pj.theta[i]))
        da, db = wrap(pj.rod_angles[i] - c.rod_angles_home)
        out[f"rod{c.index}_x"], out[f"rod{c.index}_y"] = float(da), float(db)
    dx, dy, dz = wrap(pj.platform_joint_xyz[0] - model.platform_xyz_home)
    out["platform_x"], out["platform_y"], out["platform_z"] = float(dx), float(dy), float(dz)
    return out

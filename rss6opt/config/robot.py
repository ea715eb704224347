"""Schema of a robot file: six R-S-S chains, units, motor frames and limits, a home-pose guess.

Frames and symbols follow SPEC.md: base joint ``B_i``, rotary axis ``w_i`` and zero direction
``z_i`` in the world frame, platform joint ``A'_i`` in the platform frame, crank length
``l_TB,i``, rod length ``l_AT,i``, initial angle ``θ0,i``. A chain gives ``B_i``, ``w_i`` (and
optionally ``z_i``) either one by one or at once by its ``motor_frame``, the pose of the motor
in the world (motor → world: ``x_world = R x_motor + origin``), as CAD and URDF give it.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import numpy as np
from pydantic import (
    BeforeValidator,
    Field,
    PrivateAttr,
    ValidationInfo,
    WithJsonSchema,
    field_validator,
    model_serializer,
    model_validator,
)
from pydantic_core import PydanticCustomError

from .base import (
    ANGLE_UNITS,
    Angle,
    AngularSpeed,
    Direction3,
    Point3,
    Pose,
    PositiveLength,
    StrictModel,
    ThetaRange,
    UnitsScope,
    parse_vector,
    units_of,
    warn,
)

CHAIN_FIELDS = ("base_joint", "axis", "zero_direction", "crank_length", "rod_length",
                "platform_joint", "theta0", "theta_limits", "velocity_limit")
# What a motor frame sets: a chain with motor_frame takes none of these from all_chains.
FRAME_FIELDS = ("base_joint", "axis", "zero_direction")
N_CHAINS = 6
# Joints closer than this (mm) count as shared: Hunt's robot shares platform joints.
COINCIDENT_TOL_MM = 1e-6
# The default zero direction (world x projected, SPEC.md) is ill-conditioned within this angle
# of an axis along ±x, and a given zero direction within it of the axis.
ILL_CONDITIONED_DEG = 1.0
# Motor-frame rotations: max |RᵀR − I| accepted silently (CAD exports print ~6-7 digits), and
# the most accepted at all (with a warning); the frame is then taken by Gram-Schmidt (z
# normalised, x made perpendicular to it), as SPEC.md's zero-direction rule does anyway.
ORTHONORMAL_SILENT = 1e-6
ORTHONORMAL_MAX = 1e-3


def _at(field: str, message: str) -> PydanticCustomError:
    """An error of a model validator reported at ``field`` (see ``config._messages``)."""
    kind = "missing" if message == "missing" else "value_error"
    return PydanticCustomError(kind, message, {"at_field": field})


def _branch_sign(value: Any) -> int:
    if value in ("+", "+1", 1, 1.0) and not isinstance(value, bool):
        return 1
    if value in ("-", "-1", -1, -1.0) and not isinstance(value, bool):
        return -1
    raise ValueError(f"expected +1 or -1 (or '+'/'-'), got {value!r}")


BranchSign = Annotated[
    int, BeforeValidator(_branch_sign),
    WithJsonSchema({"anyOf": [{"enum": [1, -1]}, {"enum": ["+", "-"]}]}),
]


def _check_nonzero(vector, what: str = "the rotary axis"):
    if vector is not None and math.sqrt(sum(a * a for a in vector)) < 1e-12:
        raise ValueError(f"{what} must be a nonzero vector, got [0, 0, 0]")
    return vector


# ---------------------------------------------------------------------------- motor frames
def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` (the pose convention, and URDF's ``rpy``)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def _matrix(value: Any, n: int) -> list[list[float]]:
    if (not isinstance(value, (list, tuple)) or len(value) != n
            or not all(isinstance(r, (list, tuple)) and len(r) == n for r in value)):
        raise ValueError(f"expected a {n}x{n} matrix (a list of {n} rows of {n} numbers), "
                         f"got {value!r}")
    out = []
    for row in value:
        for x in row:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise ValueError(f"expected finite numbers in the matrix, got {x!r}")
        out.append([float(x) for x in row])
    return out


class MotorFrame(StrictModel):
    """Pose of a motor in the world frame, **motor → world**: ``x_world = R x_motor + origin``.

    The motor turns about its z axis; its x axis is the crank direction at φ = 0. So
    ``B_i = origin``, ``w_i = R[:, 2]``, zero direction ``z_i = R[:, 0]`` (SPEC.md). In a file,
    one of: a 4x4 homogeneous transform ``[[R, t], [0, 0, 0, 1]]`` (``t`` in the file's length
    unit); ``{origin: [x, y, z], rotation: 3x3}``; ``{origin: [x, y, z], rpy: [r, p, y]}``
    with ``R = Rz(y) Ry(p) Rx(r)`` (URDF's ``<origin xyz rpy>``). A world → motor transform
    (e.g. a "T_motor_world") must be inverted first.
    """

    origin: Point3 = Field(description="motor origin in the world (B_i)")
    rotation: tuple[Direction3, Direction3, Direction3] = Field(
        description="rows of R; its columns are the motor x, y, z axes in the world")

    @model_validator(mode="before")
    @classmethod
    def _forms(cls, value: Any, info: ValidationInfo) -> Any:
        if isinstance(value, (list, tuple)):
            m = _matrix(value, 4)
            if max(abs(a - b) for a, b in zip(m[3], (0.0, 0.0, 0.0, 1.0), strict=True)) > 1e-9:
                raise ValueError(f"a homogeneous transform ends with the row [0, 0, 0, 1], got "
                                 f"{m[3]}")
            return {"origin": [m[0][3], m[1][3], m[2][3]], "rotation": [r[:3] for r in m[:3]]}
        if isinstance(value, dict):
            if "rpy" in value:
                if "rotation" in value:
                    raise ValueError("give one of 'rotation' (3x3) and 'rpy', not both")
                rpy = parse_vector(value["rpy"], 3, ANGLE_UNITS, units_of(info).angle, "angle",
                                   "[roll, pitch, yaw]")
                rest = {k: v for k, v in value.items() if k != "rpy"}
                return {**rest, "rotation": rpy_matrix(*rpy).tolist()}
            if "rotation" in value:
                return {**value, "rotation": _matrix(value["rotation"], 3)}
            return value
        raise ValueError("expected a 4x4 transform, {origin, rotation} or {origin, rpy}, got "
                         f"{value!r}")

    @model_validator(mode="after")
    def _rotation(self):
        R = self.matrix
        det = float(np.linalg.det(R))
        if det <= 0:
            raise ValueError(f"rotation: expected a right-handed frame (det R = +1), got det R "
                             f"= {det:.6g}")
        if self.orthonormality_error > ORTHONORMAL_MAX:
            raise ValueError(
                f"rotation: not a rotation matrix: max |R^T R - I| = "
                f"{self.orthonormality_error:.3g} (accepted up to {ORTHONORMAL_MAX:g})")
        return self

    @property
    def matrix(self) -> np.ndarray:
        """``R`` (3×3), motor → world."""
        return np.array(self.rotation, dtype=float)

    @property
    def orthonormality_error(self) -> float:
        """``max |RᵀR − I|``."""
        R = self.matrix
        return float(np.max(np.abs(R.T @ R - np.eye(3))))


_FRAME_SCHEMA = {
    "description": "pose of the motor, motor -> world (x_world = R x_motor + origin): "
    "B_i = origin, w_i = motor z axis, zero direction = motor x axis",
    "anyOf": [
        {"type": "array", "minItems": 4, "maxItems": 4,
         "items": {"type": "array", "items": {"type": "number"}, "minItems": 4, "maxItems": 4},
         "description": "4x4 homogeneous transform [[R, t], [0, 0, 0, 1]], t in the file's "
         "length unit"},
        {"type": "object", "required": ["origin", "rotation"], "additionalProperties": False,
         "properties": {"origin": {"description": "[x, y, z]"},
                        "rotation": {"type": "array", "minItems": 3, "maxItems": 3,
                                     "description": "3x3, columns = motor axes in the world"}}},
        {"type": "object", "required": ["origin", "rpy"], "additionalProperties": False,
         "properties": {"origin": {"description": "[x, y, z]"},
                        "rpy": {"description": "[roll, pitch, yaw], R = Rz Ry Rx (URDF)"}}},
    ],
}
MotorFrameField = Annotated[MotorFrame, WithJsonSchema(_FRAME_SCHEMA)]


# ---------------------------------------------------------------------------- chains
# Chain fields added after the first result files: left out of dumps when not given, so that
# the dump of an older robot file (which keys stored sweep points) does not change.
_LATER_FIELDS = ("zero_direction", "theta_limits", "velocity_limit")


class _CompactDump(StrictModel):
    @model_serializer(mode="wrap")
    def _compact(self, handler):
        out = handler(self)
        for key in _LATER_FIELDS:
            if key in out and out[key] is None:
                del out[key]
        return out


class ChainDefaults(_CompactDump):
    """Values shared by all chains; a chain's own value overrides them."""

    base_joint: Point3 | None = None
    axis: Direction3 | None = None
    zero_direction: Direction3 | None = None
    crank_length: PositiveLength | None = None
    rod_length: PositiveLength | None = None
    platform_joint: Point3 | None = None
    theta0: Angle | None = None
    theta_limits: ThetaRange | None = None
    velocity_limit: AngularSpeed | None = None

    _nonzero_axis = field_validator("axis")(_check_nonzero)
    _nonzero_zero = field_validator("zero_direction")(
        lambda v: _check_nonzero(v, "the zero direction"))


class ChainConfig(_CompactDump):
    """One R-S-S chain (SPEC.md, "One chain")."""

    motor_frame: MotorFrameField | None = Field(
        default=None, exclude=True,
        description="the motor's pose (motor -> world); sets base_joint, axis and "
        "zero_direction at once, so give none of them with it")
    base_joint: Point3 | None = Field(
        default=None, description="B_i, world frame (required unless motor_frame is given)")
    axis: Direction3 | None = Field(
        default=None, description="rotary axis w_i, world frame (normalised on load; "
        "required unless motor_frame is given)")
    zero_direction: Direction3 | None = Field(
        default=None,
        description="z_i, world frame: the crank direction at phi = 0 (theta = -theta0), any "
        "vector not parallel to the axis; projected onto the plane perpendicular to it. "
        "Default: world x projected (y when the axis is along x), ill-conditioned near +-x")
    crank_length: PositiveLength = Field(description="l_TB,i")
    rod_length: PositiveLength = Field(description="l_AT,i")
    platform_joint: Point3 = Field(description="A'_i, platform frame")
    theta0: Angle = Field(description="initial angle theta0,i, measured from the zero "
                                      "direction u_i about w_i")
    theta_limits: ThetaRange | None = Field(
        default=None,
        description="motor limits [min, max] relative to theta0, like theta (-pi <= min < max "
        "<= pi); default [-pi, pi], unlimited")
    velocity_limit: AngularSpeed | None = Field(
        default=None, description="largest motor speed (angle unit per second; default none)")

    _nonzero_axis = field_validator("axis")(_check_nonzero)
    _nonzero_zero = field_validator("zero_direction")(
        lambda v: _check_nonzero(v, "the zero direction"))

    @model_validator(mode="before")
    @classmethod
    def _frame_or_joints(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        if data.get("motor_frame") is not None:
            for key in FRAME_FIELDS:
                if data.get(key) is not None:
                    raise _at(key, "give either motor_frame or base_joint/axis/zero_direction, "
                                   "not both (the motor frame sets B_i, w_i and the zero "
                                   "direction)")
        else:
            for key in ("base_joint", "axis"):
                if data.get(key) is None:
                    raise _at(key, "missing")
        return data

    @model_validator(mode="after")
    def _from_frame(self):
        if self.motor_frame is not None:
            R = self.motor_frame.matrix
            self.base_joint = self.motor_frame.origin
            self.axis = tuple(float(x) for x in R[:, 2])
            self.zero_direction = tuple(float(x) for x in R[:, 0])
        if self.zero_direction is not None:
            w = np.asarray(self.axis, float) / np.linalg.norm(self.axis)
            z = np.asarray(self.zero_direction, float)
            if np.linalg.norm(z - z.dot(w) * w) < 1e-9 * np.linalg.norm(z):
                raise _at("zero_direction", f"the zero direction {z.tolist()} is parallel to "
                          f"the axis {list(self.axis)}; expected a vector across it")
        return self


class GeometryConfig(StrictModel):
    """The six chains, with per-chain values optionally given once in ``all_chains``."""

    all_chains: ChainDefaults = Field(default_factory=ChainDefaults)
    chains: list[ChainConfig] = Field(min_length=N_CHAINS, max_length=N_CHAINS)

    @model_validator(mode="before")
    @classmethod
    def _merge_defaults(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        defaults = data.get("all_chains") or {}
        chains = data.get("chains")
        if isinstance(defaults, dict) and isinstance(chains, list):
            given = {k: v for k, v in defaults.items() if v is not None and k in CHAIN_FIELDS}
            framed = {k: v for k, v in given.items() if k not in FRAME_FIELDS}
            data = dict(data)
            data["chains"] = [
                ({**(framed if c.get("motor_frame") is not None else given), **c}
                 if isinstance(c, dict) else c)
                for c in chains
            ]
        return data

    @model_validator(mode="after")
    def _normalise_and_report(self):
        for i, chain in enumerate(self.chains):
            where = f"geometry.chains[{i}]"
            norm = math.sqrt(sum(a * a for a in chain.axis))
            frame = chain.motor_frame
            if frame is not None and frame.orthonormality_error > ORTHONORMAL_SILENT:
                warn(f"{where}.motor_frame",
                     f"rotation is orthonormal only to {frame.orthonormality_error:.2g} (max "
                     f"|R^T R - I|); taken as z normalised and x made perpendicular to it")
            if abs(norm - 1.0) > 1e-9:
                if frame is None:
                    warn(f"{where}.axis", f"axis {list(chain.axis)} has length {norm:.6g}; "
                         "normalised to unit length")
                chain.axis = tuple(a / norm for a in chain.axis)
            self._report_zero_direction(i, chain)
            if chain.theta_limits is not None and not (
                    chain.theta_limits[0] <= 0.0 <= chain.theta_limits[1]):
                lo, hi = chain.theta_limits
                warn(f"{where}.theta_limits",
                     f"[{lo:.6g}, {hi:.6g}] rad excludes theta = 0, so the home pose is outside "
                     "the motor limits (a range problem needs min <= 0 <= max, SPEC.md)")
        for field, label in (("base_joint", "base joint"), ("platform_joint", "platform joint")):
            for group in _coincident_groups([getattr(c, field) for c in self.chains]):
                names = " and ".join(f"{j + 1}" for j in group)
                where = list(getattr(self.chains[group[0]], field))
                warn(
                    f"geometry.chains[{group[0]}].{field}",
                    f"chains {names} share a {label} at {where}"
                    " (legal, e.g. Hunt-type robots; check the file if unintended)",
                )
        return self

    @staticmethod
    def _report_zero_direction(i: int, chain: ChainConfig) -> None:
        w = np.asarray(chain.axis, float)
        limit = math.radians(ILL_CONDITIONED_DEG)
        if chain.zero_direction is None:
            off_x = math.acos(min(1.0, abs(w[0])))
            if off_x < limit:
                warn(f"geometry.chains[{i}].axis",
                     f"axis {list(chain.axis)} is {math.degrees(off_x):.3g} deg from +-x, where "
                     "the default zero direction (world x projected onto the crank plane) is "
                     "set by rounding noise; give zero_direction (or motor_frame) so that "
                     "theta0 has a defined meaning")
            return
        z = np.asarray(chain.zero_direction, float)
        across = math.acos(min(1.0, abs(z.dot(w)) / np.linalg.norm(z)))
        if across < limit:
            warn(f"geometry.chains[{i}].zero_direction",
                 f"{list(chain.zero_direction)} is {math.degrees(across):.3g} deg from the axis; "
                 "its projection (the crank's zero) is ill-conditioned")


def _coincident_groups(points) -> list[list[int]]:
    groups: list[list[int]] = []
    seen: set[int] = set()
    for i, p in enumerate(points):
        if i in seen:
            continue
        group = [i] + [
            j for j in range(i + 1, len(points))
            if math.dist(p, points[j]) < COINCIDENT_TOL_MM
        ]
        if len(group) > 1:
            seen.update(group)
            groups.append(group)
    return groups


class ModelConfig(StrictModel):
    """Shapes and material of the exported MJCF/URDF models (``rss6opt export``): they change
    nothing in the kinematics and are not part of the robot's parameter hash."""

    crank_radius: PositiveLength | None = Field(
        default=None, description="crank capsule radius (file's length unit); default 7 % of "
        "the mean crank length")
    rod_radius: PositiveLength | None = Field(
        default=None, description="rod capsule radius; default 2 % of the mean rod length")
    platform_radius: PositiveLength | None = Field(
        default=None, description="radius of the platform's edge capsules; default 4 % of the "
        "mean platform-joint radius")
    density: float | None = Field(
        default=None, gt=0, allow_inf_nan=False,
        description="density of every link (kg/m^3, whatever the file's units); default 2700")


class RobotConfig(UnitsScope):
    """A robot file. See ``problems/robots/paper.yaml`` and ``reachy_mini.yaml``."""

    name: str = Field(min_length=1, description="robot name, used in result and code file names")
    description: str | None = None
    geometry: GeometryConfig
    home_guess: Pose | None = Field(
        default=None,
        description="guess of the home pose (theta = 0) [x, y, z, roll, pitch, yaw] in the "
        "file's units; the home pose is found from it by direct kinematics",
    )
    working_mode: list[BranchSign] | None = Field(
        default=None, min_length=N_CHAINS, max_length=N_CHAINS,
        description="sign(J1) pattern (IK branch per chain); default: the pattern at home",
    )
    proper_range: str | dict[str, Any] | None = Field(
        default=None, description="optional proper motion range the robot is operated in: a "
        "max_range result.json (path relative to this file; it must be verified and computed "
        "for this robot) or {theta_min, theta_max, margins: {j1, det_j2}} in rad relative to "
        "theta0; check, check_theta, the tracker's limits and codegen use it")
    model: ModelConfig | None = Field(
        default=None, description="optional shapes and density of the exported simulator "
        "models (rss6opt export)")
    # The robot file it was read from (set by the loader, not by the file; None inline).
    _source: str | None = PrivateAttr(default=None)

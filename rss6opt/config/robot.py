"""Schema of a robot file: six R-S-S chains, units, an optional home-pose guess.

Frames and symbols follow SPEC.md: base joint ``B_i`` and rotary axis ``w_i`` in the world frame,
platform joint ``A'_i`` in the platform frame, crank length ``l_TB,i``, rod length ``l_AT,i``,
initial angle ``θ0,i``.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, WithJsonSchema, field_validator, model_validator

from .base import Angle, Pose, PositiveLength, StrictModel, Vector3, warn

CHAIN_FIELDS = ("base_joint", "axis", "crank_length", "rod_length", "platform_joint", "theta0")
N_CHAINS = 6
# Joints closer than this (mm) count as shared: Hunt's robot shares platform joints.
COINCIDENT_TOL_MM = 1e-6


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


def _check_nonzero_axis(axis):
    if axis is not None and math.sqrt(sum(a * a for a in axis)) < 1e-12:
        raise ValueError("the rotary axis must be a nonzero vector, got [0, 0, 0]")
    return axis


class Units(StrictModel):
    """Units of plain numbers in the file. Only mm and rad: use ``{deg: x}`` etc. for others."""

    length: Literal["mm"] = "mm"
    angle: Literal["rad"] = "rad"


class ChainDefaults(StrictModel):
    """Values shared by all chains; a chain's own value overrides them."""

    base_joint: Vector3 | None = None
    axis: Vector3 | None = None
    crank_length: PositiveLength | None = None
    rod_length: PositiveLength | None = None
    platform_joint: Vector3 | None = None
    theta0: Angle | None = None

    _nonzero_axis = field_validator("axis")(_check_nonzero_axis)


class ChainConfig(StrictModel):
    """One R-S-S chain (SPEC.md, "One chain")."""

    base_joint: Vector3 = Field(description="B_i, world frame (mm)")
    axis: Vector3 = Field(description="rotary axis w_i, world frame (normalised on load)")
    crank_length: PositiveLength = Field(description="l_TB,i (mm)")
    rod_length: PositiveLength = Field(description="l_AT,i (mm)")
    platform_joint: Vector3 = Field(description="A'_i, platform frame (mm)")
    theta0: Angle = Field(description="initial angle θ0,i (rad), measured from u_i about w_i")

    _nonzero_axis = field_validator("axis")(_check_nonzero_axis)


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
            data = dict(data)
            data["chains"] = [
                {**given, **c} if isinstance(c, dict) else c for c in chains
            ]
        return data

    @model_validator(mode="after")
    def _normalise_and_report(self):
        for i, chain in enumerate(self.chains):
            norm = math.sqrt(sum(a * a for a in chain.axis))
            if abs(norm - 1.0) > 1e-9:
                warn(
                    f"geometry.chains[{i}].axis",
                    f"axis {list(chain.axis)} has length {norm:.6g}; normalised to unit length",
                )
                chain.axis = tuple(a / norm for a in chain.axis)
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


class RobotConfig(StrictModel):
    """A robot file. See ``problems/robots/paper.yaml`` for a commented example."""

    name: str = Field(min_length=1, description="robot name, used in result and code file names")
    description: str | None = None
    units: Units = Field(default_factory=Units)
    geometry: GeometryConfig
    home_guess: Pose | None = Field(
        default=None,
        description="guess of the home pose (θ = 0) [x, y, z, roll, pitch, yaw] (mm, rad); "
        "the home pose is found from it by direct kinematics",
    )
    working_mode: list[BranchSign] | None = Field(
        default=None, min_length=N_CHAINS, max_length=N_CHAINS,
        description="sign(J1) pattern (IK branch per chain); default: the pattern at home",
    )

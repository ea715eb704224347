"""Schema of ``kind: theta0`` problem files (paper Section 4.1, Eq. 15–16; SPEC.md).

Choose each chain's initial angle θ0,i in (−π, π] minimising
``|θ'max − θ'min| + λ |θ'max + θ'min − 2 θ0|`` over a pose set: the crank angles the chain needs
over the set, unwrapped around θ0. The pose set is either a workspace (any ``workspace`` spec:
its boundary at every sampled orientation, as the paper's search trajectories on the surface
of U_R) or explicit trajectories (straight segments in pose coordinates).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BeforeValidator, Field, ValidationInfo, field_validator

from .base import Angles6, Pose, StrictModel, angle_field
from .problem import ProblemBase, register_kind
from .workspace import WorkspaceSpec


class Segment(StrictModel):
    """``count`` poses from ``start`` to ``end`` (linear in x, y, z, roll, pitch, yaw)."""

    start: Pose
    end: Pose | None = Field(default=None, description="default: start (a single pose)")
    count: int = Field(default=2, ge=1, le=1_000_000)


class PoseSet(StrictModel):
    """Where the crank angles are collected: ``workspace`` or ``trajectories``."""

    workspace: WorkspaceSpec | None = None
    use: Literal["boundary", "boundary_and_inside"] = Field(
        default="boundary",
        description="workspace poses used: the refined boundary points at every sampled "
        "orientation (a crank angle has no interior extremum, so the extremes are there), or "
        "also every inside grid node",
    )
    # validate_default: the 'exactly one' check must also run when the key is absent
    trajectories: list[Segment] | None = Field(default=None, min_length=1, validate_default=True)

    @field_validator("workspace")
    @classmethod
    def _no_theta_limits(cls, v):
        if v is not None and v.constraints.theta_limits is not None:
            raise ValueError("constraints.theta_limits are relative to theta0, which this "
                             "problem chooses; remove them")
        if v is not None:  # nor are the motor limits applied (the result says if they fit)
            v.constraints.theta_limits = [(-math.pi, math.pi)] * 6
        return v

    @field_validator("trajectories")
    @classmethod
    def _exactly_one(cls, v, info: ValidationInfo):
        if "workspace" in info.data and (v is None) == (info.data["workspace"] is None):
            raise ValueError("give exactly one of 'workspace' and 'trajectories'")
        return v


def _grid_step(value, info: ValidationInfo) -> float:
    step = angle_field(value, info)
    if not 0 < step <= math.pi:
        raise ValueError(f"expected a step in (0, pi] rad, got {step:.6g}")
    return step


def _optional_grid_step(value, info: ValidationInfo) -> float | None:
    return None if value is None else _grid_step(value, info)


class Theta0Reference(StrictModel):
    """Published θ0 values to compare with (``reference_comparison`` in ``result.json``).

    Every result is compared with the θ0 of its robot file; a reference adds a second
    comparison, e.g. with a paper's answer, and optionally the answer of the same pose set on
    that reference's coarser grid (the paper's Δθ0 = π/3).
    """

    theta0: Angles6 = Field(description="the reference θ0 of each chain")
    source: str = Field(description="where the values come from, e.g. 'paper Section 4.1'")
    grid_step: Annotated[float | None, BeforeValidator(_optional_grid_step)] = Field(
        default=None, description="the reference's own grid step Δθ0 (e.g. {deg: 60}): the "
        "same pose set is solved on that grid too, to tell a grid effect from a disagreement")
    note: str | None = Field(default=None, description="caveats of the comparison")


@register_kind
class Theta0Problem(ProblemBase):
    """A ``kind: theta0`` file. See ``problems/theta0.yaml``."""

    kind: Literal["theta0"] = "theta0"
    pose_set: PoseSet
    weight: float = Field(default=0.5, alias="lambda", ge=0.0, le=100.0,
                          description="λ of Eq. 15-16, weight of the centring term")
    grid_step: Annotated[float, BeforeValidator(_grid_step)] = Field(
        default=math.radians(1.0),
        description="Δθ0 of the grid over (-pi, pi]; rounded to 2π/n")
    refine: bool = Field(default=True, description="refine the grid's best cell with IPOPT")
    branch_reading: Literal["working_mode", "nearest"] = Field(
        default="working_mode",
        description="IK branch at each pose: the robot's working mode (sign(J1) pattern), or "
        "whichever branch is nearest theta0 (SPEC.md: can jump to the other working mode)",
    )
    reference: Theta0Reference | None = Field(
        default=None, description="optional published θ0 to compare with (the robot file's "
        "θ0 is always compared)")

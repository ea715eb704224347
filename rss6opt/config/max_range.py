"""Schema of ``kind: max_range`` problem files: the maximal proper motion range (paper Eq. 17).

Maximise ``Σ λ_i (θmax,i − θmin,i)`` with ``lower_i ≤ θmin,i ≤ −min_side``, ``min_side ≤
θmax,i ≤ upper_i`` (rad, relative to θ0; ``lower``/``upper`` default to the robot's motor
limits) such that for every θ in the box the DK pose on the home branch exists, keeps
``sign(J1)`` equal to the home pattern and ``det J2`` on the home side, both with margins.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BeforeValidator,
    Field,
    ValidationInfo,
    WithJsonSchema,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from .base import Angle, Length, StrictModel, _angles6, angle_field, positive_entries
from .evaluation import EvaluationConfig
from .problem import ProblemBase, register_kind

FORMULATIONS = ("sampled_nlp", "reduced", "exchange", "bisection")
Formulation = Literal["sampled_nlp", "reduced", "exchange", "bisection"]


def _at(field: str, message: str) -> PydanticCustomError:
    """A model validator's error reported at ``field`` (see ``config._messages``)."""
    return PydanticCustomError("value_error", message, {"at_field": field})


def _one_or_six_angles(value: Any, info: ValidationInfo) -> tuple[float, ...] | None:
    """One angle for all six chains, or six (a list, or ``{deg: [six]}``), stored in rad."""
    if value is None:
        return None
    six = isinstance(value, (list, tuple)) or (
        isinstance(value, dict) and len(value) == 1
        and isinstance(next(iter(value.values())), (list, tuple)))
    if six:
        return _angles6(value, info)
    return (angle_field(value, info),) * 6


OneOrSixAngles = Annotated[
    tuple[float, ...] | None, BeforeValidator(_one_or_six_angles),
    WithJsonSchema({"description": "one angle for all chains or six (one per chain), in the "
                    "file's angle unit or {deg: x} / {deg: [six]}"}),
]


class Margins(StrictModel):
    """Required margins: ``b_i · s_i·sw_i ≥ j1`` and ``σ · det_j2_scaled ≥ det_j2``, each met
    to within ``tolerance``."""

    j1: float = Field(default=1e-3, ge=0.0, lt=1.0,
                      description="scaled J1 margin (s_i·sw_i is dimensionless, in [-1, 1])")
    det_j2: float = Field(default=1e-3, ge=0.0,
                          description="scaled det J2 margin (det J2 / L_c^3, dimensionless)")
    tolerance: float = Field(
        default=1e-6, ge=0.0, le=1e-2,
        description="the one margin tolerance (dimensionless): IPOPT's constraint-violation "
        "tolerance, the continuation's sign test (a sign change is a margin below -tolerance) "
        "and every check (exchange, verification, bisection: a margin is met at required - "
        "tolerance)")


class Reference(StrictModel):
    """A published range to compare with (shown in ``result.json`` and ``ranges.png``)."""

    theta_max: OneOrSixAngles = Field(description="the reference theta_max (one or six)")
    theta_min: OneOrSixAngles = Field(default=None,
                                      description="the reference theta_min; default -theta_max")
    source: str = Field(description="where the value comes from, e.g. 'paper Section 4.2'")
    note: str | None = Field(default=None, description="caveats of the comparison")

    @field_validator("theta_max")
    @classmethod
    def _given(cls, v):
        if v is None:
            raise ValueError("expected one angle or six")
        return v


class Sampling(StrictModel):
    """Samples of the box used as NLP constraints (``u ∈ [0, 1]⁶``)."""

    corners: bool = Field(default=True, description="the 64 corners of the box")
    faces: bool = Field(default=True, description="the 12 facet centres of the box")
    sobol: int = Field(default=256, ge=0, le=65536, description="scrambled Sobol points")
    seed: int = 0


class ExchangeSettings(StrictModel):
    """Worst-case search over the whole box and re-solve rounds."""

    max_rounds: int = Field(default=8, ge=1, le=100)
    starts: int = Field(default=6, ge=1, le=200,
                        description="multi-starts of each margin's inner NLP")
    scan: int = Field(default=1024, ge=0, le=65536,
                      description="Sobol points scanned to pick the starts")
    add_per_round: int = Field(default=32, ge=1, le=1000,
                               description="most worst points added per round")
    inner: Literal["sampled_nlp", "reduced"] = Field(
        default="reduced",
        description="the NLP solved in every round: reduced (bounds only, the DK of each "
        "sample an implicit function; 25-100x faster at 256-4096 samples) or sampled_nlp "
        "(full space)")


class ReducedSettings(StrictModel):
    """The ``reduced`` NLP: IPOPT over the bounds only, each sample's DK an implicit function."""

    working_set: bool = Field(
        default=True,
        description="IPOPT sees a working set of samples, all samples checked after each solve "
        "and the violators added (exact for the sample set); false: IPOPT sees all samples")
    first_set: int | None = Field(
        default=None, ge=1, le=65536,
        description="size of the first working set (default 128)")
    add_per_round: int = Field(default=64, ge=1, le=65536,
                               description="most violating samples added per round")
    max_step: float = Field(default=0.05, gt=0.0, le=0.5,
                            description="largest step of each sample's root tracking (rad)")
    hessian: Literal["limited-memory", "exact"] = Field(
        default="limited-memory",
        description="limited-memory: IPOPT's L-BFGS on the 1 or 12 bounds; exact: "
        "second-order implicit-function sensitivities of every sample (compiles a further "
        "library per robot, ~20 s)")


class SampleStudy(StrictModel):
    """``compare`` only: solve times by sample count, every formulation on the same samples."""

    sobol: list[int] = Field(min_length=1, description="Sobol sample counts to run")
    corners: bool = Field(default=False, description="add the 64 corners to every set")
    faces: bool = Field(default=False, description="add the 12 facet centres to every set")
    formulations: list[Literal["sampled_nlp", "reduced"]] = ["sampled_nlp", "reduced"]
    full_space_max: int = Field(
        default=4096, ge=0,
        description="largest Sobol count given to sampled_nlp (its solve takes minutes above)")


class CertificateSettings(StrictModel):
    """The interval certificate (``method: certificate``; docs/CERTIFICATE.md)."""

    initial_h: Literal["auto"] | Annotated[Angle, Field(gt=0.0, le=1.0)] = Field(
        default="auto", description="half-width of the initial grid cells (angle), or auto: "
        "the largest of 0.2 ... 0.02 rad at which 60 % of 64 probe cells pass the Krawczyk "
        "test")
    cpu_limit: float = Field(default=600.0, gt=0.0,
                             description="CPU seconds per certificate attempt")
    shrink_tolerance: float = Field(
        default=0.002, gt=0.0, lt=1.0,
        description="when the box itself cannot be certified: bracket width of the common "
        "shrink factor s of the largest certified s * box")
    recheck: int = Field(default=200, ge=-1,
                         description="leaves re-checked with arb balls (-1: all)")
    seed: int = Field(default=0, description="of the random subset re-checked with arb")
    min_width: Angle = Field(default=1e-3, gt=0.0,
                             description="narrowest leaf before a box is given up (angle)")


class VerificationSettings(StrictModel):
    """Check of the final box: corners + Sobol points by DK continuation from home
    (``sampled``), then, with ``method: certificate``, the interval certificate."""

    method: Literal["sampled", "certificate"] = Field(
        default="sampled",
        description="sampled: the sampled check only; certificate: also prove the box with "
        "interval arithmetic (the reported range is then the largest certified s * box)")
    certificate: CertificateSettings = Field(default_factory=CertificateSettings)
    sobol: int = Field(default=10000, ge=0, le=1000000)
    seed: int = Field(default=20260, description="differs from the NLP's samples on purpose")
    max_step: Angle = Field(default=0.05, gt=0.0, le=0.5,
                            description="largest continuation step along each path (stored "
                            "in rad, at most 0.5 rad)")
    refine: bool = Field(default=True,
                         description="polish the worst points by local worst-case NLPs")
    refine_starts: int = Field(default=4, ge=0, le=100)


class BisectionSettings(StrictModel):
    """The paper-like baseline: bisect a common range ``r``, checking samples by continuation."""

    tolerance: Angle = Field(default=1e-4, gt=0.0, description="final bracket width (angle)")
    sobol: int = Field(default=256, ge=0, le=65536)


class ThetaBoxAnalysis(StrictModel):
    """Sobol points of the bounds box (by default the motor limits) classified by continuation."""

    sobol: int = Field(default=2048, ge=1, le=65536)
    seed: int = 3


class PoseBox(StrictModel):
    """Poses ``home ± half-widths`` (each default 0: that coordinate stays at home)."""

    label: str
    x: Length = Field(default=0.0, ge=0.0, description="half-width in x")
    y: Length = Field(default=0.0, ge=0.0, description="half-width in y")
    z: Length = Field(default=0.0, ge=0.0, description="half-width in z")
    roll: Angle = Field(default=0.0, ge=0.0, le=math.pi, description="half-width in roll")
    pitch: Angle = Field(default=0.0, ge=0.0, le=math.pi, description="half-width in pitch")
    yaw: Angle = Field(default=0.0, ge=0.0, le=math.pi, description="half-width in yaw")

    def half_widths(self) -> np.ndarray:
        """``[x, y, z, roll, pitch, yaw]`` half-widths (mm, rad)."""
        return np.array([self.x, self.y, self.z, self.roll, self.pitch, self.yaw], float)


class LimitsAnalysis(StrictModel):
    """How much of the motor-limit box and of pose boxes is proper, singular or unreachable
    (rss6opt.formulations.max_range.limits)."""

    theta_box: ThetaBoxAnalysis | None = Field(
        default_factory=ThetaBoxAnalysis,
        description="the box [lower, upper] of crank angles (default the motor limits); null "
        "to skip")
    pose_boxes: list[PoseBox] = Field(default_factory=list,
                                      description="pose boxes around home to classify")
    pose_sobol: int = Field(default=8192, ge=1, le=1 << 20)
    pose_seed: int = 5
    path_points: int = Field(default=32, ge=2, le=1000,
                             description="points on each straight pose segment from home "
                             "checked for a sign change of det J2")


class IpoptSettings(StrictModel):
    tol: float = Field(default=1e-8, gt=0.0)
    max_iter: int = Field(default=500, ge=1)
    print_level: int = Field(default=0, ge=0, le=12)


class MaxRangeProblem(ProblemBase):
    """The maximal proper motion range (paper Section 4.2, Eq. 17; SPEC.md)."""

    kind: Literal["max_range"] = "max_range"
    formulation: Formulation = "exchange"
    formulations: list[Formulation] | None = Field(
        default=None, description="what `compare` runs (default: all four)")
    range: Literal["common", "per_chain"] = Field(
        default="common",
        description="common: theta_min,i = -theta_max,i = -r for all i (the paper's "
        "simplification); per_chain: twelve bounds")
    weights: list[float] = Field(default=[1.0] * 6, min_length=6, max_length=6,
                                 description="lambda_i of Eq. 17")
    lower: OneOrSixAngles = Field(
        default=None, description="smallest allowed theta_min,i (relative to theta0): one "
        "angle or six, in [-pi, 0); default the robot's motor limits (theta_limits)")
    upper: OneOrSixAngles = Field(
        default=None, description="largest allowed theta_max,i: one angle or six, in (0, pi]; "
        "default the robot's motor limits")
    min_side: Angle = Field(
        default=0.0, ge=0.0,
        description="least travel on each side of home: theta_min,i <= -min_side and "
        "theta_max,i >= min_side (common: r >= min_side); 0 allows one-sided ranges")
    initial_range: Angle = Field(
        default=0.3, gt=0.0,
        description="half-width of the box the NLP starts from, clipped to the bounds and "
        "halved until that box is proper")
    reference: Reference | None = Field(
        default=None, description="a published range to compare with (e.g. the paper's)")
    margins: Margins = Field(default_factory=Margins)
    limits_analysis: LimitsAnalysis | None = Field(
        default=None, description="also classify the motor-limit box and pose boxes "
        "(proper, singular, bifurcating, unreachable)")
    sampling: Sampling = Field(default_factory=Sampling)
    exchange: ExchangeSettings = Field(default_factory=ExchangeSettings)
    reduced: ReducedSettings = Field(default_factory=ReducedSettings)
    sample_study: SampleStudy | None = Field(
        default=None, description="compare: also time the formulations by sample count")
    verification: VerificationSettings = Field(default_factory=VerificationSettings)
    bisection: BisectionSettings = Field(default_factory=BisectionSettings)
    ipopt: IpoptSettings = Field(default_factory=IpoptSettings)
    evaluation: EvaluationConfig = Field(
        default_factory=EvaluationConfig,
        description="backend of the batch DK continuation in the scans and the verification")

    _positive = field_validator("weights")(positive_entries("six positive weights lambda_i"))

    @model_validator(mode="before")
    @classmethod
    def _moved_tolerances(cls, data):
        # exchange.tolerance and verification.tolerance were one knob each; now one tolerance
        # serves the NLP, the sign test and every check.
        if isinstance(data, dict):
            for section in ("exchange", "verification"):
                if isinstance(data.get(section), dict) and "tolerance" in data[section]:
                    raise _at(f"{section}.tolerance", "moved to margins.tolerance (one "
                              "tolerance for the NLP, the continuation's sign test and every "
                              "check)")
        return data

    def motor_limits(self) -> np.ndarray:
        """The robot's motor limits (6, 2), rad relative to θ0; ``[-π, π]`` where none."""
        return np.array([c.theta_limits or (-math.pi, math.pi)
                         for c in self.robot.geometry.chains], float)

    def bounds(self) -> tuple[np.ndarray, np.ndarray, str]:
        """``(lower, upper, source)``: six bounds each (rad, relative to θ0), the file's or the
        robot's motor limits, within [-π, π]."""
        lim = self.motor_limits()
        lo = lim[:, 0] if self.lower is None else np.array(self.lower, float)
        hi = lim[:, 1] if self.upper is None else np.array(self.upper, float)
        given = [n for n, v in (("lower", self.lower), ("upper", self.upper)) if v is not None]
        source = ("the robot's motor limits (theta_limits)" if not given else
                  f"{' and '.join(given)} from the problem file"
                  + ("" if len(given) == 2 else "; the other from the robot's motor limits"))
        return np.maximum(lo, -math.pi), np.minimum(hi, math.pi), source

    @model_validator(mode="after")
    def _consistent(self):
        lim = self.motor_limits()
        lo, hi, _ = self.bounds()
        for name, given, values, ok in (("lower", self.lower, lo, lo < 0),
                                        ("upper", self.upper, hi, hi > 0)):
            if not ok.all():
                i = int(np.flatnonzero(~ok)[0])
                if given is None:
                    raise _at(name, f"the robot's motor limits of chain {i + 1} "
                              f"[{lim[i, 0]:.4g}, {lim[i, 1]:.4g}] rad exclude home on one side "
                              f"(a range needs theta_min < 0 < theta_max); give {name}")
                want = "-pi <= lower < 0" if name == "lower" else "0 < upper <= pi"
                raise _at(name, f"expected {want} (rad, relative to theta0) for every chain, "
                          f"got {values[i]:.4g} in chain {i + 1}")
        for name, given in (("lower", self.lower), ("upper", self.upper)):
            if given is not None and not (-math.pi - 1e-12 <= min(given)
                                          and max(given) <= math.pi + 1e-12):
                raise _at(name, f"expected angles within [-pi, pi] rad, got "
                          f"{[round(v, 4) for v in given]}")
        room = np.minimum(-lo, hi)
        if self.min_side > 0 and self.min_side > room.min():
            i = int(np.argmin(room))
            raise _at("min_side", f"expected at most the room the bounds leave on each side "
                      f"({room.min():.4g} rad, chain {i + 1}: [{lo[i]:.4g}, {hi[i]:.4g}]), got "
                      f"{self.min_side:.4g} rad")
        if self.range == "per_chain" and "bisection" in ([self.formulation] +
                                                         (self.formulations or [])):
            raise ValueError("formulation: bisection needs range: common")
        if self.verification.method == "certificate" and not (
                self.margins.j1 > 0 and self.margins.det_j2 > 0):
            raise ValueError(
                "verification.method: certificate needs positive margins.j1 and margins.det_j2 "
                "(a positive lower bound is what proves the sign); got "
                f"{self.margins.j1:g}, {self.margins.det_j2:g}")
        if self.sampling.sobol == 0 and not (self.sampling.corners or self.sampling.faces):
            raise ValueError("sampling: give corners, faces or sobol points")
        return self


register_kind(MaxRangeProblem)

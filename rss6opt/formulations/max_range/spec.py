"""What every range formulation shares: the spec, the box, the result types, the seven
margins as one SX Function, the check at home and unit-cube samples."""

from __future__ import annotations

import itertools
import warnings
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy.stats import qmc

from ...errors import InputError, SolveError
from ...robot import Robot
from ...solve import NLPResult, Status
from ..direct_kinematics import dk_path, dk_paths

MARGIN_NAMES = [f"j1_chain{i + 1}" for i in range(6)] + ["det_j2"]
PAPER_COMMON_RANGE = 0.9948  # rad, paper Section 4.2 (its crank/rod lengths are not given)
# A continuation that stops with the (scaled) det J2 margin below this has met a fold of the
# home branch (det J2 -> 0 like the square root of the distance), whatever its corrector says.
FOLD_DET_MARGIN = 1e-2


# ---------------------------------------------------------------------------- data
@dataclass
class RangeSpec:
    """Everything a range formulation needs (built from a problem file or in Python).

    Attributes
    ----------
    common
        One half-width ``r`` for all chains (θmin,i = −θmax,i = −r) instead of twelve bounds.
    weights
        ``λ_i`` of Eq. 17.
    lower, upper
        Bounds on θmin,i and θmax,i (rad, relative to θ0): one number for all chains or six
        (stored as six); a problem file defaults them to the robot's motor limits.
    min_side
        Least travel on each side (rad): ``θmin,i ≤ −min_side`` and ``θmax,i ≥ min_side``
        (for a common range, ``r ≥ min_side``).
    j1_margin, det_margin
        Required margins (dimensionless).
    tolerance
        The one margin tolerance (dimensionless) of the NLP (IPOPT's constraint-violation
        tolerance), the continuation's sign test (a sign change is a margin below
        ``-tolerance``) and every margin check (a margin counts as met at ``required −
        tolerance``).
    initial_range
        Half-width of the box the NLP starts from (halved until that box is proper).
    """

    robot: Robot
    common: bool = True
    weights: np.ndarray = field(default_factory=lambda: np.ones(6))
    lower: Any = -np.pi / 2
    upper: Any = np.pi / 2
    j1_margin: float = 1e-3
    det_margin: float = 1e-3
    initial_range: float = 0.3
    ipopt: dict = field(default_factory=lambda: {"tol": 1e-8, "max_iter": 500})
    # Backend of the batch DK continuation (rss6opt.evaluation; None: SX).
    evaluation: Any = None
    min_side: float = 0.0
    tolerance: float = 1e-6

    def __post_init__(self):
        self.lower = np.broadcast_to(np.asarray(self.lower, float), (6,)).copy()
        self.upper = np.broadcast_to(np.asarray(self.upper, float), (6,)).copy()
        if np.any(self.lower >= 0) or np.any(self.upper <= 0):
            raise InputError(f"lower/upper: expected lower < 0 < upper for every chain (rad), "
                             f"got {self.lower.round(6).tolist()}, {self.upper.round(6).tolist()}")

    @property
    def required(self) -> np.ndarray:
        """Required value of each of the 7 margins (6 chains' J1, then det J2)."""
        return np.r_[np.full(6, self.j1_margin), self.det_margin]

    @property
    def max_common(self) -> float:
        """Largest common half-width the bounds allow (rad)."""
        return float(np.min(np.r_[-self.lower, self.upper]))

    # ------------------------------------------------ the range variables of the NLPs
    def range_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the NLPs' range variables: ``[r]`` with ``min_side ≤ r ≤ max_common``
        (common), else ``[θmin; θmax]`` with ``lower ≤ θmin ≤ −min_side`` and
        ``min_side ≤ θmax ≤ upper`` (rad, relative to θ0)."""
        ms = self.min_side
        if self.common:
            return np.array([ms]), np.array([self.max_common])
        return np.r_[self.lower, np.full(6, ms)], np.r_[np.full(6, -ms), self.upper]

    def range_vector(self, box: Box) -> np.ndarray:
        """The range variables of ``box`` (common: its smallest half-width)."""
        if self.common:
            return np.array([float(np.min(np.r_[-box.lo, box.hi]))])
        return np.r_[box.lo, box.hi]

    def box_of_range(self, x: np.ndarray) -> Box:
        """The box of the range variables ``x`` (1 or 12 values)."""
        x = np.asarray(x, float)
        if self.common:
            return Box.symmetric(x[0])
        return Box(x[0:6].copy(), x[6:12].copy())

    def ipopt_options(self) -> dict:
        """IPOPT options with the constraint-violation tolerances set to :attr:`tolerance`, so
        an NLP solution meets every margin to the tolerance the checks allow, and no bound
        relaxation: IPOPT would otherwise leave the range bounds by ~1e-8 rad, and near a
        fold of the DK (det J2 ∝ √distance) clipping the box back moves a det J2 margin of
        1e-3 by 1e-4 (measured on Reachy Mini at min_side = 0.25)."""
        return {"constr_viol_tol": self.tolerance,
                "acceptable_constr_viol_tol": self.tolerance, "bound_relax_factor": 0.0,
                **self.ipopt}

    def paths(self, theta_to, **options):
        """:func:`~rss6opt.formulations.direct_kinematics.dk_paths` from home with this spec's
        backend and sign tolerance."""
        return dk_paths(self.robot, theta_to, self.robot.home.pose, evaluation=self.evaluation,
                        sign_tol=self.tolerance, **options)

    def path(self, theta_to, **options):
        """:func:`~rss6opt.formulations.direct_kinematics.dk_path` from home with this spec's
        sign tolerance."""
        return dk_path(self.robot, np.zeros(6), theta_to, self.robot.home.pose,
                       sign_tol=self.tolerance, **options)


@dataclass
class Box:
    """A crank-angle box ``Π [lo_i, hi_i]`` (rad, relative to θ0)."""

    lo: np.ndarray
    hi: np.ndarray

    def theta(self, U: np.ndarray) -> np.ndarray:
        """θ of unit-cube points ``U`` (n, 6)."""
        return self.lo + np.atleast_2d(U) * (self.hi - self.lo)

    def unit(self, theta: np.ndarray) -> np.ndarray:
        width = np.where(self.hi > self.lo, self.hi - self.lo, 1.0)
        return np.clip((np.atleast_2d(theta) - self.lo) / width, 0.0, 1.0)

    def objective(self, weights) -> float:
        return float(np.sum(np.asarray(weights) * (self.hi - self.lo)))

    @classmethod
    def symmetric(cls, r: float) -> Box:
        return cls(np.full(6, -float(r)), np.full(6, float(r)))


@dataclass
class WorstPoint:
    """A point of the box with its margins (from a scan, an inner NLP or verification)."""

    u: np.ndarray
    theta: np.ndarray
    pose: np.ndarray
    margins: np.ndarray  # the 7 margins at the point
    kind: int  # index into MARGIN_NAMES that this point minimises
    on_home_branch: bool
    source: str

    def slack(self, required: np.ndarray) -> float:
        return float(self.margins[self.kind] - required[self.kind])


@dataclass
class Verification:
    """Outcome of :func:`verify`."""

    verified: bool
    reason: str
    samples: int
    corners: int
    sobol: int
    seed: int
    tolerance: float
    paths_failed: int
    shortfalls: int
    min_j1_margin: float
    min_det_margin: float
    worst_theta: np.ndarray
    worst_kind: str
    worst_j1_theta: np.ndarray
    worst_det_theta: np.ndarray
    crossing_cases: dict
    refined: list
    failures: list
    time_s: float
    worst_path: dict

    def as_dict(self) -> dict:
        return {
            "verified": self.verified,
            "reason": self.reason,
            "method": (
                f"all {self.corners} corners and {self.sobol} scrambled Sobol points "
                f"(seed {self.seed}) of the box, each reached by DK continuation from home along "
                "theta = s * theta_k, s in [0, 1], refusing any step that changes sign(J1) or "
                "sign(det J2) (paper Section 3.2 singularity-crossing test on every step: a "
                "sign change is a margin below -tolerance); margins taken at every accepted "
                "step and met when >= required - tolerance; then local worst-case NLPs from "
                "the worst points"
            ),
            "samples": self.samples,
            "tolerance": self.tolerance,
            "paths_failed": self.paths_failed,
            "margin_shortfalls": self.shortfalls,
            "min_j1_margin": self.min_j1_margin,
            "min_det_margin": self.min_det_margin,
            "worst_theta": self.worst_theta,
            "worst_kind": self.worst_kind,
            "worst_j1_theta": self.worst_j1_theta,
            "worst_det_theta": self.worst_det_theta,
            "crossing_cases": self.crossing_cases,
            "refined": self.refined,
            "failures": self.failures[:20],
            "seconds": self.time_s,
            "worst_path": self.worst_path,
        }


@dataclass
class RangeSolution:
    """What every range formulation returns."""

    formulation: str
    status: Status
    reason: str
    box: Box
    objective: float
    verification: Verification | None
    binding: list
    history: list
    nlp: dict
    timings: dict
    last_nlp: NLPResult | None = None
    samples: np.ndarray | None = None  # the NLP's unit-cube samples (K, 6)
    sample_poses: np.ndarray | None = None  # their DK poses at the solution (K, 6)


# ---------------------------------------------------------------------------- pieces
def margins_function(robot: Robot) -> ca.Function:
    """``margins(pose, theta) -> closure, margins``.

    ``closure`` (6, mm): ``(‖A_i − T_i‖² − l_AT,i²) / (2 l_AT,i)``; ``margins`` (7): ``b_i ·
    s_i·sw_i`` for the six chains, then ``σ · det J2 / L_c³``.
    """
    kin = robot.kinematics
    pose, theta = ca.SX.sym("pose", 6), ca.SX.sym("theta", 6)
    _, sq = kin.closure(pose, theta)
    closure = sq / (2 * ca.DM(robot.geometry.rod_lengths))
    _, j1s = kin.j1(pose, theta)
    _, det = kin.det_j2(pose, theta)
    m = ca.vertcat(ca.DM(robot.working_mode) * j1s, robot.home.assembly_mode * det)
    return ca.Function("range_margins", [pose, theta], [closure, m], ["pose", "theta"],
                       ["closure", "margins"])


def unit_samples(corners: bool = True, faces: bool = True, sobol: int = 0,
                 seed: int = 0) -> np.ndarray:
    """Points of the unit cube [0, 1]⁶: corners, facet centres and scrambled Sobol points."""
    parts = []
    if corners:
        parts.append(np.array(list(itertools.product([0.0, 1.0], repeat=6))))
    if faces:
        f = np.full((12, 6), 0.5)
        for i in range(6):
            f[2 * i, i], f[2 * i + 1, i] = 0.0, 1.0
        parts.append(f)
    if sobol:
        with warnings.catch_warnings():  # balance needs a power of 2; any count is still a
            warnings.simplefilter("ignore", UserWarning)  # low-discrepancy set
            parts.append(qmc.Sobol(6, scramble=True, seed=seed).random(sobol))
    return np.vstack(parts) if parts else np.zeros((0, 6))


def check_home(spec: RangeSpec) -> None:
    """Raise :class:`InfeasibleRange` when the margins fail already at θ = 0 (home)."""
    robot = spec.robot
    _, m = margins_function(robot)(robot.home.pose, np.zeros(6))
    m = np.array(m).ravel()
    short = [k for k in range(7) if m[k] < spec.required[k]]
    if short:
        parts = [f"{MARGIN_NAMES[k]} = {m[k]:.4g} < {spec.required[k]:.4g}" for k in short]
        raise InfeasibleRange(
            "no range can meet the margins: at theta = 0 (home) " + ", ".join(parts)
            + "; lower margins.j1 / margins.det_j2 (or change the robot)", m)


class InfeasibleRange(SolveError):
    """No range meets the requirements: the margins fail at θ = 0, or even the smallest
    admissible box (``min_side``, or a tiny box around home) is not proper (exit code 1)."""

    def __init__(self, message: str, margins_at_home: np.ndarray | None = None,
                 theta: np.ndarray | None = None):
        super().__init__(message)
        self.margins_at_home = margins_at_home
        self.theta = theta


@dataclass
class BoxCheck:
    """Outcome of :func:`check_box`: are the samples of a box reached and the margins met?

    Attributes
    ----------
    proper
        Every sample reached from home by continuation with its margins ≥ required − tol.
    poses
        DK poses at the samples (for a failed path, where it stopped).
    theta
        The first failing sample (None when proper).
    what
        What failed there, for a person ('' when proper).
    shortfall
        True when that failure is a margin below the required one (the box reaches too close
        to, or across, a bifurcation or singularity), False when the point cannot be reached
        at all (the continuation's corrector fails with the margins still met).
    """

    proper: bool
    poses: np.ndarray
    theta: np.ndarray | None
    what: str
    shortfall: bool


def describe_path_failure(spec: RangeSpec, min_j1: float, min_det: float, reason: str
                          ) -> tuple[str, bool]:
    """A person's description of a failed or short path and whether it is a margin shortfall.

    ``min_j1``/``min_det`` are the smallest margins met on the accepted part of the path,
    ``reason`` the continuation's stop reason ('' for a path that reached its target).
    """
    tol = spec.tolerance
    parts = []
    if min_j1 < spec.j1_margin - tol:
        parts.append(f"the J1 margin falls to {min_j1:.4g} < required {spec.j1_margin:g} "
                     "(a bifurcation at or near the box)")
    if min_det < spec.det_margin - tol:
        parts.append(f"the det J2 margin falls to {min_det:.4g} < required "
                     f"{spec.det_margin:g} (a parallel singularity at or near the box)")
    # The continuation's sign test stops a path where a margin falls below -tolerance: that
    # is a shortfall too, though the accepted part of the path never shows it.
    if not parts and "det J2 changes sign" in reason:
        parts.append(f"the det J2 margin falls below -{tol:g} on the way (a parallel "
                     "singularity inside the box)")
    elif not parts and "sign J1 change" in reason:
        parts.append(f"a J1 margin falls below -{tol:g} on the way (a bifurcation inside the "
                     "box)")
    shortfall = bool(parts)
    if reason:
        parts.append(f"DK continuation from home {reason}")
        if not shortfall and min_det < FOLD_DET_MARGIN:
            # det J2 ∝ √(distance) at a fold of the home branch: a small det margin at a stop
            # whose corrector fails is the branch ending at a parallel singularity.
            parts.append(f"det J2 margin only {min_det:.3g} where it stops: the home branch "
                         "ends at a parallel singularity (a fold) there")
    return "margin shortfall: " + "; ".join(parts) if shortfall else \
        "cannot be reached: " + "; ".join(parts), shortfall


def check_box(spec: RangeSpec, box: Box, U: np.ndarray) -> BoxCheck:
    """Reach every sample ``box.theta(U)`` from home by continuation; check the margins met on
    the way (≥ required − tolerance).

    All samples march in lockstep first; a sample that fails there (a fixed step may be too
    coarse next to a fold) is redone by the adaptive continuation, one at a time, stopping at
    the first sample that fails for good — so a box far too large costs one adaptive path.
    """
    thetas = box.theta(U)
    out = spec.paths(thetas, fallback=False)
    tol = spec.tolerance
    poses, ok = out["pose"].copy(), out["success"].copy()
    min_j1, min_det = out["min_j1_margin"].copy(), out["min_det_margin"].copy()
    reasons = list(out["reason"])
    short = (min_j1 < spec.j1_margin - tol) | (min_det < spec.det_margin - tol)
    bad = ok & short
    k_bad = int(np.flatnonzero(bad)[0]) if bad.any() else None
    if k_bad is None:
        for k in np.flatnonzero(~ok):
            path = spec.path(thetas[k])
            poses[k], ok[k], reasons[k] = path.pose, path.success, path.reason
            min_j1[k], min_det[k] = path.min_j1_margin, path.min_det_margin
            if not path.success or min_j1[k] < spec.j1_margin - tol or \
                    min_det[k] < spec.det_margin - tol:
                k_bad = int(k)
                break
    if k_bad is None:
        return BoxCheck(True, poses, None, "", False)
    k = k_bad
    what, shortfall = describe_path_failure(spec, float(min_j1[k]), float(min_det[k]),
                                            "" if ok[k] else (reasons[k] or "stops on the way"))
    return BoxCheck(False, poses, thetas[k], what, shortfall)


def _path_margins(robot: Robot, fn: ca.Function, poses: np.ndarray,
                  thetas: np.ndarray) -> np.ndarray:
    """The 7 margins at many (pose, θ) pairs in one batched call, shape (n, 7)."""
    if len(poses) == 0:
        return np.zeros((0, 7))
    _, m = fn.map(len(poses))(poses.T, thetas.T)
    return np.array(m).T

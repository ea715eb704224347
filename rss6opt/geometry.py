"""Numeric robot geometry (SPEC.md conventions), built from a validated :class:`RobotConfig`.

All arrays are float64: points in mm, axes unit vectors, angles in rad. Row ``i`` is chain
``i + 1``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace

import numpy as np

from .config import RobotConfig

N_CHAINS = 6


def crank_plane_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Crank-plane basis ``(u, v)`` of a unit axis ``w`` (SPEC.md).

    ``u`` is the normalised projection of the world x axis onto the plane perpendicular to
    ``w`` (the y axis when ``w`` is parallel to x), and ``v = w × u``.
    """
    w = np.asarray(axis, dtype=float)
    for ref in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
        proj = ref - np.dot(ref, w) * w
        n = np.linalg.norm(proj)
        if n > 1e-9:
            u = proj / n
            return u, np.cross(w, u)
    raise ValueError("axis is not a unit vector")  # unreachable for a unit axis


@dataclass(frozen=True, eq=False)
class Geometry:
    """The six chains of a 6-RSS robot.

    Attributes
    ----------
    name
        Robot name.
    base_joints
        ``B_i``, (6, 3), world frame, mm.
    axes
        Unit rotary axes ``w_i``, (6, 3), world frame.
    crank_lengths, rod_lengths
        ``l_TB,i`` and ``l_AT,i``, (6,), mm.
    platform_joints
        ``A'_i``, (6, 3), platform frame, mm.
    theta0
        ``θ0,i``, (6,), rad.
    home_guess
        Guess of the home pose (θ = 0), (6,), mm and rad.
    working_mode
        sign(J1) pattern given in the file, or ``None`` to take it from the home pose.
    """

    name: str
    base_joints: np.ndarray
    axes: np.ndarray
    crank_lengths: np.ndarray
    rod_lengths: np.ndarray
    platform_joints: np.ndarray
    theta0: np.ndarray
    home_guess: np.ndarray
    working_mode: np.ndarray | None = None
    description: str | None = None
    u: np.ndarray = field(init=False, repr=False)
    v: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        for name in ("base_joints", "axes", "platform_joints"):
            arr = np.array(getattr(self, name), dtype=float).reshape(N_CHAINS, 3)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for name in ("crank_lengths", "rod_lengths", "theta0", "home_guess"):
            size = 6
            arr = np.array(getattr(self, name), dtype=float).reshape(size)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        axes = self.axes / np.linalg.norm(self.axes, axis=1, keepdims=True)
        axes.setflags(write=False)
        object.__setattr__(self, "axes", axes)
        if self.working_mode is not None:
            wm = np.sign(np.asarray(self.working_mode, dtype=float)).astype(int)
            object.__setattr__(self, "working_mode", wm)
        basis = [crank_plane_basis(w) for w in self.axes]
        object.__setattr__(self, "u", np.array([b[0] for b in basis]))
        object.__setattr__(self, "v", np.array([b[1] for b in basis]))

    @classmethod
    def from_config(cls, cfg: RobotConfig) -> Geometry:
        """Build from a validated robot configuration."""
        chains = cfg.geometry.chains
        base = np.array([c.base_joint for c in chains])
        plat = np.array([c.platform_joint for c in chains])
        axes = np.array([c.axis for c in chains])
        crank = np.array([c.crank_length for c in chains])
        rod = np.array([c.rod_length for c in chains])
        if cfg.home_guess is not None:
            guess = np.array(cfg.home_guess, dtype=float)
        else:
            guess = default_home_guess(base, axes, crank, rod, plat)
        return cls(
            name=cfg.name,
            description=cfg.description,
            base_joints=base,
            axes=axes,
            crank_lengths=crank,
            rod_lengths=rod,
            platform_joints=plat,
            theta0=np.array([c.theta0 for c in chains]),
            home_guess=guess,
            working_mode=None if cfg.working_mode is None else np.array(cfg.working_mode),
        )

    @property
    def characteristic_length(self) -> float:
        """``L_c``: mean platform-joint radius ``mean ‖A'_i‖`` (mm), for scaling ``det J2``."""
        return float(np.mean(np.linalg.norm(self.platform_joints, axis=1)))

    def parameters(self) -> dict:
        """Every number that defines the kinematics, as plain lists (for hashing and results)."""
        return {
            "base_joints": self.base_joints.tolist(),
            "axes": self.axes.tolist(),
            "crank_lengths": self.crank_lengths.tolist(),
            "rod_lengths": self.rod_lengths.tolist(),
            "platform_joints": self.platform_joints.tolist(),
            "theta0": self.theta0.tolist(),
        }

    @property
    def parameter_hash(self) -> str:
        """Short SHA-256 of :meth:`parameters` (12 hex digits), e.g. for generated file names."""
        text = json.dumps(self.parameters(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    def replace(self, **changes) -> Geometry:
        """A copy with some fields changed (``crank_lengths=...``, ``theta0=...``)."""
        return replace(self, **changes)


def default_home_guess(base, axes, crank, rod, plat) -> np.ndarray:
    """A home guess when the file gives none: platform level, centred over the base joints.

    The height puts each rod at its full length above the mean horizontal gap between base and
    platform joint radii, measured along the mean axis.
    """
    w = np.mean(axes, axis=0)
    w = w / np.linalg.norm(w) if np.linalg.norm(w) > 1e-9 else np.array([0.0, 0.0, 1.0])
    centre = np.mean(base, axis=0)
    gap = abs(np.mean(np.linalg.norm(plat[:, :2], axis=1)) -
              np.mean(np.linalg.norm((base - centre)[:, :2], axis=1)))
    height = float(np.sqrt(max(np.mean(rod) ** 2 - gap**2, (0.5 * np.mean(rod)) ** 2)))
    pos = centre + height * w
    return np.array([pos[0], pos[1], pos[2], 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class Symmetry:
    """A rigid motion of the world that maps the robot onto itself, chain ``i`` to ``perm[i]``.

    ``kind`` is ``"rotation"`` (about the z axis by ``angle``) or ``"mirror"`` (in the plane
    through the z axis at polar angle ``angle``). Angles in rad.
    """

    kind: str
    angle: float
    perm: tuple[int, ...]

    @property
    def matrix(self) -> np.ndarray:
        c, s = np.cos(self.angle), np.sin(self.angle)
        if self.kind == "rotation":
            return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        c2, s2 = np.cos(2 * self.angle), np.sin(2 * self.angle)
        return np.array([[c2, s2, 0.0], [s2, -c2, 0.0], [0.0, 0.0, 1.0]])

    def describe(self) -> str:
        deg = np.degrees(self.angle)
        chains = " ".join(f"{i + 1}->{j + 1}" for i, j in enumerate(self.perm))
        if self.kind == "rotation":
            return f"rotation {deg:.1f} deg about z ({chains})"
        return f"mirror in the vertical plane at {deg:.1f} deg ({chains})"

    def map_crank_angle(self, phi):
        """Crank angle ``φ`` (from ``u = x̂``, axes along ±z) of the image chain."""
        if self.kind == "rotation":
            return phi + self.angle
        return 2 * self.angle - phi


def find_symmetries(geometry: Geometry, tol: float = 0.3) -> list[Symmetry]:
    """Rotations about z and vertical mirrors mapping joints, axes and lengths onto themselves.

    Only for robots whose axes are all parallel to z (the common case; others return ``[]``).
    ``tol`` (mm) absorbs the rounding of published tables (Table 1 is given to 0.1 mm).
    The identity is not listed.
    """
    g = geometry
    if not np.allclose(np.abs(g.axes[:, 2]), 1.0, atol=1e-9):
        return []
    B, a = g.base_joints, g.platform_joints
    ang_b = np.arctan2(B[:, 1], B[:, 0])
    candidates = []
    for j in range(N_CHAINS):
        candidates.append(("rotation", float(ang_b[j] - ang_b[0])))
        candidates.append(("mirror", float(0.5 * (ang_b[j] + ang_b[0]))))
    found: list[Symmetry] = []
    for kind, angle in candidates:
        angle = float(np.mod(angle + np.pi, 2 * np.pi) - np.pi)
        if kind == "rotation" and abs(angle) < 1e-6:
            continue
        if kind == "mirror":
            angle = float(np.mod(angle, np.pi))
        Q = Symmetry(kind, angle, ()).matrix
        perm = []
        for i in range(N_CHAINS):
            qb, qa = Q @ B[i], Q @ a[i]
            match = [
                k for k in range(N_CHAINS)
                if np.linalg.norm(qb - B[k]) < tol and np.linalg.norm(qa - a[k]) < tol
                and abs(g.crank_lengths[i] - g.crank_lengths[k]) < 1e-9
                and abs(g.rod_lengths[i] - g.rod_lengths[k]) < 1e-9
            ]
            if len(match) != 1:
                break
            perm.append(match[0])
        if len(perm) == N_CHAINS and len(set(perm)) == N_CHAINS:
            sym = Symmetry(kind, angle, tuple(perm))
            if not any(s.kind == sym.kind and abs(s.angle - sym.angle) < 1e-6 for s in found):
                found.append(sym)
    return found

"""Workspaces by batch reachability (paper Section 3.1, Eq. 11; SPEC.md "Inverse kinematics").

A platform position ``t`` at orientation ``R`` is in the workspace when every chain reaches it,
``|c_i| ≤ 1``, and (optionally) its crank angle on the required IK branch lies in the chain's
limits. The *chain margin*

    m_i = min(1 − |c_i|,  θ_i − θmin,i,  θmax,i − θ_i)        (the θ terms only with limits)

is ≥ 0 exactly there, and ``m = min_i m_i`` is the level function whose zero level is the
boundary: where ``1 − |c_i|`` is the smallest term it is chain i's stationary-configuration
surface ``|c_i| = 1``, otherwise a θ-limit surface. ``m`` mixes a dimensionless term with
radians; only its sign and zero level are used.

Everything here is computation without files: batch evaluation of the named SX Function
``workspace_margin`` through ``map`` and a CasADi ``FunctionBuffer`` (no Python loop per pose),
fixed-interval grids, Sobol Monte Carlo, volumes with error estimates, boundary points, bounding
box and inscribed shapes.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import weakref
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..kinematics import Kinematics, wrap_angle

# A chain margin larger than any real one (the reach term is <= 1, a θ term <= 2π).
NO_LIMIT = 10.0
# Regula-falsi (Illinois) iterations refining a boundary crossing on a grid edge.
BOUNDARY_ITERATIONS = 12
# Batch size for the positions left over after the full chunks.
SMALL_BATCH = 1024


# ---------------------------------------------------------------------------- orientations
def rpy_from_matrices(R: np.ndarray) -> np.ndarray:
    """``(n, 3)`` roll, pitch, yaw of rotation matrices ``(n, 3, 3)`` (|pitch| < π/2)."""
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    pitch = np.arctan2(-R[:, 2, 0], np.hypot(R[:, 2, 1], R[:, 2, 2]))
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    return np.stack([roll, pitch, yaw], axis=1)


def _rz(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1),
                     np.stack([z, z, o], -1)], -2)


def _ry(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1),
                     np.stack([-s, z, c], -1)], -2)


def tilt_torsion_rpy(tilt, azimuth, torsion) -> np.ndarray:
    """roll, pitch, yaw of ``R = Rz(a) Ry(τ) Rz(−a) Rz(ψ)`` (tilt τ towards azimuth a, torsion ψ).

    The platform z axis is tilted by τ from the world z axis, in the vertical plane at azimuth
    a, and the platform is turned by ψ about it. Under a rotation Q about z the set maps to
    azimuth a + angle; under a vertical mirror to azimuth −a and torsion −ψ, so a cone with a
    symmetric yaw range is invariant under the robot's symmetries.
    """
    tilt, azimuth, torsion = (np.atleast_1d(np.asarray(v, float)) for v in
                              (tilt, azimuth, torsion))
    R = _rz(azimuth) @ _ry(tilt) @ _rz(torsion - azimuth)
    return rpy_from_matrices(R)


@dataclass
class OrientationSamples:
    """Sampled orientations: ``rpy`` (n, 3) rad, a label each, and what the set was."""

    rpy: np.ndarray
    labels: list[str]
    description: str
    kind: str
    parameters: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.rpy)


def _spread(lo: float, hi: float, n: int) -> np.ndarray:
    if n == 1 or hi == lo:
        return np.array([0.5 * (lo + hi)])
    return np.linspace(lo, hi, n)


def _deg(x: float) -> str:
    return f"{math.degrees(x):.3g}°"


def _fixed(spec) -> OrientationSamples:
    rpy = np.array([o.rpy for o in spec.orientations], dtype=float)
    labels = []
    for k, o in enumerate(spec.orientations):
        labels.append(o.label or f"orientation {k + 1}")
    return OrientationSamples(rpy, labels, "fixed orientations", "fixed")


def _tilt_cone(spec) -> OrientationSamples:
    cone = spec.orientation_set.tilt_cone
    lo, hi = cone.yaw
    if cone.grid is not None:
        g = cone.grid
        tilts, azims = [0.0], [0.0]
        for k in range(1, g.tilt + 1):
            for j in range(g.azimuth):
                tilts.append(cone.max_tilt * k / g.tilt)
                azims.append(2 * math.pi * j / g.azimuth)
        tilt = np.repeat(tilts, g.yaw)
        azim = np.repeat(azims, g.yaw)
        tors = np.tile(_spread(lo, hi, g.yaw), len(tilts))
        how = f"grid {g.tilt} tilt x {g.azimuth} azimuth x {g.yaw} yaw"
    else:
        from scipy.stats import qmc

        u = qmc.Sobol(3, scramble=True, seed=cone.sobol.seed).random(cone.sobol.count)
        # Uniform in solid angle inside the cone: cos(tilt) uniform.
        tilt = np.arccos(1 - u[:, 0] * (1 - math.cos(cone.max_tilt)))
        azim = 2 * math.pi * u[:, 1]
        tors = lo + (hi - lo) * u[:, 2]
        how = f"{cone.sobol.count} Sobol points (seed {cone.sobol.seed})"
    rpy = tilt_torsion_rpy(tilt, azim, tors)
    desc = (f"tilt cone: tilt <= {_deg(cone.max_tilt)}, yaw (torsion) in "
            f"[{_deg(lo)}, {_deg(hi)}]; {how}")
    labels = [f"tilt {_deg(t)} az {_deg(a)} yaw {_deg(p)}" for t, a, p in zip(tilt, azim, tors,
                                                                            strict=True)]
    return OrientationSamples(rpy, labels, desc, "tilt_cone",
                              {"tilt": tilt, "azimuth": azim, "torsion": tors})


def _rpy_box(spec) -> OrientationSamples:
    box = spec.orientation_set.rpy_box
    if box.grid is not None:
        g = box.grid
        axes = [_spread(*box.roll, g.roll), _spread(*box.pitch, g.pitch),
                _spread(*box.yaw, g.yaw)]
        rpy = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        how = f"grid {g.roll} x {g.pitch} x {g.yaw}"
    else:
        from scipy.stats import qmc

        u = qmc.Sobol(3, scramble=True, seed=box.sobol.seed).random(box.sobol.count)
        lo = np.array([box.roll[0], box.pitch[0], box.yaw[0]])
        hi = np.array([box.roll[1], box.pitch[1], box.yaw[1]])
        rpy = lo + u * (hi - lo)
        how = f"{box.sobol.count} Sobol points (seed {box.sobol.seed})"
    desc = (f"roll in [{_deg(box.roll[0])}, {_deg(box.roll[1])}], pitch in "
            f"[{_deg(box.pitch[0])}, {_deg(box.pitch[1])}], yaw in [{_deg(box.yaw[0])}, "
            f"{_deg(box.yaw[1])}]; {how}")
    labels = [f"rpy ({_deg(a)}, {_deg(b)}, {_deg(c)})" for a, b, c in rpy]
    return OrientationSamples(rpy, labels, desc, "rpy_box")


# The orientation variants of the workspace family.
ORIENTATION_SETS: dict[str, Callable] = {"fixed": _fixed, "tilt_cone": _tilt_cone,
                                         "rpy_box": _rpy_box}


def sample_orientations(spec) -> OrientationSamples:
    """The orientations of a :class:`~rss6opt.config.workspace.WorkspaceSpec`."""
    if spec.orientation_set is None:
        return ORIENTATION_SETS["fixed"](spec)
    kind = "tilt_cone" if spec.orientation_set.tilt_cone is not None else "rpy_box"
    return ORIENTATION_SETS[kind](spec)


# ---------------------------------------------------------------------------- batch evaluation
class BufferedMap:
    """Evaluate a Function over many columns without a Python loop per column.

    The Function's first input is mapped over batches of ``chunk`` columns; the other inputs are
    the same for the whole batch. Each batch is one call of the mapped Function through a
    CasADi ``FunctionBuffer`` that reads and writes the numpy arrays in place (no DM copies).
    The columns left after the full batches go in batches of ``SMALL_BATCH`` (the last one
    padded). ``backend="casadi_jit"`` compiles each mapped Function with CasADi's JIT and the
    system C compiler (gcc) into a temporary directory removed with this object.
    """

    def __init__(self, function: ca.Function, chunk: int = 65536, backend: str = "casadi"):
        if backend not in ("casadi", "casadi_jit"):
            raise ValueError(f"backend must be 'casadi' or 'casadi_jit', got {backend!r}")
        self.function = function
        self.chunk = int(chunk)
        self.backend = backend
        self.evaluations = 0
        self._maps: dict[int, tuple] = {}
        self._tmpdir: str | None = None
        self._n_in = function.n_in()

    def _mapped(self, size: int):
        if size not in self._maps:
            f = self.function
            fixed = list(range(1, self._n_in))
            mapped = f.map(f"{f.name()}_batch", "serial", size, fixed, [])
            if self.backend == "casadi_jit":
                if self._tmpdir is None:
                    self._tmpdir = tempfile.mkdtemp(prefix="rss6opt_jit_")
                    weakref.finalize(self, shutil.rmtree, self._tmpdir, True)
                ins = [ca.MX.sym(f.name_in(i), mapped.sparsity_in(i)) for i in range(self._n_in)]
                mapped = ca.Function(
                    f"{f.name()}_batch_jit", ins, mapped.call(ins), f.name_in(), f.name_out(),
                    # The temporary directory is removed with this object, not by CasADi.
                    {"jit": True, "compiler": "shell", "jit_cleanup": False,
                     "jit_options": {"flags": ["-O2"], "directory": self._tmpdir,
                                     "cleanup": False, "verbose": False}},
                )
            buf, run = mapped.buffer()
            self._maps[size] = (mapped, buf, run)
        return self._maps[size]

    def __call__(self, columns: np.ndarray, *fixed) -> list[np.ndarray]:
        """Outputs ``(N, n_out_i)`` for ``columns`` ``(N, n_in_0)``; ``fixed`` as the Function
        takes them (matrices in numpy layout)."""
        f = self.function
        cols = np.ascontiguousarray(columns, dtype=float).reshape(-1, f.nnz_in(0))
        n = len(cols)
        outs = [np.empty((n, f.nnz_out(j))) for j in range(f.n_out())]
        # Column-major nonzeros of each fixed input: the C-order buffer of its transpose.
        fixed_c = [np.ascontiguousarray(np.asarray(x, float).reshape(
            f.size1_in(i + 1), f.size2_in(i + 1)).T) for i, x in enumerate(fixed)]
        k = 0
        while k < n:
            size = self.chunk if n - k >= self.chunk else min(self.chunk, SMALL_BATCH)
            _, buf, run = self._mapped(size)
            for i, x in enumerate(fixed_c):
                buf.set_arg(i + 1, memoryview(x))
            m = min(size, n - k)
            if m == size:
                buf.set_arg(0, memoryview(cols[k:k + size]))
                for j, o in enumerate(outs):
                    buf.set_res(j, memoryview(o[k:k + size]))
                run()
            else:  # a partial batch: pad with its first column
                pin = np.empty((size, cols.shape[1]))
                pin[:m] = cols[k:k + m]
                pin[m:] = cols[k]
                pouts = [np.empty((size, o.shape[1])) for o in outs]
                buf.set_arg(0, memoryview(pin))
                for j, o in enumerate(pouts):
                    buf.set_res(j, memoryview(o))
                run()
                for o, po in zip(outs, pouts, strict=True):
                    o[k:k + m] = po[:m]
            k += m
        self.evaluations += n
        return outs


def reachability_batch(kinematics: Kinematics, poses: np.ndarray, chunk: int = 65536,
                       backend: str = "casadi") -> np.ndarray:
    """``c_i`` ``(N, 6)`` of poses ``(N, 6)`` by ``Kinematics.reachability`` over batches.

    Chain i reaches pose n iff ``|c[n, i]| ≤ 1``. For repeated calls keep a
    :class:`BufferedMap` of ``kinematics.reachability`` instead (it caches the mapped
    Functions).
    """
    return BufferedMap(kinematics.reachability, chunk, backend)(poses)[0]


# ---------------------------------------------------------------------------- margin Function
@dataclass(frozen=True)
class ChainConditions:
    """Branch and θ limits of the workspace (SPEC.md: θ relative to θ0, in (−π, π]).

    ``branch`` is six ±1 (the IK branch whose angle must be within the limits) or ``None``
    for either branch; ``lower``/``upper`` are ``None`` without limits.
    """

    branch: np.ndarray | None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None

    @property
    def limited(self) -> np.ndarray:
        if self.lower is None:
            return np.zeros(6, bool)
        return ~((self.lower <= -math.pi) & (self.upper >= math.pi))


class WorkspaceMargins:
    """Named SX Functions of the workspace margin and a fast batch evaluator.

    Parameters
    ----------
    kinematics
        The robot's :class:`~rss6opt.kinematics.Kinematics`.
    conditions
        Branch and θ limits.
    backend
        ``"casadi"`` (SX virtual machine) or ``"casadi_jit"`` (the mapped Function compiled by
        CasADi's JIT with the system C compiler).
    chunk
        Positions per batch call.

    Attributes
    ----------
    function
        ``workspace_margin(position[3], arms[3x6]) -> chain_margin[6]``: ``arms`` are the
        moment arms ``R a_i`` (mm, world frame) of the orientation, so a batch over positions
        of one orientation passes them once.
    detail
        ``workspace_margin_detail(position, arms) -> reach_margin, limit_margin, theta_plus,
        theta_minus, c`` (θ relative to θ0, wrapped to (−π, π]).
    """

    def __init__(self, kinematics: Kinematics, conditions: ChainConditions,
                 backend: str = "casadi", chunk: int = 65536):
        self.kinematics = kinematics
        self.conditions = conditions
        self.backend = backend
        self.chunk = int(chunk)
        t = ca.SX.sym("position", 3)
        arms = ca.SX.sym("arms", 3, 6)
        A = arms + ca.repmat(t, 1, 6)
        psi, alpha, c = kinematics.ik_parts_from_joints_expr(A)
        reach = 1 - ca.fabs(c)
        theta0 = ca.DM(kinematics.geometry.theta0)
        plus = wrap_angle(psi + alpha - theta0)
        minus = wrap_angle(psi - alpha - theta0)
        limit = self._limit_expr(plus, minus)
        chain = reach if limit is None else ca.fmin(reach, limit)
        self.function = ca.Function("workspace_margin", [t, arms], [chain],
                                    ["position", "arms"], ["chain_margin"])
        limit_out = ca.DM.ones(6) * NO_LIMIT if limit is None else limit
        self.detail = ca.Function(
            "workspace_margin_detail", [t, arms], [reach, limit_out, plus, minus, c],
            ["position", "arms"],
            ["reach_margin", "limit_margin", "theta_plus", "theta_minus", "c"],
        )
        self._batch = BufferedMap(self.function, self.chunk, backend)

    def _limit_expr(self, plus, minus):
        cond = self.conditions
        if cond.lower is None or not np.any(cond.limited):
            return None
        lo, hi = ca.DM(cond.lower), ca.DM(cond.upper)
        lim_plus = ca.fmin(plus - lo, hi - plus)
        lim_minus = ca.fmin(minus - lo, hi - minus)
        if cond.branch is None:
            lim = ca.fmax(lim_plus, lim_minus)
        else:
            b = ca.DM(cond.branch)
            lim = ca.if_else(b > 0, lim_plus, lim_minus)
        free = ca.DM(~cond.limited)
        return ca.if_else(free, NO_LIMIT, lim)

    # ------------------------------------------------------------------ batch evaluation
    def arms(self, rpy) -> np.ndarray:
        """Moment arms ``R a_i`` (3×6, mm) of the orientation ``[roll, pitch, yaw]``."""
        pose = np.r_[0.0, 0.0, 0.0, np.asarray(rpy, float).reshape(3)]
        return np.array(self.kinematics.platform_joints(pose))

    def chain_margins(self, positions: np.ndarray, arms: np.ndarray) -> np.ndarray:
        """Chain margins ``(N, 6)`` of positions ``(N, 3)`` (mm) at one orientation's arms
        (3×6, mm), through a :class:`BufferedMap` of :attr:`function`."""
        return self._batch(positions, np.asarray(arms, float).reshape(3, 6))[0]

    @property
    def evaluations(self) -> int:
        """Positions evaluated so far."""
        return self._batch.evaluations

    def margin(self, positions: np.ndarray, arms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(m, chain)``: ``m = min_i m_i`` (N,) and the (0-based) chain attaining it."""
        cm = self.chain_margins(positions, arms)
        return cm.min(axis=1), np.argmin(cm, axis=1).astype(np.int8)

    def details(self, positions: np.ndarray, rpy: np.ndarray) -> dict[str, np.ndarray]:
        """Every output of :attr:`detail` for positions ``(N, 3)`` and orientations ``(N, 3)``."""
        positions = np.asarray(positions, float).reshape(-1, 3)
        rpy = np.broadcast_to(np.asarray(rpy, float), positions.shape)
        n = len(positions)
        if n == 0:
            return {k: np.zeros((0, 6)) for k in self.detail.name_out()}
        poses = np.c_[np.zeros((n, 3)), rpy].T
        arms = np.array(self.kinematics.platform_joints.map(n)(poses))  # 3 x 6n
        f = self.detail.map(n)
        out = f(positions.T, arms)
        return {name: np.array(v).T for name, v in zip(self.detail.name_out(), out,
                                                        strict=True)}


def conditions_from_spec(spec, working_mode: np.ndarray) -> ChainConditions:
    """:class:`ChainConditions` of a spec's ``constraints`` (branch resolved to six signs)."""
    cons = spec.constraints
    if cons.branch == "any":
        branch = None
    elif cons.branch == "working_mode":
        branch = np.asarray(working_mode, int)
    else:
        branch = np.asarray(cons.branch, int)
    if cons.theta_limits is None:
        return ChainConditions(branch)
    lim = np.array(cons.theta_limits, float)
    return ChainConditions(branch, lim[:, 0], lim[:, 1])


# ---------------------------------------------------------------------------- grids
@dataclass
class Grid:
    """Fixed-interval grid ``center + (i, j, k)·step`` within the region (mm)."""

    center: np.ndarray
    step: float
    offsets: tuple[np.ndarray, np.ndarray, np.ndarray]

    @classmethod
    def from_region(cls, center, ranges, step: float) -> Grid:
        offs = []
        for lo, hi in ranges:
            k0, k1 = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
            offs.append(step * np.arange(k0, k1 + 1))
        return cls(np.asarray(center, float), float(step), tuple(offs))

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(len(o) for o in self.offsets)  # type: ignore[return-value]

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def center_index(self) -> tuple[int, int, int]:
        return tuple(int(np.argmin(np.abs(o))) for o in self.offsets)  # type: ignore

    def axes(self) -> list[np.ndarray]:
        """Absolute node coordinates per axis (mm)."""
        return [self.center[d] + self.offsets[d] for d in range(3)]

    def positions(self) -> np.ndarray:
        """All nodes ``(N, 3)``, C order over ``(i, j, k)``."""
        X, Y, Z = np.meshgrid(*self.axes(), indexing="ij")
        return np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the node span (mm)."""
        ax = self.axes()
        return np.array([a[0] for a in ax]), np.array([a[-1] for a in ax])


def iter_orientation_margins(margins: WorkspaceMargins, positions: np.ndarray,
                             orientations: OrientationSamples, progress=None
                             ) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
    """Yield ``(o, m, chain)`` for every orientation: margins of all positions at it."""
    for o in range(len(orientations)):
        m, chain = margins.margin(positions, margins.arms(orientations.rpy[o]))
        if progress is not None:
            progress.update(1)
        yield o, m, chain


# ---------------------------------------------------------------------------- volumes
def line_volume(M: np.ndarray, step: float, axis: int) -> float:
    """Volume (mm³) of ``{M ≥ 0}`` from node values: exact lengths along grid lines.

    Along each grid line parallel to ``axis`` the inside length is integrated with ``M``
    interpolated linearly between nodes (a crossing edge contributes ``M_in / (M_in − M_out)``
    of a step); the lines are summed with weight ``step²``.
    """
    a = np.moveaxis(M, axis, -1)
    m0, m1 = a[..., :-1], a[..., 1:]
    in0, in1 = m0 >= 0, m1 >= 0
    frac = np.where(in0 & in1, 1.0, 0.0)
    cross = in0 != in1
    with np.errstate(divide="ignore", invalid="ignore"):
        m_in = np.where(in0, m0, m1)
        m_out = np.where(in0, m1, m0)
        f = m_in / (m_in - m_out)
    frac = np.where(cross, f, frac)
    return float(frac.sum()) * step**3


def grid_volume(M: np.ndarray, step: float) -> float:
    """Mean of :func:`line_volume` along x, y and z (mm³)."""
    return float(np.mean([line_volume(M, step, ax) for ax in range(3)]))


def grid_volume_estimate(M: np.ndarray, step: float) -> dict:
    """Grid volume with its error estimate.

    ``error_mm3`` is the largest difference to the 8 grids of twice the step that the nodes
    contain (offsets 0/1 per axis): a conservative estimate of the error for any convergence
    order ≥ 1. ``count_volume_mm3`` is the paper's fixed-interval count (inside nodes × step³).
    """
    v = grid_volume(M, step)
    coarse = []
    for o in np.ndindex(2, 2, 2):
        sub = M[o[0]::2, o[1]::2, o[2]::2]
        if min(sub.shape) >= 2:
            coarse.append(grid_volume(sub, 2 * step))
    err = float(max(abs(v - c) for c in coarse)) if coarse else float("nan")
    return {"volume_mm3": v, "error_mm3": err, "count_volume_mm3": float((M >= 0).sum())
            * step**3, "inside_nodes": int((M >= 0).sum()), "nodes": int(M.size),
            "step_mm": step}


def grid_convergence(M: np.ndarray, step: float, levels: int = 4) -> list[dict]:
    """Grid volume at steps ``step·2^k`` (subgrids of the same nodes), coarse to fine."""
    rows = []
    for k in range(levels):
        sub = M[:: 2**k, :: 2**k, :: 2**k]
        if min(sub.shape) < 4:
            break
        rows.append(grid_volume_estimate(sub, step * 2**k))
    return rows[::-1]


def student_t975(dof: int) -> float:
    """Two-sided 95 % Student-t factor."""
    from scipy.stats import t

    return float(t.ppf(0.975, dof))


def monte_carlo_volume(inside: Callable[[np.ndarray], np.ndarray], lower: np.ndarray,
                       upper: np.ndarray, count: int, replicates: int, seed: int) -> dict:
    """Randomised-QMC volume (mm³): ``replicates`` independent scrambled Sobol sets.

    The estimate is the mean of the replicates' box-volume × inside fraction; ``error_mm3``
    is the 95 % half-width ``t(R−1) · s / √R`` over the R replicates. ``convergence`` gives
    the same for the first ``n`` points of each replicate (Sobol prefixes of length 2^k keep
    their balance).
    """
    from scipy.stats import qmc

    per = count // replicates
    mexp = int(round(math.log2(per)))
    vbox = float(np.prod(upper - lower))
    seeds = np.random.SeedSequence(seed).spawn(replicates)
    sizes = [2**k for k in range(6, mexp + 1)]
    fractions = np.zeros((replicates, len(sizes)))
    for r in range(replicates):
        u = qmc.Sobol(3, scramble=True, seed=np.random.default_rng(seeds[r])).random_base2(mexp)
        hit = inside(lower + u * (upper - lower))
        csum = np.cumsum(hit)
        fractions[r] = [csum[n - 1] / n for n in sizes]
    tf = student_t975(replicates - 1)
    rows = []
    for j, n in enumerate(sizes):
        v = vbox * fractions[:, j]
        se = float(np.std(v, ddof=1) / math.sqrt(replicates))
        rows.append({"count": n * replicates, "volume_mm3": float(np.mean(v)),
                     "stderr_mm3": se, "error_mm3": tf * se})
    out = dict(rows[-1])
    out.update({"replicates": replicates, "seed": seed, "box_volume_mm3": vbox,
                "convergence": rows})
    return out


# ---------------------------------------------------------------------------- boundary
@dataclass
class BoundaryPoints:
    """Zero crossings of the margin on grid edges, refined by regula falsi.

    ``inner`` points have ``m ≥ 0`` (reachable, on the boundary to within ``gap``), ``outer``
    points ``m < 0`` (unreachable); both on the same edge, ``gap`` (mm) apart, and ``edge`` is
    the edge's unit direction from inside to outside. ``orientation``
    is the index of the orientation whose margin was refined; ``chain`` (0-based) and
    ``bound`` (``0`` reach ``|c| = 1``, ``1`` θ min, ``2`` θ max) say what bounds there.
    """

    inner: np.ndarray
    outer: np.ndarray
    gap: np.ndarray
    orientation: np.ndarray
    edge: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    chain: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int8))
    bound: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int8))

    def __len__(self) -> int:
        return len(self.inner)


def crossing_edges(inside: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flat node indices ``(a, b)`` of grid edges with ``a`` inside and ``b`` outside."""
    idx = np.arange(inside.size).reshape(inside.shape)
    ins_a, outs_b = [], []
    for ax in range(3):
        sl0 = [slice(None)] * 3
        sl1 = [slice(None)] * 3
        sl0[ax] = slice(0, -1)
        sl1[ax] = slice(1, None)
        i0, i1 = inside[tuple(sl0)], inside[tuple(sl1)]
        n0, n1 = idx[tuple(sl0)], idx[tuple(sl1)]
        fwd = i0 & ~i1
        bwd = ~i0 & i1
        ins_a += [n0[fwd], n1[bwd]]
        outs_b += [n1[fwd], n0[bwd]]
    return np.concatenate(ins_a), np.concatenate(outs_b)


def refine_crossings(f: Callable[[np.ndarray], np.ndarray], pa: np.ndarray, pb: np.ndarray,
                     fa: np.ndarray, fb: np.ndarray, iterations: int = BOUNDARY_ITERATIONS
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Illinois regula falsi on segments ``pa`` (f ≥ 0) → ``pb`` (f < 0), vectorised.

    Returns ``(inner, outer, gap)``: the bracket's ends after ``iterations`` steps.
    """
    s_in = np.zeros(len(pa))
    s_out = np.ones(len(pa))
    f_in, f_out = fa.astype(float).copy(), fb.astype(float).copy()
    side = np.zeros(len(pa), np.int8)  # which end was kept last (+1 inner, -1 outer)
    d = pb - pa
    for _ in range(iterations):
        if len(pa) == 0:
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            s = s_in - f_in * (s_out - s_in) / (f_out - f_in)
        bad = ~np.isfinite(s) | (s <= s_in) | (s >= s_out)
        s = np.where(bad, 0.5 * (s_in + s_out), s)
        fs = f(pa + s[:, None] * d)
        go_in = fs >= 0
        # Illinois: halve the value kept twice in a row so the other end moves too.
        keep_out = go_in & (side == -1)
        keep_in = ~go_in & (side == 1)
        f_out = np.where(keep_out, 0.5 * f_out, f_out)
        f_in = np.where(keep_in, 0.5 * f_in, f_in)
        s_in = np.where(go_in, s, s_in)
        f_in = np.where(go_in, fs, f_in)
        s_out = np.where(go_in, s_out, s)
        f_out = np.where(go_in, f_out, fs)
        side = np.where(go_in, -1, 1).astype(np.int8)
    step_len = np.linalg.norm(d, axis=1)
    return (pa + s_in[:, None] * d, pa + s_out[:, None] * d, (s_out - s_in) * step_len)


def boundary_of_orientation(margins: WorkspaceMargins, positions: np.ndarray,
                            arms: np.ndarray, m: np.ndarray, shape: tuple[int, int, int],
                            orientation: int) -> BoundaryPoints:
    """Boundary points of one constant-orientation workspace from its node margins ``m``."""
    a, b = crossing_edges((m >= 0).reshape(shape))
    inner, outer, gap = refine_crossings(
        lambda p: margins.margin(p, arms)[0], positions[a], positions[b], m[a], m[b])
    return BoundaryPoints(inner, outer, gap, np.full(len(a), orientation, np.int32),
                          edge_directions(positions[a], positions[b]))


def edge_directions(pa: np.ndarray, pb: np.ndarray) -> np.ndarray:
    """Unit vectors from ``pa`` to ``pb``."""
    d = pb - pa
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def label_boundary(margins: WorkspaceMargins, bp: BoundaryPoints, rpy_all: np.ndarray
                   ) -> BoundaryPoints:
    """Fill ``chain`` and ``bound`` of boundary points from the detail Function."""
    if len(bp) == 0:
        bp.chain = np.zeros(0, np.int8)
        bp.bound = np.zeros(0, np.int8)
        return bp
    det = margins.details(bp.inner, rpy_all[bp.orientation])
    reach, limit = det["reach_margin"], det["limit_margin"]
    chain_m = np.minimum(reach, limit)
    chain = np.argmin(chain_m, axis=1)
    rows = np.arange(len(chain))
    by_limit = limit[rows, chain] < reach[rows, chain]
    bound = np.zeros(len(chain), np.int8)
    cond = margins.conditions
    if np.any(by_limit) and cond.lower is not None:
        branch = cond.branch
        th = det["theta_plus"] if branch is None else np.where(
            np.asarray(branch)[None, :] > 0, det["theta_plus"], det["theta_minus"])
        t = th[rows, chain]
        to_min = np.abs(t - cond.lower[chain]) <= np.abs(cond.upper[chain] - t)
        bound = np.where(by_limit, np.where(to_min, 1, 2), 0).astype(np.int8)
    bp.chain = chain.astype(np.int8)
    bp.bound = bound
    return bp


def concat_boundaries(parts: list[BoundaryPoints]) -> BoundaryPoints:
    """One :class:`BoundaryPoints` of several."""
    if not parts:
        z3 = np.zeros((0, 3))
        return BoundaryPoints(z3, z3, np.zeros(0), np.zeros(0, np.int32))
    return BoundaryPoints(*(np.concatenate([getattr(p, k) for p in parts]) for k in
                            ("inner", "outer", "gap", "orientation", "edge", "chain",
                             "bound")))


# ---------------------------------------------------------------------------- inscribed shapes
def _prefix_sum3(x: np.ndarray) -> np.ndarray:
    s = np.zeros(tuple(n + 1 for n in x.shape), np.int64)
    s[1:, 1:, 1:] = x.cumsum(0).cumsum(1).cumsum(2)
    return s


def _box_sum(s: np.ndarray, lo, hi) -> int:
    (a0, b0, c0), (a1, b1, c1) = lo, (hi[0] + 1, hi[1] + 1, hi[2] + 1)
    return int(s[a1, b1, c1] - s[a0, b1, c1] - s[a1, b0, c1] - s[a1, b1, c0]
               + s[a0, b0, c1] + s[a0, b1, c0] + s[a1, b0, c0] - s[a0, b0, c0])


def largest_centered_box(inside: np.ndarray, center: tuple[int, int, int], step: float,
                         cube: bool = False) -> np.ndarray | None:
    """Half-widths (mm) of the largest-volume axis-aligned box centred on the ``center`` node
    whose grid nodes are all inside (``cube``: equal half-widths). ``None`` if the centre is
    outside."""
    if not inside[center]:
        return None
    s = _prefix_sum3(~inside)
    ci, cj, ck = center
    ni, nj, nk = inside.shape
    pmax = min(ci, ni - 1 - ci)
    qmax = min(cj, nj - 1 - cj)
    rmax = min(ck, nk - 1 - ck)

    def ok(p, q, r):
        return _box_sum(s, (ci - p, cj - q, ck - r), (ci + p, cj + q, ck + r)) == 0

    if cube:
        best = 0
        for p in range(1, min(pmax, qmax, rmax) + 1):
            if not ok(p, p, p):
                break
            best = p
        return np.full(3, best * step)
    best, best_pqr = -1.0, (0, 0, 0)
    for p in range(0, pmax + 1):
        if not ok(p, 0, 0):
            break
        for q in range(0, qmax + 1):
            if not ok(p, q, 0):
                break
            lo_r, hi_r = 0, rmax  # largest r with ok(p, q, r): monotone in r
            while lo_r < hi_r:
                mid = (lo_r + hi_r + 1) // 2
                if ok(p, q, mid):
                    lo_r = mid
                else:
                    hi_r = mid - 1
            vol = p * q * lo_r
            if vol > best:
                best, best_pqr = vol, (p, q, lo_r)
    return np.array(best_pqr, float) * step


def largest_centered_cylinder(inside: np.ndarray, center: tuple[int, int, int], step: float
                              ) -> tuple[float, float] | None:
    """``(radius, half_height)`` (mm) of the largest vertical cylinder centred on the centre
    node whose grid nodes are all inside; ``None`` if the centre is outside."""
    if not inside[center]:
        return None
    ci, cj, ck = center
    ni, nj, nk = inside.shape
    best, best_rh = -1.0, (0.0, 0.0)
    outside = ~inside
    pmax = min(ci, ni - 1 - ci, cj, nj - 1 - cj)
    for p in range(0, pmax + 1):
        di, dj = np.nonzero(np.add.outer(np.arange(-p, p + 1) ** 2,
                                         np.arange(-p, p + 1) ** 2) <= p * p)
        bad_layer = outside[ci - p + di, cj - p + dj, :].any(axis=0)
        if bad_layer[ck]:
            break
        up = np.argmax(bad_layer[ck:]) if bad_layer[ck:].any() else nk - ck
        down = np.argmax(bad_layer[ck::-1]) if bad_layer[ck::-1].any() else ck + 1
        r = min(up, down) - 1
        vol = p * p * r
        if vol > best:
            best, best_rh = vol, (p * step, r * step)
    return best_rh


def box_samples(center: np.ndarray, half: np.ndarray, n_face: int = 24, n_inner: int = 4096,
                seed: int = 0) -> np.ndarray:
    """Points on the six faces (grids) and inside (Sobol) of a box (mm)."""
    from scipy.stats import qmc

    g = np.linspace(-1, 1, n_face)
    U, V = np.meshgrid(g, g, indexing="ij")
    u, v = U.ravel(), V.ravel()
    pts = []
    for ax in range(3):
        o1, o2 = [d for d in range(3) if d != ax]
        for sgn in (-1.0, 1.0):
            p = np.zeros((u.size, 3))
            p[:, ax] = sgn
            p[:, o1], p[:, o2] = u, v
            pts.append(p)
    inner = 2 * qmc.Sobol(3, scramble=True, seed=seed).random(n_inner) - 1
    pts.append(inner)
    return center + np.concatenate(pts) * half


def cylinder_samples(center: np.ndarray, radius: float, half_height: float, n: int = 48,
                     n_inner: int = 4096, seed: int = 0) -> np.ndarray:
    """Points on the side and caps and inside (Sobol) of a vertical cylinder (mm)."""
    from scipy.stats import qmc

    az = np.linspace(0, 2 * np.pi, n, endpoint=False)
    zz = np.linspace(-1, 1, n // 2)
    A, Z = np.meshgrid(az, zz, indexing="ij")
    side = np.c_[radius * np.cos(A.ravel()), radius * np.sin(A.ravel()), half_height * Z.ravel()]
    rr = np.sqrt(np.linspace(0, 1, n // 4))
    R_, A2 = np.meshgrid(rr, az, indexing="ij")
    cap = np.c_[radius * R_.ravel() * np.cos(A2.ravel()), radius * R_.ravel() * np.sin(A2.ravel())]
    caps = [np.c_[cap, np.full(len(cap), s * half_height)] for s in (-1.0, 1.0)]
    u = qmc.Sobol(3, scramble=True, seed=seed).random(n_inner)
    r = radius * np.sqrt(u[:, 0])
    a = 2 * np.pi * u[:, 1]
    inner = np.c_[r * np.cos(a), r * np.sin(a), half_height * (2 * u[:, 2] - 1)]
    return center + np.concatenate([side] + caps + [inner])


def verified_shape(inside_fn: Callable[[np.ndarray], np.ndarray], sampler: Callable[[float],
                   np.ndarray], max_shrinks: int = 20, factor: float = 0.98
                   ) -> tuple[float, bool, int]:
    """Largest scale ``factor^k`` (k ≤ max_shrinks) at which every sample is inside.

    ``sampler(scale)`` returns the points of the shape scaled about its centre. Returns
    ``(scale, verified, n_samples)``.
    """
    scale = 1.0
    n = 0
    for _ in range(max_shrinks + 1):
        pts = sampler(scale)
        n = len(pts)
        if np.all(inside_fn(pts)):
            return scale, True, n
        scale *= factor
    return scale, False, n


# ---------------------------------------------------------------------------- misc
def clipped_faces(inside: np.ndarray) -> list[str]:
    """Faces of the grid box that inside nodes touch (``'x-'``, ``'z+'``, ...)."""
    faces = []
    for ax, name in enumerate("xyz"):
        a = np.moveaxis(inside, ax, 0)
        if a[0].any():
            faces.append(f"{name}-")
        if a[-1].any():
            faces.append(f"{name}+")
    return faces


def components(inside: np.ndarray) -> int:
    """Number of face-connected components of the inside nodes."""
    from scipy import ndimage

    return int(ndimage.label(inside)[1])


def bounding_box(points: np.ndarray) -> dict | None:
    """Axis-aligned bounding box of points (mm)."""
    if len(points) == 0:
        return None
    lo, hi = points.min(axis=0), points.max(axis=0)
    return {"min_mm": lo, "max_mm": hi, "size_mm": hi - lo}

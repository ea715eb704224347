"""Design sweeps: solve a base problem over a grid or Sobol set of geometry parameters.

Each point is one task: the base problem(s) with the robot modified by the point's parameters,
built, solved and reduced to a record of figures. Records are stored one file per point as they
finish (atomically), keyed by a hash of everything that defines the point, so an interrupted
sweep resumes without recomputing. Tasks run on Dask (a LocalCluster by default, or an existing
scheduler) or serially.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import qmc

from ..config import (
    PROBLEM_KINDS,
    ProblemBase,
    RobotConfig,
    load_problem,
    load_robot_config,
    problem_source,
)
from ..config.sweep import PARAMETER_UNITS, SweepProblem
from ..errors import InputError, ProblemFileError, Rss6optError
from ..progress import progress as progress_bar
from ..results import to_jsonable, write_json_atomic
from ..solve import Result, Status
from . import range_problem
from .workspace import problem as workspace_problem

# The build and solve steps of the kinds a sweep can run (the same as their registered jobs').
BASE_STEPS = {"max_range": (range_problem.build, range_problem.solve),
              "workspace": (workspace_problem.build, workspace_problem.solve)}
SWEEPABLE = tuple(BASE_STEPS)


# ---------------------------------------------------------------------------- geometry edits
def _pairs(angles: np.ndarray) -> list[tuple[int, int]]:
    """Pair each joint with its angular nearest neighbour (mutual nearest pairs)."""
    diff = np.abs(np.angle(np.exp(1j * (angles[:, None] - angles[None, :]))))
    np.fill_diagonal(diff, np.inf)
    nearest = np.argmin(diff, axis=1)
    pairs = sorted({tuple(sorted((i, int(nearest[i])))) for i in range(len(angles))
                    if nearest[nearest[i]] == i})
    if len(pairs) != 3:
        raise InputError("pair angle: the joints do not form three mutual nearest pairs "
                         "(a hexagon of three joint pairs is needed)")
    return pairs


def _set_radius(points: np.ndarray, radius: float) -> np.ndarray:
    c = points[:, :2].mean(axis=0)
    rel = points[:, :2] - c
    mean_r = float(np.mean(np.linalg.norm(rel, axis=1)))
    if mean_r < 1e-9:
        raise InputError("radius: the joints all lie on the centre; nothing to scale")
    out = points.copy()
    out[:, :2] = c + rel * (radius / mean_r)
    return out


def _set_pair_angle(points: np.ndarray, angle: float) -> np.ndarray:
    c = points[:, :2].mean(axis=0)
    rel = points[:, :2] - c
    r = np.linalg.norm(rel, axis=1)
    ang = np.arctan2(rel[:, 1], rel[:, 0])
    out = points.copy()
    for i, j in _pairs(ang):
        mid = np.angle(np.exp(1j * ang[i]) + np.exp(1j * ang[j]))
        # Keep which joint of the pair is on which side of the pair's centre line.
        si = np.sign(np.angle(np.exp(1j * (ang[i] - mid)))) or -1.0
        for k, s in ((i, si), (j, -si)):
            a = mid + s * angle / 2
            out[k, :2] = c + r[k] * np.array([np.cos(a), np.sin(a)])
    return out


def apply_parameters(robot: RobotConfig, params: dict[str, float],
                     working_mode: np.ndarray) -> RobotConfig:
    """A copy of ``robot`` with the sweep parameters applied (validated again).

    ``crank_length`` / ``rod_length`` (mm) set every chain's; ``base_radius`` /
    ``platform_radius`` (mm) scale the joints radially about their centroid to that mean
    radius; ``base_pair_angle`` / ``platform_pair_angle`` (rad) set the angle between the two
    joints of each hexagon pair about the pair's centre line; ``theta0_offset`` (rad) adds
    ``b_i δ`` to θ0,i (``b`` the working mode, so mirror-image chains stay mirror images).
    """
    data = robot.model_dump(mode="json")
    chains = data["geometry"]["chains"]
    base = np.array([c["base_joint"] for c in chains], float)
    plat = np.array([c["platform_joint"] for c in chains], float)
    for name, value in params.items():
        if name in ("crank_length", "rod_length"):
            for c in chains:
                c[name] = float(value)
        elif name == "base_radius":
            base = _set_radius(base, value)
        elif name == "platform_radius":
            plat = _set_radius(plat, value)
        elif name == "base_pair_angle":
            base = _set_pair_angle(base, value)
        elif name == "platform_pair_angle":
            plat = _set_pair_angle(plat, value)
        elif name == "theta0_offset":
            for c, b in zip(chains, working_mode, strict=True):
                c["theta0"] = float(c["theta0"] + b * value)
        else:  # unreachable: the schema restricts the names
            raise InputError(f"parameters: unknown parameter {name!r}")
    for c, b, a in zip(chains, base, plat, strict=True):
        c["base_joint"], c["platform_joint"] = b.tolist(), a.tolist()
    data["geometry"]["all_chains"] = {}
    data["name"] = f"{robot.name}_sweep"
    # A design point is another robot: the base robot's proper range is not its range.
    data.pop("proper_range", None)
    return load_robot_config(data)


# ---------------------------------------------------------------------------- points
def design_points(cfg: SweepProblem) -> list[dict[str, float]]:
    """The parameter values of every point (grid product, or a scrambled Sobol set)."""
    names = list(cfg.parameters)
    if cfg.design == "grid":
        axes = []
        for n in names:
            r = cfg.parameters[n]
            axes.append(list(r.values) if r.values is not None
                        else np.linspace(r.low, r.high, r.num).tolist())
        return [dict(zip(names, map(float, combo), strict=True))
                for combo in itertools.product(*axes)]
    low = np.array([cfg.parameters[n].low for n in names])
    high = np.array([cfg.parameters[n].high for n in names])
    u = qmc.Sobol(len(names), scramble=True, seed=cfg.seed).random(cfg.points)
    return [dict(zip(names, map(float, low + row * (high - low)), strict=True)) for row in u]


def _given(obj: Any) -> Any:
    """``obj`` without the mapping entries that are ``None`` (optional fields left out), so a
    new optional field of the schemas does not change the key of a point that does not use it."""
    if isinstance(obj, dict):
        return {k: _given(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, list):
        return [_given(v) for v in obj]
    return obj


def point_key(params: dict[str, float], bases: list[dict], robot: dict) -> str:
    """Hash of everything that defines a point's answer (params, base problems, robot)."""
    text = json.dumps(_given({"params": {k: round(v, 12) for k, v in sorted(params.items())},
                              "bases": bases, "robot": robot}), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def figures(kind: str, result: Result) -> dict[str, Any]:
    """The figures a sweep collects from one solve of a base problem."""
    v = result.values
    out: dict[str, Any] = {f"{kind}.status": result.status.value}
    if kind == "max_range" and "theta_max" in v:
        lo, hi = np.asarray(v["theta_min"]), np.asarray(v["theta_max"])
        ver = v.get("verification") or {}
        out.update({
            "max_range.objective": float(v["objective"]),
            "max_range.half_width_mean": float(np.mean(hi - lo) / 2),
            "max_range.theta_min": lo.tolist(), "max_range.theta_max": hi.tolist(),
            # How the range was verified ("sampled", "certified"), or False.
            "max_range.verified": v.get("verified") or False,
            "max_range.min_j1_margin": ver.get("min_j1_margin"),
            "max_range.min_det_margin": ver.get("min_det_margin"),
        })
    elif kind == "workspace" and v.get("workspaces"):
        # The first workspace of the file (its first orientation, or U_R): grid volume, with
        # the Monte Carlo estimate when the file asks for one.
        w = v["workspaces"][0]
        vol = w.get("volume", {})
        out["workspace.label"] = w.get("label")
        out["workspace.volume"] = vol.get("grid", {}).get("volume_mm3")
        if "monte_carlo" in vol:
            out["workspace.volume_mc"] = vol["monte_carlo"].get("volume_mm3")
        out["workspace.clipped"] = bool(w.get("clipped_faces"))
    return out


def run_point(task: dict) -> dict:
    """Solve one point (in a worker): every base problem with the point's robot.

    A failure of a design (no home pose, infeasible margins, a solver failure) is recorded in
    the returned record, not raised, so the sweep goes on.
    """
    t0 = time.perf_counter()
    record = {"key": task["key"], "index": task["index"], "params": task["params"],
              "status": "solved", "reason": "", "figures": {}, "worker": os.getpid()}
    try:
        for base in task["bases"]:
            kind = base["kind"]
            problem = PROBLEM_KINDS[kind].model_validate({**base, "robot": task["robot"]})
            build, solve = BASE_STEPS[kind]
            result = solve(build(problem))
            record["figures"].update(figures(kind, result))
            if not result.success:
                record["status"] = result.status.value
                record["reason"] = f"{kind}: {result.reason}"
    except Rss6optError as exc:
        record["status"], record["reason"] = "failed", f"{type(exc).__name__}: {exc}"
    record["seconds"] = time.perf_counter() - t0
    return record


# ---------------------------------------------------------------------------- store
class PointStore:
    """One JSON record per finished point in ``directory`` (``<key>.json``, written atomically)."""

    def __init__(self, directory: Path):
        self.directory = Path(directory)

    def load(self) -> dict[str, dict]:
        out = {}
        if self.directory.is_dir():
            for f in self.directory.glob("*.json"):
                try:
                    rec = json.loads(f.read_text())
                except (OSError, json.JSONDecodeError):
                    continue  # a foreign or damaged file: the point is simply solved again
                if rec.get("key") == f.stem:
                    out[f.stem] = rec
        return out

    def save(self, record: dict) -> None:
        write_json_atomic(self.directory / f"{record['key']}.json", record)


# ---------------------------------------------------------------------------- build / solve
@dataclass
class SweepBuilt:
    config: SweepProblem
    tasks: list[dict]
    names: list[str]
    base_kinds: list[str]
    store_dir: Path | None = None


def build(config: SweepProblem) -> SweepBuilt:
    """Load the base problems, apply the parameters to the robot for every point."""
    src = problem_source(config)
    here = src.parent if src else Path.cwd()
    bases_paths = config.base if isinstance(config.base, list) else [config.base]
    bases: list[ProblemBase] = []
    for i, rel in enumerate(bases_paths):
        path = here / rel
        if not path.exists():
            raise ProblemFileError(str(src), f"base[{i}]: problem file '{rel}' not found "
                                   f"(looked at {path})")
        base = load_problem(path)
        if base.kind not in SWEEPABLE:
            raise ProblemFileError(str(src), f"base[{i}]: a sweep runs {' or '.join(SWEEPABLE)}"
                                   f" problems, '{rel}' is kind {base.kind}")
        bases.append(base)
    from ..robot import Robot

    working_mode = Robot.from_config(config.robot).working_mode
    # `evaluation` (compiled C or SX) does not change a point's answer, so it is not in the key.
    base_dumps = [b.model_dump(mode="json", exclude={"robot", "output_dir", "name", "evaluation"})
                  for b in bases]
    # The default sampled verification keys a point as it did before the certificate existed
    # (its settings change nothing then); a certificate-verified base gets its own key.
    for d in base_dumps:
        v = d.get("verification")
        if isinstance(v, dict) and v.get("method") == "sampled":
            v.pop("method")
            v.pop("certificate", None)
    tasks = []
    for index, params in enumerate(design_points(config)):
        try:
            robot = apply_parameters(config.robot, params, working_mode)
        except ProblemFileError as exc:
            raise ProblemFileError(str(src), f"parameters: the point {params} gives an invalid "
                                   f"robot: {exc.messages[0]}") from None
        robot_dump = robot.model_dump(mode="json")
        tasks.append({"index": index, "params": params, "bases": base_dumps,
                      "robot": robot_dump, "key": point_key(params, base_dumps, robot_dump)})
    return SweepBuilt(config, tasks, list(config.parameters), [b.kind for b in bases])


def _dask_client(cluster_cfg):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError("cluster.executor: dask needs the 'distributed' package; install "
                         "rss6opt[sweep] or set cluster.executor: serial") from None
    if cluster_cfg.scheduler:
        return Client(cluster_cfg.scheduler, timeout="20s"), None
    cluster = LocalCluster(n_workers=cluster_cfg.n_workers,
                           threads_per_worker=cluster_cfg.threads_per_worker, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def execute(built: SweepBuilt, store: PointStore, progress: bool = False,
            client=None, on_record=None) -> tuple[dict[str, dict], int]:
    """Run the points not yet in ``store``; returns all records and how many were solved now.

    ``client`` may be a ``distributed.Client`` (tests pass their own); otherwise the file's
    cluster settings decide. ``on_record(record)`` is called as each point finishes.
    """
    done = store.load()
    todo = [t for t in built.tasks if t["key"] not in done]
    bar = progress_bar(total=len(built.tasks), desc="sweep", enabled=progress,
                       unit="point")
    bar.update(len(built.tasks) - len(todo))
    cfg = built.config.cluster
    solved_now = 0

    def keep(rec):
        nonlocal solved_now
        store.save(rec)
        done[rec["key"]] = rec
        solved_now += 1
        bar.update(1)
        if on_record:
            on_record(rec)

    if todo and cfg.executor == "serial" and client is None:
        for t in todo:
            keep(run_point(t))
    elif todo:
        from distributed import as_completed

        own_client, cluster = (client, None) if client is not None else _dask_client(cfg)
        try:
            futures = [own_client.submit(run_point, t, key=f"rss6opt-point-{t['key']}",
                                         retries=cfg.retries, pure=False) for t in todo]
            for fut in as_completed(futures):
                keep(fut.result())
        finally:
            if client is None:
                own_client.close()
                if cluster is not None:
                    cluster.close()
    bar.close()
    return done, solved_now


def solve(built: SweepBuilt, progress: bool = False, out_dir: Path | None = None) -> Result:
    """Run (or resume) the sweep; the records are stored under ``out_dir/points``."""
    t0 = time.perf_counter()
    store = PointStore(Path(out_dir or "results/sweep") / "points")
    built.store_dir = store.directory
    records, solved_now = execute(built, store, progress)
    rows = []
    for t in built.tasks:
        rec = records.get(t["key"])
        if rec is None:
            continue
        rows.append({"index": t["index"], **t["params"], "status": rec["status"],
                     **rec["figures"], "seconds": rec.get("seconds"),
                     "reason": rec.get("reason", "")})
    rows.sort(key=lambda r: r["index"])
    missing = len(built.tasks) - len(rows)
    n_ok = sum(r["status"] == "solved" for r in rows)
    status = Status.SOLVED if missing == 0 else Status.FAILED
    reason = (f"{len(rows)} of {len(built.tasks)} points done ({solved_now} solved in this run, "
              f"{len(rows) - solved_now} reused); {n_ok} designs solved and verified, "
              f"{len(rows) - n_ok} not")
    best = best_designs(rows)
    values = {"parameters": {n: PARAMETER_UNITS[n] for n in built.names},
              "base_kinds": built.base_kinds, "points": rows, "best": best,
              "solved_now": solved_now, "reused": len(rows) - solved_now,
              "store": str(store.directory)}
    return Result(status, reason, values, {"points": len(built.tasks)},
                  {"sweep": time.perf_counter() - t0})


def best_designs(rows: list[dict], n: int = 5) -> list[dict]:
    """The verified designs with the largest max-range objective (or workspace volume)."""
    for key, need in (("max_range.objective", "max_range.verified"), ("workspace.volume", None)):
        cand = [r for r in rows if isinstance(r.get(key), (int, float))
                and (need is None or r.get(need))]
        if cand:
            cand.sort(key=lambda r: -r[key])
            return [to_jsonable(r) for r in cand[:n]]
    return []


def pareto_front(rows: list[dict]) -> list[dict]:
    """Verified designs not dominated in (range objective, workspace volume), both maximised."""
    pts = [r for r in rows if isinstance(r.get("max_range.objective"), (int, float))
           and isinstance(r.get("workspace.volume"), (int, float)) and r.get("max_range.verified")]
    front = []
    for r in pts:
        dominated = any(
            q["max_range.objective"] >= r["max_range.objective"]
            and q["workspace.volume"] >= r["workspace.volume"]
            and (q["max_range.objective"] > r["max_range.objective"]
                 or q["workspace.volume"] > r["workspace.volume"]) for q in pts)
        if not dominated:
            front.append(r)
    return sorted(front, key=lambda r: r["max_range.objective"])


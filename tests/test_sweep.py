"""Design sweeps: geometry edits, Dask execution with a killed worker, resume, files."""

from __future__ import annotations

import json
import os
import shutil
import signal
import threading
import time

import numpy as np
import pytest

from rss6opt.cli import main
from rss6opt.config import load_problem
from rss6opt.formulations import sweep
from rss6opt.geometry import Geometry, find_symmetries

from .problems import FIXTURES, PROBLEMS, ROOT, input_error_line, paper_robot

SMALL = FIXTURES / "sweep_small.yaml"


def _figures(records):
    return {r["key"]: (r["status"], r["figures"]) for r in records.values()}


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert a[k][0] == b[k][0]
        fa, fb = a[k][1], b[k][1]
        assert fa.keys() == fb.keys()
        for name in fa:
            if isinstance(fa[name], (float, int)) and not isinstance(fa[name], bool):
                assert fa[name] == pytest.approx(fb[name], rel=1e-9, abs=1e-12), name
            else:
                assert fa[name] == fb[name], name


@pytest.fixture(scope="module")
def serial_records(tmp_path_factory):
    built = sweep.build(load_problem(SMALL))
    store = sweep.PointStore(tmp_path_factory.mktemp("serial") / "points")
    records, solved_now = sweep.execute(built, store)
    assert solved_now == len(built.tasks) == 4
    return built, records


def test_parameters_edit_the_geometry_and_keep_symmetry():
    robot = paper_robot()
    cfg = robot.config
    wm = robot.working_mode
    new = sweep.apply_parameters(cfg, {"crank_length": 70.0, "rod_length": 240.0,
                                       "base_radius": 260.0, "platform_radius": 200.0,
                                       "base_pair_angle": 0.8, "platform_pair_angle": 0.3,
                                       "theta0_offset": 0.1}, wm)
    g = Geometry.from_config(new)
    assert np.allclose(g.crank_lengths, 70) and np.allclose(g.rod_lengths, 240)
    assert np.allclose(np.mean(np.linalg.norm(g.base_joints[:, :2], axis=1)), 260)
    assert np.allclose(np.mean(np.linalg.norm(g.platform_joints[:, :2], axis=1)), 200)
    # Pair angles: the two joints of a pair are 0.8 rad (base) / 0.3 rad (platform) apart.
    ang = np.arctan2(g.base_joints[:, 1], g.base_joints[:, 0])
    d = np.abs(np.angle(np.exp(1j * (ang[:, None] - ang[None, :]))))
    np.fill_diagonal(d, 9)
    assert np.allclose(np.min(d, axis=1), 0.8, atol=2e-4)  # set about the centroid
    angp = np.arctan2(g.platform_joints[:, 1], g.platform_joints[:, 0])
    dp = np.abs(np.angle(np.exp(1j * (angp[:, None] - angp[None, :]))))
    np.fill_diagonal(dp, 9)
    assert np.allclose(np.min(dp, axis=1), 0.3, atol=2e-4)
    np.testing.assert_allclose(g.theta0, robot.geometry.theta0 + 0.1 * wm)
    # The 3-fold rotation and mirrors survive every edit (to Table 1's rounding).
    assert len(find_symmetries(g)) == 5


def test_dask_two_workers_match_serial_and_survive_a_killed_worker(serial_records, tmp_path):
    from distributed import Client, LocalCluster

    built, serial = serial_records
    store = sweep.PointStore(tmp_path / "points")
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    client = Client(cluster)
    killed = []

    def kill_busy_worker():
        # Kill a worker while it is computing a point (the nanny restarts it; the scheduler
        # reruns its task elsewhere).
        deadline = time.time() + 60
        while time.time() < deadline and not killed:
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                pids = client.run(os.getpid, workers=[busy[0]])
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed.append(busy[0])
                return
            time.sleep(0.05)

    killer = threading.Thread(target=kill_busy_worker)
    try:
        killer.start()
        records, solved_now = sweep.execute(built, store, client=client)
        killer.join()
    finally:
        client.close()
        cluster.close()
    assert killed, "no worker was killed"
    assert solved_now == 4 and len(records) == 4
    assert len(list(store.directory.glob("*.json"))) == 4
    _same(_figures(records), _figures(serial))
    assert len({r["worker"] for r in records.values()}) >= 2


def test_resume_solves_only_missing_points(serial_records, tmp_path):
    built, serial = serial_records
    store = sweep.PointStore(tmp_path / "points")
    for rec in serial.values():
        store.save(rec)
    # Interrupt: two points never finished, and one record is half-written junk.
    files = sorted(store.directory.glob("*.json"))
    files[0].unlink()
    files[1].unlink()
    (store.directory / ".tmp-partial.json.tmp").write_text('{"key": ')
    files[2].write_text('{"key": "')
    records, solved_now = sweep.execute(built, store)
    assert solved_now == 3 and len(records) == 4
    _same(_figures(records), _figures(serial))


def test_sweep_cli_files_and_rerun_reuses(tmp_path, capsys):
    f = tmp_path / "sweep.yaml"
    f.write_text(SMALL.read_text().replace("sweep_base.yaml", str(FIXTURES / "sweep_base.yaml")))
    out = tmp_path / "out"
    assert main(["solve", str(f), "-o", str(out), "-q"]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["status"] == "solved" and doc["solved_now"] == 4
    rows = doc["points"]
    assert [r["crank_length"] for r in rows] == [50, 55, 60, 65]
    assert all(r["max_range.verified"] == "sampled" for r in rows)
    # The range falls as the crank grows (SPEC.md: it depends mainly on l_TB).
    hw = [r["max_range.half_width_mean"] for r in rows]
    assert all(np.diff(hw) < 0)
    assert (out / "points.csv").exists() and (out / "range.png").stat().st_size > 5000
    capsys.readouterr()
    assert main(["solve", str(f), "-o", str(out), "-q"]) == 0
    again = json.loads((out / "result.json").read_text())
    assert again["solved_now"] == 0 and again["reused"] == 4


def test_point_key_changes_with_the_answer_not_with_unused_optional_fields():
    """The key of a point covers the parameters, the base problems and the robot: any change
    of a value changes it, while an optional field left at None (e.g. a schema field added
    later) does not, so committed records stay valid."""
    robot = {"name": "r", "geometry": {"chains": [{"crank_length": 55.0, "theta0": 0.1}]}}
    base = [{"kind": "max_range", "margins": {"j1": 1e-3}}]
    key = sweep.point_key({"crank_length": 55.0}, base, robot)
    with_none = {**robot, "model": None,
                 "geometry": {"chains": [{**robot["geometry"]["chains"][0], "note": None}]}}
    assert sweep.point_key({"crank_length": 55.0}, base, with_none) == key
    other_robot = {**robot, "geometry": {"chains": [{"crank_length": 55.0, "theta0": 0.2}]}}
    for args in (({"crank_length": 56.0}, base, robot),
                 ({"crank_length": 55.0}, [{"kind": "max_range", "margins": {"j1": 2e-3}}],
                  robot),
                 ({"crank_length": 55.0}, base, other_robot)):
        assert sweep.point_key(*args) != key


def test_shipped_crank_sweep_golden():
    """Regression check of the committed results/sweep_crank (not regenerated: minutes): 8
    verified points, range falling with the crank length; one point re-solved now reproduces its
    stored figures. Each point's box is verified by the max_range verification, whose
    independent check is test_max_range.py::test_final_box_checked_with_independent_numpy_..."""
    doc = json.loads((ROOT / "results" / "sweep_crank" / "result.json").read_text())
    rows = doc["points"]
    assert [r["crank_length"] for r in rows] == [45, 50, 55, 60, 65, 70, 75, 80]
    assert all(r["max_range.verified"] == "sampled" for r in rows)
    hw = [r["max_range.half_width_mean"] for r in rows]
    assert all(np.diff(hw) < 0)
    built = sweep.build(load_problem(PROBLEMS / "sweep_crank.yaml"))
    task = next(t for t in built.tasks if t["params"]["crank_length"] == 55.0)
    rec = sweep.run_point(task)
    assert rec["figures"]["max_range.half_width_mean"] == pytest.approx(hw[2], abs=1e-6)
    stored = ROOT / "results" / "sweep_crank" / "points" / f"{task['key']}.json"
    assert stored.exists(), "committed records are keyed by the current problem definition"


BAD = [
    ("unknown_parameter", "parameters:\n  crank_lenght: {values: [50]}\n", "crank_lenght"),
    ("no_values", "parameters:\n  crank_length: {num: 3}\n", "parameters.crank_length"),
    ("low_high", "parameters:\n  crank_length: {low: 60, high: 50, num: 3}\n", "low < high"),
    ("bad_executor", "parameters:\n  crank_length: {values: [50]}\ncluster: {executor: mpi}\n",
     "cluster.executor"),
    ("negative_crank", "parameters:\n  crank_length: {values: [-5]}\n",
     "positive length"),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_sweep_files(case, tmp_path, capsys):
    _, body, fragment = case
    f = tmp_path / "bad.yaml"
    f.write_text(f"kind: sweep\nbase: {FIXTURES / 'sweep_base.yaml'}\n" + body)
    line = input_error_line(capsys, ["solve", str(f), "-o", str(tmp_path / "out")], f)
    assert fragment in line, line


def test_base_of_wrong_kind_is_refused(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text(f"kind: sweep\nbase: {PROBLEMS / 'dk.yaml'}\nparameters:\n"
                 "  crank_length: {values: [50]}\n")
    assert main(["solve", str(f)]) == 2
    assert "base[0]" in capsys.readouterr().err
    shutil.rmtree(tmp_path, ignore_errors=True)


def test_shipped_crank_rod_sweep_golden():
    """Regression check of the committed results/sweep_crank_rod (not regenerated: minutes):
    all 12 verified, a Pareto front, and the short-rod long-crank corner, re-solved now, is
    bound by the parallel singularity (det J2), not the bifurcation. The independent check of
    that corner is test_dk.py::test_dk_path_stops_at_the_parallel_singularity_of_the_80_220_design
    (numpy det J2 ~ 0 where continuation stops)."""
    doc = json.loads((ROOT / "results" / "sweep_crank_rod" / "result.json").read_text())
    rows = doc["points"]
    assert len(rows) == 12 and all(r["max_range.verified"] == "sampled" for r in rows)
    assert all(r["workspace.status"] == "solved" and not r["workspace.clipped"] for r in rows)
    assert len(doc["pareto_front"]) >= 3
    for f in ("range_heatmap.png", "pareto.png", "points.csv"):
        assert (ROOT / "results" / "sweep_crank_rod" / f).exists()
    built = sweep.build(load_problem(PROBLEMS / "sweep_crank_rod.yaml"))
    task = next(t for t in built.tasks
                if t["params"] == {"crank_length": 80.0, "rod_length": 220.0})
    rec = sweep.run_point(task)
    stored = next(r for r in rows if (r["crank_length"], r["rod_length"]) == (80, 220))
    got = rec["figures"]
    assert got["max_range.half_width_mean"] == pytest.approx(
        stored["max_range.half_width_mean"], abs=1e-6)
    assert got["workspace.volume"] == pytest.approx(stored["workspace.volume"], rel=1e-9)
    assert got["max_range.min_det_margin"] == pytest.approx(1e-3, abs=2e-5)
    assert got["max_range.min_j1_margin"] > 0.1


def test_scheduler_option_runs_on_an_existing_cluster(tmp_path, capsys):
    """`solve --scheduler ADDRESS` sends the points to a running scheduler (here one started
    by the test, as a user's cluster would be)."""
    from distributed import LocalCluster

    f = tmp_path / "sweep.yaml"
    f.write_text(SMALL.read_text().replace("sweep_base.yaml", str(FIXTURES / "sweep_base.yaml"))
                 .replace("values: [50, 55, 60, 65]", "values: [50, 60]"))
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        rc = main(["solve", str(f), "-o", str(tmp_path / "out"), "-q",
                   "--scheduler", cluster.scheduler_address])
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((tmp_path / "out" / "result.json").read_text())
    assert doc["solved_now"] == 2
    assert doc["problem"]["cluster"]["scheduler"] == cluster.scheduler_address
    # Only sweeps take a scheduler.
    assert main(["solve", str(PROBLEMS / "dk.yaml"), "--scheduler", "tcp://x:1"]) == 2
    assert "--scheduler" in capsys.readouterr().err

"""Direct kinematics: round trips, mode locking, continuation, enumeration, problem files."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from rss6opt.cli import main
from rss6opt.formulations.direct_kinematics import (
    DK_METHOD_NAMES,
    dk_path,
    dk_paths,
    enumerate_dk,
)
from rss6opt.robot import DK_METHODS
from rss6opt.solve import Status

from .problems import (
    PROBLEMS,
    ROOT,
    closing_robot,
    input_error_line,
    paper_poses_in_theta_box,
    paper_robot,
)

POS_TOL_MM, ANG_TOL_RAD = 1e-8, 1e-10


@pytest.fixture(scope="module")
def round_trip_set():
    return paper_poses_in_theta_box(1000, theta_limit=0.9, seed=11)


def _close(pose, true):
    return (np.max(np.abs(pose[:3] - true[:3])) <= POS_TOL_MM
            and np.max(np.abs(np.angle(np.exp(1j * (pose[3:] - true[3:]))))) <= ANG_TOL_RAD)


def test_registry_has_every_method():
    assert set(DK_METHOD_NAMES) <= set(DK_METHODS)


def test_round_trip_dk_path_every_pose(round_trip_set):
    """dk_path from home returns DK(IK(p)) = p for all 1000 poses with θ in [−0.9, 0.9]⁶."""
    robot = paper_robot()
    poses, thetas = round_trip_set
    assert np.all(np.abs(thetas) <= 0.9)
    home = robot.home.pose
    bad = []
    for p, th in zip(poses, thetas, strict=True):
        path = dk_path(robot, np.zeros(6), th, home)
        if not (path.success and _close(path.pose, p)):
            bad.append((p, path.reason))
    assert not bad, f"{len(bad)} of 1000 failed, e.g. {bad[:2]}"


def test_round_trip_batched_paths_match(round_trip_set):
    robot = paper_robot()
    poses, thetas = round_trip_set
    out = dk_paths(robot, thetas, robot.home.pose)
    assert out["success"].all()
    err_pos = np.max(np.abs(out["pose"][:, :3] - poses[:, :3]))
    err_ang = np.max(np.abs(out["pose"][:, 3:] - poses[:, 3:]))
    assert err_pos <= POS_TOL_MM and err_ang <= ANG_TOL_RAD
    # The lockstep pass needs no adaptive redo inside the proper range.
    assert out["adaptive"].sum() == 0
    assert np.all(out["min_j1_margin"] > 0) and np.all(out["min_det_margin"] > 0)


@pytest.mark.parametrize("method", ["quasi_gough_newton", "quasi_gough_ipopt"])
def test_round_trip_direct_methods_from_home(method, round_trip_set):
    """Direct solves from home: the large majority exact; never a false success."""
    robot = paper_robot()
    poses, thetas = round_trip_set
    correct = 0
    for p, th in zip(poses, thetas, strict=True):
        res = robot.dk(th, method=method)
        right = _close(res.pose, p)
        correct += res.success and right
        # Every failure or wrong-mode answer is reported as such, never as success.
        if res.success:
            assert right, (method, res.reason, res.pose, p)
        else:
            assert res.status in (Status.WRONG_SOLUTION, Status.MAX_ITERATIONS, Status.FAILED,
                                  Status.INFEASIBLE, Status.NUMERICAL_ERROR)
    assert correct >= 950, f"{method}: only {correct} of 1000"


def test_theta_space_and_scipy_round_trip(round_trip_set):
    robot = paper_robot()
    poses, thetas = round_trip_set
    for method in ("theta_space", "scipy_least_squares"):
        for p, th in zip(poses[:60], thetas[:60], strict=True):
            res = robot.dk(th, method=method)
            assert res.success and _close(res.pose, p), (method, res.reason)


def _other_mode_theta(robot, chain):
    """θ of a pose near home with one chain on its other IK branch."""
    b = robot.working_mode.copy()
    b[chain] *= -1
    pose = robot.home.pose + np.array([2.0, -1.0, 1.0, 0.01, 0.0, 0.01])
    return robot.ik(pose, b), pose


@pytest.mark.parametrize("chain", range(6))
def test_unlocked_ipopt_leaves_mode_locked_does_not(chain):
    robot = paper_robot()
    theta, pose = _other_mode_theta(robot, chain)
    unlocked = robot.dk(theta, method="quasi_gough_ipopt")
    # The unlocked least squares converges to the nearby pose with chain flipped...
    assert unlocked.working_mode[chain] != robot.working_mode[chain]
    assert np.max(np.abs(unlocked.pose - pose)) < 1e-6
    # ...and says so: not a success.
    assert unlocked.status is Status.WRONG_SOLUTION and not unlocked.success
    locked = robot.dk(theta, method="quasi_gough_ipopt", lock_working_mode=True,
                      lock_assembly_mode=True, j1_margin=1e-3, det_margin=1e-3)
    assert np.array_equal(locked.working_mode, robot.working_mode)
    assert locked.assembly_mode == robot.home.assembly_mode
    assert not locked.success  # no closing pose in the home modes near home


def test_locked_ipopt_never_leaves_home_modes():
    """Over random θ (some in other modes), the locked solve stays in the home modes."""
    robot = paper_robot()
    rng = np.random.default_rng(5)
    thetas = [rng.uniform(-1.5, 1.5, 6) for _ in range(40)]
    thetas += [_other_mode_theta(robot, k)[0] for k in range(6)]
    for th in thetas:
        res = robot.dk(th, method="quasi_gough_ipopt", lock_working_mode=True,
                       lock_assembly_mode=True, j1_margin=1e-3, det_margin=1e-3)
        assert np.array_equal(res.working_mode, robot.working_mode)
        assert res.assembly_mode == robot.home.assembly_mode
        assert np.min(robot.working_mode * res.j1_scaled) >= 1e-3 - 1e-7
        assert robot.home.assembly_mode * res.det_j2_scaled >= 1e-3 - 1e-7


def test_dk_path_refuses_crossing_a_bifurcation():
    """Marching one crank far enough drives its chain to a stationary configuration."""
    robot = paper_robot()
    target = np.array([3.0, 0, 0, 0, 0, 0])
    path = dk_path(robot, np.zeros(6), target, robot.home.pose, record=True)
    assert not path.success and 0 < path.reached < 1
    assert "bifurcation" in path.reason or "singularity" in path.reason or "converge" in \
        path.reason
    # Every accepted point keeps the home modes.
    for th, p in zip(path.thetas, path.poses, strict=True):
        _, j1s = (np.array(x).ravel() for x in robot.kinematics.j1(p, th))
        assert np.all(robot.working_mode * j1s > 0)
        assert robot.home.assembly_mode * robot.det_j2(p, th) > 0


def test_dk_path_on_random_robot_round_trip():
    """Known answer on a random robot: the path from the constructed closing pose to itself
    and back along a small loop returns the same pose."""
    robot, pose, theta, _ = closing_robot(3)
    far = theta + 0.05
    there = dk_path(robot, theta, far, pose)
    assert there.success
    back = dk_path(robot, far, theta, there.pose)
    assert back.success and np.max(np.abs(back.pose - pose)) < 1e-8


def test_enumerate_dk_at_zero():
    robot = paper_robot()
    enum = enumerate_dk(robot, np.zeros(6), n_starts=2048)
    assert enum.count <= 40 and enum.n_starts == 2048
    d = np.min(np.max(np.abs(enum.poses - robot.home.pose), axis=1))
    assert d < 1e-6, "home pose not among the solutions"
    assert len(set(enum.assembly_modes.tolist())) >= 2
    # Every solution closes the chains.
    for p in enum.poses:
        assert np.max(np.abs(robot.closure(p, np.zeros(6)))) < 1e-8
    assert "starts" in enum.summary()


def test_newton_mode_any_accepts_other_branch():
    robot = paper_robot()
    theta, pose = _other_mode_theta(robot, 2)
    res = robot.dk(theta, method="quasi_gough_newton", mode="any")
    assert res.success and np.max(np.abs(res.pose - pose)) < 1e-8


# ---------------------------------------------------------------------------- problem files
def test_solve_dk_problem_file_golden(tmp_path):
    rc = main(["solve", str(PROBLEMS / "dk.yaml"), "-o", str(tmp_path), "-q"])
    assert rc == 0
    new = json.loads((tmp_path / "result.json").read_text())
    golden = json.loads((ROOT / "results" / "dk" / "result.json").read_text())
    assert new["status"] == golden["status"] == "solved"
    assert len(new["solutions"]) == len(golden["solutions"])
    for a, b in zip(new["solutions"], golden["solutions"], strict=True):
        np.testing.assert_allclose(a["pose"], b["pose"], atol=1e-9)
        assert a["working_mode"] == b["working_mode"]
    robot = paper_robot()
    # The SPEC rows' θ come back to their poses.
    from .problems import REFERENCE_ROWS

    for row, sol in zip(REFERENCE_ROWS, new["solutions"][1:3], strict=True):
        np.testing.assert_allclose(sol["pose"], robot.home.pose + np.array(row["offset"]),
                                   atol=1e-6)


def test_compare_dk_golden(tmp_path):
    data = yaml.safe_load((PROBLEMS / "compare_dk.yaml").read_text())
    data["robot"] = str(PROBLEMS / "robots" / "paper.yaml")
    data["sampling"]["count"] = 10  # same distances, fewer poses: the test stays fast
    f = tmp_path / "compare_small.yaml"
    f.write_text(yaml.safe_dump(data))
    assert main(["compare", str(f), "-o", str(tmp_path / "out"), "-q"]) == 0
    md = (tmp_path / "out" / "comparison.md").read_text()
    for m in DK_METHOD_NAMES:
        assert m in md
    rows = json.loads((tmp_path / "out" / "comparison.json").read_text())["rows"]
    assert all(r["false_success"] == 0 for r in rows)
    assert (tmp_path / "out" / "comparison.png").stat().st_size > 1000
    # The committed full comparison: no false success; every method's row present.
    golden = json.loads((ROOT / "results" / "compare_dk" / "comparison.json").read_text())
    assert {r["method"] for r in golden["rows"]} == set(DK_METHOD_NAMES)
    assert all(r["false_success"] == 0 for r in golden["rows"])
    newton = next(r for r in golden["rows"] if r["method"] == "quasi_gough_newton")
    assert newton["correct_rate"] >= 0.95


BAD_DK = [
    ("both_sources", {"sampling": {"count": 3}}, "exactly one of 'theta'"),
    ("short_theta", {"theta": [[0, 0, 0]]}, "theta[0]"),
    ("unknown_method", {"method": "newton"}, "method"),
    ("unknown_option", {"options": {"max_iters": 5}}, "options.max_iters"),
    ("bad_guess", {"guess": [0, 0]}, "guess"),
    ("bad_distance", {"theta": None, "sampling": {"distances": [-1]}},
     "sampling.distances"),
    ("typo", {"methd": "theta_space"}, "did you mean 'method'"),
]


@pytest.mark.parametrize("case", BAD_DK, ids=[c[0] for c in BAD_DK])
def test_bad_dk_problem_files(case, tmp_path, capsys):
    _, change, fragment = case
    data = yaml.safe_load((PROBLEMS / "dk.yaml").read_text())
    data["robot"] = str(PROBLEMS / "robots" / "paper.yaml")
    for k, v in change.items():
        if v is None:
            data.pop(k, None)
        else:
            data[k] = v
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(data))
    line = input_error_line(capsys, ["solve", str(f), "-o", str(tmp_path / "out")], f)
    assert fragment in line, line
    assert not (tmp_path / "out" / "result.json").exists()

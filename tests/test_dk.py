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
from rss6opt.geometry import find_symmetries
from rss6opt.kinematics import DK_TOL_MM
from rss6opt.robot import DK_METHODS
from rss6opt.solve import Status

from . import numpy_kinematics as npk
from .problems import (
    PROBLEMS,
    REFERENCE_ROWS,
    ROOT,
    closing_robot,
    design_80_220,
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


def _numpy_modes(robot, pose, theta):
    """``(closure residual (mm), sign J1, sign det J2)`` by the independent numpy kinematics."""
    g = npk.from_geometry(robot.geometry)
    if not np.all(np.isfinite(pose)):
        return np.inf, None, None
    j1, J2 = npk.jacobians(g, pose, theta)
    return (float(np.max(np.abs(npk.closure(g, pose, theta)))), np.where(j1 >= 0, 1, -1),
            1 if np.linalg.det(J2) > 0 else -1)


@pytest.mark.parametrize("method", DK_METHOD_NAMES)
def test_every_listed_method_is_registered_and_solves_the_spec_rows(method):
    """Each name the schema accepts runs a registered method that returns SPEC.md's poses for
    SPEC.md's crank angles (printed to 1e-9 rad, so the pose agrees to ~1e-7 mm)."""
    assert method in DK_METHODS
    robot = paper_robot()
    for row in REFERENCE_ROWS:
        res = robot.dk(np.array(row["theta"]), method=method)
        assert res.success, (method, res.reason)
        np.testing.assert_allclose(res.pose, robot.home.pose + np.array(row["offset"]),
                                   atol=1e-6)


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
    """Direct solves from home inside θ ∈ [−0.9, 0.9]⁶: exact, and never a false success.

    (All 1000 succeed at the time of writing; the bound leaves room for solver changes. The
    failure statuses are checked by the next test, on angles where failures happen.)"""
    robot = paper_robot()
    poses, thetas = round_trip_set
    correct = 0
    for p, th in zip(poses, thetas, strict=True):
        res = robot.dk(th, method=method)
        right = _close(res.pose, p)
        correct += res.success and right
        if res.success:
            assert right, (method, res.reason, res.pose, p)
    assert correct >= 990, f"{method}: only {correct} of 1000"


@pytest.mark.parametrize("method", DK_METHOD_NAMES)
def test_dk_status_says_what_the_answer_is(method):
    """Over random θ in [−1.5, 1.5]⁶ (a quarter of the direct solves from home land in another
    mode, theta_space stops at a bifurcation), each status is checked against the independent
    numpy closure and modes at the returned pose: ``solved`` closes in the home modes,
    ``wrong_solution`` closes in another mode, any other failure does not close."""
    robot = paper_robot()
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(60):
        th = rng.uniform(-1.5, 1.5, 6)
        res = robot.dk(th, method=method)
        r, wm, am = _numpy_modes(robot, res.pose, th)
        home_modes = wm is not None and np.array_equal(wm, robot.working_mode) and \
            am == robot.home.assembly_mode
        seen.add(res.status)
        if res.success:
            assert r <= 10 * DK_TOL_MM and home_modes, (res.reason, r, wm, am)
        elif res.status is Status.WRONG_SOLUTION:
            assert r <= 10 * DK_TOL_MM and not home_modes, (res.reason, r, wm, am)
        else:
            assert r > 10 * DK_TOL_MM, (res.status, res.reason, r)
    assert Status.SOLVED in seen and len(seen) >= 2, seen


@pytest.mark.parametrize("method", DK_METHOD_NAMES)
def test_dk_from_the_mirrored_home_guess_is_wrong_solution(method):
    """The home pose mirrored in the base plane closes at θ = 0 with the same sign(J1) and the
    other sign(det J2) (numpy): every method converges to it and must say wrong_solution (with
    mode='any' it is accepted)."""
    robot = paper_robot()
    mirrored = robot.home.pose * np.array([1, 1, -1, -1, -1, 1])
    r, wm, am = _numpy_modes(robot, mirrored, np.zeros(6))
    assert r < 1e-12 and np.array_equal(wm, robot.working_mode)
    assert am == -robot.home.assembly_mode
    res = robot.dk(np.zeros(6), guess=mirrored, method=method)
    assert res.status is Status.WRONG_SOLUTION and not res.success, res.reason
    assert "det J2 on the other side" in res.reason
    assert np.max(np.abs(res.pose - mirrored)) < 1e-6
    assert robot.dk(np.zeros(6), guess=mirrored, method=method, mode="any").success


def test_closure_residual_above_ten_times_the_tolerance_is_not_a_solution():
    """``_finish`` (every method ends there): a pose 3e-8 mm off the SPEC row-1 pose closes
    only to ~3e-8 mm (numpy), 270 x the 1e-10 mm tolerance, so it is a failure even when the
    solver says it converged; the exact pose is a success."""
    import time

    from rss6opt.formulations.direct_kinematics.methods import _finish

    robot = paper_robot()
    pose = robot.home.pose + np.array(REFERENCE_ROWS[0]["offset"])
    theta = robot.ik(pose)
    for dz, expect in ((0.0, Status.SOLVED), (3e-8, Status.FAILED)):
        p = pose + np.array([0, 0, dz, 0, 0, 0])
        r, _, _ = _numpy_modes(robot, p, theta)
        res = _finish(robot, theta, p, True, "test", 1, time.perf_counter(), "test", "home")
        assert res.status is expect, (dz, r, res.reason)
        if dz:
            assert 100 * DK_TOL_MM < r < 1000 * DK_TOL_MM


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
    """Marching crank 1 alone drives chain 1 to a stationary configuration (J1_11 = 0)."""
    robot = paper_robot()
    target = np.array([3.0, 0, 0, 0, 0, 0])
    path = dk_path(robot, np.zeros(6), target, robot.home.pose, record=True)
    assert not path.success and 0 < path.reached < 1
    assert "bifurcation (sign J1 change in chain(s) [1]:" in path.reason, path.reason
    # Independent: at the stop the numpy J1_11 is ~0 (the other chains are far from it).
    g = npk.from_geometry(robot.geometry)
    th_stop = path.reached * target
    j1, _ = npk.jacobians(g, path.pose, th_stop)
    j1s = robot.working_mode * j1 / robot.geometry.crank_lengths
    assert 0 < j1s[0] < 1e-4 and np.all(j1s[1:] > 0.3), j1s
    # Every accepted point keeps the home modes (numpy).
    for th, p in zip(path.thetas, path.poses, strict=True):
        r, wm, am = _numpy_modes(robot, p, th)
        assert r < 1e-9 and np.array_equal(wm, robot.working_mode)
        assert am == robot.home.assembly_mode


def test_dk_path_refuses_a_start_outside_the_requested_mode():
    """Asked to follow the home modes from the mirrored home (other sign of det J2, numpy in
    test_dk_from_the_mirrored_home_guess_is_wrong_solution), dk_path and dk_paths refuse to
    start; with the start's own modes they run."""
    robot = paper_robot()
    mirrored = robot.home.pose * np.array([1, 1, -1, -1, -1, 1])
    target = np.full(6, 0.1)
    path = dk_path(robot, np.zeros(6), target, mirrored, assembly_mode=robot.home.assembly_mode)
    assert path.status is Status.WRONG_SOLUTION and path.reached == 0
    assert "not in the requested mode" in path.reason
    assert dk_path(robot, np.zeros(6), target, mirrored).success
    # dk_paths checks the start as dk_path does: nothing is marched, and it says why.
    for fallback in (False, True):
        out = dk_paths(robot, np.stack([target, np.zeros(6)]), mirrored,
                       assembly_mode=robot.home.assembly_mode, fallback=fallback)
        assert not out["success"].any() and (out["steps"] == 0).all()
        assert all("not in the requested mode" in r for r in out["reason"]), out["reason"]
    assert dk_paths(robot, target[None, :], mirrored)["success"][0]


def test_dk_paths_lockstep_refuses_steps_on_the_other_det_sign(monkeypatch):
    """The lockstep step rule on its own (the start check bypassed): from the mirrored home,
    whose det J2 has the other sign, every lockstep step is refused when the home assembly
    mode is asked for, and accepted for the start's own mode."""
    from rss6opt.formulations.direct_kinematics import continuation

    robot = paper_robot()
    mirrored = robot.home.pose * np.array([1, 1, -1, -1, -1, 1])
    target = np.full(6, 0.1)
    monkeypatch.setattr(continuation, "_in_mode", lambda *args: True)
    out = dk_paths(robot, target[None, :], mirrored, assembly_mode=robot.home.assembly_mode,
                   fallback=False)
    assert not out["success"][0] and out["min_det_margin"][0] < 0
    assert dk_paths(robot, target[None, :], mirrored, fallback=False)["success"][0]


def test_dk_path_refuses_a_corrector_that_moves_more_than_the_predictor():
    """The jump rule: a corrector moving more than half the predictor is taken for a jump to
    another branch. From a start 2 mm off the closing home pose, the first corrector moves ~2 mm
    while the predictor of a 0.05 rad step moves less than 4 mm: every step is refused, in the
    adaptive path (down to the minimum step) and in the batched lockstep pass; 0.5 mm off, the
    predictor dominates and the path runs."""
    robot = paper_robot()
    target = np.full(6, 0.3)
    off = robot.home.pose + np.array([2.0, 0, 0, 0, 0, 0])
    path = dk_path(robot, np.zeros(6), target, off)
    assert not path.success and path.reached == 0 and path.steps == 0
    assert "corrector jumped towards another branch" in path.reason, path.reason
    assert not dk_paths(robot, target[None, :], off, fallback=False)["success"][0]
    near = robot.home.pose + np.array([0.5, 0, 0, 0, 0, 0])
    assert dk_path(robot, np.zeros(6), target, near).success


def test_dk_path_stops_at_the_parallel_singularity_of_the_80_220_design():
    """Crank 80 mm, rod 220 mm (problems/sweep_crank_rod.yaml): its committed proper range
    r = 0.5895 rad is bound by det J2 at the corner r (1, 1, 1, −1, −1, −1). Continuing past it,
    det J2 reaches 0 just beyond: the path stops there and says so, every accepted point keeping
    the home sign of det J2 (numpy); the batched lockstep pass refuses it too."""
    robot = design_80_220()
    g = npk.from_geometry(robot.geometry)
    lc = robot.geometry.characteristic_length
    target = 1.2 * 0.5895 * np.array([1, 1, 1, -1, -1, -1.0])
    path = dk_path(robot, np.zeros(6), target, robot.home.pose, record=True)
    assert not path.success
    assert "parallel singularity (det J2 changes sign:" in path.reason, path.reason
    stop = path.reached * target
    assert 0.589 < np.max(np.abs(stop)) < 0.6, stop
    # Independent: the stop pose closes and its det J2 is ~0 on the home side.
    np.testing.assert_allclose(npk.closure(g, path.pose, stop), 0, atol=1e-9)
    det = robot.home.assembly_mode * np.linalg.det(npk.jacobians(g, path.pose, stop)[1]) / lc**3
    assert 0 < det < 0.01, det
    for th, p in zip(path.thetas, path.poses, strict=True):
        assert _numpy_modes(robot, p, th)[2] == robot.home.assembly_mode
    out = dk_paths(robot, target[None, :], robot.home.pose, fallback=False)
    assert not out["success"][0]


def test_dk_path_on_random_robot_round_trip():
    """Known answer on a random robot: the path from the constructed closing pose to itself
    and back along a small loop returns the same pose."""
    robot, pose, theta, _ = closing_robot(3)
    far = theta + 0.05
    there = dk_path(robot, theta, far, pose)
    assert there.success
    back = dk_path(robot, far, theta, there.pose)
    assert back.success and np.max(np.abs(back.pose - pose)) < 1e-8


def _image(pose, Q):
    """The pose mapped by the orthogonal matrix ``Q`` of a symmetry: ``t → Q t``, ``R → Q R Qᵀ``
    (``det Q = −1`` too: a reflected rotation is a rotation)."""
    R = npk.rot(pose)
    return npk.pose_from(Q @ np.asarray(pose[:3]), Q @ R @ Q.T)


def test_enumerate_dk_at_zero():
    """At θ = 0 every solution closes (numpy), the set holds home and its mirror in the base
    plane, and it is closed under the robot's symmetries (Table 1's rounding: to ~0.1 mm) and
    under that mirror, which maps θ = 0 to itself."""
    robot = paper_robot()
    g = npk.from_geometry(robot.geometry)
    enum = enumerate_dk(robot, np.zeros(6), n_starts=2048)
    assert enum.n_starts == 2048 and "starts" in enum.summary()
    for p in enum.poses:
        np.testing.assert_allclose(npk.closure(g, p, np.zeros(6)), 0, atol=1e-8)
    home, mirror = robot.home.pose, robot.home.pose * np.array([1, 1, -1, -1, -1, 1])
    for p in (home, mirror):
        assert np.min(np.max(np.abs(enum.poses - p), axis=1)) < 1e-6
    lc = robot.geometry.characteristic_length

    def dist(p, q):
        d = np.r_[p[:3] - q[:3], lc * np.angle(np.exp(1j * (p[3:] - q[3:])))]
        return float(np.max(np.abs(d)))

    maps = [s.matrix for s in find_symmetries(robot.geometry)] + [np.diag([1.0, 1, -1])]
    assert len(maps) == 6
    for Q in maps:
        for p in enum.poses:
            img = _image(p, Q)
            assert np.max(np.abs(npk.closure(g, img, np.zeros(6)))) < 0.5
            assert min(dist(img, q) for q in enum.poses) < 0.5, (Q, p)
    assert set(enum.assembly_modes.tolist()) == {-1, 1}


def test_newton_mode_any_accepts_other_branch():
    robot = paper_robot()
    theta, pose = _other_mode_theta(robot, 2)
    res = robot.dk(theta, method="quasi_gough_newton", mode="any")
    assert res.success and np.max(np.abs(res.pose - pose)) < 1e-8


# ---------------------------------------------------------------------------- problem files
def test_solve_dk_problem_file_golden(tmp_path):
    """Re-solves problems/dk.yaml; the comparison with results/dk/result.json is a regression
    check only. The independent check is the SPEC rows at the end (and
    test_every_listed_method_is_registered_and_solves_the_spec_rows)."""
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
    """A 10-pose compare run now (no false success). The rest is a regression check of the
    committed results/compare_dk/comparison.json, not regenerated here (10³ poses per method);
    the independent check of the statuses is test_dk_status_says_what_the_answer_is."""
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
    ("zero_distance", {"theta": None, "sampling": {"distances": [0.5, 0]}},
     "sampling.distances: expected positive distances"),
    ("zero_half_width", {"theta": None, "sampling": {"box": {"position": [30, 0, 25]}}},
     "sampling.box.position: expected three positive half-widths"),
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

"""θ0 selection (Eq. 15–16): closed-form arcs, the paper's coarse-grid answer, symmetry,
refinement never worse than the grid, bad input and the golden result."""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import numpy as np
import pytest
import yaml

from rss6opt.cli import main
from rss6opt.config import load_problem
from rss6opt.formulations import theta0 as t0
from rss6opt.formulations import theta0_problem as tj
from rss6opt.geometry import find_symmetries

from . import numpy_kinematics as npk
from .problems import PROBLEMS, ROOT, input_error_line, robot_dict, write_problem

PAPER = np.array([-np.pi / 3, -np.pi / 3, np.pi, np.pi, np.pi / 3, np.pi / 3])


def _wrapdiff(a, b):
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


# ---------------------------------------------------------------------------- closed form
# Base joints on the z axis and a pure yaw sweep: chain i's crank angle is
# φ_i(ψ) = az_i + ψ + b_i α_i with α_i = acos(c_i) constant, so over ψ in [ψ1, ψ2] its angle
# set is the arc [az_i + b_i α_i + ψ1, ... + ψ2] and the optimum of Eq. 16 is its midpoint
# with value ψ2 − ψ1 (both λ terms vanish there).
ARC_MIDS = np.array([0.3, -1.2, np.pi - 0.1, 2.0, -np.pi + 0.25, np.pi])  # 3, 5, 6 wrap
ARC_HALF = 0.4
ARC_BRANCH = np.array([1, -1, 1, -1, 1, -1])


def arc_robot():
    crank = np.full(6, 40.0)
    rho = 150.0 + 5.0 * np.arange(6)
    zb = np.arange(6, dtype=float)  # distinct base joints, all on the z axis
    h = 200.0
    c = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.25])
    alpha = np.arccos(c)
    az = ARC_MIDS - ARC_BRANCH * alpha  # the sweep is centred on yaw 0
    plat = np.c_[rho * np.cos(az), rho * np.sin(az), np.zeros(6)]
    base = np.c_[np.zeros(6), np.zeros(6), zb]
    d2 = rho**2 + (h - zb) ** 2
    rod = np.sqrt(d2 + crank**2 - 2 * crank * c * rho)
    data = robot_dict(base, np.tile([0, 0, 1.0], (6, 1)), crank, rod, plat, np.zeros(6),
                      name="arcs", home_guess=[0, 0, h, 0, 0, 0])
    data["working_mode"] = ARC_BRANCH.tolist()
    return data, h


def arc_problem(tmp_path, **extra):
    robot, h = arc_robot()
    data = {"kind": "theta0", "robot": robot,
            "pose_set": {"trajectories": [{"start": [0, 0, h, 0, 0, -ARC_HALF],
                                           "end": [0, 0, h, 0, 0, ARC_HALF], "count": 161}]},
            "lambda": 0.5, "grid_step": {"deg": 1}, "refine": True, **extra}
    return load_problem(write_problem(tmp_path, data, "arcs"))


def test_arc_robot_angle_sets_are_the_stated_arcs(tmp_path):
    """Independent numpy IK confirms the construction: the sweep's ends are mid ∓ half."""
    problem = arc_problem(tmp_path)
    built = tj.build(problem)
    g = npk.from_geometry(built.robot.geometry)
    for psi, sign in ((-ARC_HALF, -1), (ARC_HALF, 1), (0.0, 0)):
        th, c = npk.ik(g, np.r_[built.poses[0, :5], psi], ARC_BRANCH)
        assert np.all(np.abs(c) < 1)
        np.testing.assert_allclose(_wrapdiff(th, ARC_MIDS + sign * ARC_HALF), 0, atol=1e-12)


def test_closed_form_optimum_to_1e_6_including_wrapping_arcs(tmp_path):
    problem = arc_problem(tmp_path)
    result = tj.solve(tj.build(problem))
    assert result.success, result.reason
    expected = t0.wrap(ARC_MIDS)
    theta0 = np.asarray(result.values["theta0"])
    assert np.all(theta0 > -np.pi) and np.all(theta0 <= np.pi)
    np.testing.assert_allclose(_wrapdiff(theta0, expected), 0, atol=1e-6)
    assert theta0[5] == pytest.approx(np.pi, abs=1e-6)  # π, not −π
    np.testing.assert_allclose(result.values["objective"], 2 * ARC_HALF, atol=1e-6)
    for lo, hi in result.values["ranges"]:
        assert lo == pytest.approx(-ARC_HALF, abs=1e-6) and hi == pytest.approx(ARC_HALF,
                                                                                abs=1e-6)
    # The grid alone is within half a step; the refinement improved every chain.
    step = result.values["grid_step"]["used_rad"]
    for row in result.values["chains"]:
        assert abs(_wrapdiff(row["grid"]["theta0"], expected[row["chain"] - 1])) <= step / 2
        assert row["refined"]["value"] <= row["grid"]["value"]
        assert not row["refined"]["kept_grid"] or row["grid"]["value"] == pytest.approx(
            2 * ARC_HALF, abs=1e-9)


def test_unreachable_trajectory_pose_is_bad_input(tmp_path, capsys):
    robot, h = arc_robot()
    data = {"kind": "theta0", "robot": robot,
            "pose_set": {"trajectories": [
                {"start": [0, 0, h, 0, 0, 0]},
                {"start": [0, 0, h, 0, 0, 0], "end": [0, 0, h + 500, 0, 0, 0], "count": 5}]}}
    f = write_problem(tmp_path, data)
    assert main(["solve", str(f), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "pose_set.trajectories[1]" in err
    assert "unreachable" in err


# ---------------------------------------------------------------------------- paper robot
@pytest.fixture(scope="module")
def paper_built(tmp_path_factory):
    """Paper robot, pose set: boundary of U over a symmetric 2° cone grid on a 4 mm grid."""
    tmp = tmp_path_factory.mktemp("t0")
    ws_spec = {
        "region": {"center": "home", "x": [-80, 90], "y": [-80, 80], "z": [-48, 32]},
        "orientation_set": {"tilt_cone": {"max_tilt": {"deg": 2},
                                          "yaw": [{"deg": -3}, {"deg": 3}],
                                          "grid": {"tilt": 1, "azimuth": 6, "yaw": 3}}},
        "sampling": {"grid": {"step": 4.0}},
    }
    data = {"kind": "theta0", "robot": "robots/paper.yaml",
            "pose_set": {"workspace": ws_spec}, "lambda": 0.5, "grid_step": {"deg": 1}}
    built = tj.build(load_problem(write_problem(tmp, data, "paper_t0")))
    tj.solve(built)  # collects the angles once
    return built


def _variant(built, **changes):
    problem = built.problem.model_copy(update=changes)
    return dataclasses.replace(built, problem=problem)


def test_working_mode_reading_with_pi_over_3_grid_reproduces_the_paper(paper_built):
    result = tj.solve(_variant(paper_built, grid_step=math.pi / 3, refine=False))
    assert result.values["grid_step"]["points"] == 6
    np.testing.assert_allclose(_wrapdiff(result.values["theta0"], PAPER), 0, atol=1e-12)
    assert result.values["theta0"][2] == pytest.approx(np.pi)  # π is on the grid, −π is not
    assert "reference_comparison" not in result.values   # none asked for
    # The paper robot's file has the paper's θ0: no difference there.
    np.testing.assert_allclose(result.values["robot_file"]["difference_rad"], 0, atol=1e-12)


def test_reference_comparison_solves_the_reference_grid_too(paper_built):
    """A reference with its own grid step: the fine-grid answer is compared with it, and the
    same pose set on the reference's grid gives the paper's θ0 exactly (SPEC.md); a
    reference that is not the coarse grid's answer is reported as such."""
    from rss6opt.config.theta0 import Theta0Reference

    ref = Theta0Reference(theta0=tuple(PAPER), source="paper", grid_step=math.pi / 3)
    result = tj.solve(_variant(paper_built, reference=ref))
    rc = result.values["reference_comparison"]
    assert rc["coarse_grid_equals_reference"] is True
    np.testing.assert_allclose(_wrapdiff(rc["coarse_grid_theta0"], PAPER), 0, atol=1e-12)
    np.testing.assert_allclose(rc["difference_rad"],
                               _wrapdiff(result.values["theta0"], PAPER), atol=1e-12)
    assert all(v > f for v, f in zip(rc["objective_at_reference"], result.values["objective"],
                                     strict=True))
    shifted = Theta0Reference(theta0=tuple(PAPER + 0.3), source="elsewhere",
                              grid_step=math.pi / 3)
    other = tj.solve(_variant(paper_built, reference=shifted))
    assert other.values["reference_comparison"]["coarse_grid_equals_reference"] is False


def test_theta0_follows_the_robot_symmetry(paper_built):
    syms = find_symmetries(paper_built.robot.geometry)
    assert len(syms) == 5
    for refine in (False, True):
        result = tj.solve(_variant(paper_built, refine=refine))
        th = np.asarray(result.values["theta0"])
        step = result.values["grid_step"]["used_rad"]
        for s in syms:
            for i, j in enumerate(s.perm):
                # within the grid step and Table 1 rounding (symmetry angles to ~1e-4 rad)
                assert abs(_wrapdiff(s.map_crank_angle(th[i]), th[j])) <= step + 1e-3, (
                    s.describe(), refine, i, j)
        # The whole-workspace check holds.
        assert result.values["verification"]["verified"]


def _eq16(phi, theta0, lam):
    """Eq. 16 at one θ0 straight from the definition (numpy): r = wrap(φ − θ0)."""
    r = _wrapdiff(phi, theta0)
    return (r.max() - r.min()) + lam * abs(r.max() + r.min())


def _nearest(angles, theta0):
    """The nearest-branch absolute angles at θ0 (ties: the + branch), numpy."""
    plus, minus = angles
    return np.where(np.abs(_wrapdiff(plus, theta0)) <= np.abs(_wrapdiff(minus, theta0)), plus,
                    minus)


def _refined_value(angles, t_star, grid_value, step, lam, reading):
    """What refine must return, in closed form: with every angle unwrapped around the grid's
    best θ0* (φ̃ = θ0* + wrap(φ − θ0*), branch fixed as at θ0*), the epigraph objective
    (U − L) + λ |U + L − 2θ0| with U = max φ̃, L = min φ̃ is smallest at the midpoint clipped to
    the cell where that unwrapping holds; the exact Eq. 16 there, unless the grid is better."""
    phi = angles if reading == "working_mode" else _nearest(angles, t_star)
    tilde = t_star + _wrapdiff(phi, t_star)
    U, L = tilde.max(), tilde.min()
    lb, ub = max(t_star - step, U - math.pi), min(t_star + step, L + math.pi)
    theta = float(np.clip((U + L) / 2, lb, ub))
    exact = _eq16(phi if reading == "working_mode" else _nearest(angles, theta), theta, lam)
    return min(exact, grid_value), theta, exact


def test_eq16_hand_values():
    """Eq. 16 on angles worked by hand, for λ = 0, 0.5, 2 (so a λ mistake shows): φ = {0.1,
    0.5} at θ0 = 0 is 0.4 + 0.6 λ; φ = {3, −3} (an arc through π) is 6 at θ0 = 0 and
    (2π − 6) + (2π − 6) λ at θ0 = 3; the nearest-branch pair (φ+, φ−) = ({0.1, 0.5},
    {2, −2.5}) at θ0 = 1.8 reads r = {0.2, −1.3}: 1.5 + 1.1 λ."""
    near = (np.array([0.1, 0.5]), np.array([2.0, -2.5]))
    for lam in (0.0, 0.5, 2.0):
        cases = [((np.array([0.1, 0.5]), 0.0, "working_mode"), 0.4 + 0.6 * lam),
                 ((np.array([3.0, -3.0]), 0.0, "working_mode"), 6.0),
                 ((np.array([3.0, -3.0]), 3.0, "working_mode"),
                  (2 * np.pi - 6) * (1 + lam)),
                 ((near, 1.8, "nearest"), 1.5 + 1.1 * lam)]
        for (angles, theta0, reading), want in cases:
            assert t0.evaluate(angles, theta0, lam, reading)[0] == pytest.approx(want,
                                                                                  abs=1e-12)
            g = t0.grid_objective(angles, np.array([theta0]), lam, reading)
            assert g["value"] == pytest.approx(want, abs=1e-12)
    r_lo, r_hi = t0.evaluate(near, 1.8, 0.5, "nearest")[1:]
    assert (r_lo, r_hi) == (pytest.approx(-1.3), pytest.approx(0.2))


def test_refinement_reaches_the_closed_form_optimum_of_its_cell(paper_built, tmp_path):
    """refine against its closed form (:func:`_refined_value`), on the shipped-like runs and on
    40 random angle sets (both readings, grids of 0.5° to 40°); each reported value is also Eq.
    16 evaluated from the definition at the reported θ0."""
    runs = [(paper_built, tj.solve(_variant(paper_built))),
            (paper_built, tj.solve(_variant(paper_built, branch_reading="nearest"))),
            (paper_built, tj.solve(_variant(paper_built, grid_step=math.radians(7), weight=2.0)))]
    improved = 0
    for built, result in runs:
        reading, lam = result.values["branch_reading"], result.values["lambda"]
        step = result.values["grid_step"]["used_rad"]
        for i, row in enumerate(result.values["chains"]):
            angles = built.angles.chain(i, reading)
            g = row["grid"]
            want, _, _ = _refined_value(angles, g["theta0"], g["value"], step, lam, reading)
            assert row["value"] == pytest.approx(want, abs=1e-8), (reading, i)
            improved += row["value"] < g["value"] - 1e-6
            phi = angles if reading == "working_mode" else _nearest(angles, row["theta0"])
            assert row["value"] == pytest.approx(_eq16(phi, row["theta0"], lam), abs=1e-10)
    assert improved >= 6
    rng = np.random.default_rng(7)
    improved = 0
    for k in range(40):
        n = int(rng.integers(3, 200))
        centre, spread = rng.uniform(-np.pi, np.pi), rng.uniform(0.1, 5.5)
        phi = centre + spread * (rng.random(n) - 0.5)
        reading = "working_mode" if k % 2 == 0 else "nearest"
        angles = phi if reading == "working_mode" else (phi, phi + rng.uniform(0.5, 3, n))
        grid, step = t0.theta0_grid(math.radians(rng.uniform(0.5, 40)))
        lam = float(rng.uniform(0.05, 2))
        g = t0.grid_objective(angles, grid, lam, reading)
        ref = t0.refine(angles, g["theta0"], g["value"], step, lam, reading)
        want, theta, _ = _refined_value(angles, g["theta0"], g["value"], step, lam, reading)
        assert ref.value == pytest.approx(want, abs=1e-8), (k, reading)
        if want < g["value"] - 1e-9:
            improved += 1
            assert abs(_wrapdiff(ref.theta0, theta)) < 1e-6
        ph = angles if reading == "working_mode" else _nearest(angles, ref.theta0)
        assert ref.value == pytest.approx(_eq16(ph, ref.theta0, lam), abs=1e-10)
    assert improved >= 20
    # Coarse grids, nearest reading: where a branch changes inside the cell, the cell's epigraph
    # optimum can be worse than the grid's best (exact Eq. 16): refine must keep the grid's.
    rng = np.random.default_rng(1)
    kept = 0
    for _ in range(600):
        n = int(rng.integers(3, 40))
        centre, spread = rng.uniform(-np.pi, np.pi), rng.uniform(0.1, 5.5)
        phi = centre + spread * (rng.random(n) - 0.5)
        angles = (phi, phi + rng.uniform(0.5, 3, n))
        grid, step = t0.theta0_grid(math.radians(rng.uniform(5, 60)))
        lam = float(rng.uniform(0.05, 2))
        g = t0.grid_objective(angles, grid, lam, "nearest")
        _, _, exact = _refined_value(angles, g["theta0"], g["value"], step, lam, "nearest")
        if exact > g["value"] + 1e-6:
            ref = t0.refine(angles, g["theta0"], g["value"], step, lam, "nearest")
            assert ref.kept_grid and ref.value == pytest.approx(g["value"], abs=1e-12)
            kept += 1
    assert kept >= 2


def test_whole_workspace_coverage_check_by_hand():
    """The check of θ0's ranges over every inside node (occupancy bins of the circle): bins
    inside [θ0 + r_min, θ0 + r_max] pass, one bin 0.01 rad beyond r_max fails (by 0.01), also
    across ±π."""
    w = 2 * np.pi / tj.CHECK_BINS
    for theta0 in (0.3, np.pi - 0.05):
        occ = np.zeros(tj.CHECK_BINS, bool)
        phi = theta0 + np.linspace(-0.4, 0.5, 50)
        occ[tj._bins(phi)] = True
        assert tj._coverage(occ, theta0, -0.4, 0.5)[0]
        occ[tj._bins(np.array([theta0 + 0.51]))] = True
        ok, excess = tj._coverage(occ, theta0, -0.4, 0.5)
        assert not ok and excess == pytest.approx(0.01, abs=2 * w)


def test_nearest_branch_reading_moves_to_the_other_working_mode(paper_built):
    """SPEC.md: the nearest-branch reading lands far (about π) from the paper's values."""
    wm = tj.solve(_variant(paper_built))
    near = tj.solve(_variant(paper_built, branch_reading="nearest"))
    d = np.abs(_wrapdiff(near.values["theta0"], PAPER))
    assert np.sum(d > np.pi / 2) >= 3, d
    assert near.values["branch_reading"] == "nearest"
    assert "nearest" in near.values["verification"]["method"]
    assert not np.allclose(near.values["theta0"], wm.values["theta0"])


def test_extremes_by_sorting_equal_brute_force():
    rng = np.random.default_rng(3)
    for _ in range(100):
        phi = rng.uniform(-7, 7, int(rng.integers(1, 60)))
        th = np.r_[rng.uniform(-np.pi, np.pi, 40), np.pi]
        lo, hi = t0.extremes_working(phi, th)
        r = t0.wrap(phi[None, :] - th[:, None])
        np.testing.assert_allclose(lo, r.min(axis=1), atol=1e-12)
        np.testing.assert_allclose(hi, r.max(axis=1), atol=1e-12)
        lo2, hi2 = t0.extremes((phi, phi), th, "nearest")
        np.testing.assert_allclose(lo2, lo, atol=1e-12)
        np.testing.assert_allclose(hi2, hi, atol=1e-12)


def test_nearest_branch_interval_stabbing_equals_the_dense_choice():
    rng = np.random.default_rng(4)
    for k in range(200):
        n = int(rng.integers(1, 80))
        plus = rng.uniform(-7, 7, n)
        minus = plus + rng.uniform(-3, 3, n) if k % 3 else rng.uniform(-4, 4, n)
        if k % 4 == 0:  # stationary configurations (|c| = 1): both branches coincide
            same = rng.random(n) < 0.5
            minus[same] = plus[same]
        G = int(rng.integers(1, 300))
        th = rng.uniform(-np.pi, np.pi, G) if k % 2 else t0.theta0_grid(2 * np.pi / G)[0]
        lo, hi = t0.extremes_nearest(plus, minus, th)
        r = t0.relative_nearest(plus, minus, th)
        np.testing.assert_allclose(lo, r.min(axis=1), atol=1e-9)
        np.testing.assert_allclose(hi, r.max(axis=1), atol=1e-9)


# ---------------------------------------------------------------------------- bad input
DELETE = object()
TRAJ = {"trajectories": [{"start": [0, 0, 219, 0, 0, 0], "end": [5, 0, 219, 0, 0, 0],
                          "count": 3}]}
BAD = [
    ("grid_step_zero", "grid_step", 0, "grid_step", "(0, pi]"),
    ("reference_five", "reference", {"theta0": [0, 0, 0, 0, 0], "source": "x"},
     "reference.theta0", "six angles"),
    ("reference_step", "reference", {"theta0": [0] * 6, "source": "x", "grid_step": -1},
     "reference.grid_step", "(0, pi]"),
    ("reference_source", "reference", {"theta0": [0] * 6}, "reference.source", "missing"),
    ("grid_step_big", "grid_step", {"deg": 270}, "grid_step", "(0, pi]"),
    ("lambda_negative", "lambda", -1, "lambda", "greater than or equal"),
    ("reading", "branch_reading", "closest", "branch_reading", "'working_mode' or 'nearest'"),
    ("pose_set_missing", "pose_set", DELETE, "pose_set", "missing"),
    ("pose_set_empty", "pose_set", {}, "pose_set.trajectories", "exactly one of"),
    ("both_sources", "pose_set", {**TRAJ, "workspace": {
        "region": {"x": [-1, 1], "y": [-1, 1], "z": [-1, 1]}, "orientations": [[0, 0, 0]],
        "sampling": {"grid": {"step": 1}}}}, "pose_set.trajectories", "exactly one of"),
    ("theta_limits", "pose_set", {"workspace": {
        "region": {"x": [-1, 1], "y": [-1, 1], "z": [-1, 1]}, "orientations": [[0, 0, 0]],
        "sampling": {"grid": {"step": 1}}, "constraints": {"theta_limits": [-1, 1]}}},
     "pose_set.workspace", "relative to theta0"),
    ("count_zero", "pose_set", {"trajectories": [{"start": [0, 0, 219, 0, 0, 0], "count": 0}]},
     "pose_set.trajectories[0].count", "greater than or equal"),
    ("pose_short", "pose_set", {"trajectories": [{"start": [0, 0, 219]}]},
     "pose_set.trajectories[0].start", "pose"),
    ("typo", "refine_", True, "(top level)", "did you mean 'refine'"),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_theta0_input_exits_2_naming_the_field(case, tmp_path, capsys):
    _, key, value, field, fragment = case
    data = {"kind": "theta0", "robot": str(PROBLEMS / "robots" / "paper.yaml"),
            "pose_set": copy.deepcopy(TRAJ)}
    if value is DELETE:
        del data[key]
    else:
        data[key] = copy.deepcopy(value)
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    line = input_error_line(capsys, ["validate", str(f)], f)
    assert line.startswith(f"{f}: {field}"), line
    assert fragment in line, line


# ---------------------------------------------------------------------------- golden result
def test_golden_result_of_shipped_theta0_problem(tmp_path):
    """Regression only: problems/theta0.yaml re-solved now equals the committed
    results/theta0/result.json. The independent checks are the closed-form arcs
    (test_closed_form_optimum_to_1e_6_including_wrapping_arcs), the paper's values on its π/3
    grid and test_refinement_reaches_the_closed_form_optimum_of_its_cell."""
    stored = json.loads((ROOT / "results" / "theta0" / "result.json").read_text())
    problem = load_problem(PROBLEMS / "theta0.yaml")
    out = tmp_path / "out"
    result, files = __import__("rss6opt.pipeline", fromlist=["run"]).run(problem, out)
    assert result.success and stored["status"] == "solved"
    np.testing.assert_allclose(_wrapdiff(result.values["theta0"], stored["theta0"]), 0,
                               atol=1e-7)
    np.testing.assert_allclose(result.values["objective"], stored["objective"], rtol=1e-8)
    np.testing.assert_allclose(result.values["ranges"], stored["ranges"], atol=1e-7)
    assert stored["reference_comparison"]["coarse_grid_equals_reference"] is True
    assert stored["verification"]["verified"] is True
    assert result.values["pose_set"]["boundary_points"] == stored["pose_set"]["boundary_points"]
    names = {f.name for f in files}
    assert {"result.json", "theta0_objective.png", "theta0_ranges.png", "objective.csv"} <= names


def test_readme_theta0_example_is_a_valid_problem(tmp_path):
    import re

    text = (ROOT / "README.md").read_text()
    block = re.search(r"## θ0 selection\n.*?```yaml\n(.*?)```", text, flags=re.S).group(1)
    problem = load_problem(write_problem(tmp_path, yaml.safe_load(block)))
    assert problem.kind == "theta0" and problem.weight == 0.5
    assert problem.grid_step == pytest.approx(math.radians(0.5))

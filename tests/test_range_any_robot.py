"""The range problem on any robot (issue #16, second half), one test per reported defect:

* per-chain ``lower``/``upper`` defaulting to the motor limits, and ``min_side`` (Reachy Mini's
  one-sided per-chain box, in which the head cannot rise from neutral);
* ``initial_range`` halved until the start box is proper, a tiny box that fails being a solve
  failure (exit 1, the file named), not bad input;
* a reference value only where a problem file asks for one;
* one tolerance for the NLP, the continuation's sign test and every check, so that zero margins
  verify (the paper robot's r equals an independent bisection's), and margin shortfalls said so;
* ``exchange`` at ``max_rounds`` verifying the box it returns, labelled with its own figures;
* ``-o`` checked before any work; a robot that cannot assemble told from a bad home guess;
* the workspace and θ0 problems using the motor limits.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

import rss6opt
from rss6opt.cli import main
from rss6opt.config import load_problem
from rss6opt.errors import CannotAssemble, SolverFailed
from rss6opt.formulations import max_range as mr
from rss6opt.formulations import range_problem
from rss6opt.formulations.direct_kinematics import dk_path
from rss6opt.robot import robot_from_dict

from . import numpy_kinematics as npk
from .problems import FIXTURES, PROBLEMS, ROOT, input_error_line, paper_robot

PAPER_YAML = str(PROBLEMS / "robots" / "paper.yaml")
REACHY_YAML = str(PROBLEMS / "robots" / "reachy_mini.yaml")
FAST = {"sampling": {"corners": True, "faces": True, "sobol": 32, "seed": 0},
        "exchange": {"max_rounds": 4, "starts": 2, "scan": 256},
        "verification": {"sobol": 500, "refine": False}}


def _write(tmp_path, data: dict, name: str = "problem.yaml") -> str:
    f = tmp_path / name
    f.write_text(yaml.safe_dump(data))
    return str(f)


def _reachy(**changes) -> dict:
    return {"kind": "max_range", "robot": REACHY_YAML, **FAST, **changes}


def _paper_main(**changes) -> dict:
    data = yaml.safe_load((PROBLEMS / "max_range.yaml").read_text())
    data["robot"] = PAPER_YAML
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return data


@pytest.fixture(scope="module")
def reachy():
    return rss6opt.load_robot(REACHY_YAML)


# ---------------------------------------------------------------------------- bounds
def test_bounds_default_to_the_motor_limits_or_take_one_or_six(tmp_path, reachy):
    lo, hi, src = load_problem(_write(tmp_path, _reachy())).bounds()
    np.testing.assert_array_equal(np.c_[lo, hi], reachy.theta_limits)
    assert "motor limits" in src
    six = [-0.1, -0.2, -0.3, -0.4, -0.5, -0.6]
    lo, hi, src = load_problem(_write(tmp_path, _reachy(lower=six, upper={"deg": 20}))).bounds()
    np.testing.assert_allclose(lo, six)
    np.testing.assert_allclose(hi, np.radians(20))
    assert "lower and upper from the problem file" in src
    # The paper robot has no motor limits: (-pi, pi] on every chain.
    lo, hi, _ = load_problem(_write(tmp_path, {"kind": "max_range",
                                               "robot": PAPER_YAML})).bounds()
    np.testing.assert_allclose(np.c_[lo, hi], np.tile([-np.pi, np.pi], (6, 1)))


def _limits_excluding_home() -> dict:
    data = yaml.safe_load((PROBLEMS / "robots" / "paper.yaml").read_text())
    data["geometry"]["chains"][2]["theta_limits"] = [0.1, 0.6]
    return data


BAD = [
    ("min_side_too_big", _reachy(min_side=0.8), "min_side: expected at most the room"),
    ("lower_positive", _reachy(lower=0.5), "lower: expected -pi <= lower < 0"),
    ("lower_five", _reachy(lower=[-0.1] * 5), "lower: expected six angles"),
    ("upper_beyond_pi", _reachy(upper=4.0), "upper: expected angles within [-pi, pi]"),
    ("limits_exclude_home", {"kind": "max_range", "robot": "INLINE"},
     "lower: the robot's motor limits of chain 3 [0.1, 0.6] rad exclude home"),
    ("exchange_tolerance", _reachy(exchange={"tolerance": 1e-6}),
     "exchange.tolerance: moved to margins.tolerance"),
    ("reference_without_value", _reachy(reference={"source": "x"}), "reference.theta_max"),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_bounds_are_one_line_errors(case, tmp_path, capsys):
    _, data, fragment = case
    if data["robot"] == "INLINE":
        data = {**data, "robot": _limits_excluding_home()}
    f = _write(tmp_path, data)
    line = input_error_line(capsys, ["solve", f, "-o", str(tmp_path / "out")], f,
                            allow_warnings=True)
    assert fragment in line, line
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------------------- min_side
def test_reachy_per_chain_is_one_sided_without_min_side(reachy):
    """The defect: the widest per-chain box of Reachy Mini turns every motor only one way
    (odd chains [-0.63, 0], even [0, +0.63]), the way that lowers the head."""
    lim = reachy.theta_limits
    spec = mr.RangeSpec(reachy, common=False, lower=lim[:, 0], upper=lim[:, 1])
    sol = mr.solve_sampled(spec, mr.unit_samples(True, True, 0, 0))
    assert sol.status.success
    assert np.max(sol.box.hi[0::2]) < 1e-6 and np.min(sol.box.lo[1::2]) > -1e-6
    assert np.min(sol.box.hi[1::2]) > 0.5 and np.max(sol.box.lo[0::2]) < -0.5


def test_reachy_per_chain_min_side_moves_both_ways_and_verifies(tmp_path, reachy):
    f = _write(tmp_path, _reachy(range="per_chain", min_side={"deg": 10},
                                 formulation="sampled_nlp",
                                 sampling={"corners": True, "faces": True, "sobol": 0},
                                 verification={"sobol": 200, "refine": False}))
    problem = range_problem.build(load_problem(f))
    res = range_problem.solve(problem)
    assert res.status.value == "solved" and res.values["verified"], res.reason
    lo, hi, ms = res.values["theta_min"], res.values["theta_max"], math.radians(10)
    assert np.all(lo <= -ms + 1e-9) and np.all(hi >= ms - 1e-9)
    # min_side binds where the head would otherwise not rise (odd chains' upper side)
    np.testing.assert_allclose(hi[0::2], ms, atol=1e-6)
    assert res.values["bounds"]["min_side"] == pytest.approx(ms)
    assert "reference_comparison" not in res.values  # the file asks for none
    # independent: margins by the numpy kinematics at random θ of the box, reached from home
    g = npk.from_geometry(reachy.geometry)
    thetas = lo + np.random.default_rng(8).random((150, 6)) * (hi - lo)
    out = problem.spec.paths(thetas)
    assert out["success"].all()
    for pose, th in zip(out["pose"], thetas, strict=True):
        np.testing.assert_allclose(npk.closure(g, pose, th), 0, atol=1e-8)
        j1, J2 = npk.jacobians(g, pose, th)
        assert np.all(reachy.working_mode * j1 / reachy.geometry.crank_lengths > 1e-3 - 1e-6)
        lc = reachy.geometry.characteristic_length
        assert np.linalg.det(J2) / lc**3 >= 1e-3 - 1e-6


@pytest.mark.parametrize("formulation,range_", [("exchange", "per_chain"),
                                                ("bisection", "common")])
def test_min_side_that_cannot_be_met_says_so(formulation, range_, tmp_path, capsys):
    """min_side 0.3 rad > Reachy's common range 0.2716: the box [-0.3, 0.3]⁶ that every
    admissible box contains is not proper (a det J2 shortfall)."""
    f = _write(tmp_path, _reachy(range=range_, formulation=formulation, min_side=0.3))
    out = tmp_path / "out"
    rc = main(["solve", f, "-o", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 1, err
    assert f in err and "min_side = 0.3 rad cannot be met" in err and "theta = [" in err
    assert "det J2" in err and "Traceback" not in err
    doc = json.loads((out / "result.json").read_text())
    assert doc["status"] == "infeasible" and len(doc["failed_at_theta"]) == 6


# ---------------------------------------------------------------------------- start box
def test_initial_range_is_halved_until_the_start_box_is_proper(reachy):
    """The defect: initial_range 0.3 on Reachy exited 2 ("bad input"). The 0.3 box is not
    proper (a corner path stops at a parallel singularity); 0.15 is."""
    lim = reachy.theta_limits
    spec = mr.RangeSpec(reachy, lower=lim[:, 0], upper=lim[:, 1], initial_range=0.3)
    U = mr.unit_samples(True, True, 0, 0)
    box, poses, tried = mr.start_box(spec, U)
    assert tried == [0.3, 0.15]
    np.testing.assert_allclose(box.hi, 0.15)
    assert not all(dk_path(reachy, np.zeros(6), th, reachy.home.pose).success
                   for th in mr.Box.symmetric(0.3).theta(U))
    np.testing.assert_allclose(reachy.closure(poses[5], box.theta(U[5])[0]), 0, atol=1e-9)


def test_start_box_that_fails_even_tiny_is_a_solve_failure_naming_the_file(tmp_path, capsys):
    """Margins met at home by 1e-7 only: every box, even ±1e-3 rad, falls short. That is a
    failed solve (exit 1) naming the file, what failed and where."""
    robot = paper_robot()
    _, m = mr.margins_function(robot)(robot.home.pose, np.zeros(6))
    j1_home = float(np.min(np.array(m).ravel()[:6]))
    f = _write(tmp_path, _paper_main(margins={"j1": j1_home - 1e-7}))
    rc = main(["solve", f, "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert rc == 1, err
    assert err.startswith(f"{f}: infeasible: no proper start box"), err
    assert "half-width 0.001 rad" in err and "theta = [" in err and "J1 margin" in err


# ---------------------------------------------------------------------------- reference
def test_a_reference_only_where_the_file_asks_for_one(monkeypatch):
    """The defect: every robot's result.json and ranges.png compared it with the paper's
    ±0.9948. Now only problems/max_range.yaml asks (its `reference`)."""
    assert "reference" in yaml.safe_load((PROBLEMS / "max_range.yaml").read_text())
    for name in ("max_range_reachy_mini.yaml", "max_range_reachy_mini_per_chain.yaml"):
        assert "reference" not in yaml.safe_load((PROBLEMS / name).read_text())
    main_doc = json.loads((ROOT / "results" / "max_range" / "result.json").read_text())
    assert main_doc["reference_comparison"]["source"] == "paper Section 4.2"
    assert main_doc["reference_comparison"]["theta_max"] == [0.9948] * 6
    reachy_doc = (ROOT / "results" / "max_range_reachy_mini" / "result.json").read_text()
    assert "reference" not in json.loads(reachy_doc) and "0.9948" not in reachy_doc
    # the picture draws the reference exactly when the values carry one
    from rss6opt.plots import max_range as plots

    labels = {}
    monkeypatch.setattr(plots, "save", lambda fig, path: labels.setdefault(
        path, [t.get_text() for t in fig.axes[0].get_legend().get_texts()]))
    for doc in (main_doc, json.loads(reachy_doc)):
        plots.ranges_figure(doc, doc["name"], "t")
    assert any("reference (paper Section 4.2)" in t for t in labels["max_range"])
    assert not any("reference" in t for t in labels["max_range_reachy_mini"])
    assert "motor limits" in labels["max_range_reachy_mini"]


# ---------------------------------------------------------------------------- tolerance
def _corner_at_zero_j1(robot):
    """The paper robot's binding corner direction and the r where its J1 margin is 0 (by
    bisection on strict continuations), plus the margin's slope there."""
    doc = json.loads((ROOT / "results" / "max_range" / "result.json").read_text())
    row = next(b for b in doc["binding"] if b["constraint"].startswith("j1"))
    d = np.sign(row["theta"])
    lo, hi = 0.9, 1.1
    for _ in range(45):
        mid = 0.5 * (lo + hi)
        ok = dk_path(robot, np.zeros(6), mid * d, robot.home.pose).success
        lo, hi = (mid, hi) if ok else (lo, mid)
    return d, lo


def test_the_sign_test_and_verify_use_the_tolerance():
    """The defect: a J1 margin of −1e-8 (IPOPT's tolerance) counted as a crossing. Now a sign
    change means a margin below −tolerance, in dk_path, dk_paths and verify alike."""
    robot = paper_robot()
    d, r0 = _corner_at_zero_j1(robot)
    fn = mr.margins_function(robot)
    # step past r0 until the corner's J1 margin is between -1e-7 and -1e-9
    r = r0
    for _ in range(60):
        r += 2e-9
        p = dk_path(robot, np.zeros(6), r * d, robot.home.pose, sign_tol=1e-6)
        m = float(np.min(np.array(fn(p.pose, r * d)[1]).ravel()[:6]))
        if m < -1e-9:
            break
    assert -1e-7 < m < -1e-9, m
    assert p.success
    strict = dk_path(robot, np.zeros(6), r * d, robot.home.pose)
    assert not strict.success and "bifurcation" in strict.reason
    assert not dk_path(robot, np.zeros(6), r * d, robot.home.pose, sign_tol=1e-10).success
    from rss6opt.formulations.direct_kinematics import dk_paths

    batch = dk_paths(robot, (r * d)[None, :], robot.home.pose, fallback=False, sign_tol=1e-6)
    assert batch["success"][0]
    assert not dk_paths(robot, (r * d)[None, :], robot.home.pose, fallback=False)["success"][0]
    # the range problem's own continuations (scans, start box, bisection) use its tolerance
    spec = mr.RangeSpec(robot, j1_margin=0.0, det_margin=0.0, tolerance=1e-6)
    assert spec.paths((r * d)[None, :], fallback=False)["success"][0]
    assert spec.path(r * d).success
    # verify with zero margins: the box meets them to the tolerance, and only to it
    box = mr.Box.symmetric(r)
    v = mr.verify(spec, box, sobol=100, refine=False)
    assert v.verified, v.reason
    assert v.as_dict()["tolerance"] == 1e-6
    tight = mr.verify(spec, box, sobol=100, refine=False, tolerance=1e-10)
    assert not tight.verified and "margin shortfall" in tight.reason
    assert not mr.box_is_proper(spec, box, mr.unit_samples(True, False, 0), tolerance=1e-10)
    assert mr.box_is_proper(spec, box, mr.unit_samples(True, False, 0))


@pytest.mark.slow
def test_zero_margin_main_job_verifies_and_equals_an_independent_bisection(tmp_path):
    """The zero-margin main job (margins 0/0) verifies, and its r equals, to 1e-6, the r of a
    bisection that only uses strict continuations (sign test at 0, no NLP)."""
    f = _write(tmp_path, _paper_main(margins={"j1": 0.0, "det_j2": 0.0},
                                     verification={"sobol": 2000}))
    out = tmp_path / "out"
    assert main(["solve", f, "-o", str(out), "-q"]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["status"] == "solved" and doc["verified"], doc["reason"]
    assert doc["verification"]["tolerance"] == doc["margins_required"]["tolerance"] == 1e-6
    assert doc["reference_comparison"]["theta_max"] == [0.9948] * 6  # the file asks for it
    r_nlp = doc["theta_max"][0]
    spec = mr.RangeSpec(paper_robot(), j1_margin=0.0, det_margin=0.0, tolerance=0.0,
                        lower=-1.05, upper=1.05, min_side=0.95)
    bis = mr.solve_bisection(spec, mr.unit_samples(True, True, 64, 1), tolerance=1e-7)
    assert abs(r_nlp - bis.box.hi[0]) < 1e-6, (r_nlp, bis.box.hi[0])


def test_zero_margin_sampled_nlp_verifies():
    """The sampled NLP alone, zero margins: its box verifies (it ended not_verified before)."""
    robot = paper_robot()
    spec = mr.RangeSpec(robot, j1_margin=0.0, det_margin=0.0)
    sol = mr.solve_sampled(spec, mr.unit_samples(True, True, 64, 0))
    v = mr.verify(spec, sol.box, sobol=500, refine=False)
    assert sol.status.success and v.verified, v.reason
    assert v.min_j1_margin > -1e-6


def test_a_margin_shortfall_is_called_one():
    """A box slightly too large: the paths meet a J1 margin below the required one; the
    message says 'margin shortfall' and names J1, not 'cannot be reached'."""
    robot = paper_robot()
    doc = json.loads((ROOT / "results" / "max_range" / "result.json").read_text())
    v = mr.verify(mr.RangeSpec(robot), mr.Box.symmetric(doc["theta_max"][0] + 0.01),
                  sobol=200, refine=False)
    assert not v.verified and "margin shortfall" in v.reason and "J1 margin" in v.reason
    assert "cannot be reached" not in v.reason.split(";")[0]


# ---------------------------------------------------------------------------- exchange
def test_exchange_at_max_rounds_verifies_the_box_it_returns(tmp_path):
    """The defect: at max_rounds exchange returned the re-solved box unverified, labelled with
    the previous box's violations. Per-chain paper range from 8 samples, max_rounds 1."""
    f = _write(tmp_path, {
        "kind": "max_range", "robot": PAPER_YAML, "range": "per_chain",
        "sampling": {"corners": False, "faces": False, "sobol": 8, "seed": 0},
        "exchange": {"max_rounds": 1, "starts": 1, "scan": 32},
        "verification": {"sobol": 50, "refine": False}})
    res = range_problem.solve(range_problem.build(load_problem(f)))
    v = res.values
    assert res.status.value == "max_iterations"
    assert v["verification"] is not None and not v["verified"]
    last = v["history"][-1]
    assert len(v["history"]) == 1 and last["violations"] > 0
    np.testing.assert_array_equal(last["theta_max"], v["theta_max"])
    np.testing.assert_array_equal(last["theta_min"], v["theta_min"])
    assert "its box: not verified" in res.reason


# ---------------------------------------------------------------------------- -o
@pytest.fixture()
def no_build(monkeypatch):
    """Fail the test if a max_range problem gets built (the check must come first)."""
    from rss6opt.jobs import JOBS, Job
    from rss6opt.pipeline import _import_jobs

    _import_jobs()

    def refuse(problem):
        raise AssertionError("built before the output directory was checked")

    job = JOBS["max_range"]
    monkeypatch.setitem(JOBS, "max_range", Job(job.kind, refuse, job.solve, job.report))


def test_output_dir_is_checked_before_any_work(tmp_path, capsys, no_build):
    f = _write(tmp_path, {"kind": "max_range", "robot": PAPER_YAML})
    existing = tmp_path / "a_file"
    existing.write_text("x")
    line = input_error_line(capsys, ["solve", f, "-o", str(existing)], existing)
    assert line == f"error: -o {existing}: exists and is not a directory; choose another " \
                   "output directory"
    under = existing / "sub" / "dir"
    line = input_error_line(capsys, ["solve", f, "-o", str(under)], under)
    assert f"cannot be created: {existing} is a file" in line
    # the file's output_dir field: the message names the file and the field
    g = _write(tmp_path, {"kind": "max_range", "robot": PAPER_YAML, "output_dir": "a_file"},
               "with_dir.yaml")
    line = input_error_line(capsys, ["solve", g], g)
    assert "output_dir:" in line and "exists and is not a directory" in line


# ---------------------------------------------------------------------------- assembly
def test_a_robot_that_cannot_assemble_is_bad_input_naming_the_robot_file(tmp_path, capsys):
    """Table 1 as printed: no pose closes the six chains at θ = 0 (the multi-start search
    finds none), so the old hint "set home_guess nearer" was wrong."""
    robot_file = str(FIXTURES / "paper_table1_as_printed.yaml")
    f = _write(tmp_path, {"kind": "max_range", "robot": robot_file})
    line = input_error_line(capsys, ["solve", f, "-o", str(tmp_path / "out")], robot_file,
                            allow_warnings=True)
    assert "cannot assemble" in line and "home_guess" not in line.split("(")[0]
    assert not (tmp_path / "out").exists()
    # rods of 40 mm, inline: the problem file is named
    data = yaml.safe_load((PROBLEMS / "robots" / "paper.yaml").read_text())
    data["geometry"]["all_chains"]["rod_length"] = 40
    g = _write(tmp_path, {"kind": "max_range", "robot": data}, "short_rods.yaml")
    line = input_error_line(capsys, ["solve", g, "-o", str(tmp_path / "out")], g)
    assert "cannot assemble" in line


def test_a_bad_home_guess_is_still_called_one():
    """Newton from a guess in the base plane fails (a singular start) but poses exist: then
    the hint is right, and it gives one of them."""
    data = yaml.safe_load((PROBLEMS / "robots" / "paper.yaml").read_text())
    data["home_guess"] = [0, 0, 0, 0, 0, 0]
    robot = robot_from_dict(data)
    with pytest.raises(SolverFailed, match=r"set home_guess .* e\.g\. \[") as info:
        robot.home  # noqa: B018
    assert not isinstance(info.value, CannotAssemble)
    pose = np.array([float(x) for x in str(info.value).split("e.g. [")[1].split("]")[0]
                     .split(",")])
    g = npk.from_geometry(robot.geometry)
    np.testing.assert_allclose(npk.closure(g, pose, np.zeros(6)), 0, atol=5e-3)  # 6 digits


# ---------------------------------------------------------------------------- motor limits
def test_workspace_defaults_to_the_motor_limits(tmp_path, reachy):
    base = {"kind": "workspace", "robot": REACHY_YAML,
            "region": {"center": "home", "x": [-85, 85], "y": [-85, 85], "z": [-90, 35],
                       "allow_clipping": True},
            "orientations": [[0, 0, 0]], "sampling": {"grid": {"step": 5.0}}}
    docs = {}
    for name, cons in (("motor", {}), ("none", {"constraints": {"theta_limits": "none"}})):
        f = _write(tmp_path, {**base, **cons}, f"{name}.yaml")
        assert main(["solve", f, "-o", str(tmp_path / name), "-q"]) == 0
        docs[name] = json.loads((tmp_path / name / "result.json").read_text())
    c = docs["motor"]["conditions"]
    np.testing.assert_allclose(c["theta_limits"], reachy.theta_limits)
    assert c["theta_limits_source"] == "the robot's motor limits (theta_limits)"
    assert docs["none"]["conditions"]["theta_limits"] is None
    v = {k: d["workspaces"][0]["volume"]["grid"]["volume_mm3"] for k, d in docs.items()}
    assert v["motor"] < 0.9 * v["none"]
    # independent: the share of level poses of the region that the numpy IK puts within the
    # URDF limits on the working mode (Monte Carlo) against the two volumes' ratio
    g = npk.from_geometry(reachy.geometry)
    rng = np.random.default_rng(3)
    lo, hi = np.array([-85, -85, -90]), np.array([85, 85, 35])
    pts = lo + rng.random((20000, 3)) * (hi - lo)
    poses = np.c_[pts + reachy.home.pose[:3], np.zeros((20000, 3))]
    theta, cc = npk.ik_batch(g, poses, reachy.working_mode)
    reach = np.all(np.abs(cc) <= 1, axis=1)
    lim = reachy.theta_limits
    within = reach & np.all((theta >= lim[:, 0]) & (theta <= lim[:, 1]), axis=1)
    box = float(np.prod(hi - lo))
    assert within.mean() * box == pytest.approx(v["motor"], rel=0.05)
    assert reach.mean() * box == pytest.approx(v["none"], rel=0.05)


def test_theta0_reports_whether_the_required_span_fits_the_motor_limits(tmp_path, reachy):
    h = reachy.home.pose
    f = _write(tmp_path, {
        "kind": "theta0", "robot": REACHY_YAML, "refine": False, "grid_step": {"deg": 1},
        "pose_set": {"trajectories": [
            {"start": [0, 0, 177, 0, 0, {"deg": -50}], "end": [0, 0, 177, 0, 0, {"deg": 50}],
             "count": 41}]}})
    assert main(["solve", f, "-o", str(tmp_path / "out"), "-q"]) == 0
    doc = json.loads((tmp_path / "out" / "result.json").read_text())
    ml = doc["motor_limits"]
    assert ml["limited"]
    # independent: the numpy IK's angles over the yaw sweep, relative to the chosen θ0
    g = npk.from_geometry(reachy.geometry)
    yaw = np.radians(np.linspace(-50, 50, 41))
    poses = np.c_[np.tile(h[:3], (41, 1)), np.zeros((41, 2)), yaw]
    theta, _ = npk.ik_batch(g, poses, reachy.working_mode)
    phi = theta + reachy.geometry.theta0
    rel = np.angle(np.exp(1j * (phi - np.array(doc["theta0"]))))
    need = rel.max(axis=0) - rel.min(axis=0)
    np.testing.assert_allclose(ml["required_span"], need, atol=1e-6)
    have = reachy.theta_limits[:, 1] - reachy.theta_limits[:, 0]
    assert ml["span_fits"] == (need <= have).tolist()
    lim = reachy.theta_limits
    inside = (rel.min(axis=0) >= lim[:, 0]) & (rel.max(axis=0) <= lim[:, 1])
    assert ml["range_within_limits"] == inside.tolist()
    # Compared with the robot file's own θ0 (Reachy's motor zeros), not with the paper's.
    assert "reference_comparison" not in doc and "paper" not in doc
    np.testing.assert_allclose(doc["robot_file"]["theta0"], reachy.geometry.theta0, atol=1e-12)
    rel_file = np.angle(np.exp(1j * theta))   # θ relative to the file's θ0
    lo, hi = rel_file.min(axis=0), rel_file.max(axis=0)
    want = hi - lo + 0.5 * np.abs(hi + lo)   # Eq. 16 at the file's θ0 (λ = 0.5)
    np.testing.assert_allclose(doc["robot_file"]["objective"], want, atol=1e-6)

"""The control-loop API (issue 13): statuses, limits and ranges, clamping, the tracking DK, the
generated C against the Python path, and the compiled per-call path.

Every status is built from a known configuration and checked with an independent computation:
tests/numpy_kinematics.py (IK, J1, J2), the URDF limits read from the fixture, the max_range
result read as JSON, and ``dk_path`` (a separate implementation of the continuation rules).
The robots here use the compiled per-call path (``use_fast("compiled")``; the first run
compiles each robot's C, later runs find it in the cache).
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

import rss6opt
from rss6opt.errors import CodegenError, InputError, ProblemFileError, UnreachablePoseError
from rss6opt.formulations.direct_kinematics import dk_path
from rss6opt.operator import CheckStatus, TrackStatus, check, check_theta, clamp
from rss6opt.operator.checks import _sx_theta_records

from . import numpy_kinematics as npk
from .problems import PAPER_YAML, PROBLEMS, ROOT

pytest.importorskip("cffi")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

REACHY_YAML = PROBLEMS / "robots" / "reachy_mini.yaml"
RANGE_JSON = ROOT / "results" / "max_range" / "result.json"
HEAD_Z = 177.0
# Reachy Mini: a pose past det J2 = 0 inside its documented range and motor limits (found by
# tests/test_reachy_mini.py, which checks it against the numpy Jacobians and their IK).
PAST_SINGULARITY = np.array([-5.65, -12.42, HEAD_Z - 8.61, math.radians(-22.81),
                             math.radians(38.04), math.radians(62.06)])
# Two Reachy Mini poses, each ok (reachable, inside the motor limits, det J2 margin > 0.01),
# whose straight segment crosses det J2 = 0 twice (between s ≈ 0.09 and s ≈ 0.76): found by
# a random search around PAST_SINGULARITY; re-checked below with numpy.
SEGMENT_A = np.array([-4.535, -11.337, 170.788, -0.7943, 0.3823, 1.2683])
SEGMENT_B = np.array([-6.765, -13.503, 165.992, -0.0019, 0.9455, 0.8980])
# A θ ray of Reachy Mini that meets a parallel singularity (det J2 changes sign) at s ≈ 0.70
# inside the motor limits (found by marching random rays with dk_path).
SINGULAR_RAY = np.array([-0.11, 1.14, -0.25, 1.32, 0.29, -0.76])


@pytest.fixture(scope="module")
def reachy():
    return rss6opt.load_robot(REACHY_YAML).use_fast("compiled")


@pytest.fixture(scope="module")
def paper():
    """The paper robot with its committed proper range attached."""
    return rss6opt.load_robot(PAPER_YAML).use_fast("compiled").attach_range(RANGE_JSON)


def _npk_margins(robot, pose):
    """Independent (θ, c, b_i s_i·sw_i, σ det J2 / L_c³) from tests/numpy_kinematics.py."""
    g = npk.from_geometry(robot.geometry)
    theta, c = npk.ik(g, pose, robot.working_mode)
    J1, J2 = npk.jacobians(g, pose, theta)
    lc = np.mean(np.linalg.norm(g["plat"], axis=1))
    det = np.linalg.det(np.c_[J2[:, :3], J2[:, 3:] / lc])
    return theta, c, robot.working_mode * J1 / g["crank"], robot.home.assembly_mode * det


@pytest.fixture(params=["compiled", "sx"])
def backend(request):
    return None if request.param == "compiled" else "sx"


# ---------------------------------------------------------------------------- statuses
def test_ok_at_a_pose_near_home_with_every_field_checked(paper, backend):
    pose = paper.home.pose + np.array([4.0, -3.0, 2.0, 0.02, -0.01, 0.03])
    c = check(paper, pose, backend=backend)
    theta, cc, m, det = _npk_margins(paper, pose)
    assert c.status is CheckStatus.OK and c.ok and c.chains == ()
    np.testing.assert_allclose(c.theta, theta, atol=1e-12)
    np.testing.assert_allclose(c.c, cc, atol=1e-12)
    np.testing.assert_allclose(c.j1_margin, m, atol=1e-12)
    assert c.det_margin == pytest.approx(det, rel=1e-10)
    doc = json.loads(RANGE_JSON.read_text())
    dist = np.min(np.minimum(theta - doc["theta_min"], np.array(doc["theta_max"]) - theta))
    assert c.range_distance == pytest.approx(dist, abs=1e-12)


def test_near_singularity_past_det_j2_zero_on_reachy(reachy, backend):
    """A reachable pose inside the motor limits with det J2 on the other side of zero."""
    c = check(reachy, PAST_SINGULARITY, backend=backend)
    _, cc, m, det = _npk_margins(reachy, PAST_SINGULARITY)
    assert det < 0 and np.all(np.abs(cc) <= 1) and np.all(m > 1e-3)  # numpy: past det = 0
    assert c.status is CheckStatus.NEAR_SINGULARITY
    assert c.singular and c.chains == () and c.bifurcation_chains == ()
    assert c.det_margin == pytest.approx(det, rel=1e-9)
    assert c.motor_chains == () and c.unreachable_chains == ()
    assert "past det J2 = 0" in c.reason


def test_near_singularity_threshold_is_the_det_margin(reachy, backend):
    """Along home -> PAST_SINGULARITY the det margin falls through 1e-3 then 0: just above the
    threshold is ok, just below (still positive) is near_singularity."""
    home = reachy.home.pose

    def det_at(s):
        return _npk_margins(reachy, home + s * (PAST_SINGULARITY - home))[3]

    lo, hi = 0.5, 1.0  # det > 0 at 0.5, < 0 at 1 (numpy)
    for _ in range(20):  # to ~5e-7 in s, i.e. ~1.5e-6 in the margin either side of 1e-3
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if det_at(mid) > 1e-3 else (lo, mid)
    above, below = home + lo * (PAST_SINGULARITY - home), home + hi * (PAST_SINGULARITY - home)
    assert 1e-3 < det_at(lo) < 1e-3 + 1e-5 and 1e-3 - 1e-5 < det_at(hi) < 1e-3
    assert check(reachy, above, backend=backend).ok
    c = check(reachy, below, backend=backend)
    assert c.status is CheckStatus.NEAR_SINGULARITY and 0 < c.det_margin < 1e-3


def test_near_singularity_at_a_bifurcation_names_the_chain(paper, backend):
    """Translating the paper robot along y until chain 4 stops reaching (numpy c_4 = 1, found
    by bisection): just inside, chain 4's J1 margin is positive but below 1e-3 (its IK
    branches meet), det J2 is far from zero; the status names chain 4."""
    g = npk.from_geometry(paper.geometry)
    home, d = paper.home.pose, np.array([0, 100.0, 0, 0, 0, 0])
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.all(np.abs(npk.ik(g, home + mid * d, [1] * 6)[1]) <= 1) \
            else (lo, mid)
    pose = home + (lo - 1e-7) * d
    _, cc, m, det = _npk_margins(paper, pose)
    assert np.all(np.abs(cc) <= 1) and 0 < m[3] < 1e-3 and np.all(np.delete(m, 3) > 0.2)
    assert det > 1
    c = check(paper, pose, backend=backend)
    assert c.status is CheckStatus.NEAR_SINGULARITY and c.chains == (4,)
    assert c.bifurcation_chains == (4,) and not c.singular
    assert check(paper, home + (lo - 1e-3) * d, backend=backend).status is not \
        CheckStatus.NEAR_SINGULARITY


def _urdf_limits_relative(robot):
    import xml.etree.ElementTree as ET

    from .problems import FIXTURES

    root = ET.parse(FIXTURES / "reachy_mini_1.13.0" / "stewart_joints.urdf").getroot()
    lim = {j.get("name"): j.find("limit") for j in root.findall("joint")}
    out = np.array([[float(lim[f"stewart_{i}"].get("lower")),
                     float(lim[f"stewart_{i}"].get("upper"))] for i in range(1, 7)])
    return out - robot.geometry.theta0[:, None]


def test_outside_motor_limits_on_reachy(reachy, backend):
    """Roll 0.85 rad at the neutral position: reachable, far from singular, but crank 2 beyond
    its URDF limit (numpy IK against the limits read from the URDF fixture)."""
    pose = reachy.home.pose + np.array([0, 0, 0, 0.85, 0, 0])
    theta, cc, m, det = _npk_margins(reachy, pose)
    lim = _urdf_limits_relative(reachy)
    outside = [i + 1 for i in range(6) if not lim[i, 0] <= theta[i] <= lim[i, 1]]
    assert outside == [2] and np.all(np.abs(cc) <= 1) and det > 0.5 and np.all(m > 0.25)
    c = check(reachy, pose, backend=backend)
    assert c.status is CheckStatus.OUTSIDE_MOTOR_LIMITS and c.chains == (2,)
    # rolled the other way, crank 5 goes above its upper limit
    pose = reachy.home.pose + np.array([0, 0, 0, -0.85, 0, 0])
    theta = _npk_margins(reachy, pose)[0]
    assert theta[4] > lim[4, 1] and np.all(np.delete(theta, 4) < np.delete(lim[:, 1], 4))
    assert check(reachy, pose, backend=backend).chains == (5,)


def test_unreachable_pose(reachy, backend):
    pose = reachy.home.pose + np.array([0, 0, 40.0, 0, 0, 0])
    _, cc, _, _ = _npk_margins(reachy, pose)
    c = check(reachy, pose, backend=backend)
    assert c.status is CheckStatus.UNREACHABLE
    assert c.chains == tuple(i + 1 for i in range(6) if abs(cc[i]) > 1) != ()


def test_precedence_with_several_conditions(reachy, backend):
    """On the line home -> PAST_SINGULARITY: at s = 1.2 past det J2 = 0 *and* outside the motor
    limits (motor limits win); at s = 1.8 unreachable as well (unreachable wins). Every
    condition is still reported in its own set."""
    home = reachy.home.pose
    p12 = home + 1.2 * (PAST_SINGULARITY - home)
    c = check(reachy, p12, backend=backend)
    _, cc, _, det = _npk_margins(reachy, p12)
    assert det < 0 and np.all(np.abs(cc) <= 1)
    assert c.status is CheckStatus.OUTSIDE_MOTOR_LIMITS and c.singular
    p18 = home + 1.8 * (PAST_SINGULARITY - home)
    c = check(reachy, p18, backend=backend)
    assert c.status is CheckStatus.UNREACHABLE and c.motor_chains != ()


def test_outside_proper_range_paper(paper, backend):
    """θ1 = 1.0 rad, just past the proper range ±0.997384 (read from result.json), else 0."""
    doc = json.loads(RANGE_JSON.read_text())
    theta = np.array([1.0, 0, 0, 0, 0, 0])
    c = check_theta(paper, theta, backend=backend)
    assert c.status is CheckStatus.OUTSIDE_PROPER_RANGE and c.chains == (1,)
    assert c.range_distance == pytest.approx(doc["theta_max"][0] - 1.0, abs=1e-15)
    assert np.max(np.abs(paper.closure(c.pose, theta))) < 1e-9  # the DK pose closes the chains
    p = check(paper, c.pose, backend=backend)
    assert p.status is CheckStatus.OUTSIDE_PROPER_RANGE and p.chains == (1,)
    low = check_theta(paper, [0, 0, 0, -1.0, 0, 0], backend=backend)
    assert low.status is CheckStatus.OUTSIDE_PROPER_RANGE and low.chains == (4,)
    inside = check_theta(paper, [0.99, 0, 0, 0, 0, 0], backend=backend)
    assert inside.ok and inside.range_distance == pytest.approx(doc["theta_max"][0] - 0.99)


def test_check_theta_marches_from_home_like_dk_path(reachy, paper, backend):
    """check_theta's DK is the continuation from home along s·θ: where dk_path stops (a
    singularity, a bifurcation, a jump, no convergence) it stops at the same s."""
    cases = [(reachy, SINGULAR_RAY, TrackStatus.SINGULARITY, CheckStatus.NEAR_SINGULARITY),
             (reachy, [-1.28, 1.41, 0.29, -0.24, 0.45, -0.64], TrackStatus.JUMP,
              CheckStatus.NEAR_SINGULARITY),
             (reachy, [-0.54, 0.92, -0.63, -0.15, -1.17, -0.31], TrackStatus.NO_CONVERGENCE,
              CheckStatus.UNREACHABLE),
             (paper, 1.2 * np.array([1, 1, -1, -1, -1, 1.0]), TrackStatus.BIFURCATION,
              CheckStatus.NEAR_SINGULARITY)]
    words = {TrackStatus.SINGULARITY: "parallel singularity", TrackStatus.JUMP: "jumped",
             TrackStatus.NO_CONVERGENCE: "did not converge", TrackStatus.BIFURCATION:
             "bifurcation"}
    for robot, theta, track, status in cases:
        ref = dk_path(robot, np.zeros(6), theta, robot.home.pose)
        c = check_theta(robot, theta, backend=backend)
        assert words[track] in ref.reason
        assert c.track is track and c.status is status, (theta, c)
        assert c.reached == pytest.approx(ref.reached, abs=1e-9)
        assert np.all(np.isnan(c.pose))
    c = check_theta(paper, 1.2 * np.array([1, 1, -1, -1, -1, 1.0]), backend=backend)
    assert c.chains == c.bifurcation_chains == (6,)  # dk_path: "sign J1 change in chain(s) [6]"


def test_check_theta_outside_motor_limits(reachy, backend):
    theta = np.array([0.0, -0.9, 0, 0, 0, 0])  # chain 2's limit is −0.7697 (URDF)
    assert _urdf_limits_relative(reachy)[1, 0] > -0.9
    c = check_theta(reachy, theta, backend=backend)
    assert c.status is CheckStatus.OUTSIDE_MOTOR_LIMITS and c.chains == (2,)


def test_bad_input_is_an_input_error(reachy, backend):
    for bad in ([1, 2, 3], [np.nan] * 6, np.zeros((2, 5))):
        with pytest.raises(InputError, match="expected"):
            check(reachy, bad, backend=backend)
        with pytest.raises(InputError, match="expected"):
            check_theta(reachy, bad, backend=backend)


def test_vectorised_checks_equal_single_ones(reachy, backend):
    poses = np.array([reachy.home.pose, PAST_SINGULARITY, reachy.home.pose + [0, 0, 40, 0, 0, 0],
                      reachy.home.pose + [0, 0, 0, 0.85, 0, 0]])
    many = check(reachy, poses, backend=backend)
    assert len(many) == 4 and many.labels() == [
        "ok", "near_singularity", "unreachable", "outside_motor_limits"]
    assert many.counts()["ok"] == 1
    for k in range(4):
        assert many[k].as_dict() == check(reachy, poses[k], backend=backend).as_dict() or \
            np.isnan(many[k].range_distance)


# ---------------------------------------------------------------------------- C vs Python
def _assert_records_equal(a, b, atol):
    for name in ("status", "chains", "unreachable", "motor", "range", "bifurcation",
                 "singular", "track"):
        diff = np.flatnonzero(a[name] != b[name])
        assert diff.size == 0, f"{name} differs at {diff[:5]}: {a[name][diff[:5]]} vs " \
                               f"{b[name][diff[:5]]}"
    for name in ("theta", "pose", "c", "j1_margin", "det_margin", "range_distance", "reached"):
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=atol, equal_nan=True,
                                   err_msg=name)


def test_c_check_pose_agrees_with_python_on_1e4_poses(reachy, paper):
    """The generated C (export-form IK, Householder det) against the SX Kinematics and the
    numpy rules, on 10⁴ poses near and far from home (some unreachable, some past det = 0)."""
    rng = np.random.default_rng(13)
    for robot, half in ((reachy, [20, 20, 25, 0.8, 0.8, 1.3]), (paper, [40, 40, 30, 0.3, 0.3,
                                                                          0.4])):
        poses = robot.home.pose + np.array(half) * rng.uniform(-1, 1, (5000, 6))
        a = check(robot, poses).records
        b = check(robot, poses, backend="sx").records
        assert len(set(a["status"])) >= 3  # the set exercises several statuses
        _assert_records_equal(a, b, 1e-9)


def test_c_check_theta_agrees_with_python_on_1e4_angles(reachy):
    """C check_theta (its own C march) against the Python lockstep march on 10⁴ θ: the same
    statuses, march outcomes and stops, poses to 1e-9 mm."""
    rng = np.random.default_rng(14)
    lim = reachy.theta_limits
    theta = rng.uniform(1.1 * lim[:, 0], 1.1 * lim[:, 1], (10_000, 6)) * \
        rng.uniform(0.2, 1.0, (10_000, 1))
    a = check_theta(reachy, theta).records
    b = _sx_theta_records(reachy, theta, reachy.limits(), evaluation="compiled")
    assert len(set(a["track"])) >= 3 and len(set(a["status"])) >= 3
    _assert_records_equal(a, b, 1e-9)


def test_tracker_c_agrees_with_python_step_by_step(reachy):
    rng = np.random.default_rng(15)
    c_tr, sx_tr = reachy.tracker(), reachy.tracker(backend="sx")
    assert (c_tr.backend, sx_tr.backend) == ("compiled", "sx")
    theta = np.zeros(6)
    for _ in range(60):
        theta = theta + rng.normal(0, 0.08, 6)
        a, b = c_tr.step(theta), sx_tr.step(theta)
        assert (a.status, a.steps, a.rejected, a.iterations, a.chains) == \
            (b.status, b.steps, b.rejected, b.iterations, b.chains)
        np.testing.assert_allclose(a.pose, b.pose, atol=1e-10)
        if not a.accepted:
            theta = c_tr.theta
    np.testing.assert_allclose(c_tr.theta, sx_tr.theta, atol=0)


# ---------------------------------------------------------------------------- tracker
def _lissajous(robot, n=10_000, dt=1e-3):
    """10 s of head motion at 1 kHz inside Reachy Mini's documented range."""
    t = np.arange(n) * dt
    w = 2 * np.pi * np.array([0.3, 0.23, 0.41, 0.5, 0.37, 0.29])
    amp = np.array([12.0, 10.0, 8.0, 0.3, 0.25, 0.5])
    return t, robot.home.pose + amp * np.sin(w * t[:, None] + np.arange(6))


def test_tracker_follows_10s_at_1khz_on_reachy(reachy):
    """Every step accepted, closure residual ≤ 1e-9 mm, the pose the one the θ came from (IK of
    known poses) to 1e-9 mm; warm starts need about one Newton step."""
    t, poses = _lissajous(reachy)
    assert check(reachy, poses).ok.all()
    theta = np.array([reachy.ik(p) for p in poses])
    tr = reachy.tracker(theta[0], poses[0])
    worst_res, worst_err, iters = 0.0, 0.0, 0
    for k in range(1, len(t)):
        s = tr.step(theta[k])
        assert s.accepted, (k, s)
        worst_res = max(worst_res, s.residual)
        worst_err = max(worst_err, float(np.max(np.abs(s.pose[:3] - poses[k, :3]))))
        iters += s.iterations
    assert worst_res <= 1e-9 and worst_err <= 1e-9
    assert np.max(np.abs(tr.pose - poses[-1])) < 1e-9
    assert iters / (len(t) - 1) < 2.5


def test_tracker_stops_at_the_singular_corner_and_recovers(reachy):
    """θ(t) = s(t)·SINGULAR_RAY at 1 kHz, s from 0 to 1: accepted up to the parallel
    singularity, refused from there on (det J2 never changes sign on an accepted pose, numpy);
    it stops where dk_path stops; commanded back, it follows again (no wedge)."""
    ref = dk_path(reachy, np.zeros(6), SINGULAR_RAY, reachy.home.pose)
    assert "parallel singularity" in ref.reason
    s = np.linspace(0, 1, 1001)
    tr = reachy.tracker()
    accepted, refused = [], []
    for sk in s[1:]:
        step = tr.step(sk * SINGULAR_RAY)
        if step.accepted:
            accepted.append(sk)
            assert _npk_margins(reachy, step.pose)[3] > 0
        else:
            refused.append(step.status)
            assert np.allclose(step.pose, tr.pose)
    assert refused[0] is TrackStatus.SINGULARITY  # later ones are larger steps from the corner
    last = max(accepted)
    assert accepted == list(s[1:len(accepted) + 1])  # a prefix: nothing past the corner
    assert last <= ref.reached < last + 1e-3 + 1e-12
    assert np.allclose(tr.theta, last * SINGULAR_RAY, atol=0)
    back = tr.step(0.5 * SINGULAR_RAY)
    assert back.accepted and np.max(np.abs(reachy.ik(back.pose) - 0.5 * SINGULAR_RAY)) < 1e-9


def test_tracker_refuses_jumps_and_bad_input_and_keeps_its_state(reachy):
    theta = 0.05 * SINGULAR_RAY
    tr = reachy.tracker(jump_ratio=1e-9, min_step=1e-3)  # any real corrector is a "jump"
    s = tr.step(theta)
    assert s.status is TrackStatus.JUMP and not s.accepted
    np.testing.assert_allclose(tr.theta, 0, atol=0)
    np.testing.assert_allclose(tr.pose, reachy.home.pose, atol=1e-12)
    assert reachy.tracker().step(theta).accepted  # the default rule accepts the same step
    tr = reachy.tracker()
    s = tr.step([np.nan] * 6)
    assert s.status is TrackStatus.INVALID_INPUT and np.allclose(tr.theta, 0)
    with pytest.raises(InputError, match="tracker start"):
        reachy.tracker(theta=[5, 5, 5, 5, 5, 5])
    with pytest.raises(InputError, match="min_step"):
        reachy.tracker(min_step=1.0, max_step=0.1)


def test_tracker_reports_the_bifurcating_chain(paper):
    tr = paper.tracker()
    s = tr.step(1.2 * np.array([1, 1, -1, -1, -1, 1.0]))
    assert s.status is TrackStatus.BIFURCATION and s.chains == (6,)
    assert "chain(s) [6]" in s.reason


# ---------------------------------------------------------------------------- clamping
def test_clamp_stops_before_the_first_non_ok_pose(reachy):
    home = reachy.home.pose
    res = clamp(reachy, PAST_SINGULARITY, home)
    assert res.clamped and res.target.status is CheckStatus.NEAR_SINGULARITY
    assert check(reachy, res.pose).ok
    after = home + (res.fraction + 1e-8) * (PAST_SINGULARITY - home)
    assert not check(reachy, after).ok
    assert _npk_margins(reachy, res.pose)[3] >= reachy.limits().det_margin  # numpy
    assert res.stopped_by.status is CheckStatus.NEAR_SINGULARITY
    inside = home + [1, 1, 1, 0.01, 0.01, 0.01]
    assert not clamp(reachy, inside, home).clamped
    with pytest.raises(InputError, match="last_good"):
        clamp(reachy, PAST_SINGULARITY, 1.01 * PAST_SINGULARITY)
    # a segment that leaves the ok set and comes back is cut where it first leaves
    cut = clamp(reachy, SEGMENT_B + [0, 0, 40, 0, 0, 0], SEGMENT_A)
    assert cut.fraction < 0.1


# ---------------------------------------------------------------------------- limits
def test_limits_and_attached_ranges(reachy):
    robot = rss6opt.load_robot(REACHY_YAML)
    lim = robot.limits()
    np.testing.assert_allclose(lim.theta_limits, _urdf_limits_relative(robot), atol=1e-11)
    np.testing.assert_array_equal(lim.velocity_limits, 8.0)
    assert lim.proper_range is None and lim.j1_margin == lim.det_margin == 1e-3
    with pytest.raises(InputError, match=r"computed for robot 'paper' \(parameter hash "):
        robot.attach_range(RANGE_JSON)
    robot.attach_range({"theta_min": -0.3, "theta_max": [0.3] * 6,
                        "margins": {"j1": 0.01, "det_j2": 0.02}})
    lim = robot.limits()
    assert lim.proper_range.source == "inline" and (lim.j1_margin, lim.det_margin) == (0.01, 0.02)
    assert robot.check_theta([0.35, 0, 0, 0, 0, 0]).status is CheckStatus.OUTSIDE_PROPER_RANGE
    for bad, field in (({"theta_min": 0.1, "theta_max": 0.3}, "theta_min <= 0"),
                       ({"theta_max": 0.3}, "theta_min: missing"),
                       ({"theta_min": -0.1, "theta_max": 0.3, "margin": 1}, "margin: unknown")):
        with pytest.raises(ProblemFileError, match=field):
            robot.attach_range(bad)
    robot.attach_range(None)
    assert robot.limits().proper_range is None
    # Reachy Mini's own committed range (results/max_range_reachy_mini) is accepted
    own = ROOT / "results" / "max_range_reachy_mini" / "result.json"
    r = json.loads(own.read_text())["theta_max"][0]
    robot.attach_range(own)
    assert robot.limits().proper_range.theta_max[0] == r
    assert robot.check_theta([r - 0.01, 0, 0, 0, 0, 0]).ok
    c = robot.check_theta([r + 0.01, 0, 0, 0, 0, 0])
    assert c.status is CheckStatus.OUTSIDE_PROPER_RANGE and c.chains == (1,)
    paper = rss6opt.load_robot(PAPER_YAML).attach_range(RANGE_JSON)
    rng = paper.limits().proper_range
    doc = json.loads(RANGE_JSON.read_text())
    np.testing.assert_array_equal(rng.theta_max, doc["theta_max"])
    assert paper.limits().j1_margin == pytest.approx(doc["margins_required"]["j1"] - 1e-6)


def test_a_result_that_is_not_verified_is_refused(tmp_path):
    doc = json.loads(RANGE_JSON.read_text())
    doc["verified"] = False
    bad = tmp_path / "result.json"
    bad.write_text(json.dumps(doc))
    robot = rss6opt.load_robot(PAPER_YAML)
    with pytest.raises(ProblemFileError, match="verified: expected 'sampled', 'certified'"):
        robot.attach_range(bad)
    for how in ("sampled", "certified"):  # docs/CERTIFICATE.md
        doc["verified"] = how
        bad.write_text(json.dumps(doc))
        assert robot.attach_range(bad).limits().proper_range is not None
    (tmp_path / "w.json").write_text(json.dumps({"kind": "workspace"}))
    with pytest.raises(ProblemFileError, match="kind: expected a max_range result"):
        robot.attach_range(tmp_path / "w.json")


# ---------------------------------------------------------------------------- fast path
def test_compiled_ik_and_dk_equal_the_sx_ones(reachy):
    sx = rss6opt.load_robot(REACHY_YAML).use_fast("sx")
    assert reachy.fast is not None and sx.fast is None and "SX" in sx.fast_reason
    rng = np.random.default_rng(16)
    poses = reachy.home.pose + np.array([20, 20, 20, 0.6, 0.6, 0.9]) * rng.uniform(-1, 1,
                                                                                   (300, 6))
    for p in poses:
        try:
            a = reachy.ik(p)
        except UnreachablePoseError as exc:
            with pytest.raises(UnreachablePoseError) as ref:
                sx.ik(p)
            assert exc.chains == ref.value.chains and str(exc) == str(ref.value)
            continue
        np.testing.assert_allclose(a, sx.ik(p), atol=1e-12)
        assert np.allclose(reachy.ik(list(p)), a) and np.allclose(reachy.ik(tuple(p)), a)
        th = a
        da, db = reachy.dk(th), sx.dk(th)
        assert (da.status, da.iterations) == (db.status, db.iterations)
        np.testing.assert_allclose(da.pose, db.pose, atol=1e-12)
    for bad in ([np.nan] * 6, [1, 2, 3], np.zeros((1, 6)) + reachy.home.pose):
        try:
            ref = sx.ik(bad)
        except InputError as exc:
            with pytest.raises(type(exc), match=str(exc)[:20]):
                reachy.ik(bad)
        else:
            np.testing.assert_allclose(reachy.ik(bad), ref, atol=1e-12)


def test_without_a_compiler_the_sx_path_says_why(monkeypatch, tmp_path):
    monkeypatch.setenv("RSS6OPT_CC", "no-such-compiler-xyz")
    monkeypatch.setenv("RSS6OPT_CACHE_DIR", str(tmp_path))
    robot = rss6opt.load_robot(PAPER_YAML).use_fast("auto")
    assert robot.fast is None and "no C compiler" in robot.fast_reason
    pose = robot.home.pose + [1, 0, 0, 0, 0, 0]
    assert robot.check(pose).ok and robot.tracker().backend == "sx"
    assert robot.ik(pose).shape == (6,)
    # (a robot whose C this process has not loaded yet: other motor limits, other source)
    other = rss6opt.Robot(robot.geometry.replace(theta_limits=np.tile([-1.5, 1.5], (6, 1))))
    with pytest.raises(CodegenError, match="no C compiler"):
        other.use_fast("compiled")
    monkeypatch.setenv("RSS6OPT_FAST", "fastest")
    with pytest.raises(InputError, match="RSS6OPT_FAST"):
        _ = rss6opt.load_robot(PAPER_YAML).fast


def test_without_cffi_the_sx_path_says_why(monkeypatch):
    """No cffi: ``auto`` falls back to the SX Functions and says so, ``compiled`` is an error
    naming cffi, and the calls still give the compiled path's answers."""
    import sys

    fast = rss6opt.load_robot(PAPER_YAML).use_fast("auto")
    pose = fast.home.pose + [1, -2, 0.5, 0.01, 0, -0.02]
    want_theta, want_check = fast.ik(pose), fast.check(pose)
    monkeypatch.setitem(sys.modules, "cffi", None)   # import cffi now raises ImportError
    robot = rss6opt.load_robot(PAPER_YAML).use_fast("auto")
    assert robot.fast is None and "cffi is not installed" in robot.fast_reason
    np.testing.assert_allclose(robot.ik(pose), want_theta, atol=1e-12)
    assert robot.check(pose).status == want_check.status
    assert robot.tracker().backend == "sx"
    with pytest.raises(CodegenError, match="cffi"):
        rss6opt.load_robot(PAPER_YAML).use_fast("compiled")


# ---------------------------------------------------------------------------- the C export
def test_export_header_has_the_limits_and_range_and_the_example_prints_the_status(tmp_path,
                                                                                  capsys):
    """codegen --range: the header's default limits are the robot's motor limits and the
    range; the example (strict flags) prints check_theta's status for its angles."""
    import re
    import subprocess

    from rss6opt.cli import main as cli
    from rss6opt.codegen import compile_library

    rng = tmp_path / "range.json"
    doc = json.loads(RANGE_JSON.read_text())
    rng.write_text(json.dumps(doc))
    assert cli(["codegen", str(PAPER_YAML), "-o", str(tmp_path / "c"), "--range", str(rng)]) == 0
    capsys.readouterr()
    header = next((tmp_path / "c").glob("*.h")).read_text()
    robot = rss6opt.load_robot(PAPER_YAML)

    def macro(name):
        m = re.search(rf"#define paper_{name} \{{([^}}]*)\}}", header)
        return np.array([float(x) for x in m.group(1).split(",")])

    np.testing.assert_array_equal(macro("MOTOR_MIN"), robot.theta_limits[:, 0])
    np.testing.assert_array_equal(macro("RANGE_MAX"), doc["theta_max"])
    assert "#define paper_HAS_RANGE 1" in header and "#define paper_STATUS_UNREACHABLE 4" in header
    src = next((tmp_path / "c").glob("*.c"))
    exe = compile_library(tmp_path / "c" / "main.c", tmp_path / "c" / "ex", shared=False,
                          flags=["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2"],
                          extra_sources=[src])
    for theta, status in (([0.5, 0, 0, 0, 0, 0], "0 (ok)"),
                          ([1.0, 0, 0, 0, 0, 0], "1 (outside_proper_range), chains mask 1")):
        out = subprocess.run([str(exe), *map(str, theta)], capture_output=True, text=True,
                             timeout=30).stdout
        assert f"status: {status}" in out, out


def test_a_result_naming_another_robot_is_refused_by_its_hash(tmp_path):
    """A result that records the robot's parameter hash (results since issue 13) is checked
    by that hash, without rebuilding its robot."""
    doc = json.loads(RANGE_JSON.read_text())
    robot = rss6opt.load_robot(PAPER_YAML)
    doc.pop("problem")
    doc["robot_parameter_hash"] = "0123456789ab"
    path = tmp_path / "result.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"parameter hash 0123456789ab\), not for 'paper'"):
        robot.attach_range(path)
    doc["robot_parameter_hash"] = robot.geometry.parameter_hash
    path.write_text(json.dumps(doc))
    assert robot.attach_range(path).limits().proper_range.parameter_hash == \
        robot.geometry.parameter_hash


def test_robot_file_proper_range_is_attached_on_load(tmp_path, capsys):
    """``proper_range:`` in a robot file (a result path relative to the file, or inline) is
    attached when the robot loads, so check, limits and codegen use it without ``--range``;
    a missing file, another robot's range and a bad box are one-line errors naming the robot
    file and the field."""
    import re

    from rss6opt.cli import main as cli

    from .problems import input_error_line

    result = ROOT / "results" / "max_range_reachy_mini" / "result.json"
    doc = json.loads(result.read_text())
    sub = tmp_path / "robots"
    sub.mkdir()
    f = sub / "reachy.yaml"
    rel = Path("..") / "range.json"
    shutil.copy(result, tmp_path / "range.json")
    f.write_text(REACHY_YAML.read_text() + f"proper_range: {rel.as_posix()}\n")
    robot = rss6opt.load_robot(f)
    np.testing.assert_array_equal(robot.limits().proper_range.theta_max, doc["theta_max"])
    theta = np.array(doc["theta_max"]) * np.array([1.05, 0, 0, 0, 0, 0])
    assert robot.check_theta(theta).status == CheckStatus.OUTSIDE_PROPER_RANGE
    assert rss6opt.load_robot(REACHY_YAML).check_theta(theta).status == CheckStatus.OK
    assert cli(["codegen", str(f), "-o", str(tmp_path / "c")]) == 0
    capsys.readouterr()
    header = next((tmp_path / "c").glob("*.h")).read_text()
    m = re.search(r"#define reachy_mini_RANGE_MAX \{([^}]*)\}", header)
    np.testing.assert_array_equal([float(v) for v in m.group(1).split(",")], doc["theta_max"])
    inline = tmp_path / "inline.yaml"
    inline.write_text(PAPER_YAML.read_text()
                      + "proper_range: {theta_min: -0.5, theta_max: 0.4, margins: {j1: 0.01}}\n")
    lim = rss6opt.load_robot(inline).limits()
    assert lim.proper_range.theta_max.tolist() == [0.4] * 6 and lim.j1_margin == 0.01
    for case, tail in (("missing", "proper_range: nope.json\n"),
                       ("other_robot", f"proper_range: {result}\n"),
                       ("bad_box", "proper_range: {theta_min: 0.5, theta_max: 0.6}\n")):
        bad = tmp_path / f"{case}.yaml"
        bad.write_text(PAPER_YAML.read_text() + tail)
        line = input_error_line(capsys, ["info", str(bad), "--no-home"], bad)
        assert "proper_range" in line, line


def test_robot_file_proper_range_stays_with_that_robot(tmp_path):
    """A robot file's proper_range is not carried to robots derived from it: a sweep's
    design points (other geometry, so the range's parameter hash would not match) and the
    robot rebuilt from a result's ``problem.robot`` (where a relative path means nothing)."""
    from rss6opt.formulations import sweep
    from rss6opt.robot import robot_from_dict

    result = ROOT / "results" / "max_range_reachy_mini" / "result.json"
    shutil.copy(result, tmp_path / "range.json")
    f = tmp_path / "reachy.yaml"
    f.write_text(REACHY_YAML.read_text() + "proper_range: range.json\n")
    robot = rss6opt.load_robot(f)
    assert robot.proper_range is not None
    cfg = sweep.apply_parameters(robot.config, {"rod_length": 90.0}, robot.working_mode)
    assert cfg.proper_range is None and rss6opt.Robot.from_config(cfg).proper_range is None
    dumped = robot.config.model_dump(mode="json")
    assert dumped["proper_range"] == "range.json"
    rebuilt = robot_from_dict(dumped)
    assert rebuilt.proper_range is None
    assert rebuilt.geometry.parameter_hash == robot.geometry.parameter_hash

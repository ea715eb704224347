"""MJCF and URDF export (rss6opt.export, ``rss6opt export``) checked with the real libraries:
MuJoCo loads the MJCF, closes its loops at rss6opt's DK and passive joints and settles there
when driven by its actuators; yourdfpy loads the URDF and its forward kinematics reproduces the
DK pose and puts the ends of chains 2-6 on their platform joints."""

from __future__ import annotations

import functools
import itertools
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
import yourdfpy
from scipy.spatial.transform import Rotation

from rss6opt import load_robot
from rss6opt.cli import main
from rss6opt.export import (
    JOINT_ORDER,
    export,
    joint_states_text,
    mjcf_qpos,
    mjcf_text,
    qpos_layout,
    urdf_text,
)
from rss6opt.formulations.direct_kinematics import dk_paths

from . import numpy_kinematics as npk
from .problems import PAPER_YAML, ROOT, closing_robot, input_error_line, paper_robot

PAPER_HALF_WIDTH = json.loads((ROOT / "results/max_range/result.json").read_text())[
    "theta_max"][0]
REACHY_YAML = ROOT / "problems" / "robots" / "reachy_mini.yaml"
# Reachy Mini's proper range is not computed yet; this box (motor limits ∩ ±0.25 rad) is
# checked by test_reachy_box_is_reached_from_home: the DK continuation from home reaches it
# with J1 and det J2 margins far from zero. At ±0.28 rad a corner is at a parallel singularity.
REACHY_HALF_WIDTH = 0.25


@functools.lru_cache(maxsize=1)
def reachy_robot():
    return load_robot(REACHY_YAML)


def _box(name):
    """``(robot, lo, hi)`` of the θ box the export is checked on."""
    if name == "paper":
        return paper_robot(), -PAPER_HALF_WIDTH, PAPER_HALF_WIDTH
    robot = reachy_robot()
    lim = robot.theta_limits
    return (robot, np.maximum(lim[:, 0], -REACHY_HALF_WIDTH),
            np.minimum(lim[:, 1], REACHY_HALF_WIDTH))


ROBOTS = ["paper", "reachy_mini"]


def _box_thetas(robot, lo, hi, n, seed, corners=0):
    """``n`` θ uniform in the box [lo, hi] (the first ``corners`` of them at random corners)
    and their DK poses on the home branch (continuation from home, independent of export)."""
    rng = np.random.default_rng(seed)
    lo, hi = np.broadcast_to(lo, 6), np.broadcast_to(hi, 6)
    th = lo + (hi - lo) * rng.random((n, 6))
    th[:corners] = np.where(rng.random((corners, 6)) < 0.5, lo, hi)
    res = dk_paths(robot, th, robot.home.pose)
    assert res["success"].all()
    return th, res["pose"]


def _pose_error(pos_m, R, pose):
    """(position error in mm, rotation error in rad) of a body frame against a pose (mm, rad)."""
    e_t = float(np.linalg.norm(np.asarray(pos_m) * 1e3 - pose[:3]))
    e_r = float(Rotation.from_matrix(np.asarray(R) @ npk.rot(pose).T).magnitude())
    return e_t, e_r


def _mujoco(robot, **kwargs):
    text, model = mjcf_text(robot, **kwargs)
    m = mujoco.MjModel.from_xml_string(text)
    return m, mujoco.MjData(m), model


def _set_qpos(m, d, model, pj):
    """qpos by joint name through MuJoCo's own addresses (not the layout the export assumes)."""
    from rss6opt.export import mjcf_joint_values

    for name, value in mjcf_joint_values(model, pj).items():
        adr = m.joint(name).qposadr[0]
        d.qpos[adr:adr + len(value)] = value


# ---------------------------------------------------------------------------- MJCF
def _check_mjcf_closes(robot, thetas, poses, tol_m=1e-9):
    m, d, model = _mujoco(robot)
    assert (m.nq, m.nv, m.neq, m.nu) == (34, 27, 5, 6)
    pid = m.body("platform").id
    worst = {"equality_m": 0.0, "site_gap_m": 0.0, "pose_mm": 0.0, "pose_rad": 0.0}
    for theta, pose in zip(thetas, poses, strict=True):
        pj = robot.passive_joints(pose, theta)
        _set_qpos(m, d, model, pj)
        np.testing.assert_array_equal(d.qpos, mjcf_qpos(model, pj))   # the layout assumed
        mujoco.mj_forward(m, d)
        eq = d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert eq.sum() == 15                                           # 5 connects × 3
        gaps = [np.linalg.norm(d.site(f"rod{i}_end").xpos - d.site(f"platform_joint{i}").xpos)
                for i in range(1, 7)]
        e_t, e_r = _pose_error(d.xpos[pid], d.xmat[pid].reshape(3, 3), pose)
        worst["equality_m"] = max(worst["equality_m"], np.abs(d.efc_pos[:d.nefc][eq]).max())
        worst["site_gap_m"] = max(worst["site_gap_m"], max(gaps))
        worst["pose_mm"] = max(worst["pose_mm"], e_t)
        worst["pose_rad"] = max(worst["pose_rad"], e_r)
        for i in range(6):  # crank hinges at θ, their tips where rss6opt puts them
            assert d.qpos[m.joint(f"crank{i + 1}").qposadr[0]] == pytest.approx(theta[i],
                                                                                 abs=1e-15)
            np.testing.assert_allclose(d.xpos[m.body(f"rod{i + 1}").id] * 1e3,
                                       pj.crank_tips[i], atol=1e-9)
    assert worst["equality_m"] <= tol_m, worst
    assert worst["site_gap_m"] <= tol_m, worst
    assert worst["pose_mm"] <= tol_m * 1e3 and worst["pose_rad"] <= 1e-9, worst
    return worst


def test_reachy_box_is_reached_from_home():
    """The Reachy Mini box used here: every corner reached from home on the home branch with
    J1 and det J2 margins ≥ 0.5; widened to ±0.28 rad, a corner is at a parallel singularity
    (det J2 margin < 1e-2 while J1 stays ≥ 0.5): Reachy's range is bound by det J2, the
    paper robot's by J1."""
    robot, lo, hi = _box("reachy_mini")
    signs = np.array(list(itertools.product([0, 1], repeat=6)), bool)
    res = dk_paths(robot, np.where(signs, hi, lo), robot.home.pose)
    assert res["success"].all()
    assert res["min_j1_margin"].min() >= 0.5 and res["min_det_margin"].min() >= 0.5
    wide = dk_paths(robot, np.array([[-0.28, -0.28, -0.28, 0.28, 0.28, 0.28]]), robot.home.pose)
    assert wide["min_det_margin"][0] < 1e-2 and wide["min_j1_margin"][0] >= 0.5


@pytest.mark.parametrize("name", ROBOTS)
def test_mjcf_closes_the_loops_at_the_dk(name):
    """100 random θ of the box (4 of them corners): qpos from the DK and the passive joints;
    mj_forward's equality residuals ≤ 1e-9 m and the platform body is at the DK pose."""
    robot, lo, hi = _box(name)
    th, poses = _box_thetas(robot, lo, hi, 100, seed=0, corners=4)
    _check_mjcf_closes(robot, th, poses)


def test_mjcf_closes_the_loops_tilted_axes():
    """A robot with tilted axes and one along x (crank frames not aligned with the world)."""
    for seed in (0, 2):
        robot, pose, theta, _ = closing_robot(seed, tilted=True)
        _check_mjcf_closes(robot, [theta], [pose])


def test_mjcf_home_is_qpos0_and_the_keyframe():
    robot = paper_robot()
    m, d, model = _mujoco(robot)
    home = m.key("home")
    np.testing.assert_allclose(home.qpos, m.qpos0, atol=1e-15)
    np.testing.assert_array_equal(home.ctrl, np.zeros(6))
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    pid = m.body("platform").id
    e_t, e_r = _pose_error(d.xpos[pid], d.xmat[pid].reshape(3, 3), robot.home.pose)
    assert e_t < 1e-9 and e_r < 1e-12
    assert [name for name, _ in qpos_layout(model)] == [m.joint(j).name for j in range(m.njnt)]


@pytest.mark.parametrize("name", ROBOTS)
def test_mjcf_joint_ranges_are_the_motor_limits(name):
    robot = _box(name)[0]
    m, _, model = _mujoco(robot)
    limits = robot.theta_limits
    for i in range(6):
        j = m.joint(f"crank{i + 1}")
        assert j.type[0] == mujoco.mjtJoint.mjJNT_HINGE and j.limited[0]
        np.testing.assert_allclose(j.range, limits[i], atol=0)
        np.testing.assert_allclose(m.actuator(f"motor{i + 1}").ctrlrange, limits[i], atol=0)
        assert m.joint(f"rod{i + 1}").type[0] == mujoco.mjtJoint.mjJNT_BALL


def _settle(m, d, target, max_steps=5000, vel_tol=1e-5):
    """Drive from home to ``target`` with the position actuators; stop when every joint
    velocity is below ``vel_tol`` (rad/s) — a criterion that does not look at the answer."""
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    d.ctrl[:] = target
    for step in range(max_steps):
        mujoco.mj_step(m, d)
        if step > 20 and np.abs(d.qvel).max() < vel_tol:
            return step + 1
    return None


def _check_settles(robot, thetas, poses):
    m, d, _ = _mujoco(robot)
    m.opt.gravity[:] = 0
    pid = m.body("platform").id
    worst_t = worst_r = 0.0
    for theta, pose in zip(thetas, poses, strict=True):
        steps = _settle(m, d, theta)
        assert steps is not None, f"not settled in 5000 steps toward theta {theta}"
        e_t, e_r = _pose_error(d.xpos[pid], d.xmat[pid].reshape(3, 3), pose)
        worst_t, worst_r = max(worst_t, e_t), max(worst_r, e_r)
    assert worst_t <= 0.1 and worst_r <= 1e-3, (worst_t, worst_r)
    return worst_t, worst_r


@pytest.mark.parametrize("name", ROBOTS)
def test_mjcf_settles_at_the_dk(name):
    """Gravity off, actuators from home to 20 θ of the box: the platform settles within
    0.1 mm / 1e-3 rad of rss6opt's DK."""
    robot, lo, hi = _box(name)
    th, poses = _box_thetas(robot, lo, hi, 20, seed=1)
    _check_settles(robot, th, poses)


# ---------------------------------------------------------------------------- URDF
def _load_urdf(path):
    return yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False,
                              load_collision_meshes=False)


def _check_urdf(robot, urdf, model, thetas, poses, tol_m=1e-9):
    assert sorted(urdf.actuated_joint_names) == sorted(JOINT_ORDER)
    worst = 0.0
    for theta, pose in zip(thetas, poses, strict=True):
        pj = robot.passive_joints(pose, theta)
        states = yaml.safe_load(joint_states_text(robot, model, pj, "x.urdf", "test"))
        urdf.update_cfg(dict(zip(states["name"], states["position"], strict=True)))
        T = urdf.get_transform("platform", "base_link")
        e_t, e_r = _pose_error(T[:3, 3], T[:3, :3], pose)
        assert e_t <= tol_m * 1e3 and e_r <= 1e-9, (e_t, e_r)
        A = npk.joints(npk.from_geometry(robot.geometry), pose) * 1e-3
        for i in range(1, 7):
            joint = urdf.get_transform(f"platform_joint{i}", "base_link")[:3, 3]
            np.testing.assert_allclose(joint, A[i - 1], atol=tol_m)
            if i > 1:
                end = urdf.get_transform(f"rod{i}_end", "base_link")[:3, 3]
                worst = max(worst, float(np.linalg.norm(end - joint)))
        for i in range(6):
            crank = urdf.get_transform(f"rod{i + 1}_x", "base_link")[:3, 3]
            np.testing.assert_allclose(crank * 1e3, pj.crank_tips[i], atol=1e-9)
    assert worst <= tol_m, worst
    return worst


@pytest.mark.parametrize("name", ROBOTS)
def test_urdf_fk_closes_at_the_dk(tmp_path, name):
    robot, lo, hi = _box(name)
    res = export(robot, tmp_path, "urdf")
    urdf = _load_urdf(tmp_path / f"{name}.urdf")
    _, model = urdf_text(robot)
    th, poses = _box_thetas(robot, lo, hi, 20, seed=2, corners=2)
    _check_urdf(robot, urdf, model, th, poses)
    # The joint_states.yaml written by export (home): every joint zero.
    states = yaml.safe_load((tmp_path / "joint_states.yaml").read_text())
    assert states["name"] == JOINT_ORDER and np.allclose(states["position"], 0, atol=1e-15)
    assert [p.name for p in res.files] == [f"{name}.urdf", "joint_states.yaml"]


def test_urdf_fk_closes_tilted_axes(tmp_path):
    for seed in (0, 2):
        robot, pose, theta, _ = closing_robot(seed, tilted=True)
        text, model = urdf_text(robot)
        (tmp_path / f"r{seed}.urdf").write_text(text)
        _check_urdf(robot, _load_urdf(tmp_path / f"r{seed}.urdf"), model, [theta], [pose])


# ---------------------------------------------------------------------------- CLI and files
def test_cli_export_writes_both_formats(tmp_path, capsys):
    theta = [0.2, -0.1, 0.3, 0.0, -0.25, 0.1]
    assert main(["export", str(PAPER_YAML), "--format", "urdf", "-o", str(tmp_path),
                 "--theta", *map(str, theta)]) == 0
    assert main(["export", str(PAPER_YAML), "--format", "mjcf", "-o", str(tmp_path),
                 "--theta", *map(str, theta)]) == 0
    out = capsys.readouterr().out
    assert "paper.urdf" in out and "joint_states.yaml" in out and "paper.xml" in out
    robot = paper_robot()
    pose = dk_paths(robot, np.array([theta]), robot.home.pose)["pose"][0]
    states = yaml.safe_load((tmp_path / "joint_states.yaml").read_text())
    np.testing.assert_allclose(states["pose"], pose, atol=1e-9)
    _, model = urdf_text(robot)
    _check_urdf(robot, _load_urdf(tmp_path / "paper.urdf"), model, [theta], [pose])
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "paper.xml"))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("given").id)
    mujoco.mj_forward(m, d)
    pid = m.body("platform").id
    e_t, e_r = _pose_error(d.xpos[pid], d.xmat[pid].reshape(3, 3), pose)
    assert e_t < 1e-6 and e_r < 1e-9 and np.abs(d.efc_pos[:d.nefc]).max() < 1e-9
    np.testing.assert_allclose(m.key("given").ctrl, theta, atol=0)
    text = (tmp_path / "paper.xml").read_text()
    assert "Units: metres" in text and "Units: metres" in (tmp_path / "paper.urdf").read_text()


def test_cli_export_pose(tmp_path, capsys):
    robot = paper_robot()
    pose = robot.home.pose + np.array([3.0, -2.0, 4.0, 0.01, 0.02, -0.03])
    assert main(["export", str(PAPER_YAML), "--format", "urdf", "-o", str(tmp_path),
                 "--pose", *(repr(float(x)) for x in pose)]) == 0
    states = yaml.safe_load((tmp_path / "joint_states.yaml").read_text())
    np.testing.assert_allclose(states["theta"], robot.ik(pose), atol=1e-12)
    _, model = urdf_text(robot)
    _check_urdf(robot, _load_urdf(tmp_path / "paper.urdf"), model, [robot.ik(pose)], [pose])


@pytest.mark.parametrize("case", ["output_is_file", "output_uncreatable", "pose_unreachable",
                                  "pose_count", "theta_text", "theta_no_dk", "theta_limits",
                                  "bad_robot"])
def test_cli_export_bad_input(tmp_path, capsys, case):
    robot_file = PAPER_YAML
    out = tmp_path / "out"
    extra: list[str] = []
    named = robot_file
    if case == "output_is_file":
        out = tmp_path / "file.txt"
        out.write_text("x")
        named = out
    elif case == "output_uncreatable":
        (tmp_path / "file.txt").write_text("x")
        out = tmp_path / "file.txt" / "sub"
        named = out
    elif case == "pose_unreachable":
        extra = ["--pose", "0", "0", "600", "0", "0", "0"]
    elif case == "pose_count":
        extra = ["--pose", "0", "0", "200", "0", "0", "nan"]
    elif case == "theta_text":
        extra = ["--theta", "0", "0", "0", "0", "0", "x"]
    elif case == "theta_no_dk":
        extra = ["--theta", "3", "3", "3", "3", "3", "3"]
    elif case == "theta_limits":   # Reachy Mini chain 2's lower motor limit is -0.7697 rad
        robot_file = named = REACHY_YAML
        extra = ["--theta", "0", "-0.8", "0", "0", "0", "0"]
    else:
        robot_file = tmp_path / "bad.yaml"
        robot_file.write_text(PAPER_YAML.read_text().replace("crank_length: 55",
                                                             "crank_length: -55"))
        named = robot_file
    line = input_error_line(capsys, ["export", str(robot_file), "--format", "mjcf", "-o",
                                     str(out), *extra], named)
    field = {"output_is_file": "-o", "output_uncreatable": "-o", "pose_unreachable": "--pose",
             "pose_count": "--pose", "theta_text": "--theta", "theta_no_dk": "--theta",
             "theta_limits": "--theta", "bad_robot": "crank_length"}[case]
    assert field in line, line
    if case == "theta_limits":
        assert "chain(s) 2 outside the motor limits" in line, line
    if case.startswith(("pose", "theta")):
        assert not out.exists()   # checked before anything is written


def test_urdf_rpy_of_any_rotation():
    """rpy_from_matrix (the crank origins' rpy) against scipy, gimbal lock included: a crank
    pointing straight up or down at θ = 0 has pitch ±π/2."""
    from rss6opt.export.model import rpy_from_matrix

    rots = list(Rotation.random(200, random_state=3).as_matrix())
    for yaw in (0.3, -2.0):
        for pitch in (np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-9):
            rots.append(Rotation.from_euler("ZYX", [yaw, pitch, 0.7]).as_matrix())
    for R in rots:
        roll, pitch, yaw = rpy_from_matrix(R)
        np.testing.assert_allclose(Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix(),
                                   R, atol=2e-12)


def test_templates_are_package_data():
    """pyproject installs the export templates with the package."""
    text = (ROOT / "pyproject.toml").read_text()
    assert '"rss6opt.export" = ["templates/*.j2"]' in text
    import rss6opt.export.render as render

    names = {p.name for p in Path(render.TEMPLATES).glob("*.j2")}
    assert names == {"mjcf.xml.j2", "urdf.xml.j2", "joint_states.yaml.j2"}


@pytest.mark.parametrize("name", ROBOTS)
def test_committed_models_are_current(name):
    """results/export/<robot>/ is what export writes today (a regression check of the committed
    files the README pictures show; their correctness is checked by the tests above)."""
    robot = _box(name)[0]
    source = f"problems/robots/{name}.yaml"
    folder = ROOT / "results" / "export" / name
    assert (folder / f"{name}.xml").read_text() == mjcf_text(robot, source=source)[0]
    assert (folder / f"{name}.urdf").read_text() == urdf_text(robot, source=source)[0]


def test_readme_shows_a_picture_of_each_exported_robot():
    readme = (ROOT / "README.md").read_text()
    record = json.loads((ROOT / "results" / "export" / "render.json").read_text())
    for name in ROBOTS:
        png = ROOT / record[name]["picture"]
        assert record[name]["made_with"] in ("mujoco-egl", "mujoco-osmesa", "matplotlib")
        assert f"]({record[name]['picture']})" in readme
        assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_model_section_of_the_robot_file_sets_radii_and_density(tmp_path, capsys):
    """``model:`` in the robot file (lengths in the file's units) sets the capsules and the
    density of both exports; the kinematics and its parameter hash do not change; a bad value
    is one line naming ``model.<field>``."""
    import xml.etree.ElementTree as ET

    text = REACHY_YAML.read_text()   # in metres
    section = ("model: {crank_radius: {mm: 3}, rod_radius: 0.0015, platform_radius: 0.004, "
               "density: 1200}\n")
    f = tmp_path / "reachy_shapes.yaml"
    f.write_text(text + section)
    robot = load_robot(f)
    assert robot.geometry.parameter_hash == load_robot(REACHY_YAML).geometry.parameter_hash
    assert main(["export", str(f), "--format", "mjcf", "-o", str(tmp_path / "m")]) == 0
    assert main(["export", str(f), "--format", "urdf", "-o", str(tmp_path / "u")]) == 0
    capsys.readouterr()
    xml = (tmp_path / "m" / f"{robot.name}.xml").read_text()
    root = ET.fromstring(xml)
    sizes = {g.get("name"): float(g.get("size").split()[0]) for g in root.iter("geom")
             if g.get("name")}
    assert sizes["crank1"] == pytest.approx(0.003) and sizes["rod1"] == pytest.approx(0.0015)
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "m" / f"{robot.name}.xml"))
    crank = model.geom(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "crank1"))
    r, half = crank.size[0], crank.size[1]
    volume = np.pi * r**2 * 2 * half + 4 / 3 * np.pi * r**3   # a capsule
    body = model.body(crank.bodyid[0])
    assert body.mass[0] == pytest.approx(1200 * volume, rel=1e-9)
    assert "1200" in (tmp_path / "u" / f"{robot.name}.urdf").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text + "model: {rod_radius: -0.001}\n")
    line = input_error_line(capsys, ["validate", str(bad)], bad)
    assert "model.rod_radius" in line, line

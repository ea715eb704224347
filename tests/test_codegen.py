"""Generated C: compiles pedantically, agrees with the SX Functions, example main, CLI, cache.

Agreement is measured relative to each output's scale: ``|c − sx| ≤ 1e-12 · max(|sx|, s)``
with ``s`` the largest ``|sx|`` of that output over the batch (angles are compared modulo 2π).
The SX Functions themselves (the export forms that become C, and the Kinematics ones they are
compared with) are checked against the independent numpy kinematics without a compiler; only
the tests marked ``needs_gcc`` are skipped when gcc is missing.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

from rss6opt import CodegenError
from rss6opt.cli import main
from rss6opt.codegen import CFLAGS, compile_library, export, generate_sources
from rss6opt.config.evaluation import EvaluationConfig
from rss6opt.errors import InputError
from rss6opt.evaluation import fast_functions, sx_functions
from rss6opt.kinematics_export import EXPORTED, atan2_poly, householder_det

from . import numpy_kinematics as npk
from .problems import PAPER_YAML, closing_robot, paper_robot

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O3", "-fno-math-errno"]
N = 10_000
ANGLE_OUTPUTS = {"theta", "theta_plus", "theta_minus"}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The paper robot exported and compiled with the strict flags (-Werror)."""
    robot = paper_robot()
    out = tmp_path_factory.mktemp("codegen")
    res = export(robot, out)
    lib = compile_library(res.source, out / "libstrict.so", flags=STRICT)
    return robot, res, lib


def _random_inputs(robot, rng, n=N):
    """Poses near home (90 %) and far from it (10 %, some unreachable), θ near the IK."""
    near = robot.home.pose + np.array([3, 3, 3, 0.02, 0.02, 0.02]) * rng.uniform(-1, 1, (n, 6))
    far = robot.home.pose + np.array([60, 60, 40, 0.4, 0.4, 0.5]) * rng.uniform(-1, 1, (n, 6))
    poses = np.where((np.arange(n) % 10 == 0)[:, None], far, near)
    branch = np.where(rng.uniform(size=(n, 6)) < 0.8, robot.working_mode,
                      -robot.working_mode).astype(float)
    theta = rng.uniform(-np.pi, np.pi, (n, 6))
    return {"pose": poses.T, "branch": branch.T, "theta": theta.T}


def _assert_agree(name, out_name, got, ref, rtol=1e-12):
    got, ref = np.asarray(got), np.asarray(ref)
    if out_name in ANGLE_OUTPUTS:
        diff = np.abs(np.angle(np.exp(1j * (got - ref))))
    else:
        diff = np.abs(got - ref)
    scale = np.max(np.abs(ref)) if ref.size else 1.0
    bound = rtol * np.maximum(np.abs(ref), scale)
    worst = float(np.max(diff / bound))
    assert worst <= 1.0, f"{name}.{out_name}: differs by {worst:.3g} x the 1e-12 bound"


# ---------------------------------------------------------------------------- Must-show 1
@needs_gcc
def test_generated_c_compiles_with_strict_flags(built):
    """gcc -std=c99 -pedantic -Wall -Wextra -Werror on the source and on the example main."""
    robot, res, lib = built
    assert lib.exists()
    exe = compile_library(res.main, res.directory / "example", flags=STRICT, shared=False,
                          extra_sources=[res.source])
    assert exe.exists()
    assert f"{robot.geometry.parameter_hash}" in res.source.name
    assert res.source.name == f"rss6opt_paper_{robot.geometry.parameter_hash}.c"
    assert res.header.name.endswith(f"{robot.geometry.parameter_hash}.h")


@needs_gcc
@pytest.mark.parametrize("name", [n for n in EXPORTED if n != "dk_newton"])
def test_compiled_agrees_with_sx_on_1e4_inputs(built, name):
    robot, res, lib = built
    ext = ca.external(res.prefix + name, str(lib))
    sx = sx_functions(robot)[name]
    assert ext.name_in() == sx.name_in() and ext.name_out() == sx.name_out()
    args = _random_inputs(robot, np.random.default_rng(7))
    ins = [args[n] for n in sx.name_in()]
    got = ext.map(N)(*ins)
    ref = sx.map(N)(*ins)
    got = got if isinstance(got, (list, tuple)) else [got]
    ref = ref if isinstance(ref, (list, tuple)) else [ref]
    for out_name, g, r in zip(sx.name_out(), got, ref, strict=True):
        _assert_agree(name, out_name, g, r)


@needs_gcc
def test_compiled_dk_agrees_with_sx_on_1e4_inputs(built):
    """Newton DK: same pose, iterations, success as the SX iteration, on the solves that
    converge and on those that cannot (every 50th guess is 3000 mm above its pose: at the trust
    limit of 62.5 mm per step 20 steps do not get there, so both must fail after exactly 20
    steps at the same pose and residual)."""
    robot, res, lib = built
    rng = np.random.default_rng(11)
    poses = robot.home.pose + np.array([3, 3, 3, 0.02, 0.02, 0.02]) * rng.uniform(-1, 1, (N, 6))
    theta = np.array(robot.kinematics.ik_branch.map(N)(
        poses.T, np.tile(robot.working_mode[:, None], (1, N)))[0])
    guess = poses.T + np.array([1, 1, 1, 0.01, 0.01, 0.01])[:, None] * rng.uniform(-1, 1, (6, N))
    bad = np.arange(N) % 50 == 0
    guess[2, bad] += 3000.0
    ext = ca.external(res.prefix + "dk_newton", str(lib))
    sx = robot.kinematics.dk_newton
    assert ext.name_in() == sx.name_in() and ext.name_out() == sx.name_out()
    got = [np.array(x) for x in ext.map(N)(theta, guess)]
    ref = [np.array(x) for x in sx.map(N)(theta, guess)]
    np.testing.assert_array_equal(got[3], ref[3])  # success
    ok = ref[3].ravel() == 1
    np.testing.assert_array_equal(ok, ~bad)
    np.testing.assert_array_equal(got[1], ref[1])  # iterations, failures included
    assert np.all(got[1].ravel()[bad] == 20)
    _assert_agree("dk_newton", "pose", got[0], ref[0])
    _assert_agree("dk_newton", "residual", got[2], ref[2])
    assert np.all(got[2][:, ok] <= 1e-10) and np.all(got[2][:, bad] > 1000)
    # And the answer is the pose the angles came from.
    np.testing.assert_allclose(got[0][:, ok], poses.T[:, ok], atol=1e-8)


@needs_gcc
def test_c_newton_loop_takes_at_most_max_iter_steps(built):
    """``dk_newton_solve`` with the caller's ``max_iter = 2`` (through ctypes) against the SX
    iteration unrolled twice, from guesses 5 mm / 0.05 rad off that need more steps: two steps,
    the same pose and residual, and failure (status 1); with max_iter = 20 both converge."""
    robot, res, lib = built
    fn = ctypes.CDLL(str(lib))[f"{res.prefix}dk_newton_solve"]
    dp = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [dp, dp, ctypes.c_int, ctypes.c_double, dp, ctypes.POINTER(ctypes.c_int), dp]
    fn.restype = ctypes.c_int
    rng = np.random.default_rng(2)
    for max_iter, status in ((2, 1), (20, 0)):
        sx = robot.kinematics.dk_newton_function(max_iter=max_iter)
        for _ in range(5):
            target = robot.home.pose + np.array([3, 3, 3, 0.02, 0.02, 0.02]) * rng.uniform(-1, 1, 6)
            theta = np.ascontiguousarray(robot.ik(target))
            guess = np.ascontiguousarray(target + np.array([5, 5, 5, 0.05, 0.05, 0.05]))
            pose, k, r = np.zeros(6), ctypes.c_int(-1), ctypes.c_double(np.nan)
            rc = fn(theta.ctypes.data_as(dp), guess.ctypes.data_as(dp), max_iter, 1e-10,
                    pose.ctypes.data_as(dp), ctypes.byref(k), ctypes.byref(r))
            p_sx, k_sx, r_sx, ok_sx = (np.array(x).ravel() for x in sx(theta, guess))
            assert rc == status and bool(ok_sx[0]) == (status == 0)
            assert k.value == int(k_sx[0]) and (k.value == 2 if max_iter == 2 else k.value > 2)
            np.testing.assert_allclose(pose, p_sx, rtol=1e-12, atol=1e-12)
            assert r.value == pytest.approx(float(r_sx[0]), rel=1e-10, abs=1e-14)


@needs_gcc
def test_batch_c_api_equals_sx(built):
    """The plain-C ``*_batch`` functions (item after item, J2 column-major) through ctypes."""
    robot, res, lib = built
    so = ctypes.CDLL(str(lib))
    n = 1000
    args = _random_inputs(robot, np.random.default_rng(3), n)
    pose = np.ascontiguousarray(args["pose"].T)
    branch = np.ascontiguousarray(args["branch"].T)
    outs = [np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 36))]
    ptr = ctypes.POINTER(ctypes.c_double)
    fn = so[f"{res.prefix}ik_j1_j2_batch"]
    fn.restype = ctypes.c_int
    rc = fn(ctypes.c_long(n), *[a.ctypes.data_as(ptr) for a in (pose, branch, *outs)])
    assert rc == 0
    ref = [np.array(x) for x in sx_functions(robot)["ik_j1_j2"].map(n)(args["pose"],
                                                                        args["branch"])]
    _assert_agree("ik_j1_j2_batch", "theta", outs[0], ref[0].T)
    _assert_agree("ik_j1_j2_batch", "j1", outs[2], ref[2].T)
    _assert_agree("ik_j1_j2_batch", "J2", outs[3],
                  ref[3].reshape(6, n, 6).transpose(1, 2, 0).reshape(n, 36))
    # DK batch with the DK ABI outputs.
    theta = np.ascontiguousarray(outs[0][1:200:10])
    guess = np.ascontiguousarray(pose[1:200:10])
    m = len(theta)
    dk_out = [np.zeros((m, 6)), np.zeros(m), np.zeros(m), np.zeros(m)]
    rc = so[f"{res.prefix}dk_newton_batch"](
        ctypes.c_long(m), *[a.ctypes.data_as(ptr) for a in (theta, guess, *dk_out)])
    assert rc == 0
    near = np.max(np.abs(pose[1:200:10, :3] - robot.home.pose[:3]), axis=1) < 10
    assert np.all(dk_out[3][near] == 1)
    np.testing.assert_allclose(dk_out[0][near], pose[1:200:10][near], atol=1e-8)


@needs_gcc
def test_example_main_prints_the_pose_that_ik_maps_back(built):
    robot, res, lib = built
    exe = compile_library(res.main, res.directory / "example2", flags=STRICT, shared=False,
                          extra_sources=[res.source])
    target = robot.home.pose + np.array([4.0, -2.0, 3.0, 0.015, -0.01, 0.02])
    theta = robot.ik(target)
    proc = subprocess.run([str(exe), *[repr(float(t)) for t in theta]], capture_output=True,
                          text=True, timeout=30)
    assert proc.returncode == 0, proc.stderr
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("pose"))
    pose = np.array([float(x) for x in line.split(":", 1)[1].split()])
    np.testing.assert_allclose(pose, target, atol=1e-8)
    np.testing.assert_allclose(robot.ik(pose), theta, atol=1e-10)
    assert "converged" in proc.stdout
    # Standard input works too; bad input is exit 2 with one line.
    proc = subprocess.run([str(exe)], input=" ".join(repr(float(t)) for t in theta),
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0 and proc.stdout.startswith("pose")
    proc = subprocess.run([str(exe), "1", "2", "x", "4", "5", "6"], capture_output=True,
                          text=True, timeout=30)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1


# ---------------------------------------------------------------------------- SX vs numpy
def _numpy_reference(robot, pose, branch):
    """The exported outputs at one pose by the independent numpy kinematics."""
    g = npk.from_geometry(robot.geometry)
    lc = robot.geometry.characteristic_length
    plus, c = npk.ik(g, pose, np.ones(6))
    minus, _ = npk.ik(g, pose, -np.ones(6))
    theta, _ = npk.ik(g, pose, branch)
    j1, J2 = npk.jacobians(g, pose, theta)
    det = np.linalg.det(J2)
    J2s = J2 / np.r_[np.ones(3), np.full(3, lc)]
    diff = npk.joints(g, pose) - npk.crank_tips_batch(g, theta)[0]
    return {
        "rotation": {"R": npk.rot(pose)},
        "platform_joints": {"A": npk.joints(g, pose).T},
        "crank_tips": {"T": npk.crank_tips_batch(g, theta)[0].T},
        "closure": {"residual": npk.closure(g, pose, theta),
                    "residual_squared": np.sum(diff**2, axis=1) - g["rod"] ** 2},
        "reachability": {"c": c},
        "ik": {"theta_plus": plus, "theta_minus": minus, "c": c},
        "ik_branch": {"theta": theta, "c": c},
        "j1": {"j1": j1, "j1_scaled": j1 / g["crank"]},
        "j2": {"J2": J2, "J2_scaled": J2s},
        "det_j2": {"det_j2": det, "det_j2_scaled": det / lc**3},
        "ik_jacobians": {"theta": theta, "c": c, "j1": j1, "j1_scaled": j1 / g["crank"],
                         "det_j2_scaled": det / lc**3},
        "ik_j1_j2": {"theta": theta, "c": c, "j1": j1, "J2": J2},
    }, theta


@pytest.mark.parametrize("which", ["export", "kinematics"])
@pytest.mark.parametrize("tilted", [False, True], ids=["paper", "tilted_axes"])
def test_sx_functions_equal_numpy(which, tilted):
    """No compiler needed: the export forms compiled to C (``ExportKinematics``) and the
    Kinematics Functions they are compared with in the C tests, each output against the numpy
    kinematics, at 40 reachable poses with mixed branches (1e-9 of the output's scale)."""
    from rss6opt.kinematics_export import ExportKinematics

    if tilted:
        robot, pose0, theta0_, _ = closing_robot(5, tilted=True)
    else:
        robot, pose0 = paper_robot(), paper_robot().home.pose
    fns = ExportKinematics(robot.geometry).functions() if which == "export" else \
        sx_functions(robot)
    assert set(fns) == set(EXPORTED) - ({"dk_newton"} if which == "export" else set())
    rng = np.random.default_rng(8)
    wm = robot.working_mode
    checked = 0
    for _ in range(200):
        pose = pose0 + np.array([4, 4, 4, 0.03, 0.03, 0.03]) * rng.uniform(-1, 1, 6)
        branch = np.where(rng.random(6) < 0.7, wm, -wm).astype(float)
        ref, theta = _numpy_reference(robot, pose, branch)
        if np.max(np.abs(ref["ik"]["c"])) > 0.99:
            continue
        args = {"pose": pose, "branch": branch, "theta": theta}
        for name, outs in ref.items():
            fn = fns[name]
            got = fn(*[args[n] for n in fn.name_in()])
            got = got if isinstance(got, (list, tuple)) else [got]
            for out_name, value in zip(fn.name_out(), got, strict=True):
                want = np.asarray(outs[out_name], float)
                value = np.array(value).reshape(want.shape)
                if out_name.startswith("theta"):
                    value = np.angle(np.exp(1j * (value - want)))
                    want = np.zeros_like(want)
                scale = max(np.max(np.abs(want)), 1.0)
                assert np.max(np.abs(value - want)) <= 1e-9 * scale, (which, name, out_name)
        checked += 1
        if checked == 40:
            break
    assert checked == 40


# ---------------------------------------------------------------------------- pieces
def test_householder_det_equals_numpy():
    rng = np.random.default_rng(0)
    M = ca.SX.sym("M", 6, 6)
    f = ca.Function("f", [M], [householder_det(M)])
    for k in range(200):
        A = rng.normal(size=(6, 6)) * 10 ** rng.uniform(-2, 2)
        if k % 20 == 0:
            A[:, k % 6] = 0.0  # a zero column: det 0, no NaN
        assert float(f(A)) == pytest.approx(np.linalg.det(A), rel=1e-12, abs=1e-12 * np.abs(
            A).max() ** 6)


def test_atan2_poly_equals_libm_over_the_plane():
    y, x = ca.SX.sym("y"), ca.SX.sym("x")
    f = ca.Function("f", [y, x], [atan2_poly(y, x)]).map(100_000)
    rng = np.random.default_rng(1)
    Y = rng.normal(size=100_000) * 10 ** rng.uniform(-12, 6, 100_000)
    X = rng.normal(size=100_000) * 10 ** rng.uniform(-12, 6, 100_000)
    got, ref = np.array(f(Y, X)).ravel(), np.arctan2(Y, X)
    assert np.max(np.abs(got - ref)) <= 4.5e-16 * np.pi
    assert np.max(np.abs(got - ref) / np.abs(ref)) < 1e-15
    g = ca.Function("g", [y, x], [atan2_poly(y, x)])
    for yy, xx in [(0, 1), (0, -1), (1, 0), (-1, 0), (1, 1), (-1, -1), (1e-300, 1)]:
        assert float(g(yy, xx)) == pytest.approx(np.arctan2(yy, xx), abs=1e-16)
    assert np.isnan(float(g(np.nan, 1))) and np.isnan(float(g(1, np.nan)))


@needs_gcc
def test_tilted_axes_robot_exports_and_agrees(tmp_path):
    """A random robot with tilted axes (one along x): same agreement, other file names."""
    robot, pose, theta, _ = closing_robot(5, tilted=True)
    res = export(robot, tmp_path)
    lib = compile_library(res.source, tmp_path / "lib.so", flags=STRICT)
    assert robot.geometry.parameter_hash in res.source.name
    sx = sx_functions(robot)
    for name in ("ik", "ik_jacobians", "dk_newton"):
        ext = ca.external(res.prefix + name, str(lib))
        args = {"pose": pose, "branch": robot.working_mode, "theta": theta,
                "pose_guess": pose + 0.5}
        ins = [args[n] for n in sx[name].name_in()]
        for out_name, g, r in zip(sx[name].name_out(), ext(*ins), sx[name](*ins), strict=True):
            _assert_agree(name, out_name, np.array(g), np.array(r))


def test_file_names_follow_the_parameters():
    robot = paper_robot()
    other = robot.__class__(robot.geometry.replace(crank_lengths=robot.geometry.crank_lengths
                                                   + 1.0))
    a, b = generate_sources(robot), generate_sources(other)
    assert a.base != b.base and a.base.startswith("rss6opt_paper_")
    assert robot.geometry.parameter_hash in a.header
    assert "paper_parameter_hash" in a.source


# ---------------------------------------------------------------------------- fast functions
@needs_gcc
def test_fast_functions_compiled_cached_and_same_io(tmp_path, monkeypatch):
    from rss6opt import evaluation
    from rss6opt.codegen import build

    robot = paper_robot()
    monkeypatch.setattr(evaluation, "_EVALUATORS", {})
    ev = fast_functions(robot, "compiled", cache_dir=tmp_path)
    assert ev.backend == "compiled" and ev.library.exists()
    assert robot.name in ev.library.name and robot.geometry.parameter_hash in ev.library.name
    sx = sx_functions(robot)
    assert list(ev) == list(sx) == EXPORTED
    for name in ev:
        assert ev[name].name() == sx[name].name() == name
        assert ev[name].name_in() == sx[name].name_in()
        assert ev[name].name_out() == sx[name].name_out()
    pose = robot.home.pose + 1e-3
    np.testing.assert_allclose(np.array(ev["ik"](pose)[0]), np.array(sx["ik"](pose)[0]),
                               atol=1e-14)
    b = np.tile(robot.working_mode[:, None], (1, 5))
    out = ev.map("ik_jacobians", 5)(np.tile(pose[:, None], (1, 5)), b)
    assert np.array(out[0]).shape == (6, 5)
    # A second process-level call reuses the library on disk (no compile).
    monkeypatch.setattr(evaluation, "_EVALUATORS", {})
    monkeypatch.setattr(build, "compile_library", _no_compile)
    ev2 = fast_functions(robot, EvaluationConfig(backend="auto", cache_dir=str(tmp_path)))
    assert ev2.backend == "compiled" and ev2.library == ev.library
    assert "cache" in ev2.reason
    assert ev2.describe()["backend"] == "compiled"


def _no_compile(*args, **kwargs):
    raise AssertionError("compiled again although the cache holds the library")


def test_fast_functions_fall_back_without_compiler(tmp_path, monkeypatch):
    from rss6opt import evaluation

    robot = paper_robot()
    monkeypatch.setattr(evaluation, "_EVALUATORS", {})
    ev = fast_functions(robot, "auto", cache_dir=tmp_path, compiler="no-such-cc")
    assert ev.backend == "sx" and "no C compiler" in ev.reason and ev.library is None
    assert list(ev) == EXPORTED
    with pytest.raises(CodegenError, match="no C compiler"):
        fast_functions(robot, "compiled", cache_dir=tmp_path, compiler="no-such-cc")
    assert fast_functions(robot, "sx").backend == "sx"
    with pytest.raises(InputError):
        fast_functions(robot, "fast")


def test_evaluation_config_rejects_unknown_backend():
    from pydantic import ValidationError

    assert EvaluationConfig().backend == "auto"
    with pytest.raises(ValidationError):
        EvaluationConfig(backend="gpu")
    with pytest.raises(ValidationError):
        EvaluationConfig(backnd="sx")


# ---------------------------------------------------------------------------- CLI
@needs_gcc
def test_cli_codegen_compile_writes_and_loads(tmp_path, capsys):
    rc = main(["codegen", str(PAPER_YAML), "-o", str(tmp_path / "out"), "--compile"])
    out = capsys.readouterr().out
    assert rc == 0, out
    h = paper_robot().geometry.parameter_hash
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert {f"rss6opt_paper_{h}.c", f"rss6opt_paper_{h}.h", "README.md", "main.c", "Makefile",
            f"librss6opt_paper_{h}.so"} <= names
    assert "loads with casadi.external" in out
    readme = (tmp_path / "out" / "README.md").read_text()
    for word in ("column-major", "thread-safe", "mm", "rad", "paper_dk_newton_eval"):
        assert word in readme


@pytest.mark.parametrize("case", ["file_as_dir", "missing_robot", "no_compiler", "bad_yaml"])
def test_cli_codegen_errors_are_one_line(tmp_path, capsys, monkeypatch, case):
    out = tmp_path / "out"
    path = str(PAPER_YAML)
    extra = []
    expected = 2
    if case == "file_as_dir":
        out.write_text("x")
    elif case == "missing_robot":
        path = str(tmp_path / "nope.yaml")
    elif case == "no_compiler":
        monkeypatch.setenv("RSS6OPT_CC", "no-such-cc")
        extra, expected = ["--compile"], 1
    else:
        bad = tmp_path / "bad.yaml"
        bad.write_text("name: [unclosed\n")
        path = str(bad)
    rc = main(["codegen", path, "-o", str(out), *extra])
    err = capsys.readouterr().err
    assert rc == expected
    assert err.strip().count("\n") == 0 and "Traceback" not in err


def test_cflags_are_portable():
    assert "-march=native" not in CFLAGS and "-ffast-math" not in CFLAGS


@needs_gcc
def test_compiled_functions_of_any_sx_function(tmp_path):
    """A family's own SX Function compiled through the same cache (workspace, verification)."""
    from rss6opt.evaluation import compiled_functions

    robot = paper_robot()
    kin = robot.kinematics
    p = ca.SX.sym("pose", 6)
    margin = ca.Function("margin_test", [p], [1 - ca.fabs(kin.reachability(p))], ["pose"],
                         ["margin"])
    tag = f"{robot.name}_{robot.geometry.parameter_hash}_test"
    ev = compiled_functions({"margin": margin}, tag, "compiled", cache_dir=tmp_path)
    assert ev.backend == "compiled" and "test" in ev.library.name
    poses = robot.home.pose[:, None] + np.random.default_rng(0).normal(size=(6, 100))
    np.testing.assert_allclose(np.array(ev.map("margin", 100)(poses)),
                               np.array(margin.map(100)(poses)), rtol=1e-13, atol=1e-13)
    fallback = compiled_functions({"margin": margin}, tag, "auto", cache_dir=tmp_path,
                                  compiler="no-such-cc")
    assert fallback.backend == "sx" and fallback["margin"] is margin


@needs_gcc
def test_compiled_cache_key_hashes_the_source(tmp_path):
    """Two different Functions under one name and tag: the second must not be served the
    first one's cached library."""
    from rss6opt.evaluation import compiled_functions

    x = ca.SX.sym("x")
    values = []
    for offset in (1.0, 2.0):
        f = ca.Function("cache_probe", [x], [x + offset], ["x"], ["y"])
        ev = compiled_functions({"f": f}, "cache_probe_test", "compiled", cache_dir=tmp_path)
        values.append(float(ev["f"](0.5)))
    assert values == [1.5, 2.5]
    assert len(list(tmp_path.glob("*.so"))) == 2


def test_evaluation_names_still_import_from_codegen():
    """``from rss6opt.codegen import fast_functions`` (code from before the split) still works."""
    import rss6opt.codegen as codegen
    from rss6opt import evaluation

    for name in ("fast_functions", "compiled_functions", "Evaluator", "sx_functions"):
        assert getattr(codegen, name) is getattr(evaluation, name)
    with pytest.raises(AttributeError):
        codegen.no_such_name  # noqa: B018


@pytest.mark.parametrize("case", ["existing_file", "under_a_file"])
def test_codegen_output_dir_is_bad_input(tmp_path, capsys, case):
    """``codegen -o`` naming a file, or a directory under a file, is bad input: exit 2, one line
    naming the path and ``-o``, and nothing written."""
    from .problems import input_error_line

    blocker = tmp_path / "taken"
    blocker.write_text("not a directory\n")
    out = blocker if case == "existing_file" else blocker / "c"
    line = input_error_line(capsys, ["codegen", str(PAPER_YAML), "-o", str(out)], out)
    assert "-o" in line and "directory" in line, line
    assert blocker.read_text() == "not a directory\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]

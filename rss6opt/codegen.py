"""C code for a robot's kinematics, compiled evaluation inside rss6opt, and the ``codegen`` CLI.

Two uses:

* :func:`export` writes C99 sources, a documented header, a ``README.md``, an example
  ``main.c`` and a ``Makefile`` for embedding in a controller (``python -m rss6opt codegen``);
  with ``compile=True`` it also builds the shared library with gcc and checks that it loads.
* :func:`fast_functions` gives rss6opt's batch loops the same Functions (names, inputs,
  outputs) compiled and loaded with :func:`casadi.external`, cached on disk under a name that
  carries the robot name, its :attr:`~rss6opt.geometry.Geometry.parameter_hash` and a hash of the
  generated source; without a compiler it falls back to the SX Functions and says why.

Direct kinematics in C: why a C loop over one Newton step
---------------------------------------------------------
IPOPT cannot be exported, so the exported DK is the quasi-Gough Newton iteration of
:meth:`rss6opt.kinematics.Kinematics.dk_newton_function`. Three ways to run it from C were
measured on the paper robot (gcc 12 ``-O3 -fno-math-errno``, one core, 20 000 poses within
3 mm / 0.02 rad of home, each started from a pose 0.5 mm / 0.005 rad away, ~3 iterations;
``benchmarks/`` re-measures the first and the last in every run):

* CasADi's C of the unrolled, masked SX iteration (all 20 steps always evaluated): ~6–7 µs;
* CasADi's ``fast_newton`` rootfinder on the squared closure in RPY pose coordinates (its own C,
  early exit): ~2.6 µs, but no iteration count or success flag among its outputs, and a
  Jacobian through the RPY angles (singular at pitch ±π/2);
* one exported Newton step (``dk_step``, the SX step on SO(3) × R³) driven by a C loop that
  stops at convergence: ~1.3 µs, the same iterates as the SX iteration, with the iteration
  count and a success flag.

The last is exported. The loop applies the SX rule exactly — step while the residual (mm) is
above the tolerance and fewer than ``max_iter`` steps were taken — so ``iterations``,
``residual`` and ``success`` agree with the SX ``dk_newton``.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import tempfile
import textwrap
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import casadi as ca
import numpy as np

from .errors import CodegenError, CodegenInputError
from .kinematics import DK_MAX_ITER, DK_TOL_MM
from .kinematics_export import EXPORTED, ExportKinematics

if TYPE_CHECKING:  # pragma: no cover
    from .config.evaluation import EvaluationConfig
    from .robot import Robot

__all__ = [
    "CFLAGS", "CodegenResult", "Evaluator", "Sources", "c_identifier", "compile_library",
    "compiled_functions", "export", "fast_functions", "find_compiler", "generate_sources",
    "sx_functions",
]

# Bump when the generated code changes in a way the source hash would not show (it always does:
# the cache key hashes the full source text, so this is only a label in file names).
CODEGEN_FORMAT = 1
# -fno-math-errno lets gcc inline sqrt (no errno branch); NaN and Inf behave as without it.
CFLAGS = ["-std=c99", "-O3", "-fno-math-errno"]
WARNING_FLAGS = ["-pedantic", "-Wall", "-Wextra"]
Backend = Literal["auto", "sx", "compiled"]

# ----------------------------------------------------------------------------- documentation
# Inputs and outputs of every exported Function: (shape, unit, meaning). Matrices are stored
# column-major (CasADi's order): element (i, j) of an m×n matrix is at index i + m j.
POSE = ("6", "mm, rad", "platform pose [x, y, z, roll, pitch, yaw] in the world frame; "
        "R = Rz(yaw) Ry(pitch) Rx(roll)")
THETA = ("6", "rad", "crank angles θ_i, relative to θ0,i")
IO_DOCS: dict[str, tuple[str, str, str]] = {
    "pose": POSE,
    "theta": THETA,
    "branch": ("6", "±1", "IK branch per chain; +1 is the branch with sign(J1_ii) = +1"),
    "pose_guess": ("6", "mm, rad", "starting pose of the Newton iteration (a nearby pose, e.g. "
                   "the previous servo tick's)"),
    "R": ("3×3", "–", "rotation matrix of the platform frame in the world frame"),
    "A": ("3×6", "mm", "platform joints A_i in the world frame, column i = chain i + 1"),
    "T": ("3×6", "mm", "crank tips T_i in the world frame, column i = chain i + 1"),
    "residual": ("6", "mm", "closure ‖A_i − T_i‖ − l_AT,i"),
    "residual_squared": ("6", "mm²", "‖A_i − T_i‖² − l_AT,i²"),
    "c": ("6", "–", "reachability: chain i reaches the pose iff |c_i| ≤ 1 (angles are then those "
          "of the clipped c)"),
    "theta_plus": ("6", "rad", "IK branch φ = ψ + acos c (sign(J1_ii) = +1), wrapped to (−π, π]"),
    "theta_minus": ("6", "rad", "IK branch φ = ψ − acos c (sign(J1_ii) = −1), wrapped to "
                    "(−π, π]"),
    "j1": ("6", "mm", "diagonal of J1 = diag(l_TB,i s_i·sw_i); zero is a bifurcation"),
    "j1_scaled": ("6", "–", "s_i·sw_i in [−1, 1]"),
    "J2": ("6×6", "–, mm", "J2, row i = [s_iᵀ, (R a_i × s_i)ᵀ] (velocity equation J1 θ̇ = J2 [v; ω],"
           " ω in the world frame)"),
    "J2_scaled": ("6×6", "–", "J2 with the rotation columns divided by L_c"),
    "det_j2": ("1", "mm³", "det J2; zero is a parallel singularity"),
    "det_j2_scaled": ("1", "–", "det J2 / L_c³ (comparable across poses and robots)"),
    "iterations": ("1", "count", "Newton steps taken"),
    "success": ("1", "0/1", "1 when the final residual is at most the tolerance (and finite)"),
}
# The DK residual has its own meaning.
DK_RESIDUAL = ("1", "mm", "max_i |‖A_i − T_i‖ − l_AT,i| at the returned pose")

FUNCTION_DOCS: dict[str, str] = {
    "rotation": "Rotation matrix of a pose.",
    "platform_joints": "Platform joints A_i = R a_i + t in the world frame.",
    "crank_tips": "Crank tips T_i(θ) in the world frame.",
    "closure": "Closure residuals of a (pose, θ) pair; zero when the chains close.",
    "reachability": "Reachability values c_i of a pose.",
    "ik": "Inverse kinematics, both branches of every chain, and reachability.",
    "ik_branch": "Inverse kinematics on a chosen branch per chain.",
    "j1": "Diagonal of J1 at (pose, θ).",
    "j2": "J2 and its scaled form at (pose, θ).",
    "det_j2": "det J2 (raw and scaled) at (pose, θ), by Householder QR.",
    "ik_jacobians": "IK on the chosen branches and the Jacobian figures there (batch loops).",
    "ik_j1_j2": "IK on the chosen branches, diag J1 and J2 there, in one call.",
    "dk_newton": (f"Direct kinematics: quasi-Gough Newton on SO(3) × R³ from pose_guess, at most "
                  f"{DK_MAX_ITER} steps, tolerance {DK_TOL_MM:g} mm on the closure residual. "
                  "The pose is on whichever assembly mode Newton reached; warm-start from a "
                  "nearby pose."),
}


def _io_doc(fname: str, io: str) -> tuple[str, str, str]:
    if fname == "dk_newton" and io == "residual":
        return DK_RESIDUAL
    return IO_DOCS[io]


# ----------------------------------------------------------------------------- helpers
def c_identifier(name: str) -> str:
    """A C identifier from a robot name: ``"my robot-2"`` -> ``"my_robot_2"``."""
    ident = re.sub(r"[^0-9A-Za-z_]", "_", name).strip("_") or "robot"
    if ident[0].isdigit():
        ident = "r" + ident
    return ident


def base_name(robot: Robot) -> str:
    """``rss6opt_<robot>_<parameter hash>``: the stem of every exported file."""
    return f"rss6opt_{c_identifier(robot.name)}_{robot.geometry.parameter_hash}"


def find_compiler(compiler: str | None = None) -> str | None:
    """Path of the C compiler (``compiler``, else ``$RSS6OPT_CC``, else ``gcc``), or ``None``."""
    name = compiler or os.environ.get("RSS6OPT_CC") or "gcc"
    return shutil.which(name)


def _dense_size(sp: ca.Sparsity) -> int:
    if not sp.is_dense():  # pragma: no cover - every exported Function is dense
        raise CodegenError(f"cannot export a sparse input or output ({sp.dim()})")
    return sp.numel()


@dataclass(frozen=True)
class _Sig:
    """Inputs and outputs of one exported Function (names and dense sizes) and its work sizes."""

    name: str
    ins: list[tuple[str, int]]
    outs: list[tuple[str, int]]
    sz_arg: int
    sz_res: int
    sz_iw: int
    sz_w: int


def _signature(f: ca.Function, name: str | None = None) -> _Sig:
    return _Sig(
        name=name or f.name(),
        ins=[(f.name_in(i), _dense_size(f.sparsity_in(i))) for i in range(f.n_in())],
        outs=[(f.name_out(i), _dense_size(f.sparsity_out(i))) for i in range(f.n_out())],
        sz_arg=int(f.sz_arg()), sz_res=int(f.sz_res()), sz_iw=int(f.sz_iw()), sz_w=int(f.sz_w()),
    )


def _renamed(f: ca.Function, name: str) -> ca.Function:
    ins = f.sx_in()
    return ca.Function(name, ins, f.call(ins), f.name_in(), f.name_out())


def _silence_unused(src: str) -> str:
    """Mark the unused parameters of CasADi's generated functions, for ``-Wextra -Werror``.

    CasADi's SX functions keep the ABI arguments ``iw``, ``w`` and ``mem`` even when they use
    only local variables; ``(void)x;`` is the standard C way to say so.
    """
    src = re.sub(
        r"(static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, "
        r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n)",
        r"\1  (void)iw; (void)w; (void)mem;\n", src)
    return re.sub(r"(_release\(int mem\) \{\n)", r"\1  (void)mem;\n", src)


def _c_double(x: float) -> str:
    return repr(float(x))


# ----------------------------------------------------------------------------- C text
_DK_DRIVER = """
/* ------------------------------------------------------------------------------------------
 * Newton direct kinematics: a C loop over {P}dk_step with an early exit.
 * The rule is that of the masked SX iteration (rss6opt.kinematics.dk_newton_function): step while
 * the closure residual (mm) is above tol and fewer than max_iter steps were taken. A NaN
 * residual stops the loop and reports failure.
 * ---------------------------------------------------------------------------------------- */
int {P}dk_newton_solve(const casadi_real* theta, const casadi_real* pose_guess, int max_iter,
                       casadi_real tol, casadi_real* pose, int* iterations,
                       casadi_real* residual) {{
  static const casadi_real zeros[6] = {{0, 0, 0, 0, 0, 0}};
  const casadi_real* arg[{SZ_ARG}];
  casadi_real* res[{SZ_RES}];
  casadi_int iw[{SZ_IW}];
  casadi_real w[{SZ_W}];
  casadi_real tips[18], t[3], R[9], t_next[3], R_next[9], r = 0;
  int k = 0, i;
  arg[0] = theta ? theta : zeros;
  arg[1] = pose_guess ? pose_guess : zeros;
  res[0] = tips; res[1] = t; res[2] = R;
  if ({P}dk_start(arg, res, iw, w, 0)) return -1;
  for (;;) {{
    arg[0] = tips; arg[1] = t; arg[2] = R;
    res[0] = t_next; res[1] = R_next; res[2] = &r;
    if ({P}dk_step(arg, res, iw, w, 0)) return -1;
    if (!(r > tol) || k >= max_iter) break;
    for (i = 0; i < 3; ++i) t[i] = t_next[i];
    for (i = 0; i < 9; ++i) R[i] = R_next[i];
    ++k;
  }}
  if (pose) {{
    arg[0] = t; arg[1] = R; res[0] = pose;
    if ({P}dk_finish(arg, res, iw, w, 0)) return -1;
  }}
  if (iterations) *iterations = k;
  if (residual) *residual = r;
  return r <= tol ? 0 : 1;
}}

/* The CasADi calling convention of dk_newton (for casadi.external and the batch wrapper). */
static const casadi_int {P}dk_sp_vec6[3] = {{6, 1, 1}};
static const casadi_int {P}dk_sp_scalar[3] = {{1, 1, 1}};

CASADI_SYMBOL_EXPORT int {P}dk_newton(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                      casadi_real* w, int mem) {{
  casadi_real pose[6], r = 0;
  int k = 0, i, status;
  (void)iw; (void)w; (void)mem;
  status = {P}dk_newton_solve(arg[0], arg[1], {P}DK_MAX_ITER, {P}DK_TOL_MM, pose, &k, &r);
  if (status < 0) return 1;
  if (res[0]) for (i = 0; i < 6; ++i) res[0][i] = pose[i];
  if (res[1]) res[1][0] = (casadi_real) k;
  if (res[2]) res[2][0] = r;
  if (res[3]) res[3][0] = status == 0 ? 1 : 0;
  return 0;
}}
CASADI_SYMBOL_EXPORT int {P}dk_newton_checkout(void) {{ return 0; }}
CASADI_SYMBOL_EXPORT void {P}dk_newton_release(int mem) {{ (void)mem; }}
CASADI_SYMBOL_EXPORT void {P}dk_newton_incref(void) {{ }}
CASADI_SYMBOL_EXPORT void {P}dk_newton_decref(void) {{ }}
CASADI_SYMBOL_EXPORT casadi_int {P}dk_newton_n_in(void) {{ return 2; }}
CASADI_SYMBOL_EXPORT casadi_int {P}dk_newton_n_out(void) {{ return 4; }}
CASADI_SYMBOL_EXPORT casadi_real {P}dk_newton_default_in(casadi_int i) {{ (void)i; return 0; }}
CASADI_SYMBOL_EXPORT const char* {P}dk_newton_name_in(casadi_int i) {{
  switch (i) {{
    case 0: return "theta";
    case 1: return "pose_guess";
    default: return 0;
  }}
}}
CASADI_SYMBOL_EXPORT const char* {P}dk_newton_name_out(casadi_int i) {{
  switch (i) {{
    case 0: return "pose";
    case 1: return "iterations";
    case 2: return "residual";
    case 3: return "success";
    default: return 0;
  }}
}}
CASADI_SYMBOL_EXPORT const casadi_int* {P}dk_newton_sparsity_in(casadi_int i) {{
  return (i == 0 || i == 1) ? {P}dk_sp_vec6 : 0;
}}
CASADI_SYMBOL_EXPORT const casadi_int* {P}dk_newton_sparsity_out(casadi_int i) {{
  switch (i) {{
    case 0: return {P}dk_sp_vec6;
    case 1: case 2: case 3: return {P}dk_sp_scalar;
    default: return 0;
  }}
}}
CASADI_SYMBOL_EXPORT int {P}dk_newton_work(casadi_int* sz_arg, casadi_int* sz_res,
                                           casadi_int* sz_iw, casadi_int* sz_w) {{
  if (sz_arg) *sz_arg = 2;
  if (sz_res) *sz_res = 4;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}}
CASADI_SYMBOL_EXPORT int {P}dk_newton_work_bytes(casadi_int* sz_arg, casadi_int* sz_res,
                                                 casadi_int* sz_iw, casadi_int* sz_w) {{
  if (sz_arg) *sz_arg = 2 * sizeof(const casadi_real*);
  if (sz_res) *sz_res = 4 * sizeof(casadi_real*);
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}}
"""


def _wrapper_c(P: str, sig: _Sig) -> str:
    """``<P><name>_eval`` (one evaluation) and ``<P><name>_batch`` (n in a row) in plain C."""
    fn = P + sig.name
    params_in = [f"const casadi_real* {n}" for n, _ in sig.ins]
    params_out = [f"casadi_real* {n}" for n, _ in sig.outs]
    decls = (f"  const casadi_real* arg[{max(1, sig.sz_arg)}];\n"
             f"  casadi_real* res[{max(1, sig.sz_res)}];\n"
             f"  casadi_int iw[{max(1, sig.sz_iw)}];\n"
             f"  casadi_real w[{max(1, sig.sz_w)}];\n")
    one = "".join(f"  arg[{i}] = {n};\n" for i, (n, _) in enumerate(sig.ins))
    one += "".join(f"  res[{i}] = {n};\n" for i, (n, _) in enumerate(sig.outs))
    many = "".join(f"    arg[{i}] = {n} ? {n} + {s} * k : 0;\n"
                   for i, (n, s) in enumerate(sig.ins))
    many += "".join(f"    res[{i}] = {n} ? {n} + {s} * k : 0;\n"
                    for i, (n, s) in enumerate(sig.outs))
    return (
        f"\nint {fn}_eval({', '.join(params_in + params_out)}) {{\n{decls}{one}"
        f"  return {fn}(arg, res, iw, w, 0);\n}}\n"
        f"\nint {fn}_batch({', '.join(['long n'] + params_in + params_out)}) {{\n{decls}"
        f"  long k;\n  for (k = 0; k < n; ++k) {{\n{many}"
        f"    if ({fn}(arg, res, iw, w, 0)) return 1;\n  }}\n  return 0;\n}}\n"
    )


def _comment(text: str, indent: str = " * ", width: int = 96) -> str:
    return "\n".join(textwrap.fill(text, width, initial_indent=indent,
                                   subsequent_indent=indent).splitlines())


def _io_lines(sig: _Sig) -> list[str]:
    lines = []
    for kind, items in (("in ", sig.ins), ("out", sig.outs)):
        for n, _ in items:
            shape, unit, meaning = _io_doc(sig.name, n)
            lines += textwrap.wrap(f"{kind} {n} [{shape}] ({unit}): {meaning}", 96,
                                   initial_indent=" *   ", subsequent_indent=" *         ")
    return lines


def _header_api(P: str, sig: _Sig) -> str:
    fn = P + sig.name
    params_in = [f"const casadi_real* {n}" for n, _ in sig.ins]
    params_out = [f"casadi_real* {n}" for n, _ in sig.outs]
    head = textwrap.wrap(f"{fn}: {FUNCTION_DOCS[sig.name]}", 96, initial_indent="/* ",
                         subsequent_indent=" * ")
    doc = head + _io_lines(sig) + [" */"]
    return "\n".join(doc) + (
        f"\nint {fn}_eval({', '.join(params_in + params_out)});\n"
        f"int {fn}_batch({', '.join(['long n'] + params_in + params_out)});\n"
    )


@dataclass(frozen=True)
class Sources:
    """Generated C text of one robot: ``source`` (.c), ``header`` (.h) and what they export."""

    base: str
    prefix: str
    source: str
    header: str
    signatures: dict[str, _Sig]


def generate_sources(robot: Robot, prefix: str | None = None) -> Sources:
    """C99 source and header of every exported Function of ``robot``.

    Parameters
    ----------
    robot
        The robot; its numbers are embedded in the code.
    prefix
        Prefix of every C symbol; default ``"<robot name>_"``. rss6opt's own cache uses ``""``
        so that :func:`casadi.external` Functions keep the SX names.
    """
    P = f"{c_identifier(robot.name)}_" if prefix is None else prefix
    base = base_name(robot)
    ek = ExportKinematics(robot.geometry)
    fns = ek.functions()
    pieces = ek.dk_pieces()
    cg = ca.CodeGenerator(base, {"with_header": True})
    sigs: dict[str, _Sig] = {}
    for name in EXPORTED:
        if name == "dk_newton":
            continue
        f = _renamed(fns[name], P + name)
        cg.add(f)
        sigs[name] = _signature(f, name)
    piece_sigs = {}
    for name, f in pieces.items():
        g = _renamed(f, P + name)
        cg.add(g)
        piece_sigs[name] = _signature(g, name)
    sigs["dk_newton"] = _Sig(
        "dk_newton", [("theta", 6), ("pose_guess", 6)],
        [("pose", 6), ("iterations", 1), ("residual", 1), ("success", 1)], 2, 4, 0, 0)
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + os.sep)
        c_text = (Path(tmp) / f"{base}.c").read_text()
        h_text = (Path(tmp) / f"{base}.h").read_text()
    c_text = _silence_unused(c_text)
    g = robot.geometry
    defines = (
        f"#define {P}DK_MAX_ITER {DK_MAX_ITER}\n"
        f"#define {P}DK_TOL_MM {_c_double(DK_TOL_MM)}\n"
    )
    work = {k: max(1, max(getattr(s, k) for s in piece_sigs.values()))
            for k in ("sz_arg", "sz_res", "sz_iw", "sz_w")}
    c_text += (
        f"\n/* ---- rss6opt: robot '{robot.name}', parameter hash {g.parameter_hash} ---- */\n"
        f"{defines}\nconst char* {P}parameter_hash(void) {{ return \"{g.parameter_hash}\"; }}\n"
        + _DK_DRIVER.format(P=P, SZ_ARG=max(3, work["sz_arg"]), SZ_RES=max(3, work["sz_res"]),
                            SZ_IW=work["sz_iw"], SZ_W=work["sz_w"])
        # Without a prefix a wrapper's parameter could shadow a function (``j1_eval(.., j1)``);
        # the unprefixed build is rss6opt's own cache, which only needs the CasADi ABI.
        + ("".join(_wrapper_c(P, sigs[n]) for n in EXPORTED) if P else "")
    )
    header = _header_text(robot, P, base, h_text, sigs, defines)
    return Sources(base=base, prefix=P, source=c_text, header=header, signatures=sigs)


def _header_text(robot: Robot, P: str, base: str, casadi_header: str, sigs: dict[str, _Sig],
                 defines: str) -> str:
    g = robot.geometry
    guard = f"{base.upper()}_H"
    wm = ", ".join(f"{int(s):+d}" for s in robot.working_mode)
    intro = [
        f"/* {base}.h: kinematics of the 6-RSS robot '{robot.name}' (generated by rss6opt).",
        " *",
        _comment(f"Parameter hash {g.parameter_hash}: the geometry is compiled in; regenerate "
                 "(python -m rss6opt codegen) when the robot changes. Conventions (SPEC.md): "
                 "lengths mm, angles rad; pose [x, y, z, roll, pitch, yaw] of the platform in "
                 "the world frame with R = Rz(yaw) Ry(pitch) Rx(roll); crank angles θ relative "
                 "to θ0; velocity equation J1 θ̇ = J2 [v; ω] with ω in the world frame."),
        " *",
        _comment(f"Working mode (sign(J1) at home): [{wm}]. L_c = "
                 f"{g.characteristic_length:.6f} mm."),
        " *",
        _comment("Calling: every <name>_eval(inputs..., outputs...) evaluates once; "
                 "<name>_batch(n, ...) evaluates n times, where every array holds n items one "
                 "after another (item k of a 6-vector at [6k, 6k + 6), of a 6×6 matrix at "
                 "[36k, 36k + 36)). Matrices are column-major: element (i, j) of an m×n matrix "
                 "is at i + m j. A NULL output is not computed; a NULL input reads as zeros. "
                 "Both return 0 on success. No heap, no global state: every function is "
                 "reentrant and thread-safe (work arrays live on the caller's stack, < 4 kB)."),
        " *",
        _comment("The CasADi calling convention <name>(arg, res, iw, w, mem) and its "
                 "<name>_work/_sparsity_in/... helpers are declared below too, for "
                 "casadi.external and code that drives CasADi functions generically."),
        " */",
    ]
    api = "\n".join(_header_api(P, sigs[n]) for n in EXPORTED)
    dk = (
        f"/* {P}dk_newton_solve: the DK loop with your own iteration limit and tolerance (mm).\n"
        " *   Returns 0 when converged (residual <= tol), 1 when not (pose is the last iterate),\n"
        " *   -1 on an internal error. iterations and residual may be NULL.\n */\n"
        f"int {P}dk_newton_solve(const casadi_real* theta, const casadi_real* pose_guess, "
        "int max_iter,\n"
        f"                       casadi_real tol, casadi_real* pose, int* iterations, "
        "casadi_real* residual);\n"
        f"/* The DK ABI function (same inputs/outputs as {P}dk_newton_eval). */\n"
        f"int {P}dk_newton(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
        "casadi_real* w, int mem);\n"
    )
    # CasADi's header (its comment, type macros and the ABI declarations) goes in unchanged.
    return "\n".join(intro) + (
        f"\n#ifndef {guard}\n#define {guard}\n\n{casadi_header.strip()}\n\n"
        "#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n"
        f"#define {P.upper()}PARAMETER_HASH \"{g.parameter_hash}\"\n{defines}"
        f"/* The parameter hash compiled into this library (compare with the header's). */\n"
        f"const char* {P}parameter_hash(void);\n\n{api}\n{dk}\n"
        "#ifdef __cplusplus\n} /* extern \"C\" */\n#endif\n\n"
        f"#endif /* {guard} */\n"
    )


# ----------------------------------------------------------------------------- extra files
def _main_c(robot: Robot, src: Sources) -> str:
    P = src.prefix
    home = ", ".join(_c_double(x) for x in robot.home.pose)
    wm = ", ".join(f"{float(s):.1f}" for s in robot.working_mode)
    return f"""/* Example: read six crank angles (rad, relative to theta0), print the platform pose.
 *
 *   ./example 0.1 -0.05 0.02 0 0.03 -0.01      (angles as arguments)
 *   echo 0.1 -0.05 0.02 0 0.03 -0.01 | ./example  (or on standard input)
 *
 * Direct kinematics by Newton from the home pose of robot '{robot.name}', then inverse kinematics
 * on the working-mode branches as a check that the pose maps back to the angles.
 * Exit code 0 when DK converged, 1 when it did not, 2 on bad input.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "{src.base}.h"

int main(int argc, char** argv) {{
  static const double home[6] = {{{home}}};
  static const double working_mode[6] = {{{wm}}};
  double theta[6], pose[6], theta_back[6], c[6], residual = 0, worst = 0;
  int i, iterations = 0, status;
  if (argc == 7) {{
    for (i = 0; i < 6; ++i) {{
      char* end;
      theta[i] = strtod(argv[i + 1], &end);
      if (end == argv[i + 1] || *end != '\\0') {{
        fprintf(stderr, "error: angle %d: expected a number in rad, got '%s'\\n", i + 1,
                argv[i + 1]);
        return 2;
      }}
    }}
  }} else if (argc == 1) {{
    for (i = 0; i < 6; ++i) {{
      if (scanf("%lf", &theta[i]) != 1) {{
        fprintf(stderr, "error: expected six crank angles (rad) on standard input\\n");
        return 2;
      }}
    }}
  }} else {{
    fprintf(stderr, "usage: %s THETA1 ... THETA6   (rad, relative to theta0)\\n", argv[0]);
    return 2;
  }}
  status = {P}dk_newton_solve(theta, home, {P}DK_MAX_ITER, {P}DK_TOL_MM, pose, &iterations,
                              &residual);
  if (status < 0) {{
    fprintf(stderr, "error: direct kinematics failed internally\\n");
    return 1;
  }}
  printf("pose (x y z mm, roll pitch yaw rad): %.17g %.17g %.17g %.17g %.17g %.17g\\n",
         pose[0], pose[1], pose[2], pose[3], pose[4], pose[5]);
  printf("newton: %d iterations, residual %.3g mm, %s\\n", iterations, residual,
         status == 0 ? "converged" : "NOT converged");
  {P}ik_branch_eval(pose, working_mode, theta_back, c);
  for (i = 0; i < 6; ++i) {{
    double d = fabs(atan2(sin(theta_back[i] - theta[i]), cos(theta_back[i] - theta[i])));
    if (d > worst) worst = d;
  }}
  printf("ik check: max |ik(pose) - theta| = %.3g rad\\n", worst);
  return status == 0 ? 0 : 1;
}}
"""


def _makefile(src: Sources) -> str:
    flags = " ".join(CFLAGS + WARNING_FLAGS)
    return f"""# Builds the shared library and the example (GNU make; CC, CFLAGS may be overridden).
CC ?= gcc
CFLAGS ?= {flags}

all: lib{src.base}.so example

lib{src.base}.so: {src.base}.c {src.base}.h
\t$(CC) $(CFLAGS) -fPIC -shared -o $@ {src.base}.c -lm

example: main.c {src.base}.c {src.base}.h
\t$(CC) $(CFLAGS) -o $@ main.c {src.base}.c -lm

clean:
\trm -f lib{src.base}.so example

.PHONY: all clean
"""


def _readme(robot: Robot, src: Sources) -> str:
    g = robot.geometry
    P = src.prefix
    wm = ", ".join(f"{int(s):+d}" for s in robot.working_mode)
    rows = []
    for name in EXPORTED:
        sig = src.signatures[name]
        ios = []
        for kind, items in (("in", sig.ins), ("out", sig.outs)):
            for n, _ in items:
                shape, unit, _m = _io_doc(name, n)
                ios.append(f"{kind} `{n}` [{shape}] ({unit})")
        rows.append(f"| `{P}{name}_eval` / `_batch` | {FUNCTION_DOCS[name]} | "
                    + "<br>".join(ios) + " |")
    io_rows = "\n".join(f"| `{n}` | {s} | {u} | {m} |" for n, (s, u, m) in IO_DOCS.items())
    flags = " ".join(CFLAGS + WARNING_FLAGS)
    return f"""# Generated kinematics of robot `{robot.name}`

Generated by rss6opt (`python -m rss6opt codegen`) for the robot `{robot.name}`, parameter
hash `{g.parameter_hash}`. The geometry is compiled in: regenerate when the robot file changes
(the hash in every file name and `{P}parameter_hash()` tell which robot a build belongs to).

| file | what |
|---|---|
| `{src.base}.c` | C99 source of every function (no dependencies but `libm`) |
| `{src.base}.h` | documented header: conventions, inputs and outputs, units |
| `main.c` | example: six crank angles in, pose out (DK), checked by IK |
| `Makefile` | `make` builds `lib{src.base}.so` and `example` |

## Build

```sh
gcc {flags} -fPIC -shared -o lib{src.base}.so {src.base}.c -lm
gcc {flags} -o example main.c {src.base}.c -lm
./example 0.1 -0.05 0.02 0 0.03 -0.01
```

Or add `{src.base}.c` to your own build. `-fno-math-errno` lets gcc inline `sqrt`; NaN and Inf
behave as without it. The code is plain C99 and compiles warning-free with
`-std=c99 -pedantic -Wall -Wextra -Werror`.

## Conventions

Lengths in mm, angles in rad. Pose `[x, y, z, roll, pitch, yaw]` of the platform frame in the
world frame, `R = Rz(yaw) Ry(pitch) Rx(roll)`, platform joint `A_i = R a_i + t`. Crank angles
`θ_i` are relative to `θ0,i`; `φ_i = θ_i + θ0,i`. Velocity equation `J1 θ̇ = J2 [v; ω]`, `ω` the
angular velocity in the world frame. The robot's working mode (sign of `J1` at home) is
`[{wm}]`; `L_c = {g.characteristic_length:.6f}` mm.

## Calling

Every function has two forms:

* `int {P}NAME_eval(inputs..., outputs...)` evaluates once;
* `int {P}NAME_batch(long n, inputs..., outputs...)` evaluates `n` times; every array then holds
  `n` items one after another (item `k` of a 6-vector at `[6k, 6k+6)`, of a 6×6 matrix at
  `[36k, 36k+36)`).

Matrices are **column-major**: element `(i, j)` of an `m×n` matrix is at index `i + m·j`
(so `J2[i + 6j]` is row `i`, column `j`). A `NULL` output is not computed; a `NULL` input reads as
zeros. Both return 0 on success (nonzero only on an internal error). Direct kinematics also has
`int {P}dk_newton_solve(theta, pose_guess, max_iter, tol_mm, pose, &iterations, &residual)`, which
returns 0 when converged, 1 when not (then `pose` is the last iterate).

| function | what | inputs and outputs |
|---|---|---|
{chr(10).join(rows)}

| name | size | unit | meaning |
|---|---|---|---|
{io_rows}

Direct kinematics: Newton converges to the assembly mode nearest its start. Start from a nearby
pose (the previous servo tick's pose, or the home pose
`[{", ".join(f"{x:.9g}" for x in robot.home.pose)}]`) and check `success` and the sign of
`det_j2` against the home one (`{int(robot.home.assembly_mode):+d}`) if the mode matters.
Defaults: at most `{P}DK_MAX_ITER = {DK_MAX_ITER}` steps, tolerance `{P}DK_TOL_MM = {DK_TOL_MM:g}`
mm on the largest closure residual; a warm start needs 2–4 steps.

IK: a chain is reachable iff `|c_i| ≤ 1`; beyond, the angles returned are those of the clipped
`c` (the nearest stationary configuration), so always check `c`. Angles are wrapped to `(−π, π]`.

## Memory and threads

No heap allocation and no global state: every function keeps its work arrays on the caller's
stack (< 4 kB) and is reentrant and thread-safe; batch calls can be split across threads by
giving each thread its own range of items.

The CasADi calling convention `{P}NAME(const double** arg, double** res, long long* iw,
double* w, int mem)` with `{P}NAME_work`, `_n_in`, `_sparsity_in`, ... is also exported (sizes
of `arg`, `res`, `iw`, `w` from `{P}NAME_work`), so the library loads with
`casadi.external("{P}ik", "lib{src.base}.so")`.
"""


# ----------------------------------------------------------------------------- compile
def compile_library(source: Path, output: Path, compiler: str | None = None,
                    flags: list[str] | None = None, shared: bool = True,
                    extra_sources: list[Path] | None = None) -> Path:
    """Compile C sources with gcc into a shared library (or, ``shared=False``, a program).

    The output is written to a temporary name and renamed, so a concurrent or interrupted build
    never leaves a half-written library.

    Raises
    ------
    CodegenError
        No compiler, or the compiler failed (the message quotes its first error line).
    """
    cc = find_compiler(compiler)
    if cc is None:
        name = compiler or os.environ.get("RSS6OPT_CC") or "gcc"
        raise CodegenError(f"no C compiler: '{name}' not found on PATH; install gcc or set "
                           "RSS6OPT_CC to a C compiler")
    output = Path(output)
    try:
        output.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{output.name}.", suffix=".tmp", dir=output.parent)
    except OSError as exc:
        raise CodegenError(f"{output.parent}: cannot write the compiled library "
                           f"({exc.strerror})") from None
    os.close(fd)
    cmd = [cc, *(flags if flags is not None else CFLAGS + WARNING_FLAGS)]
    if shared:
        cmd += ["-fPIC", "-shared"]
    cmd += ["-o", tmp, str(source), *[str(s) for s in extra_sources or []], "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            lines = [ln for ln in proc.stderr.splitlines() if "error" in ln] or \
                proc.stderr.strip().splitlines() or ["(no message)"]
            raise CodegenError(f"{source}: {Path(cc).name} failed (exit {proc.returncode}): "
                               f"{lines[0].strip()}")
        os.replace(tmp, output)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return output


def _check_library(robot: Robot, library: Path, prefix: str) -> None:
    """Load ``library`` with casadi.external and compare IK and DK at home with the SX ones."""
    try:
        ik = ca.external(prefix + "ik_branch", str(library))
        dk = ca.external(prefix + "dk_newton", str(library))
    except RuntimeError as exc:
        raise CodegenError(f"{library}: built but does not load with casadi.external: "
                           f"{str(exc).strip().splitlines()[-1]}") from None
    kin = robot.kinematics
    pose = robot.home.pose + np.array([1.0, -1.0, 1.0, 0.01, -0.01, 0.01])
    theta = np.array(ik(pose, robot.working_mode)[0]).ravel()
    ref = np.array(kin.ik_branch(pose, robot.working_mode)[0]).ravel()
    back = np.array(dk(theta, robot.home.pose)[0]).ravel()
    if not (np.allclose(theta, ref, rtol=0, atol=1e-10) and np.allclose(back, pose, atol=1e-8)):
        raise CodegenError(f"{library}: loads but disagrees with the SX Functions "
                           f"(IK difference {np.max(np.abs(theta - ref)):.3g} rad)")


# ----------------------------------------------------------------------------- export
@dataclass
class CodegenResult:
    """Files written by :func:`export` (``library`` only with ``compile=True``)."""

    directory: Path
    source: Path
    header: Path
    readme: Path
    main: Path
    makefile: Path
    library: Path | None = None
    prefix: str = ""

    def files(self) -> list[Path]:
        out = [self.source, self.header, self.readme, self.main, self.makefile]
        return out + ([self.library] if self.library else [])


def _usable_dir(out_dir: Path) -> Path:
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise CodegenInputError(f"{out_dir}: output directory is an existing file; give a "
                                "directory (it is created if missing)")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CodegenInputError(f"{out_dir}: cannot create the output directory "
                                f"({exc.strerror}); give a writable directory") from None
    if not os.access(out_dir, os.W_OK):
        raise CodegenInputError(f"{out_dir}: output directory is not writable")
    return out_dir


def export(robot: Robot, out_dir: str | Path, compile: bool = False,
           compiler: str | None = None) -> CodegenResult:
    """Write the C export of ``robot`` to ``out_dir`` (and, with ``compile``, build it).

    Files: ``rss6opt_<robot>_<hash>.c`` / ``.h``, ``README.md``, ``main.c``, ``Makefile`` and,
    compiled, ``librss6opt_<robot>_<hash>.so`` (checked to load with :func:`casadi.external`
    and to agree with the SX Functions at a pose near home).

    Raises
    ------
    CodegenInputError
        ``out_dir`` is a file or cannot be created (exit code 2 in the CLI).
    CodegenError
        No compiler, or the build or load check failed (exit code 1).
    """
    from .results import write_text_atomic

    out_dir = _usable_dir(Path(out_dir))
    src = generate_sources(robot)
    res = CodegenResult(
        directory=out_dir,
        source=write_text_atomic(out_dir / f"{src.base}.c", src.source),
        header=write_text_atomic(out_dir / f"{src.base}.h", src.header),
        readme=write_text_atomic(out_dir / "README.md", _readme(robot, src)),
        main=write_text_atomic(out_dir / "main.c", _main_c(robot, src)),
        makefile=write_text_atomic(out_dir / "Makefile", _makefile(src)),
        prefix=src.prefix,
    )
    if compile:
        lib = compile_library(res.source, out_dir / f"lib{src.base}.so", compiler)
        _check_library(robot, lib, src.prefix)
        res.library = lib
    _publish(res.files())
    return res


def _publish(files: list[Path]) -> None:
    """Give written files the usual permissions (temporary files are created owner-only)."""
    mask = os.umask(0)
    os.umask(mask)
    for f in files:
        mode = 0o755 if f.suffix == ".so" else 0o644
        os.chmod(f, mode & ~mask)


# ----------------------------------------------------------------------------- fast functions
def sx_ik_j1_j2(robot: Robot) -> ca.Function:
    """SX ``ik_j1_j2``: ``ik_branch`` then ``j1`` and ``j2`` at the IK solution."""
    kin = robot.kinematics
    p, b = ca.SX.sym("pose", 6), ca.SX.sym("branch", 6)
    theta, c = kin.ik_branch(p, b)
    return ca.Function("ik_j1_j2", [p, b], [theta, c, kin.j1(p, theta)[0], kin.j2(p, theta)[0]],
                       ["pose", "branch"], ["theta", "c", "j1", "J2"])


def sx_functions(robot: Robot) -> dict[str, ca.Function]:
    """The SX Functions under the exported names (the fallback of :func:`fast_functions`)."""
    kin = robot.kinematics.functions()
    out = {name: kin[name] for name in EXPORTED if name in kin}
    out["ik_j1_j2"] = sx_ik_j1_j2(robot)
    return {name: out[name] for name in EXPORTED}


@dataclass
class Evaluator(Mapping):
    """Kinematics Functions of one robot on one backend: ``ev["ik_jacobians"]``.

    A read-only mapping from the names in :data:`rss6opt.kinematics_export.EXPORTED` to
    :class:`casadi.Function` objects with the SX Functions' inputs and outputs.

    Attributes
    ----------
    backend
        ``"compiled"`` or ``"sx"``: the one in use.
    requested
        The backend asked for (``"auto"``, ``"sx"`` or ``"compiled"``).
    reason
        One line saying why this backend is used (for ``result.json``).
    library
        The compiled library, or ``None`` on the SX backend.
    """

    functions: dict[str, ca.Function]
    backend: str
    requested: str
    reason: str
    library: Path | None = None
    _maps: dict = field(default_factory=dict, repr=False)

    def __getitem__(self, name: str) -> ca.Function:
        try:
            return self.functions[name]
        except KeyError:
            raise KeyError(f"no Function {name!r}; available: {', '.join(self.functions)}"
                           ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.functions)

    def __len__(self) -> int:
        return len(self.functions)

    def map(self, name: str, n: int, threads: int = 1) -> ca.Function:
        """``self[name].map(n)`` (cached); ``threads > 1`` splits the batch over threads."""
        key = (name, int(n), int(threads))
        if key not in self._maps:
            f = self[name]
            self._maps[key] = (f.map(int(n), "thread", int(threads)) if threads > 1
                               else f.map(int(n)))
        return self._maps[key]

    def describe(self) -> dict:
        """What a result file records: backend, requested backend, reason, library."""
        return {"backend": self.backend, "requested": self.requested, "reason": self.reason,
                "library": str(self.library) if self.library else None}


_EVALUATORS: dict[tuple, Evaluator] = {}
_COMPILED: dict[tuple, tuple] = {}
_LOCK = threading.Lock()


def default_cache_dir() -> Path:
    """``$RSS6OPT_CACHE_DIR``, else ``$XDG_CACHE_HOME/rss6opt/codegen``, else ``~/.cache/...``."""
    if os.environ.get("RSS6OPT_CACHE_DIR"):
        return Path(os.environ["RSS6OPT_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "rss6opt" / "codegen"


def _load_cached(source: str, base: str, names: list[str], cache_dir: Path,
                 compiler: str | None) -> Evaluator:
    """Compile ``source`` into ``cache_dir`` (unless there) and load ``names`` from it."""
    flags = CFLAGS + WARNING_FLAGS
    key = hashlib.sha256((source + "\0" + " ".join(flags)).encode()).hexdigest()[:10]
    stem = f"{base}_{key}"
    lib = cache_dir / f"lib{stem}.so"
    if not lib.exists():
        c_file = cache_dir / f"{stem}.c"
        try:
            cache_dir.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{c_file.name}.", suffix=".tmp", dir=cache_dir)
            with os.fdopen(fd, "w") as fh:
                fh.write(source)
            os.replace(tmp, c_file)
        except OSError as exc:
            raise CodegenError(f"{cache_dir}: cannot write the compiled-code cache "
                               f"({exc.strerror}); set RSS6OPT_CACHE_DIR or cache_dir") from None
        compile_library(c_file, lib, compiler, flags)
        reason = f"compiled {lib.name} with gcc {' '.join(CFLAGS)}"
    else:
        reason = f"compiled library {lib.name} from the cache (same robot and source hash)"
    try:
        fns = {name: ca.external(name, str(lib)) for name in names}
    except RuntimeError as exc:
        raise CodegenError(f"{lib}: cached library does not load ({str(exc).strip()[-200:]}); "
                           "delete it to rebuild") from None
    return Evaluator(fns, "compiled", "", reason, lib)


def _compiled(robot: Robot, cache_dir: Path, compiler: str | None) -> Evaluator:
    src = generate_sources(robot, prefix="")
    return _load_cached(src.source, src.base, EXPORTED, cache_dir, compiler)


def compiled_functions(functions: Mapping[str, ca.Function], tag: str,
                       backend: Backend | EvaluationConfig = "auto",
                       cache_dir: str | Path | None = None,
                       compiler: str | None = None) -> Evaluator:
    """Any SX Functions (a problem family's own batch Function) compiled like
    :func:`fast_functions`, with the same cache, fallback and ``Evaluator`` result.

    Parameters
    ----------
    functions
        Name -> SX Function; each is compiled under its own ``name()`` (a C identifier) and
        returned under the mapping's key.
    tag
        Names the library; put the robot name and parameter hash in it
        (``f"{robot.name}_{robot.geometry.parameter_hash}_workspace"``) — the cache key also
        hashes the generated source, so a changed Function is never served stale.
    """
    if not isinstance(backend, str):
        backend, cache_dir = backend.backend, cache_dir or backend.cache_dir
    if backend not in ("auto", "sx", "compiled"):
        raise CodegenInputError(f"backend: expected 'auto', 'sx' or 'compiled', got {backend!r}")
    plain = dict(functions)
    # One build per Function object per process: the memo holds the Functions, so their ids
    # stay unique while cached.
    key = (tag, backend, str(cache_dir), compiler, tuple((k, id(f)) for k, f in plain.items()))
    with _LOCK:
        if key in _COMPILED:
            return _COMPILED[key][0]
    ev = _compiled_functions(plain, tag, backend, cache_dir, compiler)
    with _LOCK:
        _COMPILED[key] = (ev, list(plain.values()))
    return ev


def _compiled_functions(plain: dict[str, ca.Function], tag: str, backend: str,
                        cache_dir: str | Path | None, compiler: str | None) -> Evaluator:
    if backend == "sx":
        return Evaluator(plain, "sx", "sx", "SX backend requested")
    if find_compiler(compiler) is None and backend == "auto":
        name = compiler or os.environ.get("RSS6OPT_CC") or "gcc"
        return Evaluator(plain, "sx", "auto",
                         f"no C compiler ('{name}' not on PATH): using the SX Functions")
    base = f"rss6opt_{c_identifier(tag)}"
    try:
        cg = ca.CodeGenerator(base)
        for f in plain.values():
            cg.add(f)
        with tempfile.TemporaryDirectory() as tmp:
            cg.generate(tmp + os.sep)
            source = _silence_unused((Path(tmp) / f"{base}.c").read_text())
        ev = _load_cached(source, base, [f.name() for f in plain.values()],
                          Path(cache_dir) if cache_dir else default_cache_dir(), compiler)
    except CodegenError as exc:
        if backend == "compiled":
            raise
        return Evaluator(plain, "sx", "auto",
                         f"compiled backend unavailable ({exc}): using the SX Functions")
    ev.functions = {key: ev.functions[f.name()] for key, f in plain.items()}
    ev.requested = backend
    return ev


def fast_functions(robot: Robot, backend: Backend | EvaluationConfig = "auto",
                   cache_dir: str | Path | None = None, compiler: str | None = None) -> Evaluator:
    """The robot's kinematics Functions, compiled to C where possible.

    Parameters
    ----------
    robot
        The robot.
    backend
        ``"compiled"`` (fail without a compiler), ``"sx"`` (CasADi's SX virtual machine) or
        ``"auto"`` (compiled, else SX with the reason); or an
        :class:`~rss6opt.config.evaluation.EvaluationConfig`.
    cache_dir
        Where compiled libraries are kept (default :func:`default_cache_dir`). A library is
        reused only when robot, parameter hash and generated source all match.
    compiler
        C compiler (default ``$RSS6OPT_CC`` or ``gcc``).

    Returns
    -------
    Evaluator
        Mapping name -> Function (names and IO of the SX Functions; ``ik_j1_j2`` besides),
        with ``backend`` and ``reason``. Call batches with ``ev.map("ik_jacobians", n)``.

    Raises
    ------
    CodegenError
        ``backend="compiled"`` and no compiler, or the build failed.
    """
    if not isinstance(backend, str):
        cfg = backend
        backend = cfg.backend
        cache_dir = cache_dir or cfg.cache_dir
    if backend not in ("auto", "sx", "compiled"):
        raise CodegenInputError(f"backend: expected 'auto', 'sx' or 'compiled', got {backend!r}")
    cache = Path(cache_dir) if cache_dir else default_cache_dir()
    key = (robot.geometry.parameter_hash, robot.name, backend, str(cache), compiler)
    with _LOCK:
        if key in _EVALUATORS:
            return _EVALUATORS[key]
        if backend == "sx":
            ev = Evaluator(sx_functions(robot), "sx", "sx", "SX backend requested")
        elif find_compiler(compiler) is None and backend == "auto":
            name = compiler or os.environ.get("RSS6OPT_CC") or "gcc"
            ev = Evaluator(sx_functions(robot), "sx", "auto",
                           f"no C compiler ('{name}' not on PATH): using the SX Functions")
        else:
            try:
                ev = _compiled(robot, cache, compiler)
            except CodegenError as exc:
                if backend == "compiled":
                    raise
                ev = Evaluator(sx_functions(robot), "sx", "auto",
                               f"compiled backend unavailable ({exc}): using the SX Functions")
            ev.requested = backend
        _EVALUATORS[key] = ev
        return ev

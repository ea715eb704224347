"""The ``codegen`` export: a robot's C files, an example program, a Makefile and a README.

:func:`export` writes the sources of :func:`~rss6opt.codegen.sources.generate_sources` and the
files rendered from ``templates/main.c.j2``, ``Makefile.j2`` and ``README.md.j2``; with
``compile=True`` it also builds the shared library and checks that it loads with
:func:`casadi.external` and agrees with the SX Functions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..errors import CodegenError, CodegenInputError
from ..kinematics import DK_MAX_ITER, DK_TOL_MM
from ..kinematics_export import EXPORTED
from ..results import make_output_dir
from .build import CFLAGS, WARNING_FLAGS, compile_library
from .render import render
from .sources import (
    FUNCTION_DOCS,
    IO_DOCS,
    Sources,
    c_double,
    generate_sources,
    io_doc,
    operator_context,
)

if TYPE_CHECKING:  # pragma: no cover
    from ..robot import Robot

__all__ = ["CodegenResult", "export"]


# ----------------------------------------------------------------------------- extra files
def _main_c(robot: Robot, src: Sources) -> str:
    return render(
        "main.c.j2", P=src.prefix, base=src.base, robot_name=robot.name,
        home_init="{" + ", ".join(c_double(x) for x in robot.home.pose) + "}",
        working_mode_init="{" + ", ".join(f"{float(s):.1f}" for s in robot.working_mode) + "}")


def _makefile(src: Sources) -> str:
    return render("Makefile.j2", base=src.base, flags=" ".join(CFLAGS + WARNING_FLAGS))


def _readme(robot: Robot, src: Sources) -> str:
    functions = []
    for name in EXPORTED:
        sig = src.signatures[name]
        ios = []
        for kind, items in (("in", sig.ins), ("out", sig.outs)):
            for n, _ in items:
                shape, unit, _m = io_doc(name, n)
                ios.append(f"{kind} `{n}` [{shape}] ({unit})")
        functions.append({"name": name, "doc": FUNCTION_DOCS[name], "ios": ios})
    g = robot.geometry
    return render(
        "README.md.j2", P=src.prefix, base=src.base, robot_name=robot.name,
        parameter_hash=g.parameter_hash, flags=" ".join(CFLAGS + WARNING_FLAGS),
        working_mode=", ".join(f"{int(s):+d}" for s in robot.working_mode),
        characteristic_length=f"{g.characteristic_length:.6f}", functions=functions,
        io_docs=IO_DOCS, home_pose=", ".join(f"{x:.9g}" for x in robot.home.pose),
        assembly_mode=f"{int(robot.home.assembly_mode):+d}", dk_max_iter=DK_MAX_ITER,
        dk_tol_mm_g=f"{DK_TOL_MM:g}", range_note=operator_context(robot)["range_note"])


# ----------------------------------------------------------------------------- export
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
    from ..results import write_text_atomic

    out_dir = make_output_dir(out_dir, "-o", CodegenInputError)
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
    return res


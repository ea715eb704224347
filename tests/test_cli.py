"""The CLI on every shipped file; exit codes; ``python -m rss6opt`` as a process."""

from __future__ import annotations

import subprocess
import sys

import pytest

from rss6opt.cli import main

from .problems import PROBLEMS, ROOT

SHIPPED = sorted(p for p in PROBLEMS.rglob("*.yaml"))


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(PROBLEMS)) for p in SHIPPED])
def test_validate_every_shipped_file(path, capsys):
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr()
    assert "ok" in out.out
    assert "warning" not in out.err


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(PROBLEMS)) for p in SHIPPED])
def test_info_every_shipped_file(path, capsys):
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "chain" in out and "home pose" in out and "symmetry" in out


def test_info_reports_paper_symmetry_and_home(capsys):
    assert main(["info", str(PROBLEMS / "robots" / "paper.yaml")]) == 0
    out = capsys.readouterr().out
    assert "rotation 120.0 deg" in out
    assert "sign(J1) = [+, -, +, -, +, -]" in out
    assert "sign(det J2) = -" in out


def test_module_entry_point_runs_as_process():
    proc = subprocess.run(
        [sys.executable, "-m", "rss6opt", "validate", "problems/robots/paper.yaml"],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    proc = subprocess.run(
        [sys.executable, "-m", "rss6opt", "validate", "does-not-exist.yaml"],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "Traceback" not in proc.stderr


def test_solve_rejects_robot_file(capsys):
    rc = main(["solve", str(PROBLEMS / "robots" / "paper.yaml")])
    assert rc == 2
    assert "kind" in capsys.readouterr().err


def test_console_script_equals_module():
    from pathlib import Path

    script = Path(sys.executable).parent / "rss6opt"
    assert script.exists(), "the rss6opt console script is not installed beside python"
    a = subprocess.run([str(script), "validate", "problems/robots/paper.yaml"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    b = subprocess.run([sys.executable, "-m", "rss6opt", "validate",
                        "problems/robots/paper.yaml"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert a.returncode == b.returncode == 0 and a.stdout == b.stdout


def test_written_files_get_the_usual_permissions(tmp_path):
    """Atomic writes go through an owner-only temporary file; the result must still get
    ``0666 & ~umask`` (0644 under umask 022) like any file, so another user or a web server
    can read results, exports and generated C."""
    import os
    import stat

    from rss6opt.codegen import export as codegen_export
    from rss6opt.results import write_json_atomic, write_text_atomic

    from .problems import paper_robot

    old = os.umask(0o022)
    try:
        files = [write_json_atomic(tmp_path / "r.json", {"a": 1}),
                 write_text_atomic(tmp_path / "t.md", "x\n"),
                 *codegen_export(paper_robot(), tmp_path / "c").files()]
    finally:
        os.umask(old)
    for f in files:
        assert stat.S_IMODE(f.stat().st_mode) == 0o644, (f, oct(f.stat().st_mode))

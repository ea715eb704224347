"""``python -m rss6opt bench``: runs benchmarks/bench_kinematics.py from a source checkout.

The benchmarks live in ``benchmarks/`` beside the package (STANDARDS.md: not in timed tests);
this module only finds and runs them.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from .errors import InputError

BENCH_FILE = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_kinematics.py"


def run_benchmarks(quick: bool = False, out_dir: str | Path = "results/benchmarks",
                   log=print) -> list[Path]:
    """Run the kinematics benchmarks; returns the files written (latest.json, latest.md).

    Raises
    ------
    InputError
        When rss6opt is not installed from a source checkout (no ``benchmarks/`` folder).
    """
    if not BENCH_FILE.exists():
        raise InputError(f"benchmarks not found at {BENCH_FILE}; run 'rss6opt bench' from a "
                         "source checkout installed with 'pip install -e .'")
    spec = importlib.util.spec_from_file_location("rss6opt_bench_kinematics", BENCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.run(quick=quick, out_dir=out_dir, log=log)

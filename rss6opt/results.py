"""Result files: atomic writes, JSON conversion, versions, CSV and markdown tables.

Every file is written to a temporary file in the target directory and renamed over the
target, so an interrupted run never leaves a half-written result.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import platform
import sys
import tempfile
from collections.abc import Sequence
from datetime import datetime, timezone
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from ._version import __version__
from .errors import InputError
from .solve import Result


def output_dir_problem(path: str | Path) -> str | None:
    """What stops results from being written under ``path``, or ``None`` when nothing does.

    Checked without creating anything: ``path`` must be a writable directory or not exist,
    and then its nearest existing ancestor must be a writable directory (where it would be
    created).
    """
    path = Path(path)
    if path.exists():
        if not path.is_dir():
            return "exists and is not a directory"
        if not os.access(path, os.W_OK | os.X_OK):
            return "is a directory that cannot be written (permissions)"
        return None
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        return f"cannot be created: {parent} is a file, not a directory"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"cannot be created: {parent} cannot be written (permissions)"
    return None


def check_output_dir(path: str | Path, what: str) -> Path:
    """Raise :class:`~rss6opt.errors.InputError` (one line: ``what``, the path and the
    problem) unless results can be written under ``path``; returns ``Path(path)``."""
    problem = output_dir_problem(path)
    if problem:
        raise InputError(f"{what} {path}: {problem}; choose another output directory")
    return Path(path)


def make_output_dir(path: str | Path, what: str, error: type[InputError] = InputError) -> Path:
    """Create the output directory ``path`` (and its parents) and return it.

    Raises ``error`` (an :class:`~rss6opt.errors.InputError`; one line naming ``path``,
    ``what`` and the problem) when it is a file, cannot be created or cannot be written.
    """
    path = Path(path)
    problem = output_dir_problem(path)
    if problem is None:
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            problem = f"cannot be created ({exc.strerror})"
    if problem:
        raise error(f"{path}: {what}: the output directory {problem}; give a writable "
                    "directory (it is created if missing)")
    return path


def _umask() -> int:
    """The process umask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _atomic_write_bytes(path: Path, data: bytes) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp creates the file owner-only (0600); a result gets the usual 0666 & ~umask.
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write text atomically (temporary file, then rename)."""
    return _atomic_write_bytes(Path(path), text.encode("utf-8"))


def to_jsonable(obj: Any) -> Any:
    """Plain JSON types from numpy arrays, enums, paths; non-finite floats become ``None``."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, Enum):
        return obj.value
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "model_dump"):
        return to_jsonable(obj.model_dump(mode="json"))
    return obj


def write_json_atomic(path: str | Path, data: Any) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    text = json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n"
    return write_text_atomic(path, text)


def write_csv_atomic(path: str | Path, rows: Sequence[dict], columns: Sequence[str] | None = None
                     ) -> Path:
    """Write rows of dicts as CSV, atomically."""
    columns = list(columns or (rows[0].keys() if rows else []))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(row.get(k)) for k in columns})
    return write_text_atomic(path, buf.getvalue())


def _cell(v: Any) -> Any:
    v = to_jsonable(v)
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return json.dumps(v)
    return "" if v is None else v


def markdown_table(rows: Sequence[dict], columns: Sequence[str] | None = None,
                   headers: Sequence[str] | None = None,
                   formats: dict[str, str] | None = None) -> str:
    """A GitHub markdown table of rows of dicts.

    Floats get 4 significant digits unless ``formats`` gives a column its own format spec
    (``{"theta_max": ".6f"}``).
    """
    columns = list(columns or (rows[0].keys() if rows else []))
    headers = list(headers or columns)
    formats = formats or {}

    def fmt(v: Any, spec: str = ".4g") -> str:
        v = to_jsonable(v)
        if isinstance(v, float):
            return format(v, spec)
        if v is None:
            return "–"
        return str(v)

    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for row in rows:
        lines.append("| " + " | ".join(fmt(row.get(c), formats.get(c, ".4g")) for c in columns)
                     + " |")
    return "\n".join(lines) + "\n"


def save_figure_atomic(fig, path: str | Path, dpi: int = 120) -> Path:
    """Save a matplotlib figure as PNG atomically."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return _atomic_write_bytes(Path(path), buf.getvalue())


def versions() -> dict[str, str]:
    """Versions of rss6opt, Python and the numerical libraries, and the machine."""
    import casadi
    import numpy
    import scipy

    return {
        "rss6opt": __version__,
        "python": sys.version.split()[0],
        "casadi": casadi.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_count": str(os.cpu_count()),
    }


def result_document(kind: str, problem: Any, result: Result, extra: dict | None = None) -> dict:
    """The standard ``result.json`` content: status, values, stats, timings, problem, versions."""
    doc = {
        "kind": kind,
        "name": getattr(problem, "name", None),
        "status": result.status.value,
        "success": result.success,
        "reason": result.reason,
        **to_jsonable(result.values),
        "stats": to_jsonable(result.stats),
        "timings": to_jsonable(result.timings),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "versions": versions(),
        "problem": to_jsonable(problem),
    }
    if extra:
        doc.update(to_jsonable(extra))
    return doc


def write_result(out_dir: str | Path, kind: str, problem: Any, result: Result,
                 extra: dict | None = None, name: str = "result.json") -> Path:
    """Write ``out_dir/result.json`` (or ``name``) atomically and return its path.

    Comparisons (``rss6opt compare``) write ``comparison.json`` so that a ``solve`` of the same
    file and its comparison never overwrite each other.
    """
    return write_json_atomic(Path(out_dir) / name, result_document(kind, problem, result, extra))

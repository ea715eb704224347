"""Files of ``sweep`` problems: the points table (CSV + JSON), best designs, plots."""

from __future__ import annotations

from pathlib import Path

from ..formulations import sweep
from ..jobs import register_job
from ..plots import sweep as plots
from ..results import markdown_table, write_csv_atomic, write_result, write_text_atomic
from ..solve import Result


def report(result: Result, built: sweep.SweepBuilt, out_dir: Path) -> list[Path]:
    """``result.json`` (best designs), ``points.csv``, ``points.md`` and the sweep's PNGs."""
    out_dir = Path(out_dir)
    rows = result.values["points"]
    front = sweep.pareto_front(rows)
    files = [write_result(out_dir, "sweep", built.config, result, {"pareto_front": front})]
    scalar = [k for k in (rows[0].keys() if rows else [])
              if all(not isinstance(r.get(k), list) for r in rows)]
    files.append(write_csv_atomic(out_dir / "points.csv", rows, scalar))
    name = built.config.name
    shown = [c for c in scalar if c not in ("reason", "index")]
    md = [f"# Sweep {name}\n\n{result.reason}\n\n", markdown_table(rows, shown)]
    if result.values["best"]:
        md += ["\n## Best verified designs\n\n", markdown_table(result.values["best"], shown)]
    files.append(write_text_atomic(out_dir / "points.md", "".join(md)))
    has_range = any("max_range.half_width_mean" in r for r in rows)
    if has_range and len(built.names) == 1:
        files.append(plots.range_vs_parameter(rows, built.names[0], out_dir / "range.png",
                                              f"{name}: proper range against "
                                              f"{built.names[0].replace('_', ' ')}"))
    elif has_range and len(built.names) >= 2 and built.config.design == "grid":
        files.append(plots.heat_map(rows, built.names, out_dir / "range_heatmap.png",
                                    f"{name}: proper range half-width"))
    f = plots.pareto(rows, front, out_dir / "pareto.png", f"{name}: range vs workspace volume")
    if f:
        files.append(f)
    return files


register_job("sweep", sweep.build, sweep.solve, report)

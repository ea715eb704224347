"""Pictures of DK comparisons (from results only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import new_figure, save


def comparison_figures(result, out_dir: Path) -> list[Path]:
    """Success/correct rate against distance, and median and p95 time per method."""
    rows = result.values["rows"]
    by_d = result.values["by_distance"]
    files = []
    fig, axes = new_figure("DK formulations: correct answers and time per solve", ncols=2,
                           size=(11, 4.2))
    ax = axes[0][0]
    methods = [r["method"] for r in rows]
    if by_d:
        for m in methods:
            pts = sorted((r["distance"], r.get("correct_rate", r["success_rate"]))
                         for r in by_d if r["method"] == m)
            ax.plot([p[0] for p in pts], [100 * p[1] for p in pts], "o-", label=m)
        ax.set_xlabel("distance from home (fraction of the pose box)")
    ax.set_ylabel("correct answers (%)")
    ax.set_ylim(-5, 105)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[0][1]
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r["median_us"] for r in rows], 0.4, label="median")
    ax.bar(x + 0.2, [r["p95_us"] for r in rows], 0.4, label="p95")
    ax.set_xticks(x, methods, rotation=20, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("time per solve (µs, through Python)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    files.append(save(fig, Path(out_dir) / "comparison.png"))
    return files

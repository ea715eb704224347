"""Pictures of design sweeps (from the sweep's rows only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import new_figure, save

LABELS = {"crank_length": "crank length l_TB (mm)", "rod_length": "rod length l_AT (mm)",
          "base_radius": "base joint radius (mm)", "platform_radius": "platform joint radius (mm)",
          "base_pair_angle": "base pair angle (rad)",
          "platform_pair_angle": "platform pair angle (rad)",
          "theta0_offset": "θ0 offset (rad)"}


def _has(rows, key):
    return any(isinstance(r.get(key), (int, float)) for r in rows)


def range_vs_parameter(rows: list[dict], name: str, path: Path, title: str) -> Path:
    """Mean half-width of the proper range against one parameter, verified points marked."""
    fig, axes = new_figure(title, size=(7, 4.2))
    ax = axes[0][0]
    pts = sorted((r[name], r.get("max_range.half_width_mean"), r.get("max_range.verified"))
                 for r in rows if isinstance(r.get("max_range.half_width_mean"), (int, float)))
    x = [p[0] for p in pts]
    y = [p[1] for p in pts]
    ax.plot(x, y, "-", color="tab:blue", alpha=0.6)
    for xv, yv, ok in pts:
        ax.plot(xv, yv, "o" if ok else "x", color="tab:green" if ok else "tab:red", ms=7)
    ax.plot([], [], "o", color="tab:green", label="verified")
    ax.plot([], [], "x", color="tab:red", label="not verified")
    ax.set_xlabel(LABELS.get(name, name))
    ax.set_ylabel("proper range half-width (rad)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, path)


def heat_map(rows: list[dict], names: list[str], path: Path, title: str) -> Path | None:
    """Half-width of the proper range over a 2-parameter grid."""
    a, b = names[:2]
    xs = sorted({r[a] for r in rows})
    ys = sorted({r[b] for r in rows})
    Z = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        v = r.get("max_range.half_width_mean")
        if isinstance(v, (int, float)) and r.get("max_range.verified"):
            Z[ys.index(r[b]), xs.index(r[a])] = v
    fig, axes = new_figure(title, size=(7, 5))
    ax = axes[0][0]
    im = ax.pcolormesh(xs, ys, Z, shading="nearest", cmap="viridis")
    fig.colorbar(im, ax=ax, label="proper range half-width (rad, verified points)")
    ax.set_xlabel(LABELS.get(a, a))
    ax.set_ylabel(LABELS.get(b, b))
    return save(fig, path)


def pareto(rows: list[dict], front: list[dict], path: Path, title: str) -> Path | None:
    if not (_has(rows, "workspace.volume") and _has(rows, "max_range.objective")):
        return None
    fig, axes = new_figure(title, size=(7, 4.5))
    ax = axes[0][0]
    pts = [r for r in rows if isinstance(r.get("workspace.volume"), (int, float))
           and isinstance(r.get("max_range.objective"), (int, float))]
    ax.scatter([r["workspace.volume"] / 1e3 for r in pts],
               [r["max_range.objective"] for r in pts], c="0.6", label="designs")
    ax.plot([r["workspace.volume"] / 1e3 for r in front],
            [r["max_range.objective"] for r in front], "o-", color="tab:red",
            label="Pareto front (verified)")
    ax.set_xlabel("workspace volume (cm³)")
    ax.set_ylabel("Σ λ_i (θmax,i − θmin,i) (rad)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, path)

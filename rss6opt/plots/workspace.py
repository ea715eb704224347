"""Workspace pictures (paper Figs. 3, 4, 11) from a workspace result's plot data.

Each workspace gets one figure: its boundary points in 3-D coloured by the chain that bounds
there, and the three orthogonal slices through the region centre (home by default), where the
inside is shaded and the boundary (zero level of ``m = min_i m_i``) is drawn in the bounding
chain's colour. Axes in mm. The boundary is drawn as contour slices with matplotlib (no
marching-cubes surface).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle

from . import new_figure, save

CHAIN_COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
_SLICES = {"yz": (1, 2, 0), "xz": (0, 2, 1), "xy": (0, 1, 2)}


def _chain_legend(ax, extra=()):
    handles = [Line2D([], [], color=c, lw=2, label=f"chain {i + 1}")
               for i, c in enumerate(CHAIN_COLORS)]
    ax.legend(handles=list(handles) + list(extra), fontsize=7, loc="upper right",
              framealpha=0.8)


def _slice(ax, data, name):
    M, chain = data["slices"][name]
    h_ax, v_ax, n_ax = _SLICES[name]
    axes = data["axes"]
    X, Y = axes[h_ax], axes[v_ax]
    names = "xyz"
    inside = (M >= 0).astype(float)
    if inside.any():
        ax.contourf(X, Y, inside.T, levels=[0.5, 1.5], colors=["#c8dcf0"])
    cs = ax.contour(X, Y, M.T, levels=[0.0], colors="none")
    segs = [seg for seg in cs.allsegs[0] if len(seg) > 1]
    step = X[1] - X[0] if len(X) > 1 else 1.0
    for seg in segs:
        mid = 0.5 * (seg[1:] + seg[:-1])
        i = np.clip(np.rint((mid[:, 0] - X[0]) / step).astype(int), 0, len(X) - 1)
        j = np.clip(np.rint((mid[:, 1] - Y[0]) / step).astype(int), 0, len(Y) - 1)
        colors = [CHAIN_COLORS[int(c)] for c in chain[i, j]]
        pieces = np.stack([seg[:-1], seg[1:]], axis=1)
        ax.add_collection(LineCollection(pieces, colors=colors, linewidths=1.8))
    c = data["center"]
    ax.plot([c[h_ax]], [c[v_ax]], "k+", ms=10, mew=1.5)
    ins = data.get("inscribed") or {}
    box = ins.get("box")
    if box is not None:
        hw = np.asarray(box["half_widths_mm"])
        ax.add_patch(Rectangle((c[h_ax] - hw[h_ax], c[v_ax] - hw[v_ax]), 2 * hw[h_ax],
                               2 * hw[v_ax], fill=False, ls="--", ec="k", lw=1))
    cyl = ins.get("cylinder")
    if cyl is not None:
        r, hz = cyl["radius_mm"], cyl["half_height_mm"]
        if name == "xy":
            ax.add_patch(Circle((c[0], c[1]), r, fill=False, ls=":", ec="k", lw=1))
        else:
            ax.add_patch(Rectangle((c[h_ax] - r, c[2] - hz), 2 * r, 2 * hz, fill=False,
                                   ls=":", ec="k", lw=1))
    ax.set_xlabel(f"{names[h_ax]} (mm)")
    ax.set_ylabel(f"{names[v_ax]} (mm)")
    ax.set_title(f"slice {names[n_ax]} = {c[n_ax]:.3f} mm (through the centre)", fontsize=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)


def plot_workspace(data: dict, path: str | Path) -> Path:
    """3-D boundary points and three slices through the centre of one workspace (PNG)."""
    fig, axes = new_figure(f"{data['label']}: {data['title']}", ncols=2, nrows=2,
                           size=(12.0, 10.0))
    fig.texts[0].set_fontsize(10) if fig.texts else None
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    axes[0, 0].remove()
    b = data["boundary"]
    pts = b["points"]
    if len(pts):
        colors = [CHAIN_COLORS[int(c)] for c in b["chain"]]
        ax3.scatter(pts[:, 0], pts[:, 1], pts[:, 2], c=colors, s=1.0, alpha=0.6,
                    depthshade=False)
    c = data["center"]
    ax3.scatter([c[0]], [c[1]], [c[2]], c="k", marker="+", s=60)
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    shown = len(pts)
    ax3.set_title(f"boundary points coloured by bounding chain ({shown} of {b['of']})",
                  fontsize=9)
    try:
        ax3.set_box_aspect(np.ptp(pts, axis=0) if len(pts) else (1, 1, 1))
    except (AttributeError, ValueError):  # pragma: no cover - old matplotlib
        pass
    for ax, name in zip((axes[0, 1], axes[1, 0], axes[1, 1]), ("yz", "xz", "xy"),
                        strict=True):
        _slice(ax, data, name)
    extra = [Line2D([], [], color="k", ls="--", label="inscribed box"),
             Line2D([], [], color="k", ls=":", label="inscribed cylinder")]
    _chain_legend(axes[1, 1], extra)
    vol = data["volume"]["grid"]
    fig.text(0.5, 0.005, f"grid volume {vol['volume_mm3']:.5g} ± {vol['error_mm3']:.2g} mm³ "
             f"(step {vol['step_mm']:g} mm); + marks the centre", ha="center", fontsize=9)
    return save(fig, path)


def plot_convergence(all_data: list[dict], path: str | Path) -> Path:
    """Volume against number of samples, grid and Monte Carlo, with error bars (PNG)."""
    n = max(1, len(all_data))
    fig, axes = new_figure("Workspace volume convergence", ncols=n, size=(5.5 * n, 4.5))
    for ax, data in zip(axes[0], all_data, strict=False):
        conv = data["convergence"]
        g = conv["grid"]
        ax.errorbar([e["nodes"] for e in g], [e["volume_mm3"] for e in g],
                    yerr=[e["error_mm3"] for e in g], fmt="o-", capsize=3,
                    label="grid (line-interpolated), error = max |V(h) - V(2h)|")
        for e in g:
            ax.annotate(f"{e['step_mm']:g} mm", (e["nodes"], e["volume_mm3"]), fontsize=7,
                        textcoords="offset points", xytext=(4, 4))
        if "monte_carlo" in conv:
            mc = conv["monte_carlo"]
            ax.errorbar([e["count"] for e in mc], [e["volume_mm3"] for e in mc],
                        yerr=[e["error_mm3"] for e in mc], fmt="s-", capsize=3,
                        label="Sobol Monte Carlo, 95 % interval")
        ax.set_xscale("log")
        ax.set_xlabel("samples (grid nodes or Monte Carlo points)")
        ax.set_ylabel("volume (mm³)")
        ax.set_title(data["label"], fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return save(fig, path)

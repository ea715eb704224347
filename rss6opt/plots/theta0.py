"""θ0 pictures (paper Figs. 12–14) from a θ0 result's plot data."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import new_figure, save
from .workspace import CHAIN_COLORS

_PI_TICKS = np.arange(-3, 4) * np.pi / 3
_PI_LABELS = ["−π", "−2π/3", "−π/3", "0", "π/3", "2π/3", "π"]


def plot_objective(data: dict, path: str | Path) -> Path:
    """Eq. 16 of each chain against θ0 on the grid, optimum marked (like Fig. 13)."""
    fig, axes = new_figure(
        f"θ0 objective |θ'max − θ'min| + λ|θ'max + θ'min − 2θ0| (λ = {data['lambda']:g}, "
        f"{data['reading'].replace('_', '-')} branch, grid step {np.degrees(data['step']):.3g}°)",
        ncols=3, nrows=2, size=(13.0, 7.0), sharex=True)
    grid = data["grid"]
    for i, ax in enumerate(axes.ravel()):
        row = data["chains"][i]
        ax.plot(grid, data["curves"][i], color=CHAIN_COLORS[i], lw=1.2)
        g = row["grid"]
        ax.plot(g["theta0"], g["value"], "o", mfc="none", mec="k", ms=8, label="grid best")
        if "refined" in row:
            ax.plot(row["refined"]["theta0"], row["refined"]["value"], "k*", ms=9,
                    label="refined (IPOPT)")
        ax.axvline(row["robot_file"]["theta0"], color="gray", ls="--", lw=1,
                   label="robot file's θ0")
        if "reference" in row and abs(row["reference"]["theta0"]
                                      - row["robot_file"]["theta0"]) > 1e-9:
            ax.axvline(row["reference"]["theta0"], color="tab:red", ls=":", lw=1,
                       label="reference θ0")
        ax.set_title(f"chain {i + 1}: θ0 = {row['theta0']:+.4f} rad, f = {row['value']:.4f}",
                     fontsize=9)
        ax.set_xticks(_PI_TICKS, _PI_LABELS)
        ax.set_xlim(-np.pi, np.pi)
        ax.grid(alpha=0.3)
        if i >= 3:
            ax.set_xlabel("θ0 (rad)")
        if i % 3 == 0:
            ax.set_ylabel("objective (rad)")
        if i == 0:
            ax.legend(fontsize=7)
    return save(fig, path)


def plot_ranges(data: dict, path: str | Path) -> Path:
    """Crank-angle ranges per chain: at θ0 = 0 (Fig. 12) and at the optimum (Fig. 14)."""
    fig, axes = new_figure("Crank-angle range each chain needs over the pose set", ncols=2,
                           size=(12.0, 4.8))
    chains = data["chains"]
    x = np.arange(1, 7)
    for ax, key, title in ((axes[0, 0], "theta0_zero", "θ0 = 0 for every chain (Fig. 12)"),
                           (axes[0, 1], None, "optimal θ0 (Fig. 14) and the robot file's θ0")):
        if key is None:
            lo = np.array([r["range"][0] for r in chains])
            hi = np.array([r["range"][1] for r in chains])
            plo = np.array([r["robot_file"]["range"][0] for r in chains])
            phi = np.array([r["robot_file"]["range"][1] for r in chains])
            ax.bar(x + 0.18, phi - plo, bottom=plo, width=0.32, color="#cccccc",
                   edgecolor="gray", label="robot file's θ0")
            ax.bar(x - 0.18, hi - lo, bottom=lo, width=0.32, color=CHAIN_COLORS,
                   label="optimal θ0")
            for xi, r in zip(x, chains, strict=True):
                ax.text(xi - 0.18, r["range"][1], f"{r['theta0']:+.3f}", ha="center",
                        va="bottom", fontsize=7)
            ax.legend(fontsize=8)
        else:
            lo = np.array([r[key]["range"][0] for r in chains])
            hi = np.array([r[key]["range"][1] for r in chains])
            ax.bar(x, hi - lo, bottom=lo, width=0.5, color=CHAIN_COLORS)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xticks(x, [f"chain {i}" for i in x])
        ax.set_yticks(_PI_TICKS, _PI_LABELS)
        ax.set_ylim(-np.pi, np.pi)
        ax.set_ylabel("θ relative to θ0 (rad)")
        ax.set_title(title, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    return save(fig, path)

"""Pictures from results only (never solving). One module per problem kind.

Every figure has axes with units and a title, and is written atomically as PNG through
:func:`save`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no screen needed

import matplotlib.pyplot as plt  # noqa: E402

from ..results import save_figure_atomic  # noqa: E402


def new_figure(title: str, *, ncols: int = 1, nrows: int = 1, size=(7.0, 4.5), **kw):
    """A figure with a suptitle and ``nrows × ncols`` axes."""
    fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False, **kw)
    fig.suptitle(title)
    return fig, axes


def save(fig, path: str | Path) -> Path:
    """Save as PNG atomically and close the figure."""
    try:
        return save_figure_atomic(fig, path)
    finally:
        plt.close(fig)

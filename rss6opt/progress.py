"""Progress bars for long runs: tqdm on a terminal, silent otherwise."""

from __future__ import annotations

import sys
from collections.abc import Iterable


def progress(iterable: Iterable | None = None, *, total: int | None = None, desc: str = "",
             enabled: bool | None = None, unit: str = "it"):
    """``tqdm`` when ``enabled``, else silent; ``None`` means "when stderr is a terminal".

    The CLI decides (a terminal and no ``--quiet``) and passes a bool down, so ``-q`` always
    silences the bars.
    """
    from tqdm.auto import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(iterable, total=total, desc=desc, disable=not enabled, unit=unit,
                leave=False, file=sys.stderr)

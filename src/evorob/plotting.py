"""matplotlib for every figure of evorob: the backend chosen once, one way to save.

Figures are written by runs, sweeps and reports on machines without a display,
so the non-interactive Agg backend is chosen here, once, before pyplot is
first imported, and only if nobody imported pyplot before (a user's notebook
or GUI keeps its own backend). Every module draws with :data:`plt` from here
and saves with :func:`save_figure`.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

if "matplotlib.pyplot" not in sys.modules:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt

from evorob.io import atomic_write

__all__ = ["plt", "save_figure"]


def save_figure(fig, path: str | Path, dpi: int = 120) -> Path:
    """Save ``fig`` as a PNG atomically (temp file + rename) and close it.

    Args:
        fig: a matplotlib figure.
        path: where the PNG goes; its folder is created if needed.
        dpi: resolution.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    path = Path(path)
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=dpi, bbox_inches="tight"))
    plt.close(fig)
    return path

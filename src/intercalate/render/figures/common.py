"""What every figure shares: a window-less :class:`~matplotlib.figure.Figure`, saving, PNG bytes.

Figures are made with :class:`matplotlib.figure.Figure` directly, never through ``pyplot``:
nothing opens a window, no global state changes, and any backend (or none) works.
"""

from __future__ import annotations

import io
from pathlib import Path

from matplotlib.figure import Figure

__all__ = ["new_figure", "png_bytes", "save_figure"]


def new_figure(figsize: tuple[float, float] = (5.0, 4.0), **kwargs) -> Figure:
    """A figure with no window and no pyplot state (constrained layout by default).

    Parameters
    ----------
    figsize : (float, float)
        Inches.
    **kwargs
        Further :class:`~matplotlib.figure.Figure` arguments.

    Returns
    -------
    Figure
    """
    kwargs.setdefault("layout", "constrained")
    return Figure(figsize=figsize, **kwargs)


def save_figure(fig: Figure, path, *, dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix, e.g. ``.png``); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def png_bytes(fig: Figure, dpi: int = 150) -> bytes:
    """The PNG of ``fig`` as bytes (what scene stages put into their files)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()

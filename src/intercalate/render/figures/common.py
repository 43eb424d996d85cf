"""What every figure shares: a window-less :class:`~matplotlib.figure.Figure`, saving, PNG bytes.

Figures are made with :class:`matplotlib.figure.Figure` directly, never through ``pyplot``:
nothing opens a window, no global state changes, and any backend (or none) works.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from matplotlib.figure import Figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.legend import Legend

__all__ = ["new_figure", "outside_legend", "png_bytes", "save_figure"]


def new_figure(figsize: tuple[float, float] = (5.0, 4.0), **kwargs: Any) -> Figure:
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


def save_figure(fig: Figure, path: str | os.PathLike[str], *, dpi: int = 150) -> Path:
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


def outside_legend(ax: Axes, *, ncol: int = 2, fontsize: str | float = "x-small") -> Legend:
    """The legend of ``ax`` below the figure, outside every panel (none drawn over data).

    A previous legend of ``ax`` or of the figure is replaced, so a curve added later (the
    mean field on Fig. 2(c)) joins the same legend. Needs the constrained layout of
    :func:`new_figure`.

    Parameters
    ----------
    ax : matplotlib Axes
        The axes whose labelled artists the legend lists.
    ncol : int
        Columns of the legend.
    fontsize : str or float
        As matplotlib's.

    Returns
    -------
    matplotlib.legend.Legend
    """
    if ax.get_legend() is not None:
        ax.get_legend().remove()
    fig = ax.get_figure()
    for old in list(fig.legends):
        old.remove()
    handles, labels = ax.get_legend_handles_labels()
    return fig.legend(
        handles, labels, loc="outside lower center", ncol=ncol, fontsize=fontsize, frameon=False
    )

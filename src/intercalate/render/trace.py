"""The energy trace of a T1 path (matplotlib), in the style of Fig. 1 of Bi et al. (2014).

Energy relative to the starting minimum, ``U - U_A``, against the signed length of the
shrinking edge (negative before the flip, positive after); the four-fold state at
``l = 0`` is a dotted vertical line, and the barrier ``Delta E`` is marked by a double arrow
from ``U_A`` up to the highest point on the saddle side of the path. The trace comes from
the exported CSV (:mod:`intercalate.io.csv`), a ``.pvd`` series, or a ``T1Result``.

Everything here draws on a :class:`matplotlib.figure.Figure` with the Agg canvas: no
pyplot, no display.
"""

from __future__ import annotations

import os
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import io as tio

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..transition import T1Result

__all__ = ["load_trace", "draw_trace", "plot_energy_trace", "TracePanel"]


def load_trace(
    source: str | os.PathLike[str] | tio.EnergyTrace | tio.PathSeries | T1Result,
) -> tio.EnergyTrace:
    """An :class:`~intercalate.io.EnergyTrace` from a CSV, a ``.pvd``, a series or a result."""
    if isinstance(source, tio.EnergyTrace):
        return source
    if isinstance(source, tio.PathSeries):
        return source.energy_trace()
    if isinstance(source, (str, os.PathLike)):
        p = os.fspath(source)
        if p.endswith(".pvd"):
            return tio.read_path(p).energy_trace()
        return tio.read_trace(p)
    if hasattr(source, "lengths") and hasattr(source, "energies"):
        return tio.EnergyTrace.from_result(source)
    raise TypeError(f"no energy trace in a {type(source).__name__}")


def draw_trace(
    ax: Axes,
    trace: tio.EnergyTrace,
    *,
    color: str = "#1f4e9c",
    marker_size: float = 3.5,
    barrier: bool = True,
    fontsize: float = 10.0,
) -> Axes:
    """Draw the Fig. 1-style trace on ``ax``; returns ``ax``."""
    ell = trace.signed_length
    de = trace.delta_energy
    ax.axhline(0.0, color="0.6", lw=0.8, zorder=0)
    ax.axvline(0.0, color="0.4", lw=0.9, ls=":", zorder=0)
    ax.plot(ell, de, "-o", color=color, ms=marker_size, lw=1.5, zorder=2)
    if barrier and len(trace):
        b = trace.barrier
        lb = trace.barrier_length
        ax.axhline(b, color="#c0392b", lw=0.9, ls="--", zorder=1)
        ax.annotate(
            "",
            xy=(lb, b),
            xytext=(lb, 0.0),
            zorder=3,
            arrowprops=dict(arrowstyle="<->", color="#c0392b", lw=1.3, shrinkA=0, shrinkB=0),
        )
        ax.text(
            lb,
            0.5 * b,
            f"  $\\Delta E$ = {b:.3g}",
            color="#c0392b",
            va="center",
            ha="left",
            fontsize=fontsize,
        )
    ax.set_xlabel("signed edge length $l$", fontsize=fontsize)
    ax.set_ylabel("$U - U_A$", fontsize=fontsize)
    ax.tick_params(labelsize=0.85 * fontsize)
    lo, hi = float(np.nanmin(de)), float(np.nanmax(de))
    pad = 0.12 * (hi - lo if hi > lo else 1.0)
    ax.set_ylim(lo - pad, hi + 1.6 * pad)
    if len(trace):
        ax.annotate(
            "A",
            xy=(ell[0], de[0]),
            xytext=(0, 8),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize=fontsize,
        )
    u_c = trace.summary.get("u_c")
    if u_c is not None and np.isfinite(u_c):
        dc = float(u_c) - trace.u_a
        ax.axhline(dc, color="#2e8b57", lw=0.9, ls=":", zorder=1)
        ax.text(
            1.0,
            dc,
            "C ",
            color="#2e8b57",
            transform=ax.get_yaxis_transform(),
            ha="right",
            va="bottom",
            fontsize=fontsize,
        )
        lo = min(lo, dc)
        ax.set_ylim(lo - pad, hi + 1.6 * pad)
    return ax


def plot_energy_trace(
    source: str | os.PathLike[str] | tio.EnergyTrace | tio.PathSeries | T1Result,
    path: str | os.PathLike[str] | None = None,
    *,
    figsize: tuple[float, float] = (4.2, 3.2),
    dpi: int = 150,
    title: str | None = None,
    **kw: Any,
) -> Figure:
    """Fig. 1-style figure of a path's energy trace; saved to ``path`` when given.

    Parameters
    ----------
    source : str, PathLike, EnergyTrace, PathSeries or T1Result
        A trace CSV, a ``.pvd`` written by :func:`intercalate.io.write_path`, ...
    path : str or PathLike, optional
        Output file (PNG, PDF, SVG: by extension).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    trace = load_trace(source)
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(111)
    draw_trace(ax, trace, **kw)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    if path is not None:
        path = os.fspath(path)
        d = os.path.dirname(path)
        if d:
            os.makedirs(d, exist_ok=True)
        fig.savefig(path)
    return fig


class TracePanel:
    """The trace drawn once, with a marker moved along it: one RGB image per frame.

    Parameters
    ----------
    trace : EnergyTrace (or anything :func:`load_trace` takes)
    size : (width, height) in pixels
    """

    def __init__(
        self,
        trace,
        size=(420, 540),
        *,
        dpi: int = 100,
        color: str = "#1f4e9c",
        marker_color: str = "#ff1f1f",
    ):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.trace = load_trace(trace)
        self.size = (int(size[0]), int(size[1]))
        w, h = self.size
        self.fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.fig.add_subplot(111)
        fontsize = max(7.0, min(w, h) / 40.0)
        draw_trace(
            ax, self.trace, color=color, fontsize=fontsize, marker_size=max(2.0, min(w, h) / 150.0)
        )
        self._label = ax.text(
            0.5,
            1.01,
            "step 0   $l$ = +0.000",
            transform=ax.transAxes,
            ha="center",
            va="bottom",
            fontsize=fontsize,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # a very small panel
            self.fig.tight_layout(pad=0.6)
        (self._dot,) = ax.plot(
            [],
            [],
            "o",
            ms=max(6.0, min(w, h) / 45.0),
            color=marker_color,
            mec="black",
            mew=0.8,
            zorder=5,
        )
        self._vline = ax.axvline(np.nan, color=marker_color, lw=1.0, alpha=0.6, zorder=1)
        self.ax = ax

    def image(self, i: int | None) -> np.ndarray:
        """RGB image (height, width, 3) with the marker at row ``i`` (None: no marker)."""
        if i is None:
            self._dot.set_data([], [])
            self._vline.set_xdata([np.nan, np.nan])
            self._label.set_text("")
        else:
            x = float(self.trace.signed_length[i])
            y = float(self.trace.delta_energy[i])
            self._dot.set_data([x], [y])
            self._vline.set_xdata([x, x])
            self._label.set_text(f"step {int(self.trace.step[i])}   $l$ = {x:+.3f}")
        self.canvas.draw()
        buf = np.asarray(self.canvas.buffer_rgba())
        img = buf[:, :, :3].copy()
        h, w = self.size[1], self.size[0]
        return _fit(img, w, h)


def _fit(img: np.ndarray, w: int, h: int) -> np.ndarray:
    """Crop or pad (white) an image to exactly (h, w)."""
    out = np.full((h, w, 3), 255, dtype=np.uint8)
    hh, ww = min(h, img.shape[0]), min(w, img.shape[1])
    out[:hh, :ww] = img[:hh, :ww]
    return out

"""The figure of a scene's sweep: ``<du>`` and ``c`` against the swept parameter."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from .common import new_figure

__all__ = ["figure_sweep"]


def figure_sweep(name: str, rows: Sequence[Mapping]) -> Figure:
    """``<du>`` (left) and ``c`` with its interval (right) against the swept value.

    Parameters
    ----------
    name : str
        The swept parameter (axis label).
    rows : sequence of mapping
        One per point: ``value``, ``mean_du``, ``c``, ``c_lo``, ``c_hi`` (None for missing).

    Returns
    -------
    Figure
    """
    fig = new_figure((9.0, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    x = np.array([float(r["value"]) for r in rows])
    mean = np.array([r["mean_du"] or np.nan for r in rows], dtype=float)
    c = np.array([r["c"] or np.nan for r in rows], dtype=float)
    lo = np.array([r["c_lo"] or np.nan for r in rows], dtype=float)
    hi = np.array([r["c_hi"] or np.nan for r in rows], dtype=float)
    ax1.plot(x, mean, "o-")
    ax1.set_xlabel(name)
    ax1.set_ylabel(r"$\langle\Delta\varepsilon\rangle$")
    ax1.set_yscale("log" if np.all(mean > 0) else "linear")
    ax2.errorbar(x, c, yerr=[np.abs(c - lo), np.abs(hi - c)], fmt="o-", capsize=2)
    ax2.axhline(1.18, color="C3", ls=":", lw=1, label="paper: c = 1.18")
    ax2.set_xlabel(name)
    ax2.set_ylabel("c")
    ax2.legend(frameon=False, fontsize="small")
    return fig

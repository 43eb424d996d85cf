"""The figure of a scene's sweep: ``<du>`` and ``c`` against the swept parameter."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from .common import new_figure

__all__ = ["figure_sweep"]


def _column(rows: Sequence[Mapping], key: str) -> np.ndarray:
    return np.array([np.nan if r.get(key) is None else float(r[key]) for r in rows], dtype=float)


def figure_sweep(name: str, rows: Sequence[Mapping]) -> Figure:
    """``<du>`` (left) and ``c`` with its interval (right) against the swept value.

    Without barrier statistics (no ``c`` at any point) the right panel is the mean shear
    modulus ``G`` of the relaxed tissues (``mean_G``) instead.

    Parameters
    ----------
    name : str
        The swept parameter (axis label).
    rows : sequence of mapping
        One per point: ``value``, ``mean_du``, ``c``, ``c_lo``, ``c_hi`` (None for missing),
        optionally ``point_se_du`` (the error bar of ``<du>``) and ``mean_G``.

    Returns
    -------
    Figure
    """
    fig = new_figure((9.0, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    x = np.array([float(r["value"]) for r in rows])
    mean = _column(rows, "mean_du")
    se = _column(rows, "point_se_du")
    c, lo, hi = (_column(rows, k) for k in ("c", "c_lo", "c_hi"))
    ax1.errorbar(x, mean, yerr=np.where(np.isfinite(se), se, 0.0), fmt="o-", capsize=2)
    ax1.set_xlabel(name)
    ax1.set_ylabel(r"$\langle\Delta\varepsilon\rangle$")
    ax1.set_yscale("log" if np.all(mean > 0) else "linear")
    if np.isfinite(c).any():
        ax2.errorbar(x, c, yerr=[np.abs(c - lo), np.abs(hi - c)], fmt="o-", capsize=2)
        ax2.axhline(1.18, color="C3", ls=":", lw=1, label="paper: c = 1.18")
        ax2.set_ylabel("c")
        ax2.legend(frameon=False, fontsize="small")
    else:
        ax2.plot(x, _column(rows, "mean_G"), "o-", color="C2")
        ax2.set_ylabel("shear modulus G (mean over tissues)")
    ax2.set_xlabel(name)
    return fig

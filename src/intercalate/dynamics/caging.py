"""Caging from the T1 record: neighbour persistence of cells, and its trap-model predictions.

A cell is *caged* while it keeps its neighbours. Every T1 changes the neighbours of four
cells (the lost pair and the gained pair). The stationary **persistence**

    C(t) = fraction of (cell, time origin) with no T1 involving the cell in (t0, t0 + t]

is the dynamics' counterpart of the trap model's stationary correlation (the probability that
the walker has not left its trap since a time origin), and the **caging time** is
``C(tau) = 1/e`` for both.

Two trap-model predictions from a barrier sample ``du_e`` (edges of the same tissue) at
temperature ``T``, with Arrhenius rates ``omega0 exp(-du/T)`` (``eps = T``):

* *edge traps* (the paper's model): one trap per edge, depth ``du_e``;
  :class:`intercalate.analysis.trap.TrapModel` with :class:`EmpiricalBarriers`;
* *cell traps*: a cell escapes when any of its edges flips, at ``R_c = omega0 sum_{e in c}
  exp(-du_e/T)``; ``C(t) = sum_c exp(-R_c t)/R_c / sum_c 1/R_c``.

Examples
--------
>>> import numpy as np
>>> table = np.array([[0, 1.0, 0, 1, 2, 3], [0, 3.0, 0, 2, 1, 3]])
>>> c = persistence(table, 4, 0.0, 4.0, np.array([0.0, 1.0]))
>>> [round(float(v), 6) for v in c]
[1.0, 0.333333]
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy import optimize

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "committed",
    "persistence",
    "persistence_time",
    "cell_trap_correlation",
    "cell_trap_caging_time",
]


def committed(t1_table: ArrayLike, min_dwell: float) -> np.ndarray:
    """The T1 table without recrossings: a T1 undone within ``min_dwell`` is dropped with
    its reversal (both rows), so a flicker of the four-fold point counts as no T1."""
    tab = np.asarray(t1_table, dtype=float).reshape(-1, 6)
    keep = np.ones(len(tab), dtype=bool)
    last: dict = {}
    for k, row in enumerate(tab):
        lost, gained = (int(row[2]), int(row[3])), (int(row[4]), int(row[5]))
        prev = last.get(lost)
        if prev is not None and keep[prev]:
            pl = (int(tab[prev, 2]), int(tab[prev, 3]))
            if pl == gained and row[1] - tab[prev, 1] <= min_dwell:
                keep[prev] = keep[k] = False
                last.pop(lost, None)
                continue
        last[gained] = k
    return tab[keep]


def persistence(
    t1_table: ArrayLike, n_cells: int, t_start: float, t_end: float, lags: ArrayLike
) -> np.ndarray:
    """Stationary neighbour persistence ``C(t)`` at each lag (exact over time origins).

    Parameters
    ----------
    t1_table : ndarray (m, 6)
        step, t, lost_i, lost_j, gained_k, gained_l (:meth:`Dynamics.t1_array`).
    n_cells : int
    t_start, t_end : float
        The observation window (origins in ``[t_start, t_end - t]``).
    lags : ndarray
        Lags ``t`` (< ``t_end - t_start``).
    """
    tab = np.asarray(t1_table, dtype=float).reshape(-1, 6)
    span = t_end - t_start
    lags = np.asarray(lags, dtype=float)
    if np.any(lags >= span) or np.any(lags < 0):
        raise ValueError("lags must lie in [0, t_end - t_start)")
    times: list[list[float]] = [[] for _ in range(n_cells)]
    for row in tab:
        if t_start < row[1] <= t_end:
            for c in {int(v) for v in row[2:6] if v >= 0}:
                times[c].append(row[1])
    gaps = []
    for ts in times:
        b = np.concatenate([[t_start], np.sort(ts), [t_end]])
        gaps.append(np.diff(b))
    g = np.concatenate(gaps)
    return np.array([np.sum(np.maximum(g - t, 0.0)) / (n_cells * (span - t)) for t in lags])


def persistence_time(
    lags: ArrayLike, c: ArrayLike, level: float = float(np.exp(-1.0))
) -> tuple[float, bool]:
    """First lag where ``C`` falls to ``level`` (linear interpolation); ``(tau, reached)``."""
    lags = np.asarray(lags, dtype=float)
    c = np.asarray(c, dtype=float)
    below = np.flatnonzero(c <= level)
    if len(below) == 0:
        return float(lags[-1]), False
    i = int(below[0])
    if i == 0:
        return float(lags[0]), True
    w = (c[i - 1] - level) / (c[i - 1] - c[i])
    return float(lags[i - 1] + w * (lags[i] - lags[i - 1])), True


def _cell_rates(edge_barriers, edge_cells, n_cells: int, T: float, omega0: float):
    du = np.asarray(edge_barriers, dtype=float)
    ec = np.asarray(edge_cells, dtype=np.int64).reshape(-1, 2)
    w = np.exp(-(du - du.min()) / T)
    r = np.zeros(n_cells)
    np.add.at(r, ec[:, 0], w)
    np.add.at(r, ec[:, 1], w)
    return omega0 * np.exp(-du.min() / T) * r


def cell_trap_correlation(
    t: ArrayLike,
    edge_barriers: ArrayLike,
    edge_cells: ArrayLike,
    n_cells: int,
    T: float,
    omega0: float,
) -> np.ndarray:
    """``C(t)`` of the cell-trap model (see the module docstring)."""
    r = _cell_rates(edge_barriers, edge_cells, n_cells, T, omega0)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    return np.array([np.sum(np.exp(-r * x) / r) / np.sum(1.0 / r) for x in t])


def cell_trap_caging_time(
    edge_barriers: ArrayLike, edge_cells: ArrayLike, n_cells: int, T: float, omega0: float
) -> float:
    """Caging time ``C(tau) = 1/e`` of the cell-trap model."""
    r = _cell_rates(edge_barriers, edge_cells, n_cells, T, omega0)
    inv = 1.0 / r

    def f(x):
        return np.sum(np.exp(-r * x) * inv) / np.sum(inv) - np.exp(-1.0)

    hi = 1.0 / r.max()
    while f(hi) > 0:
        hi *= 2.0
    return float(optimize.brentq(f, 0.0, hi, xtol=1e-12 * hi, rtol=1e-12))

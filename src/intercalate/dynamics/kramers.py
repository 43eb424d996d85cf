"""Kramers check: spontaneous T1 rates of each edge against the edge's own barrier.

Protocol. From one relaxed tissue ``A`` (a local minimum), many independent Brownian runs
are started; each runs until its first T1 (the edge whose two cells lose contact is the edge
that escaped) or until ``t_max`` (censored). The escapes through the different edges are
competing exponential processes, so the maximum-likelihood rate of edge ``e`` is

    r_e = n_e / sum_i t_i,

``n_e`` the escapes through ``e`` and ``t_i`` the time each run spent in ``A`` (escape or
censoring time), with the exact Poisson interval for ``n_e``. Kramers (overdamped) predicts
``r_e = omega_e exp(-du_e / T)`` for ``du_e >> T`` with a prefactor ``omega_e`` set by the
curvatures at ``A`` and at the saddle. Across edges at one ``T``, ``log r_e`` against
``du_e / T`` should have slope ``-1``; for one edge across temperatures, the Arrhenius slope
of ``log r_e`` against ``1/T`` is its barrier.

A T1 is counted at the flip (the four-fold vertex opening into the new pair), not at a
commitment point past the saddle, so fast recrossings of the T1 point are counted as
escapes: this raises the measured prefactor, not the slope.

Examples
--------
>>> import numpy as np
>>> fit = arrhenius_across_edges(np.array([0.1, 0.2, 0.3]),
...     np.exp(-np.array([0.1, 0.2, 0.3]) / 0.05) * 2.0, np.array([400, 60, 9]), 0.05)
>>> round(fit["slope"], 6), round(fit["prefactor"], 6)
(-1.0, 2.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy import stats

from ..energy import VertexModel
from ..tissue import Tissue
from .integrator import Dynamics

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["escape_runs", "edge_rates", "arrhenius_across_edges", "arrhenius_per_edge"]


def escape_runs(
    model: VertexModel,
    tissue: Tissue,
    T: float,
    *,
    n_runs: int,
    t_max: float,
    dt: float = 0.01,
    seed: int = 0,
    chunk: int = 2000,
) -> dict:
    """Independent runs from ``tissue`` to their first T1 (or ``t_max``).

    Returns
    -------
    dict
        ``lost`` (n_runs, 2) cell pair that lost its edge (``-1`` if censored), ``gained``
        (n_runs, 2), ``time`` (n_runs,) escape or censoring time, ``escaped`` (n_runs,) bool,
        ``T``, ``dt``.
    """
    if n_runs < 1 or not t_max > 0:
        raise ValueError("n_runs must be >= 1 and t_max > 0")
    lost = -np.ones((n_runs, 2), dtype=np.int64)
    gained = -np.ones((n_runs, 2), dtype=np.int64)
    time = np.zeros(n_runs)
    escaped = np.zeros(n_runs, dtype=bool)
    max_steps = int(round(t_max / dt))
    for i in range(n_runs):
        sim = Dynamics(model, tissue, T=T, dt=dt, seed=seed * 1_000_003 + i, sample_every=10**9)
        while sim.step < max_steps and not sim.t1_events:
            sim.run(min(chunk, max_steps - sim.step), stop_on_t1=True)
        if sim.t1_events:
            ev = sim.t1_events[0]
            lost[i], gained[i], time[i], escaped[i] = ev.lost, ev.gained, ev.t, True
        else:
            time[i] = sim.t
    return {"lost": lost, "gained": gained, "time": time, "escaped": escaped, "T": T, "dt": dt}


def edge_rates(runs: dict, edge_pairs: Sequence[Sequence[int]]) -> dict:
    """Per-edge escape rates with exact 95% Poisson intervals.

    Parameters
    ----------
    runs : dict
        From :func:`escape_runs`.
    edge_pairs : sequence of (int, int)
        The cell pair of each edge of ``A`` (sorted pairs).

    Returns
    -------
    dict
        ``counts`` (E,), ``exposure`` (total time in A), ``rate`` (E,), ``lo``, ``hi`` (E,),
        ``unassigned`` (escapes whose lost pair is no edge of A, e.g. rosettes).
    """
    index = {tuple(sorted(map(int, p))): k for k, p in enumerate(edge_pairs)}
    counts = np.zeros(len(index), dtype=np.int64)
    unassigned = 0
    for (i, j), esc in zip(runs["lost"], runs["escaped"], strict=True):
        if not esc:
            continue
        k = index.get((min(i, j), max(i, j)))
        if k is None:
            unassigned += 1
        else:
            counts[k] += 1
    exposure = float(np.sum(runs["time"]))
    lo = np.where(counts > 0, 0.5 * stats.chi2.ppf(0.025, 2 * np.maximum(counts, 1)), 0.0)
    hi = 0.5 * stats.chi2.ppf(0.975, 2 * (counts + 1))
    return {
        "counts": counts,
        "exposure": exposure,
        "rate": counts / exposure,
        "lo": lo / exposure,
        "hi": hi / exposure,
        "unassigned": unassigned,
    }


def arrhenius_across_edges(
    du: ArrayLike, rate: ArrayLike, counts: ArrayLike, T: float, *, min_count: int = 3
) -> dict:
    """Fit ``log r_e = log omega - s * du_e / T`` across edges (Poisson-weighted).

    Weights ``n_e`` (the inverse variance of ``log r_e`` is ``n_e``); edges with fewer than
    ``min_count`` escapes are left out. Returns the slope ``-s`` (Kramers: -1), the common
    prefactor ``omega``, their 95% intervals, and the edges used.
    """
    du, rate, counts = (np.asarray(a, dtype=float) for a in (du, rate, counts))
    use = counts >= min_count
    n = int(use.sum())
    if n < 3:
        raise ValueError(f"only {n} edges with >= {min_count} escapes: too few for a fit")
    xv = du[use] / T
    y = np.log(rate[use])
    w = counts[use]
    X = np.column_stack([np.ones(n), xv])
    W = np.diag(w)
    cov = np.linalg.inv(X.T @ W @ X)
    beta = cov @ X.T @ W @ y
    resid = y - X @ beta
    chi2_red = float(resid @ W @ resid / (n - 2)) if n > 2 else float("nan")
    # scale the covariance by the reduced chi^2 when the scatter exceeds counting noise
    cov = cov * max(1.0, chi2_red)
    tq = stats.t.ppf(0.975, n - 2)
    se = np.sqrt(np.diag(cov))
    return {
        "slope": float(beta[1]),
        "slope_interval": (float(beta[1] - tq * se[1]), float(beta[1] + tq * se[1])),
        "prefactor": float(np.exp(beta[0])),
        "prefactor_interval": (
            float(np.exp(beta[0] - tq * se[0])),
            float(np.exp(beta[0] + tq * se[0])),
        ),
        "chi2_reduced": chi2_red,
        "edges": np.flatnonzero(use),
    }


def arrhenius_per_edge(
    temperatures: ArrayLike, rates: ArrayLike, counts: ArrayLike, *, min_count: int = 3
) -> dict:
    """For each edge, the Arrhenius barrier and prefactor from its rates at several T.

    Parameters
    ----------
    temperatures : (m,)
    rates, counts : (m, E)

    Returns
    -------
    dict
        ``barrier`` (E,), ``barrier_se`` (E,), ``prefactor`` (E,), ``n_temperatures`` (E,)
        (NaN where fewer than two temperatures have ``min_count`` escapes).
    """
    T = np.asarray(temperatures, dtype=float)
    R = np.asarray(rates, dtype=float)
    N = np.asarray(counts, dtype=float)
    E = R.shape[1]
    out = {k: np.full(E, np.nan) for k in ("barrier", "barrier_se", "prefactor")}
    out["n_temperatures"] = np.zeros(E, dtype=np.int64)
    for e in range(E):
        use = N[:, e] >= min_count
        out["n_temperatures"][e] = int(use.sum())
        if use.sum() < 2:
            continue
        X = np.column_stack([np.ones(use.sum()), -1.0 / T[use]])
        W = np.diag(N[use, e])
        cov = np.linalg.inv(X.T @ W @ X)
        beta = cov @ X.T @ W @ np.log(R[use, e])
        out["barrier"][e] = beta[1]
        out["barrier_se"][e] = np.sqrt(cov[1, 1])
        out["prefactor"][e] = np.exp(beta[0])
    return out

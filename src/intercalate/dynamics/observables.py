"""Observables of a dynamics run: MSD, alpha2, F_s(q, t), tau_alpha, T1 rate, shape index.

All take the samples of a run (:meth:`Dynamics.take_samples` or
:func:`intercalate.dynamics.store.load_samples`): cell centres ``(n, F, 2)`` unwrapped across
the box and recorded at equal time intervals. Averages run over cells and over all time
origins. With ``remove_drift=True`` (default) the mean displacement of all cells at each lag
is subtracted first (the whole tissue's centre of mass diffuses under vertex noise).

Examples
--------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> walk = np.cumsum(rng.normal(0, 0.1, (2000, 50, 2)), axis=0)
>>> lags = np.array([1, 10, 100])
>>> m = msd(walk, lags, remove_drift=False)
>>> bool(np.allclose(m / lags, 2 * 0.1**2, rtol=0.1))
True
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.special import j0

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "log_lags",
    "displacements",
    "msd",
    "alpha2",
    "self_intermediate",
    "Relaxation",
    "tau_alpha",
    "t1_rate",
    "mean_shape_index",
]


def log_lags(n_samples: int, per_decade: int = 8) -> np.ndarray:
    """Distinct, roughly log-spaced lags from 1 to ``n_samples - 1`` (in samples)."""
    if n_samples < 2:
        raise ValueError(f"need at least 2 samples for a lag, got {n_samples}")
    top = np.log10(n_samples - 1)
    lags = np.unique(np.round(np.logspace(0, top, max(2, int(per_decade * top) + 1))))
    return lags.astype(np.int64)


def _check(centres) -> np.ndarray:
    c = np.asarray(centres, dtype=float)
    if c.ndim != 3 or c.shape[2] != 2:
        raise ValueError(f"centres must have shape (n_samples, n_cells, 2), got {c.shape}")
    return c


def displacements(centres: ArrayLike, lag: int, *, remove_drift: bool = True) -> np.ndarray:
    """All displacements over ``lag`` samples, shape (n - lag, F, 2)."""
    c = _check(centres)
    if not 0 < lag < len(c):
        raise ValueError(f"lag must be in 1..{len(c) - 1}, got {lag}")
    d = c[lag:] - c[:-lag]
    if remove_drift:
        d = d - d.mean(axis=1, keepdims=True)
    return d


def msd(centres: ArrayLike, lags: Iterable[int], *, remove_drift: bool = True) -> np.ndarray:
    """Mean squared displacement at each lag (length**2), shape (len(lags),)."""
    return np.array(
        [
            np.mean(np.sum(displacements(centres, int(k), remove_drift=remove_drift) ** 2, -1))
            for k in lags
        ]
    )


def alpha2(centres: ArrayLike, lags: Iterable[int], *, remove_drift: bool = True) -> np.ndarray:
    """Non-Gaussian parameter in 2-D, ``<dr^4> / (2 <dr^2>^2) - 1``, at each lag."""
    out = []
    for k in lags:
        r2 = np.sum(displacements(centres, int(k), remove_drift=remove_drift) ** 2, -1)
        out.append(np.mean(r2**2) / (2.0 * np.mean(r2) ** 2) - 1.0)
    return np.array(out)


def self_intermediate(
    centres: ArrayLike, q: float, lags: Iterable[int], *, remove_drift: bool = True
) -> np.ndarray:
    """Self-intermediate scattering function ``F_s(q, t)``, averaged over directions of q.

    In 2-D the angular average of ``exp(i q . dr)`` is ``J_0(q |dr|)``.
    """
    if not (np.isfinite(q) and q > 0):
        raise ValueError(f"q must be positive, got {q}")
    out = []
    for k in lags:
        d = displacements(centres, int(k), remove_drift=remove_drift)
        out.append(np.mean(j0(q * np.hypot(d[..., 0], d[..., 1]))))
    return np.array(out)


@dataclass(frozen=True)
class Relaxation:
    """``tau``: first time ``F_s`` falls to ``level``; ``reached`` says whether it did.

    If not reached, ``tau`` is the last time measured (a lower bound), never a guess.
    """

    tau: float
    reached: bool
    level: float


def tau_alpha(t: ArrayLike, fs: ArrayLike, level: float = float(np.exp(-1.0))) -> Relaxation:
    """Relaxation time: where ``F_s(t)`` first crosses ``level`` (log-linear in t).

    Parameters
    ----------
    t : ndarray (n,)
        Increasing lag times (> 0).
    fs : ndarray (n,)
    level : float, default 1/e
    """
    t = np.asarray(t, dtype=float)
    fs = np.asarray(fs, dtype=float)
    if t.shape != fs.shape or t.ndim != 1 or len(t) == 0:
        raise ValueError("t and fs must be 1-D arrays of the same length")
    below = np.flatnonzero(fs <= level)
    if len(below) == 0:
        return Relaxation(float(t[-1]), False, level)
    i = int(below[0])
    if i == 0:
        return Relaxation(float(t[0]), True, level)
    f1, f2 = fs[i - 1], fs[i]
    w = (f1 - level) / (f1 - f2) if f1 != f2 else 1.0
    lt = np.log(t[i - 1]) + w * (np.log(t[i]) - np.log(t[i - 1]))
    return Relaxation(float(np.exp(lt)), True, level)


def t1_rate(t1_table: ArrayLike, duration: float, n_cells: int) -> dict:
    """T1 events per unit time, in total and per cell, with a Poisson 95% interval.

    Parameters
    ----------
    t1_table : ndarray (m, 6)
        :meth:`Dynamics.t1_array`.
    duration : float
        Time the events were collected over.
    n_cells : int
    """
    if not duration > 0:
        raise ValueError(f"duration must be positive, got {duration}")
    from scipy.stats import chi2

    m = len(np.asarray(t1_table))
    lo = 0.5 * chi2.ppf(0.025, 2 * m) if m > 0 else 0.0
    hi = 0.5 * chi2.ppf(0.975, 2 * (m + 1))
    return {
        "events": m,
        "rate": m / duration,
        "rate_per_cell": m / duration / n_cells,
        "rate_interval": (lo / duration, hi / duration),
    }


def mean_shape_index(shape: ArrayLike) -> float:
    """Mean cell shape index ``p / sqrt(a)`` over samples and cells."""
    s = np.asarray(shape, dtype=float)
    if s.size == 0:
        raise ValueError("no shape samples")
    return float(s.mean())

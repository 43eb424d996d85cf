"""Statistics of T1 energy barriers: distribution, exponential tail, bootstrap, model comparison.

Everything here works on plain numpy arrays, so a survey's SQLite table, a CSV file or a
dict of columns can feed it (:func:`as_columns`, :func:`survey_arrays`); pandas is not used.

The paper's law and what is estimated
-------------------------------------
The paper (Bi, Lopez, Schwarz & Manning 2014) reports ``rho(du) ~ exp(-c du/<du>)`` with
``c = 1.18``, where ``<du>`` is the mean of *all* barriers. Written with the decay scale
``eps0`` of the tail, ``rho(du) ~ exp(-du/eps0)`` and ``c = <du>/eps0``. For a pure
exponential over the whole range the maximum-likelihood ``eps0`` *is* the sample mean, so
``c = 1`` identically; ``c != 1`` says that the body of the distribution is not the
continuation of its tail (``c > 1``: fewer small barriers than an exponential has, e.g. a
shifted exponential, for which ``c = 1 + u0/eps0``; ``c < 1``: an excess of small barriers,
e.g. a fraction ``p`` of zero barriers, for which ``c = 1 - p``). ``c`` is therefore estimated
as the ratio of two estimates:

* ``<du>``: the mean of all valid barriers of the sample (zeros included, see below);
* ``eps0``: the maximum-likelihood decay scale of the barriers above a threshold ``u_min``.
  Above the threshold the model is the shifted exponential
  ``rho(du | du > u_min) = exp(-(du - u_min)/eps0)/eps0`` whose MLE is
  ``eps0 = mean(du - u_min)`` over ``du > u_min`` (unbiased, variance ``eps0**2/n_tail``).
  When ``u_min`` is an order statistic ``x_(k)`` of the sample, the excesses of the points
  above it are exactly i.i.d. exponential for exponential data (memorylessness), so the
  estimator has no threshold bias.

The threshold
-------------
``u_min`` is either given, or chosen (default) by the method of Clauset, Shalizi & Newman
(SIAM Rev. 51, 661, 2009): among candidate thresholds at the quantiles
:data:`DEFAULT_QUANTILES` (10 % ... 80 %) of the *positive* barriers, take the one that
minimises the Kolmogorov-Smirnov distance between the tail and its fitted exponential,
keeping at least ``min_tail`` barriers in the tail. Candidates start at 10 %, not at the
smallest barrier: with the threshold at the minimum, ``c`` is pinned near 1 by construction and
its bootstrap interval collapses to a width ``~1/n`` (the bootstrap of a sample minimum is
degenerate). The bootstrap re-selects the threshold in each replicate, so the interval carries
the uncertainty of the choice; :func:`threshold_scan` shows how ``c`` depends on ``u_min``
(the stability plot, :func:`intercalate.render.figures.barriers.plot_threshold_scan`).

Zero and negative barriers
--------------------------
A barrier is ``max(U along the path) - U(start)`` and cannot be negative; a path with no
barrier gives ``0`` up to the minimiser's tolerance (~1e-8). :func:`prepare_barriers` maps
every value in ``[-zero_tol, zero_tol]`` to exactly ``0`` and keeps it: such an edge is a real
measurement (it rearranges for free) and enters ``<du>`` and the histograms. A zero can never
be in the tail (``u_min >= 0`` and the tail is ``du > u_min``), and threshold quantiles are
taken over the positive barriers. Values below ``-zero_tol`` are an upstream error: they are
dropped, counted and warned about. Non-finite values (failed paths) are dropped and counted.

Goodness of fit and the power law with a cutoff
-----------------------------------------------
:func:`tail_goodness_of_fit` gives the KS and Anderson-Darling statistics of the tail with
p-values from a semi-parametric bootstrap (synthetic samples from the fitted model above
``u_min`` and the empirical body below, refitted by the same rule, threshold included), which
makes them valid for estimated parameters. :func:`compare_tail_models` fits, on the same tail,
the power law with an exponential cutoff ``du**(-alpha) exp(-du/s)`` (sheared foams). It
contains the exponential (``alpha = 0``), so the comparison is a likelihood-ratio test with
one degree of freedom (Wilks; ``alpha = 0`` is an interior point); AIC values are reported too,
and a pure power law is compared with the exponential by Vuong's test (non-nested).
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import integrate, optimize, special, stats

__all__ = [
    "DEFAULT_QUANTILES",
    "MIN_TAIL",
    "ZERO_TOL",
    "BarrierAnalysis",
    "BarrierReport",
    "BarrierSample",
    "ExponentialTailFit",
    "GoodnessOfFit",
    "Histogram",
    "PowerLawCutoffFit",
    "PowerLawFit",
    "TailBootstrap",
    "TailModelComparison",
    "ThresholdScan",
    "analyze_barriers",
    "as_columns",
    "barrier_density",
    "bootstrap_tail",
    "clean_barriers",
    "compare_tail_models",
    "fit_exponential_tail",
    "fit_power_law_cutoff",
    "log_upper_gamma",
    "prepare_barriers",
    "survey_arrays",
    "tail_goodness_of_fit",
    "threshold_scan",
]

#: Barriers with ``|du| <= ZERO_TOL`` are "no barrier" and set to exactly 0 (the minimiser's
#: energy tolerance is ~1e-8).
ZERO_TOL = 1e-8

#: Candidate thresholds of the automatic choice: quantiles of the positive barriers.
DEFAULT_QUANTILES = tuple(round(q, 2) for q in np.arange(0.10, 0.801, 0.05))

#: Least number of barriers above an automatically chosen threshold.
MIN_TAIL = 50


def as_generator(seed) -> np.random.Generator:
    """``seed`` if it is a numpy Generator, else ``np.random.default_rng(seed)``."""
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


# --------------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------------

_MISSING = {"", "nan", "none", "null", "na"}
_BOOL = {"true": True, "false": False, "yes": True, "no": False}


def _column(values) -> np.ndarray:
    """One column as a numpy array; text that reads as numbers or booleans is converted."""
    a = np.asarray(values)
    if a.dtype.kind not in "USO":
        return a
    flat = a.ravel()
    text = ("" if v is None else str(v).strip().lower() for v in flat)
    try:  # numbers; stops at the first value that is not one (cheap for long JSON text)
        nums = [math.nan if t in _MISSING else float(t) for t in text]
        return np.array(nums, dtype=float).reshape(a.shape)
    except ValueError:
        pass
    words = [("" if v is None else str(v).strip().lower()) for v in flat[:1]]
    if words and words[0] in _BOOL:
        words = [("" if v is None else str(v).strip().lower()) for v in flat]
        if all(w in _BOOL for w in words):
            return np.array([_BOOL[w] for w in words], dtype=bool).reshape(a.shape)
    return a.astype(str)


def as_columns(table, names: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """Columns of a table as a dict of numpy arrays.

    Parameters
    ----------
    table : mapping, structured array, or sequence of rows
        A mapping of column name to values (a dict, the survey's ``Table``); a numpy
        structured or record array; or a sequence of rows that each have ``keys()``
        (dicts, ``csv.DictReader`` rows, ``sqlite3.Row``). Text that reads as numbers becomes
        ``float`` (empty, ``nan``, ``none``, ``null`` become NaN), text that reads as
        ``true``/``false``/``yes``/``no`` (any case) becomes ``bool``.
    names : sequence of str, optional
        Only these columns (those the table has); default all.

    Returns
    -------
    dict of str to ndarray

    Examples
    --------
    >>> import csv, io
    >>> rows = csv.DictReader(io.StringIO("barrier,Q_S,status\\n0.5,1,ok\\n,2,failed\\n"))
    >>> cols = as_columns(list(rows))
    >>> cols["barrier"], cols["status"]
    (array([0.5, nan]), array(['ok', 'failed'], dtype='<U6'))
    """
    if isinstance(table, np.ndarray) and table.dtype.names:
        keys, get = list(table.dtype.names), table.__getitem__
    elif isinstance(table, Mapping):
        keys, get = [str(k) for k in table], lambda k: table[k]
    else:
        rows = list(table)
        if not rows:
            return {}
        if not hasattr(rows[0], "keys"):
            raise TypeError(
                "a table is a mapping of columns, a structured array, or rows with keys()"
            )
        keys, get = list(rows[0].keys()), lambda k: [row[k] for row in rows]
    if names is not None:
        keys = [k for k in keys if k in set(names)]
    return {k: _column(get(k)) for k in keys}


def _path_flags(cols: dict, flagged: str, extra: str) -> np.ndarray | None:
    """Per row, whether another edge collapsed along the path: the ``flagged`` column, or the
    ``flagged`` / ``n_collapsed`` entries of the JSON ``extra`` column; None if neither says."""
    if flagged in cols and cols[flagged].dtype.kind in "biuf":  # bool, or SQLite's 0/1
        return np.nan_to_num(cols[flagged].astype(float)) != 0
    if extra not in cols or cols[extra].dtype.kind not in "US":
        return None
    out, known = [], False
    for text in cols[extra]:
        try:
            d = json.loads(text) if text else {}
        except ValueError:
            d = {}
        d = d if isinstance(d, dict) else {}
        known |= "flagged" in d or "n_collapsed" in d
        out.append(bool(d.get("flagged", False)) or int(d.get("n_collapsed", 0) or 0) > 0)
    return np.array(out, dtype=bool) if known else None


def survey_arrays(
    table,
    *,
    du: str = "barrier",
    q_s: str = "Q_S",
    end_sides: tuple[str, str] = ("Z_S1", "Z_S2"),
    length: str = "L",
    status: str = "status",
    flagged: str = "flagged",
    extra: str = "extra",
    clean_status: str = "ok",
    failed_status: str = "failed",
) -> dict[str, np.ndarray]:
    """The arrays the statistics need, from a survey table (any form :func:`as_columns` reads).

    Returns a dict of arrays, one entry per row:

    ``du``
        the barrier;
    ``q_s``
        the ``q_s`` column when the table has one, else ``(6 - Z_S1) + (6 - Z_S2)`` from the
        ``end_sides`` columns (a negative or missing side number gives NaN);
    ``L``
        the initial edge length (when the table has it);
    ``valid``
        a finite barrier and a status other than ``failed_status``;
    ``flagged``
        another edge collapsed along the path (a passive T1): the boolean ``flagged`` column,
        or the ``flagged`` / ``n_collapsed`` entries of the JSON ``extra`` column, as the
        survey's barrier task writes them; absent when the table says neither;
    ``clean``
        valid and not flagged (a clean single-T1 path); when the table has no path flags,
        valid with status ``clean_status``.

    Column names are keywords, defaulting to those of :class:`intercalate.survey.store.Table`.
    """
    cols = as_columns(table, names=[du, q_s, *end_sides, length, status, flagged, extra])
    if du not in cols:
        raise KeyError(f"no barrier column {du!r} in the table (columns found: {sorted(cols)})")
    out = {"du": np.asarray(cols[du], dtype=float)}
    if q_s in cols:
        out["q_s"] = np.asarray(cols[q_s], dtype=float)
    elif all(name in cols for name in end_sides):
        z1, z2 = (np.asarray(cols[name], dtype=float) for name in end_sides)
        q = (6.0 - z1) + (6.0 - z2)
        out["q_s"] = np.where((z1 >= 0) & (z2 >= 0), q, np.nan)  # the store's -1 is missing
    if length in cols:
        out["L"] = np.asarray(cols[length], dtype=float)
    valid = np.isfinite(out["du"])
    st = np.asarray(cols[status]).astype(str) if status in cols else None
    if st is not None:
        valid &= st != failed_status
    out["valid"] = valid
    flags = _path_flags(cols, flagged, extra)
    if flags is not None:
        out["flagged"] = flags
        out["clean"] = valid & ~flags
    else:
        out["clean"] = valid & (st == clean_status) if st is not None else valid.copy()
    return out


# --------------------------------------------------------------------------------------------
# the sample
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BarrierSample:
    """Valid barriers of a sample, with counts of what was set aside.

    ``values`` holds the finite, non-negative barriers, with those in
    ``[-zero_tol, zero_tol]`` set to exactly 0 (they stay in the sample).
    """

    values: np.ndarray
    n_input: int
    n_nonfinite: int
    n_negative: int
    n_zero: int
    zero_tol: float

    @property
    def n(self) -> int:
        """Number of valid barriers (zeros included)."""
        return int(self.values.size)

    @property
    def positive(self) -> np.ndarray:
        """The barriers above zero, in their order."""
        return self.values[self.values > 0]

    @property
    def mean(self) -> float:
        """``<du>``, the mean of all valid barriers, zeros included."""
        return float(self.values.mean()) if self.n else math.nan


def prepare_barriers(du, *, mask=None, zero_tol: float = ZERO_TOL) -> BarrierSample:
    """Clean an array of barriers (see the module docstring for the rules).

    Parameters
    ----------
    du : array_like or BarrierSample
        Barriers; a :class:`BarrierSample` is returned as it is (``mask`` must then be None).
    mask : array_like of bool, optional
        Rows to use (e.g. the clean paths), applied before anything else.
    zero_tol : float
        Barriers with ``|du| <= zero_tol`` become 0.

    Examples
    --------
    >>> s = prepare_barriers([0.3, 2e-9, -1e-10, float("nan"), 1.2])
    >>> s.values, s.n_zero, s.n_nonfinite
    (array([0.3, 0. , 0. , 1.2]), 2, 1)
    """
    if isinstance(du, BarrierSample):
        if mask is not None:
            raise ValueError("mask applies to raw barriers, not to a BarrierSample")
        return du
    a = np.asarray(du, dtype=float).ravel()
    if mask is not None:
        m = np.asarray(mask, dtype=bool).ravel()
        if m.shape != a.shape:
            raise ValueError(f"mask has {m.size} entries for {a.size} barriers")
        a = a[m]
    v, keep = clean_barriers(a, zero_tol=zero_tol, stacklevel=3)
    v = v[keep]
    return BarrierSample(
        values=v,
        n_input=int(a.size),
        n_nonfinite=int((~np.isfinite(a)).sum()),
        n_negative=int(np.sum(a < -zero_tol)),
        n_zero=int(np.sum(v == 0)),
        zero_tol=float(zero_tol),
    )


def clean_barriers(du, *, zero_tol: float = ZERO_TOL, stacklevel: int = 2):
    """Barriers with ``|du| <= zero_tol`` set to 0, and the mask of the usable ones.

    Returns ``(values, keep)``, both of the shape of ``du``: ``keep`` is False for non-finite
    values and for values below ``-zero_tol`` (which are warned about). The rows of other
    columns (``Q_S``, ``L``) can be selected with the same ``keep``.
    """
    a = np.asarray(du, dtype=float)
    finite = np.isfinite(a)
    negative = finite & (a < -zero_tol)
    n_negative = int(negative.sum())
    if n_negative:
        warnings.warn(
            f"{n_negative} barriers below -{zero_tol:g} (min {a[negative].min():.3g}) were "
            "dropped: a barrier cannot be negative, check the paths that gave them",
            RuntimeWarning,
            stacklevel=stacklevel,
        )
    v = np.where(finite & (np.abs(a) <= zero_tol), 0.0, a)
    return v, finite & ~negative


# --------------------------------------------------------------------------------------------
# histogram
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Histogram:
    """A density histogram normalised to the whole sample.

    ``density[i] = counts[i] / (n * width[i])`` with ``n`` every valid barrier (zeros and
    values outside the bins included), so it is directly comparable with
    :meth:`ExponentialTailFit.pdf`. ``error`` is the Poisson error ``sqrt(counts)/(n*width)``.
    Values are in units of ``scale`` (``du/scale``).
    """

    edges: np.ndarray
    counts: np.ndarray
    density: np.ndarray
    error: np.ndarray
    n: int
    scale: float
    log: bool = False

    @property
    def centers(self) -> np.ndarray:
        """Bin centres (geometric for logarithmic bins)."""
        e = self.edges
        return np.sqrt(e[:-1] * e[1:]) if self.log else 0.5 * (e[:-1] + e[1:])

    @property
    def widths(self) -> np.ndarray:
        return np.diff(self.edges)


def barrier_density(
    du,
    *,
    bins: int | Sequence[float] = 30,
    scale: str | float | None = "mean",
    log_bins: bool = False,
    bin_range: tuple[float, float] | None = None,
    mask=None,
    zero_tol: float = ZERO_TOL,
) -> Histogram:
    """Density of barriers, for a semi-log (default) or log-log plot.

    Parameters
    ----------
    du : array_like or BarrierSample
    bins : int or sequence
        Number of bins, or their edges (in scaled units).
    scale : "mean", float or None
        Divide barriers by ``<du>`` (the paper's ``du/<du>``, default), by a number, or not.
    log_bins : bool
        Geometric bins over the positive barriers (for comparison with power laws; zeros are
        then outside every bin but still count in the normalisation).
    bin_range : (lo, hi), optional
        Bin range in scaled units; default from 0 (or the smallest positive value) to the
        largest value.
    """
    s = prepare_barriers(du, mask=mask, zero_tol=zero_tol)
    if s.n == 0:
        raise ValueError("no valid barriers")
    sc = s.mean if scale == "mean" else (1.0 if scale is None else float(scale))
    if not sc > 0:
        raise ValueError(f"scale must be positive, got {sc}")
    x = s.values / sc
    if np.ndim(bins) == 0:
        pos = x[x > 0]
        if log_bins:
            if pos.size == 0:
                raise ValueError("no positive barriers for logarithmic bins")
            lo, hi = bin_range if bin_range is not None else (pos.min(), pos.max())
            edges = np.geomspace(lo, hi * (1 + 1e-12), int(bins) + 1)
        else:
            lo, hi = bin_range if bin_range is not None else (0.0, x.max())
            edges = np.linspace(lo, hi if hi > lo else lo + 1.0, int(bins) + 1)
    else:
        edges = np.asarray(bins, dtype=float)
    counts, _ = np.histogram(x, bins=edges)
    w = np.diff(edges)
    return Histogram(
        edges=edges,
        counts=counts,
        density=counts / (s.n * w),
        error=np.sqrt(counts) / (s.n * w),
        n=s.n,
        scale=float(sc),
        log=bool(log_bins),
    )


# --------------------------------------------------------------------------------------------
# exponential tail
# --------------------------------------------------------------------------------------------


def _ks_exponential(z: np.ndarray) -> float:
    """KS distance of sorted ``z`` (tail excess / eps0) from the standard exponential."""
    n = z.size
    f = -np.expm1(-z)
    i = np.arange(1, n + 1)
    return float(max(np.max(i / n - f), np.max(f - (i - 1) / n)))


def _ad_exponential(z: np.ndarray) -> float:
    """Anderson-Darling statistic of sorted ``z > 0`` against the standard exponential."""
    n = z.size
    log_f = np.log(-np.expm1(-z))
    log_sf = -z
    i = np.arange(1, n + 1)
    return float(-n - np.mean((2 * i - 1) * (log_f + log_sf[::-1])))


@dataclass(frozen=True)
class _TailRule:
    """How the threshold is set: fixed ``u_min``, or KS-minimising over quantiles."""

    u_min: float | None
    quantiles: tuple[float, ...]
    min_tail: int

    @classmethod
    def make(cls, u_min, quantiles, min_tail) -> _TailRule:
        if u_min is not None:
            u_min = float(u_min)
            if not u_min >= 0:
                raise ValueError(f"u_min must be >= 0, got {u_min}")
        qs = tuple(float(q) for q in np.atleast_1d(quantiles))
        if not qs or any(not 0 <= q < 1 for q in qs):
            raise ValueError(f"quantiles must lie in [0, 1), got {quantiles}")
        return cls(u_min, qs, int(min_tail))

    @property
    def auto(self) -> bool:
        return self.u_min is None

    @staticmethod
    def candidate(xs: np.ndarray, q: float) -> float:
        """Threshold at quantile ``q`` of sorted positive ``xs``: ``x_(k)``, ``k = floor(q n)``
        (0 for ``k = 0``, i.e. the tail is every positive barrier)."""
        k = int(math.floor(q * xs.size))
        return float(xs[k - 1]) if k >= 1 else 0.0

    def apply(self, xs: np.ndarray, *, warn: bool = True):
        """Fit on sorted positive barriers ``xs``: ``(u_min, q, eps0, ks, tail_excess)``."""
        if not self.auto:
            y = xs[np.searchsorted(xs, self.u_min, side="right") :] - self.u_min
            if y.size < 2:
                raise ValueError(f"fewer than 2 barriers above u_min = {self.u_min:g}")
            eps0 = float(y.mean())
            return self.u_min, None, eps0, _ks_exponential(y / eps0), y
        best = None
        fallback = None
        for q in self.quantiles:
            u = self.candidate(xs, q)
            y = xs[np.searchsorted(xs, u, side="right") :] - u
            if y.size < 2:
                continue
            eps0 = float(y.mean())
            d = _ks_exponential(y / eps0)
            cand = (u, q, eps0, d, y)
            if fallback is None or y.size > fallback[4].size:
                fallback = cand
            if y.size >= self.min_tail and (best is None or d < best[3]):
                best = cand
        if best is None:
            if fallback is None:
                raise ValueError(f"too few positive barriers ({xs.size}) for a tail fit")
            if warn:
                warnings.warn(
                    f"no candidate threshold leaves {self.min_tail} barriers in the tail "
                    f"({xs.size} positive barriers); using the lowest candidate, "
                    f"{fallback[4].size} in the tail",
                    RuntimeWarning,
                    stacklevel=3,
                )
            best = fallback
        return best


@dataclass(frozen=True)
class ExponentialTailFit:
    """Maximum-likelihood exponential tail ``exp(-(du - u_min)/eps0)/eps0`` above ``u_min``.

    Attributes
    ----------
    c : float
        ``<du>/eps0``, the paper's constant in ``exp(-c du/<du>)``.
    eps0 : float
        Decay scale of the tail (MLE ``mean(du - u_min)`` over ``du > u_min``).
    mean : float
        ``<du>``, mean of all valid barriers (zeros included).
    u_min : float
        Threshold; the tail is ``du > u_min``.
    quantile : float or None
        Quantile of the positive barriers at which the threshold was chosen (None if given).
    n, n_zero, n_positive, n_tail : int
        Valid barriers, zero barriers, positive barriers, barriers in the tail.
    ks : float
        KS distance between the tail and the fitted exponential.
    loglik : float
        Log-likelihood of the tail under the fit.
    """

    c: float
    eps0: float
    mean: float
    u_min: float
    quantile: float | None
    n: int
    n_zero: int
    n_positive: int
    n_tail: int
    ks: float
    loglik: float

    @property
    def tail_fraction(self) -> float:
        return self.n_tail / self.n

    @property
    def eps0_se(self) -> float:
        """Asymptotic standard error of ``eps0`` (``eps0/sqrt(n_tail)``)."""
        return self.eps0 / math.sqrt(self.n_tail)

    def pdf(self, du) -> np.ndarray:
        """Fitted density in ``du``, normalised to the whole sample (NaN below ``u_min``)."""
        du = np.asarray(du, dtype=float)
        p = self.tail_fraction / self.eps0 * np.exp(-(du - self.u_min) / self.eps0)
        return np.where(du >= self.u_min, p, np.nan)

    def pdf_scaled(self, x) -> np.ndarray:
        """Fitted density of ``x = du/<du>``: ``f c exp(-c (x - u_min/<du>))``, slope ``-c``
        on semi-log axes (``f`` the tail fraction)."""
        x = np.asarray(x, dtype=float)
        return self.mean * self.pdf(x * self.mean)

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _fit_from_sample(s: BarrierSample, rule: _TailRule, *, warn: bool = True):
    xs = np.sort(s.positive)
    if xs.size < 2:
        raise ValueError(f"too few positive barriers ({xs.size}) for a tail fit")
    u, q, eps0, d, y = rule.apply(xs, warn=warn)
    fit = ExponentialTailFit(
        c=s.mean / eps0,
        eps0=eps0,
        mean=s.mean,
        u_min=u,
        quantile=q,
        n=s.n,
        n_zero=s.n_zero,
        n_positive=int(xs.size),
        n_tail=int(y.size),
        ks=d,
        loglik=float(-y.size * (math.log(eps0) + 1.0)),
    )
    return fit, y


def fit_exponential_tail(
    du,
    u_min: float | None = None,
    *,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask=None,
    zero_tol: float = ZERO_TOL,
) -> ExponentialTailFit:
    """Fit the exponential tail and ``c = <du>/eps0``.

    Parameters
    ----------
    du : array_like or BarrierSample
        Barriers (cleaned by :func:`prepare_barriers`).
    u_min : float, optional
        Threshold; the tail is ``du > u_min``. Default: chosen among ``quantiles`` of the
        positive barriers by the least KS distance, with at least ``min_tail`` in the tail.
        Pass one quantile, e.g. ``quantiles=(0.5,)``, for a threshold at the median.
    mask : array_like of bool, optional
        Rows to use.

    Examples
    --------
    A shifted exponential ``u0 + Exp(eps0)`` has ``c = 1 + u0/eps0``:

    >>> rng = np.random.default_rng(1)
    >>> fit = fit_exponential_tail(0.18 + rng.exponential(1.0, 20000))
    >>> round(fit.c, 1), round(fit.eps0, 1)
    (1.2, 1.0)
    """
    s = prepare_barriers(du, mask=mask, zero_tol=zero_tol)
    return _fit_from_sample(s, _TailRule.make(u_min, quantiles, min_tail))[0]


@dataclass(frozen=True)
class ThresholdScan:
    """``c`` and ``eps0`` against the threshold (the stability plot).

    ``c_se`` is the delta-method standard error of ``<du>/eps0`` at a fixed threshold,
    with the covariance of ``<du>`` and ``eps0`` (the tail is part of the sample).
    """

    quantile: np.ndarray
    u_min: np.ndarray
    n_tail: np.ndarray
    eps0: np.ndarray
    c: np.ndarray
    c_se: np.ndarray
    ks: np.ndarray
    mean: float
    chosen: ExponentialTailFit | None = None


def threshold_scan(
    du,
    quantiles: Sequence[float] = tuple(np.round(np.arange(0.0, 0.901, 0.05), 2)),
    *,
    min_tail: int = MIN_TAIL,
    mask=None,
    zero_tol: float = ZERO_TOL,
) -> ThresholdScan:
    """Tail fits at thresholds on the quantiles of the positive barriers.

    Quantile 0 puts the threshold at 0 (the tail is every positive barrier). ``chosen`` is the
    automatic choice of :func:`fit_exponential_tail` with the default candidates.
    """
    s = prepare_barriers(du, mask=mask, zero_tol=zero_tol)
    xs = np.sort(s.positive)
    var_all = float(s.values.var(ddof=1)) if s.n > 1 else math.nan
    rows = []
    for q in quantiles:
        u = _TailRule.candidate(xs, float(q))
        y = xs[np.searchsorted(xs, u, side="right") :] - u
        if y.size < 2:
            continue
        e = float(y.mean())
        c = s.mean / e
        var_y = float(y.var(ddof=1))
        # delta method for m/e: Var m = var_all/n, Var e = var_y/n_t, Cov(m, e) = var_y/n
        rel = var_all / (s.n * s.mean**2) + var_y / (y.size * e**2) - 2 * var_y / (s.n * s.mean * e)
        rows.append((q, u, y.size, e, c, c * math.sqrt(max(rel, 0.0)), _ks_exponential(y / e)))
    if not rows:
        raise ValueError("too few positive barriers for a threshold scan")
    cols = [np.array(col) for col in zip(*rows, strict=True)]
    try:
        chosen = _fit_from_sample(s, _TailRule.make(None, DEFAULT_QUANTILES, min_tail))[0]
    except ValueError:
        chosen = None
    return ThresholdScan(*cols, mean=s.mean, chosen=chosen)


# --------------------------------------------------------------------------------------------
# bootstrap and goodness of fit
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TailBootstrap:
    """Percentile bootstrap of ``c``, ``eps0`` and ``<du>`` (barriers resampled, threshold
    re-chosen in each replicate when it is automatic)."""

    fit: ExponentialTailFit
    level: float
    c_ci: tuple[float, float]
    eps0_ci: tuple[float, float]
    mean_ci: tuple[float, float]
    c_samples: np.ndarray = field(repr=False)
    eps0_samples: np.ndarray = field(repr=False)
    mean_samples: np.ndarray = field(repr=False)
    u_min_samples: np.ndarray = field(repr=False)

    @property
    def n_boot(self) -> int:
        return int(self.c_samples.size)

    @property
    def c_se(self) -> float:
        return float(self.c_samples.std(ddof=1))

    @property
    def eps0_se(self) -> float:
        return float(self.eps0_samples.std(ddof=1))

    def contains(self, c: float) -> bool:
        """Whether ``c`` lies in the interval."""
        return self.c_ci[0] <= c <= self.c_ci[1]


def _percentile_ci(a: np.ndarray, level: float) -> tuple[float, float]:
    lo, hi = np.quantile(a, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def bootstrap_tail(
    du,
    u_min: float | None = None,
    *,
    n_boot: int = 2000,
    level: float = 0.95,
    seed=None,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask=None,
    zero_tol: float = ZERO_TOL,
) -> TailBootstrap:
    """Bootstrap confidence intervals for ``c``, ``eps0 = <du>/c`` and ``<du>``.

    Each replicate resamples all valid barriers (zeros included) with replacement and
    recomputes ``<du>`` and the tail fit by the same rule, so the interval of ``c`` carries
    the correlation of ``<du>`` and ``eps0`` and, for the automatic threshold, the uncertainty
    of its choice. Intervals are percentile intervals at ``level``.

    Examples
    --------
    >>> rng = np.random.default_rng(3)
    >>> b = bootstrap_tail(rng.exponential(1.0, 2000), n_boot=200, seed=4)
    >>> b.contains(1.0)
    True
    """
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    s = prepare_barriers(du, mask=mask, zero_tol=zero_tol)
    rule = _TailRule.make(u_min, quantiles, min_tail)
    fit = _fit_from_sample(s, rule)[0]
    rng = as_generator(seed)
    v = np.sort(s.values)  # sorted once: a sorted index draw then gives a sorted resample
    out = np.empty((int(n_boot), 4))
    for b in range(int(n_boot)):
        r = v[np.sort(rng.integers(0, s.n, s.n))]
        xs = r[r > 0]
        if xs.size < 2:
            out[b] = np.nan
            continue
        u, _, eps0, _, _ = rule.apply(xs, warn=False)
        m = float(r.mean())
        out[b] = (m / eps0, eps0, m, u)
    ok = np.all(np.isfinite(out), axis=1)
    out = out[ok]
    if out.shape[0] < 2:
        raise ValueError("too few usable bootstrap replicates")
    return TailBootstrap(
        fit=fit,
        level=level,
        c_ci=_percentile_ci(out[:, 0], level),
        eps0_ci=_percentile_ci(out[:, 1], level),
        mean_ci=_percentile_ci(out[:, 2], level),
        c_samples=out[:, 0],
        eps0_samples=out[:, 1],
        mean_samples=out[:, 2],
        u_min_samples=out[:, 3],
    )


def _null_samples(s: BarrierSample, fit: ExponentialTailFit, n_sim: int, rng):
    """Synthetic samples under the fitted tail (sorted positive values), Clauset et al.:
    each point is ``u_min + Exp(eps0)`` with probability ``n_tail/n``, else a draw from the
    observed barriers at or below ``u_min``."""
    body = s.values[s.values <= fit.u_min]
    for _ in range(n_sim):
        n_t = int(rng.binomial(s.n, fit.n_tail / s.n)) if body.size else s.n
        synth = fit.u_min + rng.exponential(fit.eps0, n_t)
        if body.size:
            synth = np.concatenate([synth, rng.choice(body, s.n - n_t)])
        yield np.sort(synth[synth > 0])


@dataclass(frozen=True)
class GoodnessOfFit:
    """KS and Anderson-Darling statistics of the tail, with bootstrap p-values.

    A small p-value (e.g. < 0.05 or 0.1, as Clauset et al. use) rejects the exponential tail.
    """

    fit: ExponentialTailFit
    ks: float
    ks_pvalue: float
    ad: float
    ad_pvalue: float
    n_sim: int


def tail_goodness_of_fit(
    du,
    u_min: float | None = None,
    *,
    n_sim: int = 1000,
    seed=None,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask=None,
    zero_tol: float = ZERO_TOL,
) -> GoodnessOfFit:
    """Goodness of fit of the exponential tail, valid for estimated parameters.

    The p-values come from the semi-parametric bootstrap of Clauset, Shalizi & Newman: each
    synthetic sample has the size of the data; each of its points is, with probability
    ``n_tail/n``, ``u_min + Exp(eps0)`` from the fit, and otherwise a draw from the observed
    barriers at or below ``u_min`` (zeros included). Each synthetic sample is refitted by the
    same rule (threshold re-chosen when automatic) and its KS and AD statistics computed;
    ``p = (1 + #{stat_sim >= stat_obs}) / (1 + n_sim)``.
    """
    s = prepare_barriers(du, mask=mask, zero_tol=zero_tol)
    rule = _TailRule.make(u_min, quantiles, min_tail)
    fit, y = _fit_from_sample(s, rule)
    ks_obs = fit.ks
    ad_obs = _ad_exponential(y / fit.eps0)
    rng = as_generator(seed)
    ks_sim = np.full(int(n_sim), np.nan)
    ad_sim = np.full(int(n_sim), np.nan)
    for i, xs in enumerate(_null_samples(s, fit, int(n_sim), rng)):
        try:
            _, _, eps0, d, ys = rule.apply(xs, warn=False)
        except ValueError:
            continue
        ks_sim[i] = d
        ad_sim[i] = _ad_exponential(ys / eps0)
    ok = np.isfinite(ks_sim)
    n_ok = int(ok.sum())
    return GoodnessOfFit(
        fit=fit,
        ks=ks_obs,
        ks_pvalue=(1 + int(np.sum(ks_sim[ok] >= ks_obs))) / (1 + n_ok),
        ad=ad_obs,
        ad_pvalue=(1 + int(np.sum(ad_sim[ok] >= ad_obs))) / (1 + n_ok),
        n_sim=n_ok,
    )


# --------------------------------------------------------------------------------------------
# power law with an exponential cutoff
# --------------------------------------------------------------------------------------------


def log_upper_gamma(a: float, z: float) -> float:
    """``log Gamma(a, z)``, the upper incomplete gamma function, for any real ``a`` and ``z > 0``.

    For ``a > 0`` it uses ``scipy.special.gammaincc`` while that does not underflow; otherwise
    (``a <= 0``, or ``z`` far in the tail) the integral ``Gamma(a, z) = z**a exp(-z)
    int_0^inf exp(a s - z (e**s - 1)) ds`` (from ``x = z e**s``), whose integrand is at most 1
    and decreasing, by adaptive quadrature. Accurate to ~1e-13 relative over
    ``-40 <= a <= 15``, ``1e-14 <= z <= 1e9``.

    Examples
    --------
    >>> round(math.exp(log_upper_gamma(0.0, 1.0)), 10)   # E1(1)
    0.2193839344
    """
    a = float(a)
    z = float(z)
    if not z > 0:
        raise ValueError(f"z must be positive, got {z}")
    if a > 0:
        q = special.gammaincc(a, z)
        if q > 1e-280:
            return float(math.log(q) + special.gammaln(a))
    # the integrand is below exp(-60) past s_max (for a > 0 we get here only with z >> a)
    s_max = math.log1p(60.0 / z) if a <= 0 else 60.0 / (z - a)
    val, _ = integrate.quad(
        lambda s: math.exp(a * s - z * math.expm1(s)),
        0.0,
        s_max,
        points=[s_max * 1e-3, s_max * 1e-2, s_max * 0.1],
        limit=200,
        epsabs=0.0,
        epsrel=1e-12,
    )
    return float(a * math.log(z) - z + math.log(val))


def _plc_log_z1(alpha: float, mu: float, u_positive: bool) -> float:
    """Log-normaliser of ``t**-alpha exp(-mu t)`` on ``t > 1`` (``u_positive``) or ``t > 0``."""
    if u_positive:
        if mu == 0.0:
            return -math.log(alpha - 1.0) if alpha > 1 else math.inf
        return (alpha - 1.0) * math.log(mu) + log_upper_gamma(1.0 - alpha, mu)
    if alpha >= 1 or mu <= 0:
        return math.inf
    return float(special.gammaln(1.0 - alpha) + (alpha - 1.0) * math.log(mu))


@dataclass(frozen=True)
class PowerLawCutoffFit:
    """MLE of ``rho(du) ~ du**(-alpha) exp(-du/s)`` on the tail ``du > u_min``.

    ``s = inf`` (``pure_power_law``) when the best fit is the pure power law at the boundary.
    ``alpha = 0`` is the exponential with ``eps0 = s``.
    """

    alpha: float
    s: float
    u_min: float
    n_tail: int
    loglik: float
    log_norm: float
    pure_power_law: bool

    def logpdf(self, du) -> np.ndarray:
        """Log density of the tail model (normalised on ``du > u_min``)."""
        du = np.asarray(du, dtype=float)
        lam = 0.0 if math.isinf(self.s) else 1.0 / self.s
        return -self.alpha * np.log(du) - lam * du - self.log_norm


@dataclass(frozen=True)
class PowerLawFit:
    """MLE of the pure power law ``(alpha - 1)/u_min (du/u_min)**(-alpha)`` on ``du > u_min``."""

    alpha: float
    u_min: float
    n_tail: int
    loglik: float

    def logpdf(self, du) -> np.ndarray:
        du = np.asarray(du, dtype=float)
        return np.log((self.alpha - 1) / self.u_min) - self.alpha * np.log(du / self.u_min)


def _fit_power_law(x: np.ndarray, u: float) -> PowerLawFit | None:
    if not u > 0:
        return None
    lt = np.log(x / u)
    alpha = 1.0 + x.size / float(lt.sum())
    ll = x.size * math.log((alpha - 1.0) / u) - alpha * float(lt.sum())
    return PowerLawFit(alpha=alpha, u_min=u, n_tail=int(x.size), loglik=ll)


def _fit_plc_tail(x: np.ndarray, u: float) -> PowerLawCutoffFit:
    """MLE of the power law with cutoff on tail values ``x > u`` (u >= 0).

    Works in ``t = x/sigma`` (``sigma = u``, or the tail mean when ``u = 0``) and
    ``mu = sigma/s``; the negative log-likelihood is
    ``alpha sum(log t) + mu sum(t) + n log Z1(alpha, mu) + n log sigma``.
    """
    n = x.size
    u_pos = u > 0
    sigma = u if u_pos else float(x.mean())
    t = x / sigma
    slt, st = float(np.log(t).sum()), float(t.sum())

    def nll(theta):
        alpha, log_mu = theta
        if abs(alpha) > 100 or abs(log_mu) > 60:
            return math.inf
        lz = _plc_log_z1(alpha, math.exp(log_mu), u_pos)
        return alpha * slt + math.exp(log_mu) * st + n * lz if math.isfinite(lz) else math.inf

    eps0 = float(np.mean(x - u))
    starts = [(0.0, math.log(sigma / eps0)), (-1.0, math.log(2 * sigma / eps0))]
    pl = _fit_power_law(x, u)
    if pl is not None:
        starts.append((pl.alpha, math.log(0.1 / float(t.max()))))
    best = None
    for x0 in starts:
        r = optimize.minimize(
            nll,
            x0,
            method="Nelder-Mead",
            options={"xatol": 1e-9, "fatol": 1e-11, "maxiter": 4000},
        )
        if best is None or r.fun < best.fun:
            best = r
    best = optimize.minimize(
        nll,
        best.x,
        method="Nelder-Mead",
        options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000},
    )
    alpha, log_mu = (float(v) for v in best.x)
    ll = -float(best.fun) - n * math.log(sigma)
    log_norm = _plc_log_z1(alpha, math.exp(log_mu), u_pos) + (1.0 - alpha) * math.log(sigma)
    fit = PowerLawCutoffFit(
        alpha=alpha,
        s=sigma / math.exp(log_mu),
        u_min=u,
        n_tail=n,
        loglik=ll,
        log_norm=log_norm,
        pure_power_law=False,
    )
    if pl is not None and pl.loglik > ll:
        fit = PowerLawCutoffFit(
            alpha=pl.alpha,
            s=math.inf,
            u_min=u,
            n_tail=n,
            loglik=pl.loglik,
            log_norm=(1.0 - pl.alpha) * math.log(u) - math.log(pl.alpha - 1.0),
            pure_power_law=True,
        )
    return fit


def fit_power_law_cutoff(
    du,
    u_min: float | None = None,
    *,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask=None,
    zero_tol: float = ZERO_TOL,
) -> PowerLawCutoffFit:
    """Fit ``du**(-alpha) exp(-du/s)`` above the threshold of the exponential-tail fit.

    The normalisation on ``du > u_min > 0`` is ``s**(1 - alpha) Gamma(1 - alpha, u_min/s)``
    (:func:`log_upper_gamma`, valid for every ``alpha``); for ``u_min = 0`` it is
    ``s**(1 - alpha) Gamma(1 - alpha)`` and needs ``alpha < 1``. The MLE is found by
    Nelder-Mead in ``(alpha, log(u_min/s))`` from the exponential and power-law starts, and
    the pure power law (``s = inf``) is taken when it is better.
    """
    s = prepare_barriers(du, mask=mask, zero_tol=zero_tol)
    fit, y = _fit_from_sample(s, _TailRule.make(u_min, quantiles, min_tail))
    return _fit_plc_tail(y + fit.u_min, fit.u_min)


@dataclass(frozen=True)
class TailModelComparison:
    """Exponential tail against a power law with cutoff (and a pure power law), same tail.

    ``lr = 2 (loglik_cutoff - loglik_exponential) >= 0`` with ``lr_pvalue`` from chi2(1): the
    exponential is the cutoff model at ``alpha = 0``. With a threshold fixed in advance, ``lr``
    follows chi2(1) under the exponential; with the automatic threshold, chosen where the
    exponential fits best, the chi2 p-value is conservative (too large), and
    ``lr_pvalue_sim`` (when ``n_sim > 0``) calibrates it on synthetic samples from the fitted
    exponential tail, threshold re-chosen in each. ``preferred`` is ``"power_law_cutoff"``
    when the p-value (the simulated one when there is one) is below ``significance``, else
    ``"exponential"``. ``vuong`` compares the exponential with the pure power law (positive
    favours the exponential; two-sided p-value); it is None when ``u_min = 0``. ``aic`` maps
    model name to ``2k - 2 loglik``.
    """

    exponential: ExponentialTailFit
    cutoff: PowerLawCutoffFit
    power_law: PowerLawFit | None
    lr: float
    lr_pvalue: float
    lr_pvalue_sim: float | None
    vuong: float | None
    vuong_pvalue: float | None
    aic: dict[str, float]
    significance: float
    preferred: str

    @property
    def pvalue(self) -> float:
        """The p-value the decision uses (simulated when available)."""
        return self.lr_pvalue if self.lr_pvalue_sim is None else self.lr_pvalue_sim


def _lr_exp_vs_cutoff(y: np.ndarray, u: float):
    """The cutoff fit on tail excesses ``y`` over ``u``, and its LR statistic against the
    exponential, ``(fit, 2 (loglik_cutoff - loglik_exponential))``."""
    eps0 = float(y.mean())
    ll_exp = -y.size * (math.log(eps0) + 1.0)
    plc = _fit_plc_tail(y + u, u)
    if plc.loglik < ll_exp:  # the optimiser can at best tie the nested exponential
        plc = PowerLawCutoffFit(
            alpha=0.0,
            s=eps0,
            u_min=u,
            n_tail=int(y.size),
            loglik=ll_exp,
            log_norm=math.log(eps0) - u / eps0,
            pure_power_law=False,
        )
    return plc, 2.0 * (plc.loglik - ll_exp)


def _vuong(l1: np.ndarray, l2: np.ndarray) -> tuple[float, float]:
    d = l1 - l2
    sd = float(d.std())
    if sd == 0:
        return 0.0, 1.0
    z = float(d.sum()) / (sd * math.sqrt(d.size))
    return z, float(special.erfc(abs(z) / math.sqrt(2)))


def compare_tail_models(
    du,
    u_min: float | None = None,
    *,
    significance: float = 0.05,
    n_sim: int = 0,
    seed=None,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask=None,
    zero_tol: float = ZERO_TOL,
) -> TailModelComparison:
    """Which fits the tail: the exponential or a power law with an exponential cutoff?

    Parameters
    ----------
    n_sim : int
        Synthetic samples for the calibrated p-value ``lr_pvalue_sim`` (0: none; each costs
        one cutoff fit, ~30 ms).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> compare_tail_models(rng.exponential(1.0, 3000)).preferred
    'exponential'
    >>> compare_tail_models(rng.pareto(1.5, 3000) + 1).preferred
    'power_law_cutoff'
    """
    s = prepare_barriers(du, mask=mask, zero_tol=zero_tol)
    rule = _TailRule.make(u_min, quantiles, min_tail)
    fit, y = _fit_from_sample(s, rule)
    x = y + fit.u_min
    plc, lr = _lr_exp_vs_cutoff(y, fit.u_min)
    lr_p = float(stats.chi2.sf(lr, 1))
    lr_p_sim = None
    if n_sim > 0:
        sims = []
        for xs in _null_samples(s, fit, int(n_sim), as_generator(seed)):
            try:
                u, _, _, _, ys = rule.apply(xs, warn=False)
            except ValueError:
                continue
            sims.append(_lr_exp_vs_cutoff(ys, u)[1])
        lr_p_sim = (1 + int(np.sum(np.array(sims) >= lr - 1e-9))) / (1 + len(sims))
    pl = _fit_power_law(x, fit.u_min)
    aic = {"exponential": 2 - 2 * fit.loglik, "power_law_cutoff": 4 - 2 * plc.loglik}
    vz = vp = None
    if pl is not None:
        aic["power_law"] = 2 - 2 * pl.loglik
        l_exp = -math.log(fit.eps0) - y / fit.eps0
        vz, vp = _vuong(l_exp, pl.logpdf(x))
    return TailModelComparison(
        exponential=fit,
        cutoff=plc,
        power_law=pl,
        lr=lr,
        lr_pvalue=lr_p,
        lr_pvalue_sim=lr_p_sim,
        vuong=vz,
        vuong_pvalue=vp,
        aic=aic,
        significance=significance,
        preferred="power_law_cutoff"
        if (lr_p if lr_p_sim is None else lr_p_sim) < significance
        else "exponential",
    )


# --------------------------------------------------------------------------------------------
# everything at once, both ways
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BarrierAnalysis:
    """Fit, bootstrap, goodness of fit and model comparison of one set of paths."""

    name: str
    sample: BarrierSample
    bootstrap: TailBootstrap
    gof: GoodnessOfFit
    comparison: TailModelComparison

    @property
    def fit(self) -> ExponentialTailFit:
        return self.bootstrap.fit

    def summary(self) -> str:
        f, b, g, m = self.fit, self.bootstrap, self.gof, self.comparison
        pct = round(100 * b.level)
        q = "given" if f.quantile is None else f"q = {f.quantile:.2f}"
        cut = m.cutoff
        s_txt = "inf" if math.isinf(cut.s) else f"{cut.s:.4g}"
        return "\n".join(
            [
                f"{self.name} (n = {f.n}, zero barriers {f.n_zero}): "
                f"<du> = {f.mean:.4g} [{b.mean_ci[0]:.4g}, {b.mean_ci[1]:.4g}]",
                f"  tail du > {f.u_min:.4g} ({q}, n_tail = {f.n_tail}): "
                f"eps0 = {f.eps0:.4g} [{b.eps0_ci[0]:.4g}, {b.eps0_ci[1]:.4g}]",
                f"  c = {f.c:.3f}, {pct}% interval [{b.c_ci[0]:.3f}, {b.c_ci[1]:.3f}] "
                f"({b.n_boot} bootstrap replicates)",
                f"  goodness of fit: KS = {g.ks:.4f} (p = {g.ks_pvalue:.3f}), "
                f"AD = {g.ad:.3f} (p = {g.ad_pvalue:.3f}), {g.n_sim} synthetic samples",
                f"  power law with cutoff: alpha = {cut.alpha:.3f}, s = {s_txt}; "
                f"LR = {m.lr:.2f} (chi2 p = {m.lr_pvalue:.3g}"
                + ("" if m.lr_pvalue_sim is None else f", simulated p = {m.lr_pvalue_sim:.3g}")
                + f") -> {m.preferred.replace('_', ' ')} preferred",
            ]
        )


@dataclass(frozen=True)
class BarrierReport:
    """Barrier statistics over all usable paths and over the clean single-T1 paths only."""

    n_paths: int
    n_flagged: int
    results: dict[str, BarrierAnalysis]

    @property
    def flagged_fraction(self) -> float:
        return self.n_flagged / self.n_paths if self.n_paths else math.nan

    def __getitem__(self, name: str) -> BarrierAnalysis:
        return self.results[name]

    def summary(self) -> str:
        a = self.results["all"].sample
        lines = [
            f"paths: {self.n_paths}; set aside: {a.n_nonfinite} non-finite, "
            f"{a.n_negative} negative; zero barriers (|du| <= {a.zero_tol:g}): {a.n_zero}",
        ]
        if "clean" in self.results:
            lines.append(
                f"paths with another edge collapsing along the path (passive T1): "
                f"{self.n_flagged} of {self.n_paths} ({100 * self.flagged_fraction:.1f}%)"
            )
        lines += [r.summary() for r in self.results.values()]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()


def analyze_barriers(
    du,
    *,
    clean=None,
    valid=None,
    u_min: float | None = None,
    n_boot: int = 2000,
    n_sim: int = 500,
    n_sim_lr: int = 200,
    level: float = 0.95,
    significance: float = 0.05,
    seed=None,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    zero_tol: float = ZERO_TOL,
) -> BarrierReport:
    """The whole barrier analysis, with passive T1s allowed (``"all"``) and on clean paths only.

    Parameters
    ----------
    du : array_like
        One barrier per path (NaN for a failed path).
    clean : array_like of bool, optional
        True for a clean single-T1 path (no other edge collapsed along it). When given, the
        report has a ``"clean"`` analysis too and counts the flagged paths.
    valid : array_like of bool, optional
        Paths to use at all (default: every path with a finite barrier).
    n_boot, n_sim, n_sim_lr : int
        Bootstrap replicates (:func:`bootstrap_tail`), synthetic samples for the goodness of
        fit (:func:`tail_goodness_of_fit`) and for the calibrated likelihood-ratio p-value
        (:func:`compare_tail_models`).
    seed : int or Generator, optional
        For the bootstrap and the simulations.

    Examples
    --------
    >>> rng = np.random.default_rng(5)
    >>> du = rng.exponential(1.0, 600)
    >>> clean = rng.random(600) > 0.3
    >>> rep = analyze_barriers(du, clean=clean, n_boot=100, n_sim=50, n_sim_lr=10, seed=1)
    >>> sorted(rep.results), rep.n_flagged > 0
    (['all', 'clean'], True)
    """
    du = np.asarray(du, dtype=float).ravel()
    use = np.ones(du.shape, bool) if valid is None else np.asarray(valid, bool).ravel()
    rng = as_generator(seed)
    kw = dict(quantiles=quantiles, min_tail=min_tail)
    sets = {"all": use}
    n_flagged = 0
    if clean is not None:
        clean = np.asarray(clean, bool).ravel()
        sets["clean"] = use & clean
        n_flagged = int(np.sum(use & ~clean & np.isfinite(du)))
    results = {}
    for name, m in sets.items():
        s = prepare_barriers(du, mask=m, zero_tol=zero_tol)
        results[name] = BarrierAnalysis(
            name=name,
            sample=s,
            bootstrap=bootstrap_tail(s, u_min, n_boot=n_boot, level=level, seed=rng, **kw),
            gof=tail_goodness_of_fit(s, u_min, n_sim=n_sim, seed=rng, **kw),
            comparison=compare_tail_models(
                s, u_min, significance=significance, n_sim=n_sim_lr, seed=rng, **kw
            ),
        )
    n_paths = int(np.sum(use & np.isfinite(du)))
    return BarrierReport(n_paths=n_paths, n_flagged=n_flagged, results=results)

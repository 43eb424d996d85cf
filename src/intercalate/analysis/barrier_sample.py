"""The barrier sample: survey tables as columns, clean barriers, and their histogram.

Everything works on plain numpy arrays (:func:`as_columns`, :func:`survey_arrays`); pandas is
not used. :func:`prepare_barriers` maps ``|du| <= zero_tol`` to exactly 0 and drops (counts,
warns about) negative and non-finite values; see :mod:`intercalate.analysis.barriers` for the
statistics built on it.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "DEFAULT_QUANTILES",
    "MIN_TAIL",
    "ZERO_TOL",
    "BarrierSample",
    "Histogram",
    "as_columns",
    "as_generator",
    "barrier_density",
    "clean_barriers",
    "prepare_barriers",
    "survey_arrays",
]

#: Barriers with ``|du| <= ZERO_TOL`` are "no barrier" and set to exactly 0 (the minimiser's
#: energy tolerance is ~1e-8).
ZERO_TOL = 1e-8

#: Candidate thresholds of the automatic choice: quantiles of the positive barriers.
DEFAULT_QUANTILES = tuple(round(q, 2) for q in np.arange(0.10, 0.801, 0.05))

#: Least number of barriers above an automatically chosen threshold.
MIN_TAIL = 50


def as_generator(seed: int | np.random.Generator | None) -> np.random.Generator:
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


def as_columns(
    table: Mapping[str, ArrayLike] | np.ndarray | Iterable[Any],
    names: Sequence[str] | None = None,
) -> dict[str, np.ndarray]:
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
    table: Mapping[str, ArrayLike] | np.ndarray | Iterable[Any],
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


def prepare_barriers(
    du: ArrayLike | BarrierSample, *, mask: ArrayLike | None = None, zero_tol: float = ZERO_TOL
) -> BarrierSample:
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


def clean_barriers(
    du: ArrayLike, *, zero_tol: float = ZERO_TOL, stacklevel: int = 2
) -> tuple[np.ndarray, np.ndarray]:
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
        """Bin widths, shape (bins,)."""
        return np.diff(self.edges)


def barrier_density(
    du: ArrayLike | BarrierSample,
    *,
    bins: int | Sequence[float] = 30,
    scale: str | float | None = "mean",
    log_bins: bool = False,
    bin_range: tuple[float, float] | None = None,
    mask: ArrayLike | None = None,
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

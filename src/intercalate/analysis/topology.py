"""Barriers against local topology and geometry: Q_S, Aboav-Weaire, edge lengths.

* ``Q_S = (6 - Z_S1) + (6 - Z_S2)``, the topological charge of the two cells at the ends of
  an edge, which gain contact in the T1 (:func:`q_s_from_sides`). :func:`qs_statistics`
  gives ``f(Q_S)`` (the fraction of edges with each ``Q_S``), the mean barrier per ``Q_S``
  with standard errors and bootstrap intervals, and the trend (Spearman's rank correlation
  over edges, and the slope of ``du`` on ``Q_S``); :func:`qs_barrier_histogram` gives the joint
  density ``p(Q_S, du)`` with its marginals ``f(Q_S)`` and ``P(du)``.
* Aboav-Weaire: ``m(n)``, the mean side number of the neighbours of ``n``-sided cells, and the
  fit of ``n m(n) = (6 - a) n + 6 a + mu2`` (:func:`aboav_weaire`), from an edge list of cell
  pairs (what a tissue offers) or neighbour lists.
* Edge lengths: the distribution of ``L`` with tests of a Gaussian
  (:func:`edge_length_statistics`), and ``du`` against ``L`` with a quadratic fit
  (:func:`barrier_vs_length`).

Inputs are plain arrays, one entry per edge (or per cell for side numbers); NaN marks a
missing value and such rows are left out. Barriers are cleaned as in
:mod:`intercalate.analysis.barriers` (``|du| <= zero_tol`` is 0; negative ones are dropped
with a warning).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import special, stats

from .barriers import ZERO_TOL, Histogram, as_generator, clean_barriers

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "AboavWeaire",
    "BarrierLengthFit",
    "LengthDistribution",
    "QSBarrierHistogram",
    "QSStatistics",
    "aboav_weaire",
    "barrier_vs_length",
    "edge_length_statistics",
    "merge_tissues",
    "q_s_from_sides",
    "qs_barrier_histogram",
    "qs_statistics",
]


def _select(du, *others, mask=None, zero_tol=ZERO_TOL):
    """Rows where ``du`` and every other column are usable; returns the selected arrays."""
    v, keep = clean_barriers(np.ravel(du), zero_tol=zero_tol, stacklevel=4)
    cols = [np.asarray(o, dtype=float).ravel() for o in others]
    for c in cols:
        if c.shape != v.shape:
            raise ValueError(f"columns differ in length: {c.size} and {v.size}")
        keep &= np.isfinite(c)
    if mask is not None:
        m = np.asarray(mask, dtype=bool).ravel()
        if m.shape != v.shape:
            raise ValueError(f"mask has {m.size} entries for {v.size} rows")
        keep &= m
    return (v[keep], *(c[keep] for c in cols))


def _integers(q: np.ndarray, name: str) -> np.ndarray:
    r = np.rint(q)
    if not np.allclose(q, r, rtol=0, atol=1e-9):
        raise ValueError(f"{name} must be integers")
    return r.astype(np.int64)


def _scale_of(du: np.ndarray, scale) -> float:
    sc = float(du.mean()) if scale == "mean" else (1.0 if scale is None else float(scale))
    if not sc > 0:
        raise ValueError(f"scale must be positive, got {sc}")
    return sc


def _ols(x: np.ndarray, y: np.ndarray, design: np.ndarray):
    """Least squares ``y ~ design @ beta``: ``(beta, cov, r2)`` (cov from the residuals)."""
    beta, *_ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ beta
    dof = y.size - design.shape[1]
    s2 = float(resid @ resid) / dof if dof > 0 else math.nan
    cov = s2 * np.linalg.pinv(design.T @ design)
    sst = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(resid @ resid) / sst if sst > 0 else math.nan
    return beta, cov, r2


# --------------------------------------------------------------------------------------------
# Q_S
# --------------------------------------------------------------------------------------------


def q_s_from_sides(z_s1: ArrayLike, z_s2: ArrayLike) -> np.ndarray:
    """``Q_S = (6 - Z_S1) + (6 - Z_S2)`` from the side numbers of the two end cells.

    >>> q_s_from_sides([5, 6, 7], [5, 6, 6])
    array([ 2,  0, -1])
    """
    return (6 - np.asarray(z_s1, dtype=np.int64)) + (6 - np.asarray(z_s2, dtype=np.int64))


@dataclass(frozen=True)
class QSStatistics:
    """Barriers grouped by ``Q_S``.

    Arrays are indexed like ``q`` (the distinct ``Q_S`` values, increasing). ``sem`` is
    ``std/sqrt(count)`` (NaN for a single edge); ``ci_low``/``ci_high`` are percentile
    bootstrap intervals of the mean at ``level``. ``spearman`` is Spearman's rank correlation
    of ``du`` with ``Q_S`` over all edges (negative: barriers fall with ``Q_S``), and
    ``slope`` the least-squares slope of ``du`` on ``Q_S`` over edges, with its standard error.
    Barriers are in units of ``scale``.
    """

    q: np.ndarray
    count: np.ndarray
    f: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    sem: np.ndarray
    median: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    level: float
    n: int
    scale: float
    spearman: float
    spearman_pvalue: float
    slope: float
    slope_se: float

    def decreasing(self, min_count: int = 10) -> bool:
        """Whether the mean barrier falls strictly with ``Q_S`` over the groups of at least
        ``min_count`` edges (False with fewer than two such groups)."""
        m = self.mean[self.count >= min_count]
        return bool(m.size >= 2 and np.all(np.diff(m) < 0))

    def table(self) -> str:
        """A plain-text table of ``Q_S``, count, ``f``, mean and its interval."""
        pct = round(100 * self.level)
        lines = [f"{'Q_S':>4} {'count':>6} {'f':>7} {'mean':>9} {'sem':>9}  {pct}% interval"]
        for i, q in enumerate(self.q):
            lines.append(
                f"{q:>4d} {self.count[i]:>6d} {self.f[i]:>7.4f} {self.mean[i]:>9.4g} "
                f"{self.sem[i]:>9.3g}  [{self.ci_low[i]:.4g}, {self.ci_high[i]:.4g}]"
            )
        lines.append(
            f"Spearman rho = {self.spearman:.3f} (p = {self.spearman_pvalue:.3g}); "
            f"slope = {self.slope:.4g} +- {self.slope_se:.2g} per unit Q_S"
        )
        return "\n".join(lines)


def qs_statistics(
    q_s: ArrayLike,
    du: ArrayLike,
    *,
    scale: str | float | None = None,
    n_boot: int = 1000,
    level: float = 0.95,
    seed: int | np.random.Generator | None = None,
    mask: ArrayLike | None = None,
    zero_tol: float = ZERO_TOL,
) -> QSStatistics:
    """``f(Q_S)`` and the mean barrier per ``Q_S`` with errors.

    Parameters
    ----------
    q_s : array_like of int
        ``Q_S`` per edge (float arrays with integral values, as in a survey table, are fine).
    du : array_like
        Barrier per edge.
    scale : None, "mean" or float
        Report barriers in units of ``<du>`` (``"mean"``) or of a number.
    n_boot : int
        Bootstrap replicates for the intervals of the means (0: intervals are NaN).

    Examples
    --------
    >>> st = qs_statistics([0, 0, 1, 1, 2, 2], [3.0, 5.0, 2.0, 2.0, 0.1, 0.3], n_boot=0)
    >>> st.q, st.mean, st.decreasing(min_count=2)
    (array([0, 1, 2]), array([4. , 2. , 0.2]), True)
    """
    du, q = _select(du, q_s, mask=mask, zero_tol=zero_tol)
    if du.size == 0:
        raise ValueError("no edges with both a barrier and Q_S")
    q = _integers(q, "Q_S")
    sc = _scale_of(du, scale)
    x = du / sc
    values, inverse, count = np.unique(q, return_inverse=True, return_counts=True)
    rng = as_generator(seed)
    k = values.size
    mean, std, sem, med = (np.full(k, np.nan) for _ in range(4))
    lo, hi = np.full(k, np.nan), np.full(k, np.nan)
    for i in range(k):
        g = x[inverse == i]
        mean[i], med[i] = g.mean(), np.median(g)
        if g.size > 1:
            std[i] = g.std(ddof=1)
            sem[i] = std[i] / math.sqrt(g.size)
            if n_boot > 0:
                means = g[rng.integers(0, g.size, (int(n_boot), g.size))].mean(axis=1)
                lo[i], hi[i] = np.quantile(means, [(1 - level) / 2, (1 + level) / 2])
    if k >= 2:
        rho, p = stats.spearmanr(q, x)
        beta, cov, _ = _ols(q, x, np.column_stack([q, np.ones_like(x)]))
        slope, slope_se = float(beta[0]), float(math.sqrt(cov[0, 0]))
    else:
        rho = p = slope = slope_se = math.nan
    return QSStatistics(
        q=values,
        count=count,
        f=count / x.size,
        mean=mean,
        std=std,
        sem=sem,
        median=med,
        ci_low=lo,
        ci_high=hi,
        level=level,
        n=int(x.size),
        scale=sc,
        spearman=float(rho),
        spearman_pvalue=float(p),
        slope=slope,
        slope_se=slope_se,
    )


@dataclass(frozen=True)
class QSBarrierHistogram:
    """Joint density ``p(Q_S, du)``: ``Q_S`` discrete, ``du`` (in units of ``scale``) binned.

    ``joint[i, j] = count / (n * width_j)`` for ``Q_S = q[i]`` and ``du`` in bin ``j``, so
    ``sum_i sum_j joint[i, j] * width_j`` is the fraction of edges inside the bins (1 by
    default). ``f`` is ``f(Q_S)``, ``marginal`` is ``P(du) = sum_i p(Q_S_i, du)``.
    """

    q: np.ndarray
    edges: np.ndarray
    counts: np.ndarray
    joint: np.ndarray
    f: np.ndarray
    marginal: np.ndarray
    n: int
    scale: float

    @property
    def centers(self) -> np.ndarray:
        """Bin centres of ``du`` (in units of ``scale``), shape (bins,)."""
        return 0.5 * (self.edges[:-1] + self.edges[1:])

    @property
    def conditional(self) -> np.ndarray:
        """``p(du | Q_S)``, each row a density in ``du``."""
        return self.joint / self.f[:, None]


def qs_barrier_histogram(
    q_s: ArrayLike,
    du: ArrayLike,
    *,
    bins: int | Sequence[float] = 25,
    scale: str | float | None = "mean",
    bin_range: tuple[float, float] | None = None,
    mask: ArrayLike | None = None,
    zero_tol: float = ZERO_TOL,
) -> QSBarrierHistogram:
    """The joint density ``p(Q_S, du)`` and its marginals (Fig. 2(c)).

    ``du`` is divided by ``<du>`` by default (``scale="mean"``); ``bins`` and ``bin_range``
    (default: 0 to the largest value) are in those units.
    """
    du, q = _select(du, q_s, mask=mask, zero_tol=zero_tol)
    if du.size == 0:
        raise ValueError("no edges with both a barrier and Q_S")
    q = _integers(q, "Q_S")
    sc = _scale_of(du, scale)
    x = du / sc
    if np.ndim(bins) == 0:
        lo, hi = bin_range if bin_range is not None else (0.0, float(x.max()))
        edges = np.linspace(lo, hi if hi > lo else lo + 1.0, int(bins) + 1)
    else:
        edges = np.asarray(bins, dtype=float)
    values, inverse = np.unique(q, return_inverse=True)
    counts = np.zeros((values.size, edges.size - 1), dtype=np.int64)
    for i in range(values.size):
        counts[i], _ = np.histogram(x[inverse == i], bins=edges)
    joint = counts / (x.size * np.diff(edges))
    return QSBarrierHistogram(
        q=values,
        edges=edges,
        counts=counts,
        joint=joint,
        f=np.bincount(inverse) / x.size,
        marginal=joint.sum(axis=0),
        n=int(x.size),
        scale=sc,
    )


# --------------------------------------------------------------------------------------------
# Aboav-Weaire
# --------------------------------------------------------------------------------------------


def merge_tissues(
    edge_lists: Sequence[ArrayLike], side_lists: Sequence[ArrayLike] | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """Put several tissues into one cell numbering for :func:`aboav_weaire`.

    Parameters
    ----------
    edge_lists : sequence of (E_k, 2) int arrays
        Cell pairs of each tissue, cells numbered from 0 in each.
    side_lists : sequence of int arrays, optional
        Side numbers of the cells of each tissue (they also fix the number of cells);
        without them each tissue's cells are ``0 .. max index``.

    Returns
    -------
    edges : (E, 2) int array
    sides : int array or None
    """
    out, sides, offset = [], [], 0
    for k, e in enumerate(edge_lists):
        e = np.asarray(e, dtype=np.int64).reshape(-1, 2)
        out.append(e + offset)
        if side_lists is not None:
            s = np.asarray(side_lists[k], dtype=np.int64).ravel()
            sides.append(s)
            offset += s.size
        else:
            offset += int(e.max()) + 1 if e.size else 0
    edges = np.concatenate(out) if out else np.zeros((0, 2), np.int64)
    return edges, (np.concatenate(sides) if side_lists is not None else None)


@dataclass(frozen=True)
class AboavWeaire:
    """Aboav-Weaire statistics of a packing.

    Attributes
    ----------
    n, count : int arrays
        Distinct side numbers and the number of cells with each.
    m, m_sem : arrays
        ``m(n)``: mean over ``n``-sided cells of the mean side number of their neighbours
        (each neighbour counted once per shared edge), and its standard error over cells.
    sides, m_cell : arrays
        Per cell: side number and mean side number of its neighbours (NaN for a cell with no
        edge in the list).
    mean_sides, mu2 : float
        ``<n>`` and ``mu2 = <(n - <n>)**2>`` over cells.
    a, a_se, mu2_fit, mu2_fit_se, r2 : float
        Free fit of ``n m(n) = (6 - a) n + 6 a + mu2`` (slope ``6 - a``, intercept
        ``6 a + mu2``) by least squares over cells (= class means weighted by ``count``).
    a_mu2_fixed, a_mu2_fixed_se : float
        One-parameter fit with ``mu2`` fixed at the measured value.
    weaire_sum : float
        ``sum_n count(n) n m(n) / N``; Weaire's identity makes it ``<n**2>`` when every
        edge of every cell is listed.

    The standard errors treat cells as independent, which neighbouring cells are not: for a
    real error bar, repeat over independent tissues.
    """

    n: np.ndarray
    count: np.ndarray
    m: np.ndarray
    m_sem: np.ndarray
    sides: np.ndarray
    m_cell: np.ndarray
    mean_sides: float
    mu2: float
    a: float
    a_se: float
    mu2_fit: float
    mu2_fit_se: float
    r2: float
    a_mu2_fixed: float
    a_mu2_fixed_se: float
    weaire_sum: float

    @property
    def nm(self) -> np.ndarray:
        """``n m(n)``."""
        return self.n * self.m

    def predict_nm(self, n: ArrayLike, *, mu2_fixed: bool = False) -> np.ndarray:
        """``n m(n)`` of the fit at side numbers ``n``."""
        n = np.asarray(n, dtype=float)
        if mu2_fixed:
            return (6 - self.a_mu2_fixed) * n + 6 * self.a_mu2_fixed + self.mu2
        return (6 - self.a) * n + 6 * self.a + self.mu2_fit


def aboav_weaire(
    edges: ArrayLike | None = None,
    sides: ArrayLike | None = None,
    *,
    neighbours: Sequence | None = None,
    n_cells: int | None = None,
) -> AboavWeaire:
    """``m(n)`` and the Aboav-Weaire fit.

    Parameters
    ----------
    edges : (E, 2) int array, optional
        One row per shared edge: the two cells that share it (the primary input; a cell
        that shares two edges with another appears in two rows, a cell that touches its own
        periodic image appears as ``(c, c)``). Combine tissues with :func:`merge_tissues`.
    sides : int array, optional
        Side number of each cell; default: the number of edges of each cell in ``edges``.
    neighbours : sequence of int arrays, optional
        Instead of ``edges``: ``neighbours[c]`` lists the neighbours of cell ``c``, once per
        shared edge.
    n_cells : int, optional
        Number of cells (default from ``sides`` or the largest index).

    Examples
    --------
    A periodic honeycomb of three cells, each sharing three edges with each other one:

    >>> aw = aboav_weaire([(0, 1), (1, 2), (2, 0)] * 3)
    >>> aw.n, aw.m
    (array([6]), array([6.]))
    """
    if (edges is None) == (neighbours is None):
        raise ValueError("give either edges or neighbours")
    if neighbours is not None:
        src = np.concatenate(
            [np.full(len(nb), c, np.int64) for c, nb in enumerate(neighbours)] or [[]]
        ).astype(np.int64)
        dst = np.concatenate([np.asarray(nb, np.int64) for nb in neighbours] or [[]]).astype(
            np.int64
        )
        if n_cells is None:
            n_cells = len(neighbours)
    else:
        e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        src = np.concatenate([e[:, 0], e[:, 1]])
        dst = np.concatenate([e[:, 1], e[:, 0]])
    if sides is not None:
        sides = np.asarray(sides, dtype=np.int64).ravel()
        n_cells = sides.size if n_cells is None else n_cells
    if n_cells is None:
        n_cells = int(max(src.max(initial=-1), dst.max(initial=-1))) + 1
    if src.size and (src.min() < 0 or max(src.max(), dst.max()) >= n_cells):
        raise ValueError(f"cell indices must lie in [0, {n_cells})")
    degree = np.bincount(src, minlength=n_cells)
    if sides is None:
        sides = degree
    elif sides.size != n_cells:
        raise ValueError(f"sides has {sides.size} entries for {n_cells} cells")
    total = np.bincount(src, weights=sides[dst], minlength=n_cells)
    with np.errstate(invalid="ignore", divide="ignore"):
        m_cell = np.where(degree > 0, total / degree, np.nan)
    ok = np.isfinite(m_cell)
    if not ok.any():
        raise ValueError("no cell has a neighbour")
    nc, mc = sides[ok], m_cell[ok]
    values, inverse, count = np.unique(nc, return_inverse=True, return_counts=True)
    m = np.bincount(inverse, weights=mc) / count
    m_sem = np.full(values.size, np.nan)
    for i in np.flatnonzero(count > 1):
        m_sem[i] = mc[inverse == i].std(ddof=1) / math.sqrt(count[i])
    mean_n = float(nc.mean())
    mu2 = float(np.mean((nc - mean_n) ** 2))
    x, y = nc.astype(float), nc * mc
    a = a_se = mu2_fit = mu2_fit_se = r2 = a1 = a1_se = math.nan
    if values.size >= 2:
        beta, cov, r2 = _ols(x, y, np.column_stack([x, np.ones_like(x)]))
        slope, icpt = beta
        a, a_se = 6.0 - slope, math.sqrt(cov[0, 0])
        # mu2 = intercept - 6 a = intercept + 6 slope - 36
        mu2_fit = icpt + 6.0 * slope - 36.0
        mu2_fit_se = math.sqrt(max(cov[1, 1] + 36.0 * cov[0, 0] + 12.0 * cov[0, 1], 0.0))
        # y - 6 n - mu2 = a (6 - n)
        d = 6.0 - x
        a1 = float(d @ (y - 6.0 * x - mu2) / (d @ d))
        res = y - 6.0 * x - mu2 - a1 * d
        a1_se = (
            math.sqrt(float(res @ res) / (x.size - 1) / float(d @ d)) if x.size > 1 else math.nan
        )
    return AboavWeaire(
        n=values,
        count=count,
        m=m,
        m_sem=m_sem,
        sides=sides,
        m_cell=m_cell,
        mean_sides=mean_n,
        mu2=mu2,
        a=float(a),
        a_se=float(a_se),
        mu2_fit=float(mu2_fit),
        mu2_fit_se=float(mu2_fit_se),
        r2=float(r2),
        a_mu2_fixed=float(a1),
        a_mu2_fixed_se=float(a1_se),
        weaire_sum=float(np.sum(count * values * m) / nc.size),
    )


# --------------------------------------------------------------------------------------------
# edge lengths
# --------------------------------------------------------------------------------------------


def _normal_ks_ad(x: np.ndarray):
    """KS and AD statistics of each row of ``x`` (shape (k, n)) against the normal with the
    row's own mean and (MLE) standard deviation."""
    n = x.shape[-1]
    z = np.sort((x - x.mean(axis=-1, keepdims=True)) / x.std(axis=-1, keepdims=True), axis=-1)
    f = special.ndtr(z)
    i = np.arange(1, n + 1)
    ks = np.maximum(np.max(i / n - f, axis=-1), np.max(f - (i - 1) / n, axis=-1))
    log_f, log_sf = special.log_ndtr(z), special.log_ndtr(-z)
    ad = -n - np.mean((2 * i - 1) * (log_f + log_sf[..., ::-1]), axis=-1)
    return ks, ad


@dataclass(frozen=True)
class LengthDistribution:
    """Distribution of edge lengths and tests of a Gaussian.

    ``ks`` and ``ad`` are the Kolmogorov-Smirnov and Anderson-Darling statistics against the
    normal with the sample's mean and standard deviation; their p-values come from ``n_sim``
    normal samples of the same size, standardised the same way (Lilliefors' approach), so
    they are valid for estimated parameters. ``shapiro`` is Shapiro-Wilk's W (for
    3 <= n <= 5000; otherwise NaN). A small p-value rejects the Gaussian. ``histogram`` is in
    units of ``L`` (``scale`` 1).
    """

    n: int
    mean: float
    std: float
    skewness: float
    excess_kurtosis: float
    ks: float
    ks_pvalue: float
    ad: float
    ad_pvalue: float
    shapiro: float
    shapiro_pvalue: float
    n_sim: int
    histogram: Histogram

    def pdf(self, L: ArrayLike) -> np.ndarray:
        """The fitted Gaussian density."""
        return stats.norm.pdf(np.asarray(L, dtype=float), self.mean, self.std)


def edge_length_statistics(
    L: ArrayLike,
    *,
    bins: int | Sequence[float] = 30,
    n_sim: int = 999,
    seed: int | np.random.Generator | None = None,
    mask: ArrayLike | None = None,
) -> LengthDistribution:
    """Mean, spread and shape of the edge lengths, and whether they are Gaussian.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> st = edge_length_statistics(rng.normal(0.6, 0.2, 500), n_sim=200, seed=1)
    >>> round(st.mean, 1), st.ad_pvalue > 0.05
    (0.6, True)
    """
    x = np.asarray(L, dtype=float).ravel()
    if mask is not None:
        x = x[np.asarray(mask, dtype=bool).ravel()]
    x = x[np.isfinite(x)]
    if x.size < 3:
        raise ValueError("need at least 3 edge lengths")
    ks, ad = (float(v[0]) for v in _normal_ks_ad(x[None, :]))
    rng = as_generator(seed)
    ks_sim, ad_sim = [], []
    chunk = max(1, int(2_000_000 // x.size))
    left = int(n_sim)
    while left > 0:
        k = min(chunk, left)
        a, b = _normal_ks_ad(rng.standard_normal((k, x.size)))
        ks_sim.append(a)
        ad_sim.append(b)
        left -= k
    ks_sim = np.concatenate(ks_sim) if ks_sim else np.zeros(0)
    ad_sim = np.concatenate(ad_sim) if ad_sim else np.zeros(0)
    if 3 <= x.size <= 5000:
        w, pw = stats.shapiro(x)
    else:
        w = pw = math.nan
    if np.ndim(bins) == 0:
        edges = np.linspace(x.min(), x.max() if x.max() > x.min() else x.min() + 1, int(bins) + 1)
    else:
        edges = np.asarray(bins, dtype=float)
    counts, _ = np.histogram(x, bins=edges)
    width = np.diff(edges)
    hist = Histogram(
        edges=edges,
        counts=counts,
        density=counts / (x.size * width),
        error=np.sqrt(counts) / (x.size * width),
        n=int(x.size),
        scale=1.0,
    )
    return LengthDistribution(
        n=int(x.size),
        mean=float(x.mean()),
        std=float(x.std(ddof=1)),
        skewness=float(stats.skew(x)),
        excess_kurtosis=float(stats.kurtosis(x)),
        ks=ks,
        ks_pvalue=(1 + int(np.sum(ks_sim >= ks))) / (1 + ks_sim.size),
        ad=ad,
        ad_pvalue=(1 + int(np.sum(ad_sim >= ad))) / (1 + ad_sim.size),
        shapiro=float(w),
        shapiro_pvalue=float(pw),
        n_sim=int(ks_sim.size),
        histogram=hist,
    )


@dataclass(frozen=True)
class BarrierLengthFit:
    """Barrier against initial edge length.

    Three fits over edges, with standard errors from the residuals:

    * ``k``: ``du = k L**2`` (least squares through the origin), ``r2_k``;
    * ``coef = (b0, b1, b2)``: ``du = b0 + b1 L + b2 L**2``, ``r2``;
    * ``exponent``: ``log du = log(prefactor) + exponent log L`` over ``du > 0`` (2 for a
      quadratic law).

    ``bin_centers``, ``bin_mean``, ``bin_sem``, ``bin_count``: mean barrier in bins of ``L``.
    """

    n: int
    k: float
    k_se: float
    r2_k: float
    coef: np.ndarray
    coef_se: np.ndarray
    r2: float
    exponent: float
    exponent_se: float
    prefactor: float
    bin_centers: np.ndarray
    bin_mean: np.ndarray
    bin_sem: np.ndarray
    bin_count: np.ndarray

    def predict(self, L: ArrayLike, model: str = "quadratic") -> np.ndarray:
        """``du`` of a fit at lengths ``L``; ``model`` is "quadratic", "k" or "power"."""
        L = np.asarray(L, dtype=float)
        if model == "quadratic":
            return self.coef[0] + self.coef[1] * L + self.coef[2] * L**2
        if model == "k":
            return self.k * L**2
        if model == "power":
            return self.prefactor * np.abs(L) ** self.exponent
        raise ValueError(f"model must be 'quadratic', 'k' or 'power', got {model!r}")


def barrier_vs_length(
    L: ArrayLike,
    du: ArrayLike,
    *,
    bins: int | Sequence[float] = 12,
    mask: ArrayLike | None = None,
    zero_tol: float = ZERO_TOL,
) -> BarrierLengthFit:
    """Fit ``du`` against ``L`` (the paper: the energy change is quadratic in ``L``).

    Examples
    --------
    >>> L = np.linspace(0.1, 1.0, 50)
    >>> fit = barrier_vs_length(L, 0.3 * L**2)
    >>> round(fit.k, 6), round(fit.exponent, 6)
    (0.3, 2.0)
    """
    du, x = _select(du, L, mask=mask, zero_tol=zero_tol)
    if du.size < 4:
        raise ValueError("need at least 4 edges with a barrier and a length")
    x2 = x**2
    k = float(x2 @ du / (x2 @ x2))
    res = du - k * x2
    k_se = math.sqrt(float(res @ res) / (du.size - 1) / float(x2 @ x2))
    sst = float(np.sum((du - du.mean()) ** 2))
    r2_k = 1.0 - float(res @ res) / sst if sst > 0 else math.nan
    coef, cov, r2 = _ols(x, du, np.column_stack([np.ones_like(x), x, x2]))
    pos = (du > 0) & (x > 0)
    if pos.sum() >= 3:
        lx, ly = np.log(x[pos]), np.log(du[pos])
        b, cb, _ = _ols(lx, ly, np.column_stack([lx, np.ones_like(lx)]))
        expo, expo_se, pref = float(b[0]), float(math.sqrt(cb[0, 0])), float(math.exp(b[1]))
    else:
        expo = expo_se = pref = math.nan
    if np.ndim(bins) == 0:
        edges = np.linspace(x.min(), x.max() if x.max() > x.min() else x.min() + 1, int(bins) + 1)
    else:
        edges = np.asarray(bins, dtype=float)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)
    inside = (x >= edges[0]) & (x <= edges[-1])
    cnt = np.bincount(idx[inside], minlength=edges.size - 1)
    s1 = np.bincount(idx[inside], weights=du[inside], minlength=edges.size - 1)
    s2 = np.bincount(idx[inside], weights=du[inside] ** 2, minlength=edges.size - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s1 / cnt
        var = (s2 - cnt * mean**2) / (cnt - 1)
        sem = np.sqrt(np.maximum(var, 0) / cnt)
    sem[cnt < 2] = np.nan
    return BarrierLengthFit(
        n=int(du.size),
        k=k,
        k_se=k_se,
        r2_k=r2_k,
        coef=coef,
        coef_se=np.sqrt(np.diag(cov)),
        r2=float(r2),
        exponent=expo,
        exponent_se=expo_se,
        prefactor=pref,
        bin_centers=0.5 * (edges[:-1] + edges[1:]),
        bin_mean=mean,
        bin_sem=sem,
        bin_count=cnt,
    )

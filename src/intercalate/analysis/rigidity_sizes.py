"""Finite-size analysis of the rigidity transition: curves of several sizes, their crossings
and their scaling collapse.

Input: for each system size, one observable per tissue at every ``p0`` of a grid (a
:class:`SizeSeries`, e.g. from a sweep's result with :func:`size_series`): the shear modulus
``G``, whether a tissue is rigid (``G > RIGID_G_TOL``), a tissue's mean barrier ``<du>`` or its
fraction of vanishing barriers. Tissues are the independent units; every interval is a
percentile bootstrap over tissues, each size resampled on its own.

* :func:`crossing`: where the mean curves of two sizes cross (NaN if they do not), with the
  fraction of bootstrap replicates that cross at all;
* :func:`level_point`: where one size's mean curve first passes a level (``p0*`` of the
  fraction rigid at 1/2);
* :func:`collapse`: ``p0*`` and the exponent ``a`` that best put every size's curve on one
  master curve of ``x = (p0 - p0*) N**a`` (``a = 1/(2 nu)`` for a correlation length
  ``xi ~ |p0 - p0*|**-nu`` in two dimensions, ``L = sqrt(N)``). The quality is the mean
  squared difference between each point and the other sizes' curves interpolated to it, in
  units of their combined standard error (about 1 for a perfect collapse within noise).
  The report tries every size and, with three or more, the two largest
  (:func:`collapse_groups`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .rigidity_barriers import RIGID_G_TOL, curve_crossing

if TYPE_CHECKING:  # only for annotations: size_series reads a SweepResult's attributes
    from ..survey.sweep import SweepResult

__all__ = [
    "OBSERVABLES",
    "PUBLISHED_P0_STAR",
    "RIGID_G_TOL",
    "CollapseEstimate",
    "SizeEstimate",
    "SizeSeries",
    "collapse",
    "collapse_groups",
    "collapse_quality",
    "collapse_quality_grid",
    "crossing",
    "level_point",
    "protocol_report",
    "size_series",
    "sizes_report",
    "vanishing_fit",
]

#: Per-tissue observables :func:`size_series` reads from a sweep result.
OBSERVABLES = ("G", "rigid", "mean_du", "frac_zero", "energy_per_cell", "mean_du_protocol")


@dataclass(frozen=True)
class SizeSeries:
    """One observable of every tissue of one size at every ``p0``.

    Attributes
    ----------
    n_cells : int
    p0 : ndarray, shape (P,)
        Increasing.
    values : ndarray, shape (T, P)
        Per tissue (row) and point (column); NaN where missing (no row, uncertified ``G``,
        no valid barrier).
    seeds : ndarray of int, shape (T,)
    name : str
    """

    n_cells: int
    p0: np.ndarray
    values: np.ndarray
    seeds: np.ndarray | None
    name: str = ""

    def __post_init__(self):
        p0 = np.asarray(self.p0, dtype=float)
        v = np.atleast_2d(np.asarray(self.values, dtype=float))
        if p0.ndim != 1 or v.shape[1] != p0.size:
            raise ValueError(f"values must have shape (tissues, {p0.size}), got {v.shape}")
        if np.any(np.diff(p0) <= 0):
            raise ValueError("p0 values must increase")
        object.__setattr__(self, "p0", p0)
        object.__setattr__(self, "values", v)
        seeds = np.arange(1, len(v) + 1) if self.seeds is None else np.asarray(self.seeds)
        object.__setattr__(self, "seeds", seeds)

    @property
    def n_tissues(self) -> int:
        """Number of tissues (rows of ``values``)."""
        return len(self.values)

    def mean(self, rows: np.ndarray | None = None) -> np.ndarray:
        """Mean over tissues (``rows``: a bootstrap draw of row indices) at every point."""
        v = self.values if rows is None else self.values[rows]
        ok = np.isfinite(v)
        n = ok.sum(axis=0)
        s = np.where(ok, v, 0.0).sum(axis=0)
        return np.where(n > 0, s / np.maximum(n, 1), np.nan)

    def se(self) -> np.ndarray:
        """Standard error of :meth:`mean` over tissues at every point (NaN below 2)."""
        ok = np.isfinite(self.values)
        n = ok.sum(axis=0)
        out = np.full(self.p0.size, np.nan)
        for j in np.flatnonzero(n >= 2):
            out[j] = np.std(self.values[ok[:, j], j], ddof=1) / np.sqrt(n[j])
        return out

    def counts(self) -> np.ndarray:
        """Tissues with a value at every point."""
        return np.isfinite(self.values).sum(axis=0)


def _tissue_value(t, observable: str) -> float:
    if observable == "G":
        return t.shear_modulus
    if observable == "rigid":
        g = t.shear_modulus
        return float(g > RIGID_G_TOL) if np.isfinite(g) else np.nan
    if observable == "energy_per_cell":
        return t.energy_per_cell
    d = t.du[t.valid]
    if d.size == 0:
        return np.nan
    if observable == "mean_du":
        return float(d.mean())
    if observable == "mean_du_protocol":
        # the whole forced path's maximum where the barrier is measured; vanishing ones stay 0
        pr = t.protocol_raw[t.valid] if t.protocol_raw is not None else np.full(d.size, np.nan)
        pr = np.where(d <= 0, 0.0, np.where(np.isfinite(pr), np.maximum(pr, d), d))
        return float(pr.mean())
    return float(np.mean(d <= 0))


def size_series(result: SweepResult, observable: str) -> SizeSeries:
    """The :class:`SizeSeries` of one observable of a ``p0`` sweep's result.

    Parameters
    ----------
    result : SweepResult
        A sweep over ``p0`` at one size (:func:`intercalate.survey.studies.p0_sizes_study`).
    observable : str
        One of :data:`OBSERVABLES`: ``"G"`` (certified shear modulus), ``"rigid"``
        (1 if ``G > RIGID_G_TOL``), ``"mean_du"`` (the tissue's mean valid barrier, zeros
        included), ``"frac_zero"`` (its fraction of vanishing barriers),
        ``"energy_per_cell"``, ``"mean_du_protocol"`` (as ``mean_du`` with the highest energy
        of the whole forced path instead of the saddle's, vanishing barriers kept at 0).
        A tissue's mean weights its edges equally, so the mean over tissues equals the
        pooled mean of the sweep's summary when every tissue has the same number of valid
        barriers.

    Returns
    -------
    SizeSeries
    """
    if observable not in OBSERVABLES:
        raise ValueError(f"unknown observable {observable!r}; choose one of {OBSERVABLES}")
    pts = sorted(result.points, key=lambda p: p.p0)
    seeds = sorted({t.spec.seed for p in pts for t in p.tissues})
    row = {s: i for i, s in enumerate(seeds)}
    v = np.full((len(seeds), len(pts)), np.nan)
    for j, p in enumerate(pts):
        for t in p.tissues:
            v[row[t.spec.seed], j] = _tissue_value(t, observable)
    return SizeSeries(
        n_cells=pts[0].n_cells,
        p0=np.array([p.p0 for p in pts]),
        values=v,
        seeds=np.array(seeds),
        name=observable,
    )


@dataclass(frozen=True)
class SizeEstimate:
    """A ``p0`` from curves of one or two sizes with its 95% bootstrap interval.

    ``fraction``: the share of bootstrap replicates in which the estimate exists (the curves
    cross, the level is reached); ``value`` is NaN when it does not exist for the data.
    """

    method: str
    value: float
    ci: tuple[float, float]
    fraction: float
    n_boot: int

    def __str__(self) -> str:
        if not np.isfinite(self.value):
            return f"{self.method}: none ({self.fraction:.0%} of the replicates have one)"
        return (
            f"{self.method}: {self.value:.4f} [{self.ci[0]:.4f}, {self.ci[1]:.4f}] "
            f"({self.fraction:.0%} of {self.n_boot} replicates)"
        )


def _interval(vals) -> tuple[float, float]:
    v = np.asarray(vals, dtype=float)
    v = v[np.isfinite(v)]
    if v.size < 2:
        return (np.nan, np.nan)
    a, b = np.quantile(v, [0.025, 0.975])
    return (float(a), float(b))


def _draw(rng, n: int) -> np.ndarray:
    return rng.integers(0, n, n)


def crossing(a: SizeSeries, b: SizeSeries, *, n_boot: int = 1000, seed: int = 0) -> SizeEstimate:
    """Where the mean curves of two sizes first cross (piecewise linear in ``p0``).

    Examples
    --------
    >>> p0 = np.linspace(3.7, 3.9, 11)
    >>> a = SizeSeries(64, p0, [3.8 - p0 + 0.1], None)
    >>> b = SizeSeries(256, p0, [2 * (3.8 - p0) + 0.1], None)
    >>> round(crossing(a, b, n_boot=10).value, 6)
    3.8
    """

    def cross(ra, rb):
        ya, yb = a.mean(ra), b.mean(rb)
        ka, kb = np.isfinite(ya), np.isfinite(yb)
        if ka.sum() < 2 or kb.sum() < 2:
            return np.nan
        return curve_crossing(a.p0[ka], ya[ka], b.p0[kb], yb[kb])

    rng = np.random.default_rng(seed)
    c0 = cross(None, None)
    boots = [cross(_draw(rng, a.n_tissues), _draw(rng, b.n_tissues)) for _ in range(n_boot)]
    return SizeEstimate(
        method=f"crossing of {a.name or 'the curves'} for N = {a.n_cells} and {b.n_cells}",
        value=float(c0),
        ci=_interval(boots),
        fraction=float(np.mean(np.isfinite(boots))) if n_boot else float(np.isfinite(c0)),
        n_boot=int(n_boot),
    )


def level_point(
    s: SizeSeries, level: float = 0.5, *, n_boot: int = 1000, seed: int = 0
) -> SizeEstimate:
    """Where the mean curve first passes ``level`` (either way), with a bootstrap interval.

    Examples
    --------
    >>> p0 = np.array([3.80, 3.82, 3.84])
    >>> s = SizeSeries(64, p0, [[1, 1, 0], [1, 0, 0]], None)
    >>> level_point(s, n_boot=0).value
    3.82
    """

    def point(rows):
        y = s.mean(rows)
        ok = np.isfinite(y)
        if ok.sum() < 2:
            return np.nan
        return curve_crossing(s.p0[ok], y[ok], s.p0[ok], np.full(ok.sum(), float(level)))

    rng = np.random.default_rng(seed)
    v0 = point(None)
    boots = [point(_draw(rng, s.n_tissues)) for _ in range(n_boot)]
    return SizeEstimate(
        method=f"{s.name or 'mean'} = {level:g}, N = {s.n_cells}",
        value=float(v0),
        ci=_interval(boots),
        fraction=float(np.mean(np.isfinite(boots))) if n_boot else float(np.isfinite(v0)),
        n_boot=int(n_boot),
    )


def collapse_quality(
    curves: Sequence[tuple[int, np.ndarray, np.ndarray, np.ndarray]],
    p0_star: float,
    exponent: float,
    floor: float = 0.0,
) -> tuple[float, int]:
    """Mean squared misfit of a collapse and the number of point pairs it rests on.

    Parameters
    ----------
    curves : sequence of (N, p0, y, se)
        One curve per size (``p0`` increasing; NaN ``y`` are skipped).
    p0_star, exponent : float
        The scaling variable is ``x = (p0 - p0_star) * N**exponent``.
    floor : float
        Added in quadrature to every standard error (keeps exact agreements, such as two
        fractions both at 0, from dominating).

    Returns
    -------
    (float, int)
        ``sum (y_j - y_i(x_j))**2 / (se_j**2 + se_i(x_j)**2 + 2 floor**2)`` over every point
        ``j`` of one curve inside the ``x`` range of another curve ``i`` (interpolated
        linearly), divided by the number of such pairs; and that number (0: NaN quality).
    """
    scaled = []
    for n, p0, y, se in curves:
        ok = np.isfinite(y)
        x = (np.asarray(p0, float)[ok] - p0_star) * float(n) ** exponent
        e = np.nan_to_num(np.asarray(se, float)[ok], nan=0.0)
        scaled.append((x, np.asarray(y, float)[ok], e))
    total, pairs = 0.0, 0
    for j, (xj, yj, ej) in enumerate(scaled):
        for i, (xi, yi, ei) in enumerate(scaled):
            if i == j or xi.size < 2:
                continue
            inside = (xj >= xi[0]) & (xj <= xi[-1])
            if not np.any(inside):
                continue
            yi_j = np.interp(xj[inside], xi, yi)
            ei_j = np.interp(xj[inside], xi, ei)
            var = ej[inside] ** 2 + ei_j**2 + 2 * floor**2
            total += float(np.sum((yj[inside] - yi_j) ** 2 / np.maximum(var, 1e-300)))
            pairs += int(inside.sum())
    return (total / pairs if pairs else np.nan), pairs


@dataclass(frozen=True)
class CollapseEstimate:
    """The best collapse ``y(p0, N) = F((p0 - p0*) N**a)`` with bootstrap intervals."""

    observable: str
    sizes: tuple
    p0_star: float
    p0_star_ci: tuple[float, float]
    exponent: float
    exponent_ci: tuple[float, float]
    quality: float
    n_pairs: int
    n_boot: int
    details: dict = field(default_factory=dict)

    def __str__(self) -> str:
        return (
            f"collapse of {self.observable} (N = {', '.join(map(str, self.sizes))}): p0* = "
            f"{self.p0_star:.4f} [{self.p0_star_ci[0]:.4f}, {self.p0_star_ci[1]:.4f}], "
            f"a = {self.exponent:.3f} [{self.exponent_ci[0]:.3f}, {self.exponent_ci[1]:.3f}], "
            f"misfit {self.quality:.2f} per pair ({self.n_pairs} pairs, {self.n_boot} replicates)"
        )


def collapse_quality_grid(
    curves: Sequence[tuple[int, np.ndarray, np.ndarray, np.ndarray]],
    p0_grid: np.ndarray,
    exponent: float,
    floor: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`collapse_quality` at every ``p0*`` of a grid at once (one exponent).

    A point ``j`` of one curve at scaled position ``x_j = (p0_j - p0*) N_j**a`` lies, on the
    ``p0`` axis of another curve ``i``, at ``p0* + x_j / N_i**a``: the interpolation is done
    there, for the whole grid in one call.

    Parameters
    ----------
    curves : sequence of (N, p0, y, se)
    p0_grid : ndarray, shape (m,)
    exponent, floor : float
        As in :func:`collapse_quality`.

    Returns
    -------
    (ndarray, ndarray), shapes (m,) and (m,)
        The quality (NaN where no pair) and the number of pairs at each grid point; equal
        to :func:`collapse_quality` to rounding.

    Examples
    --------
    >>> p0 = np.linspace(3.7, 3.9, 11)
    >>> curves = [(n, p0, 1 / (1 + np.exp((p0 - 3.8) * n**0.5)), 0.01 + 0 * p0) for n in (64, 256)]
    >>> q, n = collapse_quality_grid(curves, np.array([3.78, 3.80, 3.82]), 0.5)
    >>> int(np.argmin(q)), bool(np.isclose(q[1], collapse_quality(curves, 3.80, 0.5)[0]))
    (1, True)
    """
    grid = np.asarray(p0_grid, dtype=float)
    clean = []
    for n, p0, y, se in curves:
        ok = np.isfinite(y)
        e = np.nan_to_num(np.asarray(se, float)[ok], nan=0.0)
        clean.append((float(n), np.asarray(p0, float)[ok], np.asarray(y, float)[ok], e))
    total = np.zeros(grid.size)
    pairs = np.zeros(grid.size, dtype=int)
    for j, (nj, pj, yj, ej) in enumerate(clean):
        for i, (ni, pi, yi, ei) in enumerate(clean):
            if i == j or pi.size < 2 or pj.size == 0:
                continue
            # inside i's range: compared in the scaled variable, as collapse_quality does
            xj = (pj[None, :] - grid[:, None]) * nj**exponent
            lo, hi = ((pi[k] - grid) * ni**exponent for k in (0, -1))
            inside = (xj >= lo[:, None]) & (xj <= hi[:, None])
            at = grid[:, None] + xj / ni**exponent  # j's points on i's p0 axis
            yi_j = np.interp(at, pi, yi)
            ei_j = np.interp(at, pi, ei)
            var = ej[None, :] ** 2 + ei_j**2 + 2 * floor**2
            term = (yj[None, :] - yi_j) ** 2 / np.maximum(var, 1e-300)
            total += np.where(inside, term, 0.0).sum(axis=1)
            pairs += inside.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = np.where(pairs > 0, total / np.maximum(pairs, 1), np.nan)
    return q, pairs


def _best_collapse(curves, p0_grid, a_grid, floor):
    best = (np.inf, np.nan, np.nan, 0)
    for a in a_grid:
        q, n = collapse_quality_grid(curves, p0_grid, a, floor)
        finite = np.isfinite(q)
        if not np.any(finite):
            continue
        k = int(np.argmin(np.where(finite, q, np.inf)))  # the first of equal minima
        if q[k] < best[0]:
            best = (float(q[k]), float(p0_grid[k]), float(a), int(n[k]))
    return best


def collapse(
    series: Sequence[SizeSeries],
    *,
    p0_range: tuple[float, float] = (3.76, 3.90),
    exponent_range: tuple[float, float] = (0.0, 1.0),
    steps: tuple[int, int] = (71, 41),
    floor: float = 0.02,
    n_boot: int = 200,
    seed: int = 0,
) -> CollapseEstimate:
    """``p0*`` and ``a`` of the best scaling collapse of several sizes (grid search).

    Parameters
    ----------
    series : sequence of SizeSeries
        One per size, of the same observable.
    p0_range, exponent_range : (float, float)
        The search grid of ``p0*`` and ``a`` (``steps`` points each, ends included).
    floor : float, default 0.02
        See :func:`collapse_quality`.
    n_boot : int
        Bootstrap replicates (tissues of each size resampled on their own); each repeats the
        grid search.

    Returns
    -------
    CollapseEstimate
        ``details``: ``p0_step`` and ``exponent_step`` of the grid (an interval narrower than
        a step is not resolved) and ``at_bound``: the best ``p0*`` is an end of its search
        range, or ``a`` the largest searched, so the minimum lies at or beyond the range and
        the collapse does not locate ``p0*`` (the report says so instead of a number);
        ``flat``: a size's curve is constant where it was measured, so any ``p0*`` fits it
        and the collapse locates nothing either.
    """
    if len(series) < 2:
        raise ValueError("a collapse needs at least two sizes")
    p0_grid = np.linspace(*p0_range, steps[0])
    a_grid = np.linspace(*exponent_range, steps[1])

    def curves_of(draws):
        out = []
        for s, d in zip(series, draws, strict=True):
            if d is None:
                y, e = s.mean(), s.se()
            else:
                sub = SizeSeries(s.n_cells, s.p0, s.values[d], s.seeds[d], s.name)
                y, e = sub.mean(), sub.se()
            out.append((s.n_cells, s.p0, y, e))
        return out

    q0, p_best, a_best, n_pairs = _best_collapse(
        curves_of([None] * len(series)), p0_grid, a_grid, floor
    )
    rng = np.random.default_rng(seed)
    ps, as_ = [], []
    for _ in range(int(n_boot)):
        draws = [_draw(rng, s.n_tissues) for s in series]
        _, p, a, _ = _best_collapse(curves_of(draws), p0_grid, a_grid, floor)
        ps.append(p)
        as_.append(a)
    return CollapseEstimate(
        observable=series[0].name,
        sizes=tuple(s.n_cells for s in series),
        p0_star=float(p_best),
        p0_star_ci=_interval(ps),
        exponent=float(a_best),
        exponent_ci=_interval(as_),
        quality=float(q0),
        n_pairs=int(n_pairs),
        n_boot=int(n_boot),
        details={
            "p0_step": float(p0_grid[1] - p0_grid[0]),
            "exponent_step": float(a_grid[1] - a_grid[0]),
            # (a = 0, no size dependence, is an answer; the largest a searched is not)
            "at_bound": bool(p_best in (p0_grid[0], p0_grid[-1]) or a_best == a_grid[-1]),
            # a size whose curve is constant where it was measured (all 0, say) fits any
            # p0* and a: the collapse then locates nothing
            "flat": bool(
                any(
                    np.ptp(y[np.isfinite(y)]) == 0 for _, _, y, _ in curves_of([None] * len(series))
                )
            ),
        },
    )


# --------------------------------------------------------------------------------------------
# the report of the three-size study
# --------------------------------------------------------------------------------------------

#: Bi, Lopez, Schwarz & Manning, Nat. Phys. 11, 1074 (2015): where the mean barrier vanishes.
PUBLISHED_P0_STAR = 3.81


def _plain(v):
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_plain(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if np.isfinite(v) else None
    return v


def _estimate(method: str, value, ci, **extra) -> dict:
    return {"method": method, "value": value, "ci": list(ci), **extra}


def _with_data(s: SizeSeries) -> SizeSeries:
    keep = s.counts() > 0
    return SizeSeries(s.n_cells, s.p0[keep], s.values[:, keep], s.seeds, s.name)


def _point_rows(g_result, b_result) -> list[dict]:
    rows = []
    bpts = {round(p.p0, 6): p for p in b_result} if b_result is not None else {}
    for p in sorted(g_result.points, key=lambda q: q.p0):
        b = bpts.get(round(p.p0, 6))
        relaxed = [t for t in p.tissues if np.isfinite(t.energy_per_cell)]
        failed_relax = sum("failed" in t.info for t in p.tissues)
        row = {
            "p0": p.p0,
            "n_tissues": p.n_tissues,
            "n_uncertified": sum(not np.isfinite(t.shear_modulus) for t in relaxed),
            "n_relax_failed": int(failed_relax),
            "n_not_computed": p.n_tissues - len(relaxed) - int(failed_relax),
            "n_G": p.n_G,
            "n_rigid": p.n_rigid,
            "frac_rigid": p.n_rigid / p.n_G if p.n_G else None,
            "mean_G": p.mean_G,
            "se_G": p.se_G,
            "n_unrelaxed": p.n_unrelaxed,
            "n_floppy": p.n_floppy,
            "energy_per_cell": p.energy_per_cell,
            "shape_index": p.shape_index,
        }
        if b is not None:
            row.update(
                n_barriers=b.n_valid,
                mean_du=b.mean_du,
                se_du=b.se_du,
                frac_zero=b.frac_zero,
                failed=b.counts["failed"],
                refused=b.counts["refused"],
                missing=b.counts["missing"],
            )
        rows.append(row)
    return rows


def _g_gap(g_result) -> dict:
    """The certified ``G`` of the non-floppy tissues around the rigidity threshold."""
    g = np.array(
        [
            t.shear_modulus
            for p in g_result
            for t in p.tissues
            if not t.floppy and t.info.get("G_solver") != "floppy"
        ],
        dtype=float,
    )
    g = g[np.isfinite(g)]
    below, above = g[g <= RIGID_G_TOL], g[g > RIGID_G_TOL]
    return {
        "n": int(g.size),
        "n_below": int(below.size),
        "max_below": float(below.max()) if below.size else None,
        "min_above": float(above.min()) if above.size else None,
        "n_decade_above": int(np.count_nonzero(above < 10 * RIGID_G_TOL)),
    }


def sizes_report(
    results: Mapping[str, SweepResult | None],
    *,
    n_boot: int = 500,
    seed: int = 0,
    sizes: Sequence[int] = (64, 256, 1024),
    every: Mapping[str, SweepResult] | None = None,
) -> dict:
    """Every number of the three-size rigidity study, as plain JSON data.

    Parameters
    ----------
    results : mapping of str to SweepResult
        The results of :func:`intercalate.survey.studies.p0_sizes_study` by name
        (``"N64-G"``, ``"N64"``, ...; sizes or sweeps not run are skipped; a sweep run
        only in part counts what its store holds).
    n_boot : int
        Bootstrap replicates of every interval (the collapses use ``n_boot // 5``).
    every : mapping of str to SweepResult, optional
        Every stored row of the barrier sweeps (``Sweep.collect(..., every_row=True)``, by
        the same names), for the paired differences ``du_paired``.

    Returns
    -------
    dict
        ``points``: per size, a row per ``p0`` (``frac_rigid``, ``mean_G``, ``se_G``,
        ``n_G``, ``n_unrelaxed``, and the tissues left out of ``G``: ``n_uncertified``
        (relaxed, ``G`` not certified), ``n_relax_failed`` (the relaxation failed),
        ``n_not_computed`` (no row yet); with barriers ``mean_du``, ``se_du``, ``frac_zero``,
        ``failed``, ``refused``, ``missing``); ``p0_star``: per size the estimates (fraction
        rigid = 1/2, median of the tissues' ``G -> 0``, fit of ``<du>``, fraction of
        vanishing barriers = 1/2); ``crossings`` of consecutive sizes; ``collapses`` of
        every size and, with three or more, of the two largest;
        ``published``; ``rigid_G_tol``; ``G_gap``: per size, among the certified ``G`` of
        non-floppy tissues, how many are at or below the threshold (``n_below``), the largest
        of them and the smallest above (``max_below``, ``min_above``) and how many lie within
        a decade above it (``n_decade_above``): the threshold should sit in a gap;
        ``du_separation``: per size with barriers, which neighbouring points of ``<du>`` in
        the fit window differ by more than twice their combined standard error
        (:func:`~intercalate.analysis.rigidity_barriers.separated_neighbours`);
        ``du_paired`` (with ``every``): the same pairs told apart by the difference of the
        same cells' barriers at both points
        (:func:`~intercalate.analysis.rigidity_barriers.paired_neighbours`).
    """
    from .rigidity import rigidity_estimate
    from .rigidity_barriers import (
        P0_FIT_WINDOW,
        estimate_p0_star,
        paired_neighbours,
        separated_neighbours,
    )

    out: dict = {
        "published": PUBLISHED_P0_STAR,
        "points": {},
        "p0_star": {},
        "crossings": [],
        "collapses": [],
        "n_boot": n_boot,
        "rigid_G_tol": RIGID_G_TOL,
        "G_gap": {},
        "du_separation": {},
        "du_paired": {},
    }
    series: dict[str, dict[int, SizeSeries]] = {k: {} for k in OBSERVABLES}
    for n in sizes:
        g_res = results.get(f"N{n}-G") or results.get(f"N{n}")
        b_res = results.get(f"N{n}")
        if g_res is None or not any(p.n_G or p.n_tissues > p.n_unrelaxed for p in g_res):
            continue  # nothing of this size in the store yet
        if b_res is not None and not any(p.n_valid for p in b_res):
            b_res = None
        out["points"][str(n)] = _point_rows(g_res, b_res)
        out["G_gap"][str(n)] = _g_gap(g_res)
        est: dict = {}
        g = _with_data(size_series(g_res, "G"))
        series["G"][n] = g
        series["rigid"][n] = _with_data(size_series(g_res, "rigid"))
        if g.p0.size >= 2:
            r = rigidity_estimate(g.p0, g.values, floppy_tol=RIGID_G_TOL, n_boot=n_boot, seed=seed)
            est["G_half"] = _estimate(
                f"fraction rigid (G > {RIGID_G_TOL:g}) = 1/2",
                r.p0_half,
                r.p0_half_ci,
                n_tissues=g.n_tissues,
            )
            est["G_median"] = _estimate(
                "median of the tissues' G -> 0", r.p0_median, r.p0_median_ci, n_tissues=g.n_tissues
            )
        if b_res is not None:
            rows = out["points"][str(n)]
            out["du_separation"][str(n)] = separated_neighbours(
                [r["p0"] for r in rows],
                [r.get("mean_du") for r in rows],
                [r.get("se_du") for r in rows],
                window=P0_FIT_WINDOW,
            )
            if every and every.get(f"N{n}") is not None:
                out["du_paired"][str(n)] = paired_neighbours(
                    b_res, every[f"N{n}"], window=P0_FIT_WINDOW
                )
            series["mean_du"][n] = _with_data(size_series(b_res, "mean_du"))
            series["frac_zero"][n] = _with_data(size_series(b_res, "frac_zero"))
            e = estimate_p0_star(
                b_res, window=P0_FIT_WINDOW, n_boot=n_boot, seed=seed, crossing_observables=()
            )
            fit, zl = e.get("fit"), e.get("zero_level")
            if fit is not None:
                est["du_fit"] = _estimate(
                    f"fit <du> = A (p0* - p0)^beta, p0 in [{P0_FIT_WINDOW[0]}, {P0_FIT_WINDOW[1]}]",
                    fit.value,
                    fit.ci,
                    beta=fit.details["beta"],
                    beta_ci=list(fit.details["beta_ci"]),
                )
            if zl is not None:
                est["zero_half"] = _estimate(
                    "fraction of vanishing barriers = 1/2", zl.value, zl.ci, fraction=zl.details
                )
        out["p0_star"][str(n)] = est
    for name in ("rigid", "G", "mean_du", "frac_zero"):
        have = sorted(series[name])
        for n1, n2 in zip(have, have[1:], strict=False):
            c = crossing(series[name][n1], series[name][n2], n_boot=n_boot, seed=seed)
            out["crossings"].append(
                {
                    "observable": name,
                    "sizes": [n1, n2],
                    "value": c.value,
                    "ci": list(c.ci),
                    "fraction": c.fraction,
                }
            )
    groups = [(name, g) for name in ("rigid", "frac_zero") for g in collapse_groups(series[name])]
    for name, group in groups:
        c = collapse([series[name][n] for n in group], n_boot=max(n_boot // 5, 0), seed=seed)
        out["collapses"].append(
            {
                "observable": name,
                "sizes": list(c.sizes),
                "p0_star": c.p0_star,
                "p0_star_ci": list(c.p0_star_ci),
                "exponent": c.exponent,
                "exponent_ci": list(c.exponent_ci),
                "quality": c.quality,
                "n_pairs": c.n_pairs,
                "n_boot": c.n_boot,
                **c.details,
            }
        )
    return _plain(out)


def collapse_groups(sizes: Iterable[int]) -> list[list[int]]:
    """The groups of sizes a collapse is tried on: all of them and, with three or more, the
    two largest (the smallest size carries the largest corrections to scaling).

    Parameters
    ----------
    sizes : iterable of int
        Cells per tissue of the measured sizes.

    Returns
    -------
    list of list of int
        Each group sorted; none with fewer than two sizes.

    Examples
    --------
    >>> collapse_groups([1024, 64, 256])
    [[64, 256, 1024], [256, 1024]]
    >>> collapse_groups([64])
    []
    """
    have = sorted(sizes)
    if len(have) < 2:
        return []
    return [have] + ([have[-2:]] if len(have) > 2 else [])


def vanishing_fit(
    s: SizeSeries,
    window: tuple[float, float] = (3.70, 3.84),
    *,
    n_boot: int = 500,
    seed: int = 0,
) -> SizeEstimate:
    """``p0*`` of ``mean = A (p0* - p0)**beta`` fitted to a series' mean in ``window``.

    Weighted by the standard errors (with a floor of 1% of the largest mean, as
    :func:`intercalate.analysis.rigidity_barriers.estimate_p0_star` does); the interval
    resamples tissues.

    Examples
    --------
    >>> p0 = np.linspace(3.70, 3.84, 8)
    >>> s = SizeSeries(64, p0, [0.5 * (3.86 - p0) ** 2, 0.7 * (3.86 - p0) ** 2], None)
    >>> round(vanishing_fit(s, n_boot=0).value, 4)
    3.86
    """
    from .rigidity_barriers import fit_vanishing_power

    sel = (s.p0 >= window[0] - 1e-9) & (s.p0 <= window[1] + 1e-9)
    sub = SizeSeries(s.n_cells, s.p0[sel], s.values[:, sel], s.seeds, s.name)

    def fit(rows):
        part = sub if rows is None else SizeSeries(sub.n_cells, sub.p0, sub.values[rows], None)
        y, e = part.mean(), part.se()
        floor = 0.01 * np.nanmax(np.abs(y)) if np.any(np.isfinite(y)) else 1.0
        try:
            return fit_vanishing_power(sub.p0, y, np.sqrt(np.nan_to_num(e) ** 2 + floor**2))
        except ValueError:
            return None

    rng = np.random.default_rng(seed)
    f0 = fit(None)
    boots = [fit(_draw(rng, s.n_tissues)) for _ in range(n_boot)]
    vals = [b["p_star"] if b else np.nan for b in boots]
    return SizeEstimate(
        method=f"fit of {s.name or 'the mean'} = A (p0* - p0)^beta, p0 in "
        f"[{window[0]:g}, {window[1]:g}], N = {s.n_cells}"
        + (f" (beta = {f0['beta']:.2f})" if f0 else ""),
        value=float(f0["p_star"]) if f0 else np.nan,
        ci=_interval(vals),
        fraction=float(np.mean(np.isfinite(vals))) if n_boot else float(f0 is not None),
        n_boot=int(n_boot),
    )


def protocol_report(
    results: Mapping[str, SweepResult | None],
    reference: SweepResult | None = None,
    *,
    n_boot: int = 500,
    seed: int = 0,
) -> dict:
    """How the protocol choices move ``p0*`` at 64 cells, as plain JSON data.

    Parameters
    ----------
    results : mapping of str to SweepResult
        :func:`intercalate.survey.studies.p0_protocol_study` results (``"rsa"``,
        ``"passive"``, ``"poisson"``; missing ones are skipped).
    reference : SweepResult, optional
        The 64-cell barrier sweep of the sizes study (every point): the saddle against the
        whole path's maximum is fitted on it.

    Returns
    -------
    dict
        ``variants``: per variant, a row per ``p0`` (``mean_du``, ``se_du``, ``frac_zero``,
        ``failed``, ``refused``, ``frac_rigid``) and the estimates ``zero_half`` (fraction
        of vanishing barriers = 1/2) and ``rigid_half`` (fraction rigid = 1/2);
        ``saddle_vs_path``: the ``<du>`` fits with the saddle and with the whole path's
        maximum, and the level points, on ``reference`` (or on ``"rsa"``).
    """
    out: dict = {"variants": {}, "saddle_vs_path": {}}
    for name, r in results.items():
        if r is None or not any(p.n_valid for p in r):
            continue
        rows = [
            {
                "p0": p.p0,
                "n_barriers": p.n_valid,
                "mean_du": p.mean_du,
                "se_du": p.se_du,
                "frac_zero": p.frac_zero,
                "failed": p.counts["failed"],
                "refused": p.counts["refused"],
                "missing": p.counts["missing"],
                "frac_rigid": p.n_rigid / p.n_G if p.n_G else None,
            }
            for p in sorted(r.points, key=lambda q: q.p0)
        ]
        z = level_point(_with_data(size_series(r, "frac_zero")), n_boot=n_boot, seed=seed)
        g = level_point(_with_data(size_series(r, "rigid")), n_boot=n_boot, seed=seed)
        out["variants"][name] = {
            "points": rows,
            "zero_half": {"value": z.value, "ci": list(z.ci), "fraction": z.fraction},
            "rigid_half": {"value": g.value, "ci": list(g.ci), "fraction": g.fraction},
        }
    ref = reference if reference is not None else results.get("rsa")
    if ref is not None and any(p.n_valid for p in ref):
        for key in ("mean_du", "mean_du_protocol"):
            s = _with_data(size_series(ref, key))
            f = vanishing_fit(s, n_boot=n_boot, seed=seed)
            out["saddle_vs_path"][key] = {
                "method": f.method,
                "value": f.value,
                "ci": list(f.ci),
                "mean": list(s.mean()),
                "p0": list(s.p0),
            }
    return _plain(out)

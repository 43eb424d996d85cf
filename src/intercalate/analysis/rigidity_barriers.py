"""The rigidity transition in ``p0``: floppy tissues, vanishing barriers, the fit of
``<du> = A (p0* - p0)**beta``, the crossing of two sizes, and the exponential tail at each
point of a sweep (:class:`intercalate.survey.sweep.SweepResult`).

Floppy tissues and vanishing barriers
-------------------------------------
The energy ``sum_i kappa (p_i - p0)**2 + (a_i - a0_i)**2`` is never negative. A relaxed tissue
whose energy per cell is zero to tolerance (:data:`FLOPPY_ENERGY_TOL`, ``1e-10``) has every
cell at ``a_i = a0_i`` and ``p_i = p0``: it sits on a manifold of zero-energy states, carries
no tension and no pressure, and has no linear shear modulus (Merkel et al., PNAS 116, 6560,
2019; Bi et al., Nat. Phys. 11, 1074, 2015, whose rigidity transition is where the barriers
vanish). Such a tissue is **floppy**. In it

* a barrier below the vanishing tolerance (``zero_tol``, default ``10 * ftol``) is reported
  as exactly 0 and counted as a *floppy zero*, not as a converged value with noise. This
  includes paths whose minimisations did not converge (slow convergence on a flat manifold):
  every recorded energy is the energy of a real configuration under the path's constraint,
  so it bounds the constrained minimum from above, and the energy is never negative; a path
  whose highest recorded energy is within ``zero_tol`` of ``U_A ~ 0`` therefore has a barrier
  in ``[0, zero_tol + U_A]``. For these rows the test uses the maximum over the whole forced
  path (``protocol_barrier``), not only up to the saddle;
* a barrier above ``zero_tol`` is kept as measured. Floppy tissues do have real barriers: a
  T1 takes a side from each of the two cells that share the edge, and a cell that would be
  left with ``n`` sides cannot have zero energy at the four-fold point when ``p0`` is below
  the regular ``n``-gon's shape index ``sqrt(4 n tan(pi/n))`` (4.0 for a square, 4.559 for a
  triangle). At ``p0 = 4`` the barriers of pentagons' edges stay finite.

A rigid tissue (positive relaxed energy) can have barriers below ``zero_tol`` too; they are
reported as 0 and counted as vanishing, without the floppy flag.

Zero energy is sufficient for floppiness, not necessary. Between ``p0 = 3.812`` (the regular
pentagon) and 4 (the square), a tissue that holds a square cannot reach zero energy, because
that cell cannot have ``p = p0``; its residual energy may be confined around the square
while the rest of the tissue is floppy. Such tissues are counted apart
(``PointSummary.n_frustrated``), and the fraction of vanishing barriers, which does not care
about a stressed cell far away, is the better order parameter there. In relaxed 256-cell RSA
tissues nearly every tissue holds a square, so the fraction of floppy tissues falls with
``N`` at every ``p0 < 4``: it does not cross between sizes and does not locate ``p0*``.

Estimating the transition
-------------------------
:func:`estimate_p0_star` fits ``<du> = A (p0* - p0)**beta`` (zero above ``p0*``) to the points
of a ``p0`` sweep near the transition, with a bootstrap over tissues (whole tissues are
resampled, the same draw at every point, because the same seeds are used at every point), and,
given a second system size, locates where the two sizes' curves cross.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..presets import FLOPPY_ENERGY_TOL

if TYPE_CHECKING:  # only for annotations: the fits read a SweepResult's attributes
    from ..survey.sweep import SweepResult

#: A relaxed tissue is rigid when its pure-shear modulus exceeds this (energy per area): the
#: sweeps' summaries and the finite-size analysis (:mod:`intercalate.analysis.rigidity_sizes`).
#: The certified ``G`` of the three-size study are bimodal: near-floppy states at rounding
#: level (up to about ``1.5e-8`` with the zero-eigenvalue band of :mod:`intercalate.stability`),
#: rigid ones from about ``1e-6`` up, none between ``1e-7`` and ``1e-6`` (the report's
#: ``G_gap``); the threshold sits in that gap (it was ``1e-8``, inside the noise's tail).
RIGID_G_TOL = 1e-7

#: The default fit window of :func:`p0_report`: the rigid side, where fewer than half of the
#: barriers vanish (above it <du> is the small residue of floppy and frustrated tissues).
P0_FIT_WINDOW = (3.70, 3.84)

__all__ = [
    "FLOPPY_ENERGY_TOL",
    "P0_FIT_WINDOW",
    "RIGID_G_TOL",
    "TransitionEstimate",
    "cluster_mean",
    "curve_crossing",
    "estimate_p0_star",
    "fit_vanishing_power",
    "is_floppy",
    "mean_se",
    "p0_report",
    "paired_neighbours",
    "regular_polygon_shape_index",
    "separated_neighbours",
    "tail_by_point",
]


def regular_polygon_shape_index(n: int | np.ndarray) -> float | np.ndarray:
    """Shape index ``p/sqrt(a) = sqrt(4 n tan(pi/n))`` of the regular ``n``-gon.

    The least shape index an ``n``-sided cell can have: 4.559 (triangle), 4.0 (square),
    3.812 (pentagon), 3.722 (hexagon).
    """
    n = np.asarray(n, dtype=float)
    out = np.sqrt(4.0 * n * np.tan(np.pi / n))
    return float(out) if out.ndim == 0 else out


def is_floppy(energy_per_cell: float, tol: float = FLOPPY_ENERGY_TOL) -> bool:
    """Whether a relaxed tissue of this energy per cell is floppy (see the module notes)."""
    return bool(np.isfinite(energy_per_cell) and energy_per_cell <= tol)


def cluster_mean(parts: list[np.ndarray]) -> tuple[float, float]:
    """Pooled mean of clustered samples and its cluster-robust standard error."""
    parts = [p for p in parts if p.size]
    n = np.array([p.size for p in parts], dtype=float)
    if not parts:
        return np.nan, np.nan
    s = np.array([p.sum() for p in parts])
    m = float(s.sum() / n.sum())
    t = len(parts)
    if t < 2:
        return m, np.nan
    se = math.sqrt(t / (t - 1) * float(np.sum((s - n * m) ** 2))) / float(n.sum())
    return m, se


def mean_se(x: np.ndarray) -> tuple[float, float]:
    """Mean and standard error of the mean of the finite entries of ``x``.

    Parameters
    ----------
    x : ndarray
        Values (any shape); NaN and infinite entries are left out.

    Returns
    -------
    mean, se : float
        ``(nan, nan)`` with no finite entry; ``se`` is NaN with a single one.
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return np.nan, np.nan
    if x.size == 1:
        return float(x[0]), np.nan
    return float(x.mean()), float(x.std(ddof=1) / math.sqrt(x.size))


# --------------------------------------------------------------------------------------------
# the transition
# --------------------------------------------------------------------------------------------


def _vanishing(x, a, p_star, beta):
    return a * np.clip(p_star - x, 0.0, None) ** beta


def fit_vanishing_power(
    x: np.ndarray,
    y: np.ndarray,
    sigma: np.ndarray | None = None,
    *,
    beta: float | None = None,
) -> dict:
    """Least-squares fit of ``y = A max(p* - x, 0)**beta``.

    Parameters
    ----------
    x, y : array_like
        The points (e.g. ``p0`` and ``<du>``); points above ``p*`` count as zero.
    sigma : array_like, optional
        Standard errors of ``y`` (weights ``1/sigma``); ``None``: unweighted.
    beta : float, optional
        Fix the exponent.

    Returns
    -------
    dict
        ``A``, ``p_star``, ``beta``, ``cost`` (weighted sum of squares / 2), ``success``.

    Examples
    --------
    >>> x = np.linspace(3.6, 3.9, 16)
    >>> f = fit_vanishing_power(x, 2.0 * np.clip(3.81 - x, 0, None) ** 1.5)
    >>> round(f["p_star"], 4), round(f["beta"], 3)
    (3.81, 1.5)
    """
    from scipy.optimize import least_squares

    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    w = np.ones_like(y)
    if sigma is not None:
        s = np.asarray(sigma, dtype=float)
        ok &= np.isfinite(s)
        w = 1.0 / np.where(s > 0, s, np.nan)
        w = np.where(np.isfinite(w), w, np.nanmax(w[ok]) if np.any(np.isfinite(w[ok])) else 1.0)
    x, y, w = x[ok], y[ok], w[ok]
    if x.size < (2 if beta is not None else 3):
        raise ValueError(f"too few points ({x.size}) to fit a vanishing power law")
    pos = y > 0
    if not np.any(pos):
        raise ValueError("no positive values to fit")
    span = max(float(x.max() - x.min()), 0.01)
    lo, hi = float(x[pos].min()), float(x.max() + span)
    best = None
    starts_p = float(x[pos].max()) + np.array([-0.3, -0.1, 0.0, 0.01, 0.05, 0.2]) * span
    starts_b = [beta] if beta is not None else [0.7, 1.5, 3.0]
    for p_start in starts_p:
        for b_start in starts_b:
            a_start = max(y[pos].max() / max(p_start - x[pos].min(), 1e-3) ** b_start, 1e-12)

            def resid(theta):
                a = math.exp(theta[0])
                b = beta if beta is not None else math.exp(theta[2])
                return w * (_vanishing(x, a, theta[1], b) - y)

            def jac(theta):
                # d/d(log A), d/dp*, d/d(log beta) of w A u**beta, u = max(p* - x, 0)
                a = math.exp(theta[0])
                b = beta if beta is not None else math.exp(theta[2])
                u = np.clip(theta[1] - x, 0.0, None)
                pos = u > 0
                ub = np.where(pos, u, 1.0) ** b * pos
                cols = [w * a * ub, w * a * b * np.where(pos, ub / np.where(pos, u, 1.0), 0.0)]
                if beta is None:
                    cols.append(w * a * b * ub * np.log(np.where(pos, u, 1.0)))
                return np.stack(cols, axis=1)

            theta0 = [math.log(a_start), min(max(p_start, lo + 1e-6), hi - 1e-6)]
            lb, ub = [-50.0, lo], [50.0, hi]
            if beta is None:
                theta0.append(math.log(b_start))
                lb.append(math.log(0.05))
                ub.append(math.log(10.0))
            try:
                r = least_squares(resid, theta0, jac=jac, bounds=(lb, ub), x_scale="jac")
            except ValueError:
                continue
            if best is None or r.cost < best.cost:
                best = r
    if best is None:
        raise ValueError("the vanishing power-law fit failed")
    th = best.x
    return {
        "A": float(math.exp(th[0])),
        "p_star": float(th[1]),
        "beta": float(beta if beta is not None else math.exp(th[2])),
        "cost": float(best.cost),
        "success": bool(best.success),
        "n_points": int(x.size),
    }


@dataclass
class TransitionEstimate:
    """An estimate of the transition point with its bootstrap interval."""

    method: str
    value: float
    ci: tuple[float, float]
    se: float
    n_boot: int
    details: dict = field(default_factory=dict)

    def __str__(self) -> str:
        return (
            f"{self.method}: p0* = {self.value:.4f} (95% interval {self.ci[0]:.4f} .. "
            f"{self.ci[1]:.4f}, s.e. {self.se:.4f}, {self.n_boot} bootstrap replicates)"
        )


def _point_arrays(result: SweepResult, param: str = "p0"):
    """Sorted x, and per point a dict seed -> (du array, floppy, energy per cell)."""
    pts = sorted(result.points, key=lambda p: p.values.get(param, p.p0))
    x = np.array([p.values.get(param, p.p0) for p in pts], dtype=float)
    per = [
        {t.spec.seed: (t.du[t.valid], t.floppy, t.energy_per_cell) for t in p.tissues} for p in pts
    ]
    return x, per


def _observable(per_point, draw, name: str) -> tuple[np.ndarray, np.ndarray]:
    """An observable (and its s.e.) at every point from the tissues ``draw`` (seeds)."""
    y, se = [], []
    for tis in per_point:
        parts = [tis[s] for s in draw if s in tis]
        if name == "mean_du":
            m, e = cluster_mean([d for d, _, _ in parts])
        elif name == "frac_zero":
            m, e = cluster_mean([(d <= 0).astype(float) for d, _, _ in parts])
        elif name == "frac_floppy":
            m, e = mean_se(np.array([float(f) for _, f, _ in parts]))
        elif name == "energy_per_cell":
            m, e = mean_se(np.array([en for _, _, en in parts]))
        else:
            raise ValueError(f"unknown observable {name!r}")
        y.append(m)
        se.append(e)
    return np.array(y), np.array(se)


def curve_crossing(x1: np.ndarray, y1: np.ndarray, x2: np.ndarray, y2: np.ndarray) -> float:
    """Where two piecewise-linear curves first cross on their common range (NaN if never).

    ``x1``, ``x2`` increasing arrays; ``y1``, ``y2`` the curves' values there.

    A crossing is a change of sign of ``y1 - y2``; stretches where the curves coincide (both
    zero, say) are skipped, so that two curves that merely touch do not count.
    """
    lo, hi = max(x1.min(), x2.min()), min(x1.max(), x2.max())
    grid = np.unique(np.concatenate([x1, x2]))
    grid = grid[(grid >= lo) & (grid <= hi)]
    if grid.size < 2:
        return np.nan
    d = np.interp(grid, x1, y1) - np.interp(grid, x2, y2)
    keep = np.isfinite(d) & (np.abs(d) > 1e-12 * max(np.nanmax(np.abs(d)), 1e-300))
    g, d = grid[keep], d[keep]
    for i in range(g.size - 1):
        if d[i] * d[i + 1] < 0:
            return float(g[i] - d[i] * (g[i + 1] - g[i]) / (d[i + 1] - d[i]))
    return np.nan


def estimate_p0_star(
    result: SweepResult,
    other: SweepResult | None = None,
    *,
    window: tuple[float | None, float | None] = (3.70, None),
    observable: str = "mean_du",
    weighted: bool = True,
    beta: float | None = None,
    crossing_observables: Sequence[str] = ("frac_zero", "mean_du", "frac_floppy"),
    zero_level: float | None = 0.5,
    n_boot: int = 500,
    level: float = 0.95,
    seed: int = 0,
) -> dict[str, TransitionEstimate | None]:
    """Estimate the rigidity transition ``p0*`` of a ``p0`` sweep, with bootstrap intervals.

    Parameters
    ----------
    result : SweepResult
        A sweep over ``p0`` (other parameters fixed).
    other : SweepResult, optional
        The same sweep at another system size, for the crossing estimates.
    window : (float or None, float or None)
        ``p0`` range of the points used in the fit.
    observable : str
        What vanishes: ``"mean_du"`` (default) or ``"energy_per_cell"``.
    weighted : bool
        Weight the fit by the points' standard errors (a floor of 1% of the largest value
        keeps exact zeros from dominating).
    beta : float, optional
        Fix the exponent of the fit.
    crossing_observables : sequence of str
        Observables whose curves for the two sizes are intersected.
    zero_level : float or None, default 0.5
        Also report where the fraction of vanishing barriers first reaches this level
        (linear interpolation between points; all points are used).
    n_boot : int
        Bootstrap replicates: tissues (seeds) are resampled with replacement, the same draw
        at every point; for a crossing, each size is resampled independently.

    Returns
    -------
    dict
        ``"fit"``: a :class:`TransitionEstimate` (details: ``A``, ``beta`` and their
        intervals); ``"crossing_<observable>"`` for each crossing observable when ``other``
        is given (``None`` when the curves do not cross; ``details["fraction"]`` is the
        fraction of replicates that cross); ``"zero_level"`` (``None`` if never reached).
    """
    rng = np.random.default_rng(seed)
    x, per = _point_arrays(result)
    lo = -np.inf if window[0] is None else window[0]
    hi = np.inf if window[1] is None else window[1]
    sel = (x >= lo - 1e-12) & (x <= hi + 1e-12)
    xs, pers = x[sel], [per[i] for i in np.flatnonzero(sel)]
    seeds = sorted({s for tis in pers for s in tis})

    def fit(draw):
        y, se = _observable(pers, draw, observable)
        sigma = None
        if weighted:
            floor = 0.01 * np.nanmax(np.abs(y)) if np.any(np.isfinite(y)) else 1.0
            sigma = np.sqrt(np.nan_to_num(se, nan=0.0) ** 2 + floor**2)
        return fit_vanishing_power(xs, y, sigma, beta=beta)

    out: dict[str, TransitionEstimate | None] = {}
    qlo, qhi = (1 - level) / 2, (1 + level) / 2

    def interval(vals):
        vals = np.asarray(vals, dtype=float)
        vals = vals[np.isfinite(vals)]
        if vals.size < 2:
            return (np.nan, np.nan), np.nan
        a, b = np.quantile(vals, [qlo, qhi])
        return (float(a), float(b)), float(vals.std(ddof=1))

    try:
        f0 = fit(seeds)
    except ValueError:
        f0 = None
        out["fit"] = None
    boots = []
    for _ in range(int(n_boot) if f0 is not None else 0):
        draw = list(rng.choice(seeds, size=len(seeds), replace=True))
        try:
            boots.append(fit(draw))
        except ValueError:
            continue
    if f0 is not None:
        ci, se = interval([b["p_star"] for b in boots])
        beta_ci, _ = interval([b["beta"] for b in boots])
        a_ci, _ = interval([b["A"] for b in boots])
        out["fit"] = TransitionEstimate(
            method=(
                f"fit of {observable} = A (p0* - p0)^beta, p0 in "
                f"[{xs.min():.3g}, {xs.max():.3g}], N = {result.points[0].n_cells}"
            ),
            value=f0["p_star"],
            ci=ci,
            se=se,
            n_boot=len(boots),
            details={**f0, "beta_ci": beta_ci, "A_ci": a_ci, "n_cells": result.points[0].n_cells},
        )
    if zero_level is not None:
        # where the fraction of vanishing barriers reaches zero_level (all points, any window)
        seeds_all = sorted({s for tis in per for s in tis})
        flat = np.full_like(x, float(zero_level))

        def half(draw):
            y, _ = _observable(per, draw, "frac_zero")
            ok = np.isfinite(y)
            return curve_crossing(x[ok], y[ok], x[ok], flat[ok]) if ok.sum() >= 2 else np.nan

        h0 = half(seeds_all)
        hs = np.array(
            [
                half(list(rng.choice(seeds_all, size=len(seeds_all), replace=True)))
                for _ in range(int(n_boot))
            ]
        )
        if np.isfinite(h0):
            hci, hse = interval(hs)
            out["zero_level"] = TransitionEstimate(
                method=(
                    f"p0 at which the fraction of vanishing barriers reaches {zero_level:g}, "
                    f"N = {result.points[0].n_cells}"
                ),
                value=float(h0),
                ci=hci,
                se=hse,
                n_boot=int(np.isfinite(hs).sum()),
                details={"fraction": float(np.mean(np.isfinite(hs))) if hs.size else 1.0},
            )
        else:
            out["zero_level"] = None
    if other is not None:
        x2, per2 = _point_arrays(other)
        seeds2 = sorted({s for tis in per2 for s in tis})
        seeds1 = sorted({s for tis in per for s in tis})
        for name in crossing_observables:
            y1, _ = _observable(per, seeds1, name)
            y2, _ = _observable(per2, seeds2, name)
            c0 = curve_crossing(x, y1, x2, y2)
            cs = []
            for _ in range(int(n_boot)):
                d1 = list(rng.choice(seeds1, size=len(seeds1), replace=True))
                d2 = list(rng.choice(seeds2, size=len(seeds2), replace=True))
                cs.append(
                    curve_crossing(
                        x, _observable(per, d1, name)[0], x2, _observable(per2, d2, name)[0]
                    )
                )
            cs = np.array(cs)
            frac = float(np.mean(np.isfinite(cs))) if cs.size else float(np.isfinite(c0))
            if not np.isfinite(c0):
                out[f"crossing_{name}"] = None
                continue
            cci, cse = interval(cs)
            out[f"crossing_{name}"] = TransitionEstimate(
                method=(
                    f"crossing of {name}(p0) for N = {result.points[0].n_cells} and "
                    f"N = {other.points[0].n_cells}"
                ),
                value=c0,
                ci=cci,
                se=cse,
                n_boot=int(np.isfinite(cs).sum()),
                details={"fraction": frac},
            )
    return out


# --------------------------------------------------------------------------------------------
# robustness: the exponential tail at every point
# --------------------------------------------------------------------------------------------


def tail_by_point(
    result: SweepResult,
    *,
    n_boot: int = 1000,
    n_sim: int = 200,
    seed: int = 0,
    min_tail: int | None = None,
) -> list[dict]:
    """The exponential-tail constant ``c`` (with its bootstrap interval) at every point.

    Uses :func:`intercalate.analysis.barriers.bootstrap_tail` (threshold chosen by the KS
    rule in every replicate) and :func:`~intercalate.analysis.barriers.tail_goodness_of_fit`
    for the p-value of the exponential tail. ``min_tail`` defaults to the library's 50, or a
    third of the positive barriers when there are fewer than 150.

    Returns
    -------
    list of dict
        Per point: ``label``, ``values``, ``n``, ``n_zero``, ``mean_du``, ``c``, ``c_ci``,
        ``c_se``, ``u_min``, ``n_tail``, ``ks_p`` (goodness-of-fit p-value), or ``error``.
    """
    import warnings

    from .barriers import MIN_TAIL, bootstrap_tail, tail_goodness_of_fit

    out = []
    for i, p in enumerate(result.points):
        du = p.barriers()
        rec: dict = {"label": p.label, "values": dict(p.values), "n": int(du.size)}
        rec["n_zero"] = int(np.count_nonzero(du <= 0))
        rec["mean_du"] = float(du.mean()) if du.size else np.nan
        n_pos = int(np.count_nonzero(du > 0))
        mt = (
            min_tail if min_tail is not None else (MIN_TAIL if n_pos >= 150 else max(n_pos // 3, 5))
        )
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                b = bootstrap_tail(du, n_boot=n_boot, seed=seed + i, min_tail=mt, zero_tol=0.0)
                g = tail_goodness_of_fit(du, n_sim=n_sim, seed=seed + i, min_tail=mt, zero_tol=0.0)
        except ValueError as exc:
            rec["error"] = str(exc)
            out.append(rec)
            continue
        rec.update(
            c=b.fit.c,
            c_ci=b.c_ci,
            c_se=b.c_se,
            eps0=b.fit.eps0,
            u_min=b.fit.u_min,
            n_tail=b.fit.n_tail,
            min_tail=mt,
            ks=g.ks,
            ks_p=g.ks_pvalue,
            ad_p=g.ad_pvalue,
        )
        out.append(rec)
    return out


def p0_report(
    results: Mapping[str, SweepResult],
    n_boot: int = 500,
    seed: int = 0,
    window: tuple[float | None, float | None] = P0_FIT_WINDOW,
) -> dict:
    """Every ``p0*`` estimate of :func:`p0_study` results (keys as there)."""
    out: dict = {}
    r64, r256 = results.get("N64"), results.get("N256")
    t64, t256 = results.get("N64-tissues"), results.get("N256-tissues")
    if r64 is not None:
        e = estimate_p0_star(
            r64,
            r256,
            window=window,
            n_boot=n_boot,
            seed=seed,
            crossing_observables=("mean_du", "frac_zero"),
        )
        out["du_fit_N64"] = e.get("fit")
        out["zero_half_N64"] = e.get("zero_level")
        out["du_crossing"] = e.get("crossing_mean_du")
        out["zero_crossing"] = e.get("crossing_frac_zero")
    if r256 is not None and sum(p.n_valid > 0 for p in r256) >= 4:
        out["du_fit_N256"] = estimate_p0_star(r256, window=window, n_boot=n_boot, seed=seed).get(
            "fit"
        )
    if t64 is not None:
        e = estimate_p0_star(
            t64,
            t256,
            observable="energy_per_cell",
            n_boot=n_boot,
            seed=seed,
            crossing_observables=("frac_floppy",),
        )
        out["energy_fit_N64"] = e.get("fit")
        out["floppy_crossing"] = e.get("crossing_frac_floppy")
    if t256 is not None:
        out["energy_fit_N256"] = estimate_p0_star(
            t256, observable="energy_per_cell", n_boot=n_boot, seed=seed
        ).get("fit")
    return out


def separated_neighbours(
    p0: Sequence[float],
    mean: Sequence[float | None],
    se: Sequence[float | None],
    window: tuple[float, float] = P0_FIT_WINDOW,
    z: float = 2.0,
) -> dict:
    """Which neighbouring points of a curve are told apart by their standard errors.

    Two consecutive points ``i, i + 1`` (both in ``window``, both with a mean and a
    standard error) are *separated* when ``|mean_i - mean_{i+1}| > z sqrt(se_i**2 +
    se_{i+1}**2)``: a sample large enough for intervals that separate neighbouring points,
    pair by pair.

    Parameters
    ----------
    p0 : sequence of float, shape (m,)
        Increasing.
    mean, se : sequences of float or None, shape (m,)
        A point without either is left out (its pairs are not counted).
    window : (float, float)
        The closed range of ``p0`` whose pairs count (default the fit window of ``<du>``).
    z : float
        Separation in combined standard errors.

    Returns
    -------
    dict
        ``n_pairs``, ``n_separated``, ``window``, ``z``, and ``pairs``: per counted pair
        ``[p0_i, p0_{i+1}, |difference| / combined s.e.]``.

    Examples
    --------
    >>> r = separated_neighbours([3.70, 3.74, 3.76], [0.10, 0.07, 0.065], [0.01, 0.01, 0.01])
    >>> r["n_pairs"], r["n_separated"], [round(q[2], 2) for q in r["pairs"]]
    (2, 1, [2.12, 0.35])
    """
    lo, hi = window
    eps = 1e-9
    pairs = []
    for i in range(len(p0) - 1):
        a, b = float(p0[i]), float(p0[i + 1])
        if not (lo - eps <= a and b <= hi + eps):
            continue
        vals = (mean[i], mean[i + 1], se[i], se[i + 1])
        if any(v is None or not np.isfinite(v) for v in vals):
            continue
        combined = float(np.hypot(vals[2], vals[3]))
        diff = abs(float(vals[0]) - float(vals[1]))
        zz = diff / combined if combined > 0 else (np.inf if diff > 0 else 0.0)
        pairs.append([a, b, float(zz)])
    return {
        "n_pairs": len(pairs),
        "n_separated": sum(q[2] > z for q in pairs),
        "window": [float(lo), float(hi)],
        "z": float(z),
        "pairs": pairs,
    }


def _valid_by_cells(tissue) -> dict[tuple[int, int], float]:
    """A tissue result's valid barriers by the cell pair of their edge (first row wins)."""
    out: dict[tuple[int, int], float] = {}
    if tissue.cells is None:
        return out
    for (c1, c2), d, ok in zip(tissue.cells, tissue.du, tissue.valid, strict=True):
        if ok and c1 >= 0:
            out.setdefault((int(c1), int(c2)), float(d))
    return out


def paired_neighbours(
    study: SweepResult,
    every: SweepResult,
    window: tuple[float, float] = P0_FIT_WINDOW,
    z: float = 2.0,
    param: str = "p0",
) -> dict:
    """Neighbouring points of ``<du>`` told apart by paired differences (same cells at both).

    The tissues of a sweep are the same at every point (the same seed points, relaxed at
    each ``p0``), and so are their cells. For two consecutive points ``a < b`` in ``window``
    the pairs are the study's edges at ``a`` and at ``b``, named by the two cells sharing
    them; a pair counts where both points hold a valid barrier of the edge between those
    cells (``every`` has the rows computed for the other point,
    :func:`intercalate.survey.pairing.completion_edges`; a contact lost in the relaxation
    at the other point, or a failed or refused row, leaves the pair out and is counted).
    The difference ``du_b - du_a`` is averaged like ``<du>`` (pooled over rows, standard
    error over tissues, :func:`cluster_mean`); the points are separated when
    ``|mean| > z se``. The tissue-to-tissue spread that dominates the standard error of each
    point is common to both points of a pair and cancels in the difference.

    Parameters
    ----------
    study : SweepResult
        The sweep's own rows (``Sweep.collect``): which edges are the study's.
    every : SweepResult
        Every stored row of the same sweep (``Sweep.collect(..., every_row=True)``).
    window : (float, float)
        The closed range of ``param`` whose pairs count.
    z : float
        Separation in standard errors of the mean difference.
    param : str
        The swept parameter.

    Returns
    -------
    dict
        ``n_pairs``, ``n_separated``, ``window``, ``z``, and ``pairs``: per pair of
        neighbouring points ``{"p0": [a, b], "mean": <du_b - du_a>, "se", "z": |mean|/se
        (None without an s.e.), "n_tissues", "n_matched", "n_wanted"}``.
    """
    lo, hi = window
    eps = 1e-9

    def key(p):
        return float(p.values.get(param, p.p0))

    pts = sorted(study.points, key=key)
    other = {round(key(p), 9): p for p in every.points}
    pairs = []
    for pa, pb in zip(pts, pts[1:], strict=False):
        a, b = key(pa), key(pb)
        if not (lo - eps <= a and b <= hi + eps):
            continue
        ea, eb = other.get(round(a, 9)), other.get(round(b, 9))
        if ea is None or eb is None:
            continue
        va = {t.spec.seed: _valid_by_cells(t) for t in ea.tissues}
        vb = {t.spec.seed: _valid_by_cells(t) for t in eb.tissues}
        wanted: dict[int, set] = {}
        for t in (*pa.tissues, *pb.tissues):
            if t.cells is not None:
                cs = wanted.setdefault(t.spec.seed, set())
                cs.update((int(c1), int(c2)) for c1, c2 in t.cells if c1 >= 0)
        parts, n_matched = [], 0
        for seed, cells in sorted(wanted.items()):
            da, db = va.get(seed, {}), vb.get(seed, {})
            d = np.array([db[c] - da[c] for c in sorted(cells) if c in da and c in db])
            n_matched += d.size
            parts.append(d)
        m, se = cluster_mean(parts)
        zz = abs(m) / se if np.isfinite(se) and se > 0 else None
        pairs.append(
            {
                "p0": [a, b],
                "mean": m,
                "se": se,
                "z": zz,
                "n_tissues": sum(1 for d in parts if d.size),
                "n_matched": n_matched,
                "n_wanted": sum(len(c) for c in wanted.values()),
            }
        )
    return {
        "n_pairs": len(pairs),
        "n_separated": sum(1 for q in pairs if q["z"] is not None and q["z"] > z),
        "window": [float(lo), float(hi)],
        "z": float(z),
        "pairs": pairs,
    }

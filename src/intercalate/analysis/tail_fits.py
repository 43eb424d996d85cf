"""Exponential tail fits of barrier samples: the fit, its threshold, bootstrap and goodness of fit.

Above a threshold ``u_min`` the model is the shifted exponential
``rho(du | du > u_min) = exp(-(du - u_min)/eps0)/eps0``; ``u_min`` is given or chosen by the
Clauset-Shalizi-Newman rule (:class:`TailRule`); ``c = <du>/eps0``. The method and its
caveats are in :mod:`intercalate.analysis.barriers`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .barrier_sample import (
    DEFAULT_QUANTILES,
    MIN_TAIL,
    ZERO_TOL,
    BarrierSample,
    as_generator,
    prepare_barriers,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "ExponentialTailFit",
    "GoodnessOfFit",
    "TailBootstrap",
    "TailRule",
    "ThresholdScan",
    "bootstrap_tail",
    "fit_exponential_tail",
    "fit_from_sample",
    "null_samples",
    "tail_goodness_of_fit",
    "threshold_scan",
]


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
class TailRule:
    """How the threshold is set: fixed ``u_min``, or KS-minimising over quantiles."""

    u_min: float | None
    quantiles: tuple[float, ...]
    min_tail: int

    @classmethod
    def make(
        cls, u_min: float | None, quantiles: float | Sequence[float], min_tail: int
    ) -> TailRule:
        """A checked rule: ``u_min`` >= 0 or None (automatic), quantiles in [0, 1), ``min_tail``."""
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
        """Whether the threshold is chosen from the data (no fixed ``u_min``)."""
        return self.u_min is None

    @staticmethod
    def candidate(xs: np.ndarray, q: float) -> float:
        """Threshold at quantile ``q`` of sorted positive ``xs``: ``x_(k)``, ``k = floor(q n)``
        (0 for ``k = 0``, i.e. the tail is every positive barrier)."""
        k = int(math.floor(q * xs.size))
        return float(xs[k - 1]) if k >= 1 else 0.0

    def apply(
        self, xs: np.ndarray, *, warn: bool = True
    ) -> tuple[float, float | None, float, float, np.ndarray]:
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
        """Fraction of the sample in the tail, ``n_tail / n``."""
        return self.n_tail / self.n

    @property
    def eps0_se(self) -> float:
        """Asymptotic standard error of ``eps0`` (``eps0/sqrt(n_tail)``)."""
        return self.eps0 / math.sqrt(self.n_tail)

    def pdf(self, du: ArrayLike) -> np.ndarray:
        """Fitted density in ``du``, normalised to the whole sample (NaN below ``u_min``)."""
        du = np.asarray(du, dtype=float)
        p = self.tail_fraction / self.eps0 * np.exp(-(du - self.u_min) / self.eps0)
        return np.where(du >= self.u_min, p, np.nan)

    def pdf_scaled(self, x: ArrayLike) -> np.ndarray:
        """Fitted density of ``x = du/<du>``: ``f c exp(-c (x - u_min/<du>))``, slope ``-c``
        on semi-log axes (``f`` the tail fraction)."""
        x = np.asarray(x, dtype=float)
        return self.mean * self.pdf(x * self.mean)

    def as_dict(self) -> dict[str, Any]:
        """The fit's fields as a dict."""
        return dict(self.__dict__)


def fit_from_sample(
    s: BarrierSample, rule: TailRule, *, warn: bool = True
) -> tuple[ExponentialTailFit, np.ndarray]:
    """The :class:`ExponentialTailFit` of a prepared sample by ``rule``, and the tail excesses.

    Parameters
    ----------
    s : BarrierSample
    rule : TailRule
    warn : bool, default True
        Warn when the threshold rule cannot keep ``min_tail`` barriers.

    Returns
    -------
    fit : ExponentialTailFit
    y : ndarray
        The excesses ``du - u_min`` of the barriers in the tail (energy units).
    """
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
    du: ArrayLike | BarrierSample,
    u_min: float | None = None,
    *,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask: ArrayLike | None = None,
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
    return fit_from_sample(s, TailRule.make(u_min, quantiles, min_tail))[0]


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
    du: ArrayLike | BarrierSample,
    quantiles: Sequence[float] = tuple(np.round(np.arange(0.0, 0.901, 0.05), 2)),
    *,
    min_tail: int = MIN_TAIL,
    mask: ArrayLike | None = None,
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
        u = TailRule.candidate(xs, float(q))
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
        chosen = fit_from_sample(s, TailRule.make(None, DEFAULT_QUANTILES, min_tail))[0]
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
        """Number of bootstrap replicates."""
        return int(self.c_samples.size)

    @property
    def c_se(self) -> float:
        """Bootstrap standard error of ``c``."""
        return float(self.c_samples.std(ddof=1))

    @property
    def eps0_se(self) -> float:
        """Bootstrap standard error of ``eps0``."""
        return float(self.eps0_samples.std(ddof=1))

    def contains(self, c: float) -> bool:
        """Whether ``c`` lies in the interval."""
        return self.c_ci[0] <= c <= self.c_ci[1]


def _percentile_ci(a: np.ndarray, level: float) -> tuple[float, float]:
    lo, hi = np.quantile(a, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def bootstrap_tail(
    du: ArrayLike | BarrierSample,
    u_min: float | None = None,
    *,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int | np.random.Generator | None = None,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask: ArrayLike | None = None,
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
    rule = TailRule.make(u_min, quantiles, min_tail)
    fit = fit_from_sample(s, rule)[0]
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


def null_samples(
    s: BarrierSample, fit: ExponentialTailFit, n_sim: int, rng: np.random.Generator
) -> Iterator[np.ndarray]:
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
    du: ArrayLike | BarrierSample,
    u_min: float | None = None,
    *,
    n_sim: int = 1000,
    seed: int | np.random.Generator | None = None,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask: ArrayLike | None = None,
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
    rule = TailRule.make(u_min, quantiles, min_tail)
    fit, y = fit_from_sample(s, rule)
    ks_obs = fit.ks
    ad_obs = _ad_exponential(y / fit.eps0)
    rng = as_generator(seed)
    ks_sim = np.full(int(n_sim), np.nan)
    ad_sim = np.full(int(n_sim), np.nan)
    for i, xs in enumerate(null_samples(s, fit, int(n_sim), rng)):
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

"""Other tail models against the exponential: the power law with an exponential cutoff.

:func:`compare_tail_models` fits, on the tail of :func:`~.tail_fits.fit_exponential_tail`,
``du**(-alpha) exp(-du/s)`` (sheared foams). It contains the exponential (``alpha = 0``), so
the comparison is a likelihood-ratio test with one degree of freedom (Wilks); AIC values are
reported too, and a pure power law is compared with the exponential by Vuong's test
(non-nested).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import integrate, optimize, special, stats

from .barrier_sample import DEFAULT_QUANTILES, MIN_TAIL, ZERO_TOL, as_generator, prepare_barriers
from .tail_fits import ExponentialTailFit, TailRule, fit_from_sample, null_samples

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .barrier_sample import BarrierSample

__all__ = [
    "PowerLawCutoffFit",
    "PowerLawFit",
    "TailModelComparison",
    "compare_tail_models",
    "fit_power_law_cutoff",
    "log_upper_gamma",
]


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

    def logpdf(self, du: ArrayLike) -> np.ndarray:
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

    def logpdf(self, du: ArrayLike) -> np.ndarray:
        """Log density of the fitted power law at ``du`` (above ``u_min``)."""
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
    du: ArrayLike | BarrierSample,
    u_min: float | None = None,
    *,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask: ArrayLike | None = None,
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
    fit, y = fit_from_sample(s, TailRule.make(u_min, quantiles, min_tail))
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
    du: ArrayLike | BarrierSample,
    u_min: float | None = None,
    *,
    significance: float = 0.05,
    n_sim: int = 0,
    seed: int | np.random.Generator | None = None,
    quantiles: Sequence[float] = DEFAULT_QUANTILES,
    min_tail: int = MIN_TAIL,
    mask: ArrayLike | None = None,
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
    rule = TailRule.make(u_min, quantiles, min_tail)
    fit, y = fit_from_sample(s, rule)
    x = y + fit.u_min
    plc, lr = _lr_exp_vs_cutoff(y, fit.u_min)
    lr_p = float(stats.chi2.sf(lr, 1))
    lr_p_sim = None
    if n_sim > 0:
        sims = []
        for xs in null_samples(s, fit, int(n_sim), as_generator(seed)):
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

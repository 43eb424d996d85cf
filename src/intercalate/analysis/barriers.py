"""Statistics of T1 energy barriers: distribution, exponential tail, bootstrap, model comparison.

Everything here works on plain numpy arrays, so a survey's SQLite table, a CSV file or a
dict of columns can feed it (:func:`as_columns`, :func:`survey_arrays`); pandas is not used.

Modules: this one is the whole analysis (:func:`analyze_barriers`, both ways: all paths and
unflagged paths only) and the method below; the sample and its histogram are
:mod:`intercalate.analysis.barrier_sample`, the exponential tail fits, their bootstrap and
goodness of fit :mod:`intercalate.analysis.tail_fits`, the power law with a cutoff and the
model comparison :mod:`intercalate.analysis.tail_models`. Every name is importable from here
as before.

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

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .barrier_sample import (
    DEFAULT_QUANTILES,
    MIN_TAIL,
    ZERO_TOL,
    BarrierSample,
    Histogram,
    as_columns,
    as_generator,
    barrier_density,
    clean_barriers,
    prepare_barriers,
    survey_arrays,
)
from .tail_fits import (
    ExponentialTailFit,
    GoodnessOfFit,
    TailBootstrap,
    ThresholdScan,
    bootstrap_tail,
    fit_exponential_tail,
    tail_goodness_of_fit,
    threshold_scan,
)
from .tail_models import (
    PowerLawCutoffFit,
    PowerLawFit,
    TailModelComparison,
    compare_tail_models,
    fit_power_law_cutoff,
    log_upper_gamma,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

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
        """The exponential tail fit of the sample (the bootstrap's point estimate)."""
        return self.bootstrap.fit

    def summary(self) -> str:
        """The analysis as text: sample counts, ``c`` with its interval, goodness of fit, model
        comparison.
        """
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
        """Fraction of the paths that were flagged (NaN without paths)."""
        return self.n_flagged / self.n_paths if self.n_paths else math.nan

    def __getitem__(self, name: str) -> BarrierAnalysis:
        return self.results[name]

    def summary(self) -> str:
        """Both analyses (all paths, unflagged paths) as text."""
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
    du: ArrayLike,
    *,
    clean: ArrayLike | None = None,
    valid: ArrayLike | None = None,
    u_min: float | None = None,
    n_boot: int = 2000,
    n_sim: int = 500,
    n_sim_lr: int = 200,
    level: float = 0.95,
    significance: float = 0.05,
    seed: int | np.random.Generator | None = None,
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

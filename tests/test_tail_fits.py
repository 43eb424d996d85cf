"""Exponential tail fits (`intercalate.analysis.tail_fits`) on samples whose answers are known."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from intercalate.analysis.tail_fits import (
    BarrierSample,
    bootstrap_tail,
    fit_exponential_tail,
    prepare_barriers,
    tail_goodness_of_fit,
    threshold_scan,
)

# --------------------------------------------------------------------------------------------
# exponential tail: estimator, interval, goodness of fit
# --------------------------------------------------------------------------------------------


def test_exponential_c_recovered_within_interval_at_fixed_seed():
    rng = np.random.default_rng(11)
    b = bootstrap_tail(rng.exponential(0.7, 1500), n_boot=500, seed=12)
    assert b.contains(1.0)
    assert b.fit.eps0 == pytest.approx(0.7, rel=0.1)
    lo, hi = b.eps0_ci
    assert lo < 0.7 < hi
    # eps0 = <du>/c: the interval of eps0 is that of the ratio's replicates
    np.testing.assert_allclose(b.eps0_samples, b.mean_samples / b.c_samples)
    assert 0.01 < b.c_ci[1] - b.c_ci[0] < 0.3


def test_interval_coverage_over_seeds():
    """The 95% bootstrap interval of c contains the true c = 1 in most seeds."""
    hits = 0
    seeds = range(30)
    for seed in seeds:
        rng = np.random.default_rng(1000 + seed)
        b = bootstrap_tail(rng.exponential(1.0, 500), n_boot=200, seed=seed)
        hits += b.contains(1.0)
    assert hits / len(seeds) >= 0.85


def test_shifted_exponential_has_c_above_one():
    """du = u0 + Exp(eps0): the tail above any u_min >= u0 has scale eps0, <du> = u0 + eps0."""
    u0, eps0 = 0.36, 2.0
    c_true = 1 + u0 / eps0  # 1.18, the paper's value
    rng = np.random.default_rng(5)
    b = bootstrap_tail(u0 + rng.exponential(eps0, 3000), n_boot=400, seed=6)
    assert b.contains(c_true)
    assert not b.contains(1.0)
    assert b.fit.c == pytest.approx(c_true, abs=0.08)


def test_zero_barriers_give_c_below_one():
    """A fraction p of barriers at 0 (or at solver tolerance) and the rest Exp: c = 1 - p."""
    p = 0.3
    rng = np.random.default_rng(8)
    du = rng.exponential(1.0, 3000)
    zero = rng.random(du.size) < p
    du[zero] = rng.uniform(-1e-9, 1e-9, zero.sum())
    fit = fit_exponential_tail(du)
    assert fit.n_zero == zero.sum()
    assert fit.n_positive == du.size - zero.sum()
    b = bootstrap_tail(du, n_boot=300, seed=9)
    assert abs(b.fit.c - (1 - p)) < 3 * b.c_se
    assert b.c_ci[1] < 0.8
    # with the threshold at 0 the tail is every positive barrier: c = <du>/mean(positive)
    f0 = fit_exponential_tail(du, u_min=0.0)
    assert f0.c == pytest.approx(np.mean(np.where(zero, 0, du)) / du[~zero].mean())


def test_fixed_threshold_uses_excess_over_threshold():
    rng = np.random.default_rng(3)
    du = rng.exponential(1.0, 4000)
    fit = fit_exponential_tail(du, u_min=0.5)
    tail = du[du > 0.5]
    assert fit.n_tail == tail.size
    assert fit.eps0 == pytest.approx(np.mean(tail - 0.5))
    assert fit.quantile is None
    assert fit.loglik == pytest.approx(np.sum(-np.log(fit.eps0) - (tail - 0.5) / fit.eps0))
    # the density integrates to the tail fraction over the tail
    x = np.linspace(0.5, 40, 20001)
    assert integrate.trapezoid(fit.pdf(x), x) == pytest.approx(fit.tail_fraction, rel=1e-3)
    assert np.isnan(fit.pdf(0.1))
    with pytest.raises(ValueError):
        fit_exponential_tail(du, u_min=-1.0)


def test_automatic_threshold_respects_min_tail_and_warns_when_it_cannot():
    rng = np.random.default_rng(4)
    fit = fit_exponential_tail(rng.exponential(1.0, 300), min_tail=200)
    assert fit.n_tail >= 200
    with pytest.warns(RuntimeWarning, match="no candidate threshold"):
        small = fit_exponential_tail(rng.exponential(1.0, 30))
    assert small.n_tail == 27  # the lowest candidate, q = 0.1
    with pytest.raises(ValueError):
        fit_exponential_tail([1.0])


def test_threshold_scan():
    rng = np.random.default_rng(2)
    du = rng.exponential(1.0, 2000)
    du[:200] = 0
    scan = threshold_scan(du)
    assert scan.quantile[0] == 0 and scan.u_min[0] == 0
    assert scan.c[0] == pytest.approx(du.mean() / du[du > 0].mean())
    assert np.all(np.diff(scan.n_tail) <= 0)
    assert np.all(np.abs(scan.c - 0.9) < 4 * scan.c_se + 1e-9)
    assert scan.chosen is not None and scan.chosen.quantile in scan.quantile


def test_goodness_of_fit_accepts_exponential_rejects_power_law():
    rng = np.random.default_rng(21)
    g = tail_goodness_of_fit(rng.exponential(1.0, 1000), n_sim=200, seed=22)
    assert g.ks_pvalue > 0.01 and g.ad_pvalue > 0.01
    assert g.n_sim == 200
    g = tail_goodness_of_fit(rng.pareto(1.5, 1000) + 1.0, n_sim=200, seed=23)
    assert g.ks_pvalue < 0.01 and g.ad_pvalue < 0.01


def test_bootstrap_is_reproducible_with_seed():
    rng = np.random.default_rng(61)
    du = rng.exponential(1.0, 400)
    a = bootstrap_tail(du, n_boot=100, seed=7)
    b = bootstrap_tail(du, n_boot=100, seed=7)
    np.testing.assert_array_equal(a.c_samples, b.c_samples)
    assert isinstance(prepare_barriers(du), BarrierSample)
    with pytest.raises(ValueError):
        bootstrap_tail(du, level=1.5)

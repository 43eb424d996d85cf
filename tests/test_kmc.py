"""Kinetic Monte Carlo against the exact C(t) and tau, within errors derived from the sample size.

Every estimate of C(t) is a binomial proportion over n independent regions, so its standard
error is sqrt(C(1-C)/n) with the exact C; tau is a quantile, whose standard error is
sqrt(p(1-p)/n) / |C'(tau)| with p = 1/e and C'(tau) = -S(tau)/<T>. Tolerances are Z standard
errors with Z = 4.5, which for the handful of checks per test keeps the false-failure rate
below 1e-4 (and the seeds are fixed, so the tests are deterministic).
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

from intercalate.analysis import kmc as kmc_module
from intercalate.analysis.kmc import RegionsKMC, default_wait, sample_stationary_residuals
from intercalate.analysis.sgr import SGRModel
from intercalate.analysis.trap import EmpiricalBarriers, NoSteadyStateError, TrapModel

Z = 4.5


def test_doctests():
    assert doctest.testmod(kmc_module).failed == 0


def _check(model, kmc, factors=(0.1, 0.5, 1.0, 2.0, 5.0)):
    n = kmc.n_regions
    tau = model.caging_time()
    t = tau * np.asarray(factors)
    exact = model.correlation(t)
    est, _ = kmc.correlation(t)
    sigma = np.sqrt(exact * (1 - exact) / n)
    assert np.all(np.abs(est - exact) < Z * sigma), (est, exact, (est - exact) / sigma)
    tau_est, tau_err = kmc.caging_time()
    slope = float(model.survival(tau)) / model.mean_lifetime  # -C'(tau)
    p = math.exp(-1)
    sigma_tau = math.sqrt(p * (1 - p) / n) / slope
    assert abs(tau_est - tau) < Z * sigma_tau, (tau_est, tau, sigma_tau)
    # the distribution-free error bar reported by the estimator agrees with the theory
    assert tau_err == pytest.approx(sigma_tau, rel=0.3)


@pytest.mark.parametrize("x,seed", [(2.0, 1), (1.32, 2), (1.1, 3), (1.06, 4)])
def test_trap_stationary_start(x, seed):
    model = TrapModel(eps=x)
    kmc = RegionsKMC(model, 100_000, seed=seed).compute()
    _check(model, kmc)


def test_trap_stationary_start_then_evolved():
    # stationarity is preserved by the dynamics: observe after a long evolution
    model = TrapModel(eps=1.5)
    kmc = RegionsKMC(model, 40_000, start="stationary", t_wait=300.0, seed=7).compute()
    assert kmc.events.mean() > 50
    _check(model, kmc)


def test_trap_fresh_start_x2():
    # from a quench: the ageing bias is of order the steady-state occupation of traps that
    # outlive t_w, int_{t_w} f = t_w^(1-x) = 5e-4, well below sigma ~ 3e-3
    model = TrapModel(eps=2.0)
    kmc = RegionsKMC(model, 30_000, start="fresh", t_wait=2000.0, seed=11).compute()
    assert kmc.events.mean() == pytest.approx(2000.0 / model.mean_lifetime, rel=0.05)
    _check(model, kmc, factors=(0.2, 1.0, 3.0))


def test_trap_fresh_start_ages_near_x1():
    # at x = 1.1 a quenched system is far from stationary at t_w = 100: C is much lower
    model = TrapModel(eps=1.1)
    n = 30_000
    kmc = RegionsKMC(model, n, start="fresh", t_wait=100.0, seed=5).compute()
    t = 1000.0
    c_aged, err = kmc.correlation(t)
    assert model.correlation(t) - c_aged > 20 * err


@pytest.mark.parametrize("x,b,seed", [(1.1, 0.01, 21), (1.005, 0.01, 22), (0.5, 0.1, 23)])
def test_sgr_fresh_start_with_burn_in(x, b, seed):
    model = SGRModel(eps=x, b=b)
    kmc = RegionsKMC(model, 40_000, seed=seed).compute()
    assert kmc.t_wait == pytest.approx(default_wait(model))
    # after the burn-in no region is still in its first trap (p = 1e-9 per region)
    assert np.all(kmc.events > 0)
    _check(model, kmc)


def test_empirical_barriers_both_models():
    rng = np.random.default_rng(0)
    emp = EmpiricalBarriers(rng.exponential(1.0, 3000))
    trap = TrapModel(eps=1.6, barriers=emp)
    _check(trap, RegionsKMC(trap, 50_000, seed=31).compute())
    ramp = SGRModel(eps=0.9, b=0.02, barriers=emp)
    _check(ramp, RegionsKMC(ramp, 30_000, seed=32).compute())


def test_errors_and_guards():
    with pytest.raises(NoSteadyStateError):
        RegionsKMC(TrapModel(eps=0.8), 100, seed=0).compute()
    with pytest.raises(NoSteadyStateError):
        RegionsKMC(TrapModel(eps=2.0), 100, start="fresh")  # no finite default burn-in
    with pytest.raises(NotImplementedError):
        sample_stationary_residuals(SGRModel(eps=1.0, b=0.1), 10)
    k = RegionsKMC(TrapModel(eps=2.0), 100, seed=0)
    with pytest.raises(RuntimeError, match="compute"):
        k.correlation(1.0)
    with pytest.raises(RuntimeError, match="escapes"):
        RegionsKMC(TrapModel(eps=2.0), 1000, start="fresh", t_wait=1e4, max_events=1000).compute()
    with pytest.raises(ValueError):
        RegionsKMC(TrapModel(eps=2.0), 10, start="warm")


def test_reproducible_with_seed():
    a = RegionsKMC(SGRModel(eps=1.0, b=0.1), 500, seed=42).compute().residuals
    b = RegionsKMC(SGRModel(eps=1.0, b=0.1), 500, seed=42).compute().residuals
    np.testing.assert_array_equal(a, b)

"""SGR-like model with directed motion: closed forms, renewal identities, limits."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from scipy import integrate, special

from intercalate.analysis import sgr
from intercalate.analysis.sgr import SGRModel, exp1_scaled, sgr_caging_time
from intercalate.analysis.trap import (
    CallableBarriers,
    EmpiricalBarriers,
    TrapModel,
    trap_caging_time,
)

CASES = [(2.0, 0.1), (1.1, 0.01), (1.005, 0.01), (0.5, 0.1), (0.2, 0.01), (1.32, 1e-4)]


def test_doctests():
    assert doctest.testmod(sgr).failed == 0


def test_exp1_scaled():
    y = np.array([1e-300, 1e-6, 0.3, 2.0, 29.0, 30.0, 31.0, 80.0, 600.0])
    ref = np.exp(y) * special.exp1(y)
    np.testing.assert_allclose(exp1_scaled(y), ref, rtol=1e-14)
    # asymptotic series 1/y (1 - 1/y + 2/y^2 - 6/y^3) at large y
    for yy in (1e4, 1e8, 1e90):
        series = (1 - 1 / yy + 2 / yy**2 - 6 / yy**3) / yy
        assert exp1_scaled(yy) == pytest.approx(series, rel=1e-14)
    with pytest.raises(ValueError):
        exp1_scaled(0.0)


def _survival_direct(m, t):
    """S(t) = E[exp(-H(t, du))] with H from the hazard, by quadrature over du."""
    rho = m.barriers
    # the survivors sit near du* = eps ln(kappa (e^{bt/eps} - 1)): split the range there
    dstar = m.eps * math.log(m.kappa * math.expm1(m.b * t / m.eps))
    pts = [0.0] + [p for p in (dstar - 30 * m.eps, dstar, dstar + 30 * m.eps) if p > 0]
    return sum(
        integrate.quad(
            lambda du: float(rho.pdf(du)) * math.exp(-float(m.cumulative_hazard(t, du))),
            lo,
            hi,
            epsabs=0,
            epsrel=1e-11,
            limit=400,
        )[0]
        for lo, hi in zip(pts, pts[1:] + [math.inf], strict=True)
    )


@pytest.mark.parametrize("x,b", CASES)
def test_survival_closed_form(x, b):
    m = SGRModel(eps=x, b=b)
    for t in (0.1, 2.0, 30.0, 300.0):
        assert m.survival(t) == pytest.approx(_survival_direct(m, t), rel=1e-8, abs=1e-300)
    # hazard integrates to the cumulative hazard
    du, s = 1.7, 12.0
    h = integrate.quad(lambda v: m.hazard(v, du), 0, s, epsrel=1e-12)[0]
    assert m.cumulative_hazard(s, du) == pytest.approx(h, rel=1e-10)


@pytest.mark.parametrize("x,b", CASES)
def test_mean_lifetime_and_correlation_are_integrals_of_survival(x, b):
    m = SGRModel(eps=x, b=b)
    # the survival decays as exp(-x b t / eps) = exp(-b t/eps0): integrate to 60 e-folds
    t_end = 60.0 * m.eps / (x * b) + 200.0

    def tail(t):
        pts = np.unique(np.concatenate([[t], np.geomspace(max(t, 1e-3), t_end, 30)]))
        return sum(
            integrate.quad(m.survival, lo, hi, epsabs=0, epsrel=1e-11, limit=200)[0]
            for lo, hi in zip(pts[:-1], pts[1:], strict=True)
        ) + (integrate.quad(m.survival, 0, pts[0])[0] if t == 0 else 0.0)

    mean = tail(0.0)
    assert m.mean_lifetime == pytest.approx(mean, rel=1e-8)
    tau = m.caging_time()
    for t in (0.3 * tau, tau, 4 * tau):
        assert m.correlation(t) == pytest.approx(tail(t) / mean, rel=1e-7)
    assert m.correlation(tau) == pytest.approx(math.exp(-1), rel=1e-9)


@pytest.mark.parametrize("x,b", CASES)
def test_correlation_properties(x, b):
    m = SGRModel(eps=x, b=b)
    t = np.concatenate([[0.0], np.geomspace(1e-4, 1e5, 80)])
    c = m.correlation(t)
    assert c[0] == 1.0
    assert np.all(np.diff(c) <= 0) and np.all(np.diff(c)[c[1:] > 1e-300] < 0)
    assert np.all((c >= 0) & (c <= 1))
    assert m.has_steady_state


def test_steady_state_for_every_x_when_b_positive():
    for x in (0.05, 0.3, 0.9, 1.0, 1.2):
        tau = SGRModel(eps=x, b=0.05).caging_time()
        assert np.isfinite(tau) and tau > 0
    # tau increases as x decreases (colder, deeper effective traps)
    taus = sgr_caging_time(np.array([2.0, 1.5, 1.0, 0.7, 0.4]), 0.01)
    assert np.all(np.diff(taus) > 0)


def test_b_zero_is_trap_model():
    for x in (1.5, 3.0):
        s, t = SGRModel(eps=x, b=0.0), TrapModel(eps=x)
        tt = np.array([0.0, 1.0, 10.0])
        np.testing.assert_array_equal(s.correlation(tt), t.correlation(tt))
        assert s.caging_time() == t.caging_time()
        assert s.mean_lifetime == t.mean_lifetime


def test_trap_limit_b_to_zero_at_x2():
    # reachable at x = 2: the deviation shrinks ~ b ln(1/b); 1e-3 relative at b = 1e-4
    tau_trap = trap_caging_time(2.0)
    bs = np.array([1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-10])
    dev = np.abs(sgr_caging_time(2.0, bs) / tau_trap - 1)
    assert np.all(np.diff(dev) < 0)
    assert dev[3] < 1.5e-3 and dev[-1] < 1e-8
    # and the mean lifetime, C(t) at fixed t, follow
    m = SGRModel(eps=2.0, b=1e-8)
    assert m.mean_lifetime == pytest.approx(2.0, rel=1e-6)
    assert m.correlation(5.0) == pytest.approx(TrapModel(eps=2.0).correlation(5.0), rel=1e-6)


def test_trap_limit_is_extremely_slow_near_x1():
    # at x = 1.1 the ramp cuts the occupation tail ~ b^(x-1):
    # tau is 15% low at b = 1e-20, 2% at 1e-30
    tau_trap = trap_caging_time(1.1)
    assert sgr_caging_time(1.1, 1e-2) / tau_trap < 1e-3
    assert 0.8 < sgr_caging_time(1.1, 1e-20) / tau_trap < 0.9  # 15% low at b = 1e-20
    assert abs(sgr_caging_time(1.1, 1e-40) / tau_trap - 1) < 3e-3


def test_power_law_in_b_at_x_1p1():
    bs = np.geomspace(1e-3, 1e-1, 5)
    taus = sgr_caging_time(1.1, bs)
    slope, _ = np.polyfit(np.log(bs), np.log(taus), 1)
    assert slope == pytest.approx(-0.48, abs=0.02)
    # the local exponent drifts towards 0 as b -> 0 (tau saturates at the trap value)
    local = np.diff(np.log(taus)) / np.diff(np.log(bs))
    assert np.all(np.diff(local) < 0)


def test_barrier_objects_shared_and_consistent():
    x, b = 1.1, 0.02
    ref = SGRModel(eps=x, b=b)
    gen = SGRModel(eps=x, b=b, barriers=CallableBarriers(lambda u: np.exp(-u), tail_rate=1.0))
    t = np.array([0.0, 1.0, 10.0, 100.0])
    np.testing.assert_allclose(gen.correlation(t), ref.correlation(t), rtol=1e-8)
    assert gen.caging_time() == pytest.approx(ref.caging_time(), rel=1e-8)


def test_empirical_barriers_exact():
    rng = np.random.default_rng(5)
    du = rng.exponential(1.0, 40)
    emp = EmpiricalBarriers(du)
    m = SGRModel(eps=0.8, b=0.05, barriers=emp)

    def surv(t):  # sample mean of the per-trap survival
        return float(np.mean(np.exp(-m.cumulative_hazard(t, du))))

    mean = integrate.quad(surv, 0, 5000, limit=500, epsabs=0, epsrel=1e-11)[0]
    assert m.mean_lifetime == pytest.approx(mean, rel=1e-8)
    for t in (1.0, 10.0, 60.0):
        tail = integrate.quad(surv, t, 5000, limit=500, epsabs=0, epsrel=1e-11)[0]
        assert m.correlation(t) == pytest.approx(tail / mean, rel=1e-7)
    np.testing.assert_allclose(m.survival(np.array([0.5, 7.0])), [surv(0.5), surv(7.0)], 1e-12)


@pytest.mark.parametrize("x,b", [(1.1, 0.01), (0.5, 0.2), (1.5, 0.0)])
def test_sampled_lifetimes_follow_survival(x, b):
    m = SGRModel(eps=x, b=b)
    n = 200_000
    rng = np.random.default_rng(9)
    life = m.sample_lifetimes(m.barriers.sample(n, rng), rng)
    for t in (0.5, 3.0, 20.0, 150.0):
        s = m.survival(t)
        assert np.mean(life > t) == pytest.approx(s, abs=4.5 * math.sqrt(s * (1 - s) / n))


def test_relaxation_time():
    m = SGRModel(eps=1.1, b=0.01)
    t = m.relaxation_time(1e-9)
    assert m.survival(t) == pytest.approx(1e-9, rel=1e-6)


def test_trap_limit_deviation_scales_as_b_to_x_minus_1():
    # the ramp removes the occupation tail beyond lifetimes ~ 1/b: deviation ~ b^(x-1)
    x = 1.32
    tau_trap = trap_caging_time(x)
    b1, b2 = 1e-8, 1e-12
    d1, d2 = (1 - sgr_caging_time(x, b) / tau_trap for b in (b1, b2))
    assert math.log(d1 / d2) / math.log(b1 / b2) == pytest.approx(x - 1, abs=0.02)

"""Trap model: closed forms against independent quadrature, limits, and errors."""

from __future__ import annotations

import doctest
import math
import warnings

import numpy as np
import pytest
from scipy import integrate, special

from intercalate.analysis import trap
from intercalate.analysis.trap import (
    AccuracyWarning,
    CallableBarriers,
    EmpiricalBarriers,
    ExponentialBarriers,
    NoSteadyStateError,
    TrapModel,
    phi,
    trap_caging_time,
    trap_caging_time_asymptotic,
    trap_correlation,
)

FIG4A_X = (2.00, 1.32, 1.10, 1.06, 1.02)


def test_doctests():
    assert doctest.testmod(trap, optionflags=doctest.ELLIPSIS).failed == 0


def _phi_quad(a, z):
    """phi_a(z) = E[exp(-z e^{-u})], u ~ Exp(a), by quadrature in u (independent of scipy's
    incomplete gamma and Kummer functions)."""
    pts = [0.0, max(0.0, math.log(z)) if z > 0 else 0.0, math.inf]
    total = 0.0
    for lo, hi in zip(pts[:-1], pts[1:], strict=True):
        if hi > lo:
            total += integrate.quad(
                lambda u: a * math.exp(-a * u - z * math.exp(-u)),
                lo,
                hi,
                epsabs=0,
                epsrel=1e-12,
                limit=200,
            )[0]
    return total


@pytest.mark.parametrize("a", [1e-4, 0.02, 0.32, 1.0, 2.0, 7.5, 60.0])
@pytest.mark.parametrize("z", [0.0, 1e-8, 0.3, 1.0, 3.0, 40.0, 1e4, 1e12])
def test_phi_matches_quadrature(a, z):
    ref = 1.0 if z == 0 else _phi_quad(a, z)
    assert phi(a, z) == pytest.approx(ref, rel=1e-9, abs=1e-300)


def test_phi_limits_and_branches():
    # continuity across the series/incomplete-gamma switch at z = max(1, a + 1)
    for a in (0.3, 5.0, 40.0):
        z0 = max(1.0, a + 1.0)
        assert phi(a, z0 * (1 - 1e-12)) == pytest.approx(phi(a, z0 * (1 + 1e-12)), rel=1e-9)
    assert phi(2.0, math.inf) == 0.0
    assert phi(1.0, 1e300) == pytest.approx(1e-300, rel=1e-12)  # Gamma(2) z^-1
    with pytest.raises(ValueError):
        phi(0.0, 1.0)
    with pytest.raises(ValueError):
        phi(1.0, -1.0)


# ---------------------------------------------------------------------------- fresh traps
@pytest.mark.parametrize("x", [0.5, 1.0, 1.5, 3.0])
def test_lifetime_density(x):
    m = TrapModel(eps=x)
    # normalised on tau >= 1/omega0, with tail exponent -1-x
    norm = integrate.quad(m.lifetime_pdf, 1.0, math.inf, epsrel=1e-10)[0]
    assert norm == pytest.approx(1.0, rel=1e-8)
    t1, t2 = 1e3, 1e5
    slope = math.log(m.lifetime_pdf(t2) / m.lifetime_pdf(t1)) / math.log(t2 / t1)
    assert slope == pytest.approx(-1.0 - x, abs=1e-12)
    assert m.lifetime_pdf(0.5) == 0.0


@pytest.mark.parametrize("x", [0.6, 1.1, 2.0])
def test_survival_and_escape_density(x):
    m = TrapModel(eps=x)
    t = np.array([0.0, 0.01, 0.7, 3.0, 50.0, 1e4])
    s = m.survival(t)
    assert s[0] == 1.0 and np.all(np.diff(s) < 0)
    # S(t) = E[exp(-R t)] by direct quadrature over the barrier
    for ti, si in zip(t[1:], s[1:], strict=True):
        ref = integrate.quad(
            lambda du, ti=ti: math.exp(-du - ti * math.exp(-du / x)),
            0,
            math.inf,
            epsabs=0,
            epsrel=1e-11,
            points=None,
            limit=200,
        )[0]
        assert si == pytest.approx(ref, rel=1e-8)
    # psi = -dS/dt, normalised, tail t^(-1-x)
    h = 1e-6
    for ti in (0.5, 2.0, 30.0):
        fd = -(m.survival(ti * (1 + h)) - m.survival(ti * (1 - h))) / (2 * h * ti)
        assert m.escape_time_pdf(ti) == pytest.approx(fd, rel=1e-6)
    assert integrate.quad(m.escape_time_pdf, 0, math.inf, limit=200)[0] == pytest.approx(1, 1e-7)
    big = np.array([1e8, 1e10])
    slope = np.diff(np.log(m.escape_time_pdf(big))) / np.diff(np.log(big))
    assert slope[0] == pytest.approx(-1.0 - x, abs=1e-6)


# ---------------------------------------------------------------------------- steady state
@pytest.mark.parametrize("x", FIG4A_X)
def test_mean_lifetime_and_correlation_renewal_formula(x):
    m = TrapModel(eps=x)
    assert m.mean_lifetime == pytest.approx(x / (x - 1.0), rel=1e-14)
    big = 1e200  # beyond it S(s) = Gamma(x+1) s^-x up to exp(-s): tail added in closed form
    tail_big = math.gamma(x + 1) * big ** (1 - x) / (x - 1)
    for t in (0.3, 4.0, 200.0):
        # C(t) = (1/<T>) int_t^inf S, by quadrature of the survival in log time
        body = integrate.quad(
            lambda v: m.survival(math.exp(v)) * math.exp(v),
            math.log(t),
            math.log(big),
            limit=500,
            epsabs=0,
            epsrel=1e-11,
        )[0]
        assert m.correlation(t) == pytest.approx((body + tail_big) / m.mean_lifetime, rel=1e-8)


@pytest.mark.parametrize("x", FIG4A_X)
def test_correlation_limits(x):
    m = TrapModel(eps=x)
    t = np.geomspace(1e-6, 1e12, 400)
    c = m.correlation(t)
    assert m.correlation(0.0) == 1.0
    assert np.all(np.diff(c) < 0)
    assert np.all((c > 0) & (c < 1))
    # power-law tail Gamma(x) (omega0 t)^(1-x)
    tt = 1e12
    assert m.correlation(tt) == pytest.approx(math.gamma(x) * tt ** (1 - x), rel=1e-9)
    tau = m.caging_time()
    assert m.correlation(tau) == pytest.approx(math.exp(-1), rel=1e-10)


def test_correlation_tends_to_one_as_x_to_one():
    t = 1e3
    vals = [trap_correlation(t, 1 + a) for a in (0.3, 0.1, 0.03, 0.01, 1e-3, 1e-5)]
    assert np.all(np.diff(vals) > 0)
    assert vals[-1] > 1 - 1e-4
    # small-a expansion: C = 1 - a (ln z + gamma_E + E1(z)) + O(a^2)
    a = 1e-5
    pred = 1 - a * (math.log(t) + np.euler_gamma + special.exp1(t))
    assert trap_correlation(t, 1 + a) == pytest.approx(pred, abs=1e-8)


def test_occupation_pdf_eq5():
    for x in (1.1, 1.5, 3.0):
        m = TrapModel(eps=x)
        norm = integrate.quad(m.occupation_pdf, 1.0, math.inf, limit=400, epsrel=1e-10)[0]
        assert norm == pytest.approx(1.0, rel=1e-6)
        # f(tau) ~ tau^-x
        r = m.occupation_pdf(1e6) / m.occupation_pdf(1e3)
        assert math.log(r) / math.log(1e3) == pytest.approx(-x, abs=1e-12)
        # and C(t) = int f(tau) exp(-t/tau) dtau
        t = 5.0
        ct = integrate.quad(
            lambda v, m=m, t=t: m.occupation_pdf(math.exp(v)) * math.exp(v - t * math.exp(-v)),
            0,
            700.0,
            limit=400,
            epsrel=1e-10,
        )[0]
        ct += math.exp((1 - x) * 700.0)  # tail beyond tau = e^700, where exp(-t/tau) = 1
        assert ct == pytest.approx(m.correlation(t), rel=1e-7)


@pytest.mark.parametrize("x", [1.0, 0.99, 0.5])
def test_no_steady_state_for_x_at_most_one(x):
    m = TrapModel(eps=x)
    for call in (
        lambda: m.correlation(1.0),
        lambda: m.caging_time(),
        lambda: m.mean_lifetime,
        lambda: m.occupation_pdf(2.0),
        lambda: trap_correlation(1.0, x),
        lambda: trap_caging_time(x),
    ):
        with pytest.raises(NoSteadyStateError, match="no steady state"):
            call()
    assert not m.has_steady_state
    assert 0 < m.survival(10.0) < 1  # the fresh-trap survival is fine in the glass


def test_general_density_path_matches_closed_forms():
    for x in (2.0, 1.32, 1.1):
        m = TrapModel(eps=x)
        g = TrapModel(eps=x, barriers=CallableBarriers(lambda u: 3.0 * np.exp(-u), tail_rate=1))
        t = np.array([0.0, 0.2, 3.0, 80.0, 1e5])
        np.testing.assert_allclose(g.survival(t), m.survival(t), rtol=1e-8)
        np.testing.assert_allclose(g.escape_time_pdf(t), m.escape_time_pdf(t), rtol=1e-8)
        np.testing.assert_allclose(g.correlation(t), m.correlation(t), rtol=1e-8)
        assert g.mean_lifetime == pytest.approx(m.mean_lifetime, rel=1e-9)
        assert g.caging_time() == pytest.approx(m.caging_time(), rel=1e-9)
    bad = TrapModel(eps=0.9, barriers=CallableBarriers(lambda u: np.exp(-u), tail_rate=1.0))
    with pytest.raises(NoSteadyStateError):
        bad.correlation(1.0)


def test_callable_density_other_shape():
    # Gamma(2) barriers: rho = u e^-u; C(t) against a direct double-check by quadrature
    rho = CallableBarriers(lambda u: u * np.exp(-u), tail_rate=1.0)
    assert rho.mean == pytest.approx(2.0, rel=1e-9)
    m = TrapModel(eps=1.5, barriers=rho)
    mean = integrate.quad(lambda u: u * math.exp(-u + u / 1.5), 0, math.inf)[0]
    assert m.mean_lifetime == pytest.approx(mean, rel=1e-8)
    t = 7.0
    num = integrate.quad(lambda u: u * math.exp(-u + u / 1.5 - t * math.exp(-u / 1.5)), 0, 400)[0]
    assert m.correlation(t) == pytest.approx(num / mean, rel=1e-7)
    s = rho.sample(200_000, rng=3)
    assert s.mean() == pytest.approx(2.0, abs=5 * math.sqrt(2.0 / 2e5))


def test_empirical_barriers_exact_sample_means():
    du = np.array([0.0, 0.4, 1.3, 2.2])
    m = TrapModel(eps=0.8, barriers=EmpiricalBarriers(du, min_effective=1.0))
    taus = np.exp(du / 0.8)
    assert m.mean_lifetime == pytest.approx(taus.mean(), rel=1e-14)
    t = np.array([0.0, 0.5, 3.0, 40.0])
    ref = (taus[None, :] * np.exp(-t[:, None] / taus[None, :])).sum(1) / taus.sum()
    np.testing.assert_allclose(m.correlation(t), ref, rtol=1e-13)
    np.testing.assert_allclose(
        m.survival(t), np.exp(-t[:, None] / taus[None, :]).mean(1), rtol=1e-13
    )
    assert m.correlation(m.caging_time()) == pytest.approx(math.exp(-1), rel=1e-10)
    assert m.has_steady_state  # finite sample: always (the deepest trap is finite)
    with pytest.raises(TypeError):
        m.lifetime_pdf(2.0)


def test_empirical_barriers_converge_to_exponential():
    # a large exponential sample reproduces the closed form where the tail is well sampled
    rng = np.random.default_rng(11)
    emp = EmpiricalBarriers(rng.exponential(1.0, 400_000))
    m, e = TrapModel(eps=3.0), TrapModel(eps=3.0, barriers=emp)
    assert e.x == pytest.approx(3.0, rel=0.01)
    assert e.caging_time() == pytest.approx(m.caging_time(), rel=0.02)


def test_empirical_warns_when_few_traps_dominate():
    rng = np.random.default_rng(0)
    emp = EmpiricalBarriers(rng.exponential(1.0, 1000))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        TrapModel(eps=3.0, barriers=emp).correlation(1.0)
    with pytest.warns(AccuracyWarning, match="deepest few barriers"):
        TrapModel(eps=0.3, barriers=emp).correlation(1.0)


# ---------------------------------------------------------------------------- caging time
def test_caging_time_values_and_x2_closed_form():
    # x = 2: C(t) = (1 - e^-z)/z
    tau2 = trap_caging_time(2.0)
    assert (1 - math.exp(-tau2)) / tau2 == pytest.approx(math.exp(-1), rel=1e-13)
    taus = trap_caging_time(np.array(FIG4A_X))
    assert np.all(np.diff(taus) > 0)  # grows as x -> 1
    assert taus[-1] > 1e21


@pytest.mark.parametrize("x", [1.1, 1.06, 1.02, 1.01])
def test_caging_time_asymptotic_form(x):
    tau = trap_caging_time(x)
    # (e Gamma(x))^(1/(x-1)) is exact up to Q(x-1, tau), exponentially small
    assert trap_caging_time_asymptotic(x) == pytest.approx(tau, rel=1e-9)
    # the leading essential singularity exp(1/(x-1) - gamma_E), next order exp(pi^2 a/12)
    a = x - 1
    lead = trap_caging_time_asymptotic(x, leading=True)
    assert tau / lead == pytest.approx(math.exp(math.pi**2 * a / 12), rel=3 * a * a)


def test_caging_time_overflow_is_reported():
    with pytest.warns(AccuracyWarning, match="overflows"):
        assert trap_caging_time(1.001) == math.inf
    lt = TrapModel(eps=1.001).log_caging_time()
    assert lt == pytest.approx(1000 - np.euler_gamma, abs=0.01)
    # omega0 scales time
    assert TrapModel(eps=1.5, omega0=4.0).caging_time() == pytest.approx(
        trap_caging_time(1.5) / 4.0, rel=1e-12
    )


def test_scale_eps0():
    # only x = eps/eps0 matters (times in 1/omega0)
    a = TrapModel(eps=3.0, barriers=ExponentialBarriers(2.0))
    b = TrapModel(eps=1.5)
    assert a.x == b.x == 1.5
    assert a.caging_time() == pytest.approx(b.caging_time(), rel=1e-14)


def test_empirical_accepts_barrier_sample_objects_and_eps0():
    class Sample:  # duck type of intercalate.analysis.barriers.BarrierSample
        values = np.array([0.0, 0.2, 0.9, 1.7])

    emp = EmpiricalBarriers(Sample(), eps0=0.5)
    assert emp.eps0 == 0.5 and emp.mean == pytest.approx(0.7)
    assert TrapModel(eps=1.0, barriers=emp).x == 2.0
    with pytest.raises(ValueError):
        EmpiricalBarriers([1.0, -0.1])
    with pytest.raises(ValueError):
        EmpiricalBarriers([1.0])


def test_divergent_mean_lifetime_detected_without_tail_rate():
    # no tail_rate given: the divergence of E[1/R] itself is detected and reported
    for eps in (0.9, 1.0):
        m = TrapModel(eps=eps, barriers=CallableBarriers(lambda u: np.exp(-u)))
        assert not m.has_steady_state
        with pytest.raises(NoSteadyStateError, match="does not converge"):
            m.correlation(1.0)
    ok = TrapModel(eps=2.0, barriers=CallableBarriers(lambda u: np.exp(-u)))
    assert ok.mean_lifetime == pytest.approx(2.0, rel=1e-9)

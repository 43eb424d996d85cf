"""The power law with a cutoff against the exponential (`intercalate.analysis.tail_models`)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, special

from intercalate.analysis.tail_models import (
    compare_tail_models,
    fit_power_law_cutoff,
    log_upper_gamma,
)


def power_law_cutoff_sample(rng, n, alpha, s, xmin):
    """``x**-alpha exp(-x/s)`` on ``x > xmin`` (alpha > 1): power law thinned by the cutoff."""
    out = np.zeros(0)
    while out.size < n:
        x = xmin * (1 - rng.random(4 * n)) ** (-1 / (alpha - 1))
        out = np.concatenate([out, x[rng.random(x.size) < np.exp(-(x - xmin) / s)]])
    return out[:n]


# --------------------------------------------------------------------------------------------
# power law with cutoff
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("z", [1e-9, 1e-3, 0.3, 1.0, 2.5, 40.0, 900.0, 1e6])
def test_log_upper_gamma_closed_forms(z):
    sq = math.sqrt(z)
    cases = {
        1.0: math.exp(-z),
        0.0: special.exp1(z),
        -1.0: math.exp(-z) / z - special.exp1(z),
        0.5: math.sqrt(math.pi) * special.erfc(sq),
        -0.5: 2 * math.exp(-z) / sq - 2 * math.sqrt(math.pi) * special.erfc(sq),
        3.0: 2 * math.exp(-z) * (1 + z + z * z / 2),
    }
    for a, ref in cases.items():
        if ref > 1e-250 and (a != -0.5 or z < 100):  # closed forms lose digits there
            assert log_upper_gamma(a, z) == pytest.approx(math.log(ref), rel=1e-9, abs=1e-9)
    # recurrence Gamma(a + 1, z) = a Gamma(a, z) + z**a exp(-z); for a = -2.7 < 0 it reads
    # Gamma(a + 1, z) + |a| Gamma(a, z) = z**a exp(-z), compared in log space
    a = -2.7
    lhs = np.logaddexp(log_upper_gamma(a + 1, z), math.log(-a) + log_upper_gamma(a, z))
    assert lhs == pytest.approx(a * math.log(z) - z, rel=1e-9, abs=1e-9)


def test_log_upper_gamma_against_mpmath():
    import mpmath  # part of the [test] extra: an independent arbitrary-precision check

    mpmath.mp.dps = 40
    for a in (-30.0, -4.5, -1.0, -1e-9, 0.0, 0.7, 6.0):
        for z in (1e-12, 1e-4, 0.5, 1.0, 7.0, 300.0, 1e5):
            ref = float(mpmath.log(mpmath.gammainc(a, z)))
            assert log_upper_gamma(a, z) == pytest.approx(ref, rel=1e-11, abs=1e-11)


@pytest.mark.parametrize(
    "alpha,s,u",
    [(1.5, 20.0, 1.0), (0.5, 2.0, 0.3), (1.0, 5.0, 0.1), (-1.5, 0.7, 2.0), (2.5, 3.0, 1e-3)],
)
def test_cutoff_model_is_normalised(alpha, s, u):
    """The fitted model's density integrates to 1 on du > u_min, for alpha below and above 1."""
    rng = np.random.default_rng(0)
    x = u + rng.exponential(s, 400)
    fit = fit_power_law_cutoff(x, u_min=u)
    pdf = lambda v: math.exp(float(fit.logpdf(v)))  # noqa: E731
    lam = 0.0 if math.isinf(fit.s) else 1 / fit.s
    upper = u + 60 / lam if lam > 0 else np.inf
    total, _ = integrate.quad(pdf, u, upper, points=[u * 1.01, u * 2, u * 10], limit=400)
    assert total == pytest.approx(1.0, rel=1e-6)


def test_cutoff_fit_recovers_parameters():
    rng = np.random.default_rng(31)
    x = power_law_cutoff_sample(rng, 6000, alpha=1.5, s=20.0, xmin=1.0)
    fit = fit_power_law_cutoff(x, u_min=1.0)
    assert fit.alpha == pytest.approx(1.5, abs=0.1)
    assert fit.s == pytest.approx(20.0, rel=0.3)
    # gamma data on du > 0: du**(k-1) exp(-du/theta) is the cutoff model with alpha = 1 - k
    g = rng.gamma(3.0, 0.5, 4000)
    gf = fit_power_law_cutoff(g, u_min=0.0)
    assert gf.alpha == pytest.approx(-2.0, abs=0.2)
    assert gf.s == pytest.approx(0.5, rel=0.1)


def test_model_comparison_prefers_exponential_for_exponential_data():
    rng = np.random.default_rng(41)
    m = compare_tail_models(rng.exponential(1.0, 2000), n_sim=40, seed=1)
    assert m.preferred == "exponential"
    assert m.lr >= 0
    assert m.cutoff.alpha == pytest.approx(0.0, abs=0.3)
    assert m.aic["exponential"] < m.aic["power_law"]
    assert m.vuong > 0  # the exponential beats the pure power law
    assert m.lr_pvalue_sim is not None and m.pvalue == m.lr_pvalue_sim


def test_model_comparison_is_not_fooled_by_power_laws():
    rng = np.random.default_rng(42)
    pure = rng.pareto(1.5, 2000) + 1.0  # density ~ du**-2.5
    m = compare_tail_models(pure)
    assert m.preferred == "power_law_cutoff"
    assert m.lr_pvalue < 1e-6
    assert m.cutoff.alpha > 1.5
    assert m.vuong < 0 and m.vuong_pvalue < 1e-3  # the pure power law beats the exponential
    cut = power_law_cutoff_sample(rng, 2000, alpha=1.5, s=20.0, xmin=1.0)
    m = compare_tail_models(cut)
    assert m.preferred == "power_law_cutoff"
    assert m.aic["power_law_cutoff"] < m.aic["exponential"]

"""Barrier statistics on samples whose answers are known."""

from __future__ import annotations

import csv
import io
import math
import sqlite3
import warnings

import numpy as np
import pytest
from scipy import integrate, special

from intercalate.analysis.barriers import (
    BarrierSample,
    analyze_barriers,
    as_columns,
    barrier_density,
    bootstrap_tail,
    clean_barriers,
    compare_tail_models,
    fit_exponential_tail,
    fit_power_law_cutoff,
    log_upper_gamma,
    prepare_barriers,
    survey_arrays,
    tail_goodness_of_fit,
    threshold_scan,
)


def power_law_cutoff_sample(rng, n, alpha, s, xmin):
    """``x**-alpha exp(-x/s)`` on ``x > xmin`` (alpha > 1): power law thinned by the cutoff."""
    out = np.zeros(0)
    while out.size < n:
        x = xmin * (1 - rng.random(4 * n)) ** (-1 / (alpha - 1))
        out = np.concatenate([out, x[rng.random(x.size) < np.exp(-(x - xmin) / s)]])
    return out[:n]


# --------------------------------------------------------------------------------------------
# input handling
# --------------------------------------------------------------------------------------------


def test_prepare_barriers_zeros_negatives_and_failures():
    du = [0.5, 0.0, 3e-9, -4e-9, np.nan, np.inf, 1.5, -0.2]
    with pytest.warns(RuntimeWarning, match="1 barriers below"):
        s = prepare_barriers(du)
    assert s.n_input == 8
    assert s.n_nonfinite == 2
    assert s.n_negative == 1
    assert s.n_zero == 3  # 0, 3e-9 and -4e-9 are "no barrier"
    np.testing.assert_array_equal(s.values, [0.5, 0.0, 0.0, 0.0, 1.5])
    assert s.mean == pytest.approx(2.0 / 5)  # zeros count in <du>
    np.testing.assert_array_equal(s.positive, [0.5, 1.5])
    assert prepare_barriers(s) is s


def test_prepare_barriers_mask_and_clean_barriers():
    du = np.array([1.0, 2.0, 1e-12, 4.0])
    s = prepare_barriers(du, mask=[True, False, True, True])
    np.testing.assert_array_equal(s.values, [1.0, 0.0, 4.0])
    v, keep = clean_barriers(np.array([1.0, np.nan, 1e-10]))
    np.testing.assert_array_equal(keep, [True, False, True])
    assert v[2] == 0.0
    with pytest.raises(ValueError, match="mask"):
        prepare_barriers(du, mask=[True])


def test_as_columns_reads_every_table_form():
    text = "barrier,Q_S,status,clean\n0.5,1,ok,True\n,2,failed,false\n1.5,-1,flagged,FALSE\n"
    rows = list(csv.DictReader(io.StringIO(text)))
    cols = as_columns(rows)
    np.testing.assert_array_equal(cols["barrier"], [0.5, np.nan, 1.5])
    np.testing.assert_array_equal(cols["Q_S"], [1.0, 2.0, -1.0])
    assert cols["clean"].dtype == bool and cols["clean"].tolist() == [True, False, False]
    assert cols["status"].tolist() == ["ok", "failed", "flagged"]

    rec = np.array([(0.5, 1), (1.5, -1)], dtype=[("barrier", float), ("Q_S", int)])
    assert as_columns(rec)["Q_S"].tolist() == [1, -1]

    con = sqlite3.connect(":memory:")
    con.row_factory = sqlite3.Row
    con.execute("create table t (barrier real, Q_S integer)")
    con.executemany("insert into t values (?, ?)", [(0.5, 1), (None, 2)])
    cols = as_columns(con.execute("select * from t").fetchall())
    np.testing.assert_array_equal(cols["barrier"], [0.5, np.nan])

    assert as_columns({"a": [1, 2]})["a"].tolist() == [1, 2]
    assert as_columns({"a": [1], "b": [2]}, names=["b", "c"]).keys() == {"b"}
    # 0/1 text stays numeric; text that is neither numbers nor booleans stays text
    assert as_columns({"n": ["0", "1"]})["n"].tolist() == [0.0, 1.0]
    assert as_columns({"j": ['{"a": 1}', "x"]})["j"].dtype.kind == "U"
    with pytest.raises(TypeError):
        as_columns([1, 2, 3])


def test_survey_arrays_split_clean_and_valid():
    table = {
        "barrier": np.array([0.1, np.nan, 0.3, 0.4]),
        "Q_S": np.array([0.0, 1.0, 2.0, 0.0]),
        "L": np.array([0.5, 0.6, 0.7, 0.8]),
        "status": np.array(["ok", "failed", "flagged", "ok"]),
    }
    a = survey_arrays(table)
    assert a["valid"].tolist() == [True, False, True, True]
    assert a["clean"].tolist() == [True, False, False, True]  # no path flags: by status
    assert set(a) == {"du", "q_s", "L", "valid", "clean"}
    # the barrier task writes the path flags into the JSON extra column
    table["status"] = np.array(["ok", "failed", "ok", "ok"])
    table["extra"] = np.array(
        ['{"flagged": false, "n_collapsed": 0}', "", '{"flagged": true}', '{"n_collapsed": 2}']
    )
    a = survey_arrays(table)
    assert a["flagged"].tolist() == [False, False, True, True]
    assert a["clean"].tolist() == [True, False, False, False]
    # or a boolean column (or SQLite's 0/1)
    table["flagged"] = np.array([False, False, False, True])
    assert survey_arrays(table)["clean"].tolist() == [True, False, True, False]
    table["flagged"] = np.array([0, 0, 0, 1])
    assert survey_arrays(table)["clean"].tolist() == [True, False, True, False]
    # without a Q_S column, Q_S comes from the end cells' side numbers (-1: missing)
    z = survey_arrays({"barrier": [0.1, 0.2, 0.3], "Z_S1": [5, 7, -1], "Z_S2": [5, 6, 6]})
    np.testing.assert_array_equal(z["q_s"], [2.0, -1.0, np.nan])
    b = survey_arrays({"du": [1.0, np.nan]}, du="du")
    assert b["valid"].tolist() == [True, False] and b["clean"].tolist() == [True, False]
    with pytest.raises(KeyError):
        survey_arrays({"x": [1.0]})


def test_barrier_density_is_normalised_to_the_whole_sample():
    rng = np.random.default_rng(0)
    du = rng.exponential(2.0, 5000)
    du[:500] = 0.0
    h = barrier_density(du, bins=40)
    assert h.scale == pytest.approx(du.mean())
    assert np.sum(h.density * h.widths) == pytest.approx(1.0)
    hl = barrier_density(du, bins=20, log_bins=True)
    # zeros fall outside logarithmic bins but still count in n
    assert np.sum(hl.density * hl.widths) == pytest.approx(0.9)
    assert np.all(hl.centers > hl.edges[:-1]) and np.all(hl.centers < hl.edges[1:])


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


# --------------------------------------------------------------------------------------------
# the whole analysis
# --------------------------------------------------------------------------------------------


def test_analyze_barriers_reports_both_ways():
    rng = np.random.default_rng(51)
    n = 1200
    du = 0.18 + rng.exponential(1.0, n)
    clean = rng.random(n) > 0.3  # about three paths in ten flagged
    du[5] = np.nan  # a failed path
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rep = analyze_barriers(du, clean=clean, n_boot=200, n_sim=50, n_sim_lr=10, seed=1)
    assert set(rep.results) == {"all", "clean"}
    assert rep.n_paths == n - 1
    assert rep.n_flagged == int(np.sum(~clean & np.isfinite(du)))
    assert rep["clean"].fit.n == int(np.sum(clean & np.isfinite(du)))
    assert rep["all"].fit.n == n - 1
    for r in rep.results.values():
        assert r.bootstrap.contains(1.18)
    text = rep.summary()
    assert "c = " in text and "95% interval" in text
    assert "passive T1" in text and "non-finite" in text
    assert str(rep) == text
    alone = analyze_barriers(du, n_boot=50, n_sim=20, n_sim_lr=0, seed=2)
    assert set(alone.results) == {"all"} and alone.n_flagged == 0


def test_bootstrap_is_reproducible_with_seed():
    rng = np.random.default_rng(61)
    du = rng.exponential(1.0, 400)
    a = bootstrap_tail(du, n_boot=100, seed=7)
    b = bootstrap_tail(du, n_boot=100, seed=7)
    np.testing.assert_array_equal(a.c_samples, b.c_samples)
    assert isinstance(prepare_barriers(du), BarrierSample)
    with pytest.raises(ValueError):
        bootstrap_tail(du, level=1.5)

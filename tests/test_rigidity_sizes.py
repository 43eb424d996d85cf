"""Finite-size analysis: crossings, level points and the scaling collapse on synthetic data,
and the series read from a real (small) sweep."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import erfc

from intercalate.analysis.rigidity_barriers import RIGID_G_TOL
from intercalate.analysis.rigidity_sizes import (
    SizeSeries,
    collapse,
    collapse_quality,
    crossing,
    level_point,
    size_series,
)
from intercalate.survey.sweep import Sweep

P0 = np.round(np.arange(3.70, 3.9001, 0.01), 3)
P_STAR, A = 3.82, 0.4


def master(p0, n):
    """Probability of being rigid: a step at P_STAR sharpening as N**A."""
    return 0.5 * erfc((p0 - P_STAR) * n**A / 0.2)


def bernoulli_series(n, tissues, seed):
    rng = np.random.default_rng(seed)
    # each tissue has its own transition point: rigid below it (a monotone step per tissue)
    u = rng.random(tissues)
    grid = np.linspace(3.5, 4.2, 20001)
    cdf = 1 - master(grid, n)
    own = np.interp(u, cdf, grid)
    return SizeSeries(n, P0, (P0[None, :] < own[:, None]).astype(float), None, "rigid")


def test_collapse_recovers_the_transition_and_the_exponent_of_exact_curves():
    # a fine grid: linear interpolation of the master curve is then exact enough
    fine = np.round(np.arange(3.70, 3.9001, 0.002), 4)
    series = [SizeSeries(n, fine, [master(fine, n)], None, "exact") for n in (64, 256, 1024)]
    est = collapse(series, steps=(71, 41), n_boot=0)
    assert est.p0_star == pytest.approx(P_STAR, abs=est.details["p0_step"])
    assert est.exponent == pytest.approx(A, abs=est.details["exponent_step"])
    assert est.quality < 1e-3
    # a wrong point or exponent collapses worse
    q_true, _ = collapse_quality([(s.n_cells, s.p0, s.mean(), s.se()) for s in series], P_STAR, A)
    q_off, _ = collapse_quality(
        [(s.n_cells, s.p0, s.mean(), s.se()) for s in series], P_STAR + 0.02, A
    )
    assert q_off > 100 * max(q_true, 1e-12)


def test_a_collapse_whose_best_point_is_the_end_of_the_search_says_it_is_not_located():
    fine = np.round(np.arange(3.70, 3.9001, 0.002), 4)
    series = [SizeSeries(n, fine, [master(fine, n)], None, "exact") for n in (64, 256, 1024)]
    inside = collapse(series, steps=(71, 41), n_boot=0)
    assert inside.details["at_bound"] is False
    # the true point 3.82 lies beyond a search range that stops at 3.80: its end is the best
    short = collapse(series, p0_range=(3.70, 3.80), steps=(51, 41), n_boot=0)
    assert short.p0_star == pytest.approx(3.80) and short.details["at_bound"] is True
    # the study's report (the committed JSON) with this collapse: the table says so
    import json
    from pathlib import Path

    from intercalate.scene.readme import render_rigidity

    doc = Path(__file__).resolve().parents[1] / "docs" / "guide" / "rigidity_sizes.json"
    report = json.loads(doc.read_text())
    report["collapses"] = [{**vars_of(short), "observable": "rigid"}]
    line = next(x for x in render_rigidity(report).splitlines() if "collapse of rigid" in x)
    assert "not located: best 3.800, at the end of the search range" in line
    report["collapses"] = [{**vars_of(inside), "observable": "rigid"}]
    line = next(x for x in render_rigidity(report).splitlines() if "collapse of rigid" in x)
    assert "not located" not in line and f"{inside.p0_star:.3f}" in line
    assert inside.details["flat"] is False
    # one size measured only where its curve is 0 fits any p0*: said, not a number
    zero = SizeSeries(256, fine[:20], [np.zeros(20)], None, "exact")
    flat = collapse([series[0], zero], steps=(21, 11), n_boot=0)
    assert flat.details["flat"] is True
    report["collapses"] = [{**vars_of(flat), "observable": "frac_zero"}]
    line = next(x for x in render_rigidity(report).splitlines() if "collapse of frac_zero" in x)
    assert "not located: a size's curve is constant where measured" in line


def vars_of(est):
    return {
        "sizes": list(est.sizes),
        "p0_star": est.p0_star,
        "p0_star_ci": list(est.p0_star_ci),
        "exponent": est.exponent,
        "exponent_ci": list(est.exponent_ci),
        "quality": est.quality,
        "n_pairs": est.n_pairs,
        "n_boot": est.n_boot,
        **est.details,
    }


def test_collapse_interval_covers_the_truth_with_sampled_tissues():
    series = [
        bernoulli_series(n, t, seed) for n, t, seed in ((64, 80, 1), (256, 60, 2), (1024, 40, 3))
    ]
    est = collapse(series, steps=(29, 21), n_boot=30, seed=4)
    lo, hi = est.p0_star_ci
    step = est.details["p0_step"]
    assert lo - step <= P_STAR <= hi + step
    assert hi - lo < 0.06  # and it says something
    assert est.exponent_ci[0] - est.details["exponent_step"] <= A


def test_crossing_of_two_sizes_and_its_absence():
    rng = np.random.default_rng(0)
    noise = 0.002 * rng.standard_normal((30, P0.size))
    a = SizeSeries(64, P0, 0.5 - 2.0 * (P0 - 3.81) + noise, None, "y")
    b = SizeSeries(256, P0, 0.5 - 6.0 * (P0 - 3.81) + noise[::-1], None, "y")
    c = crossing(a, b, n_boot=200)
    assert c.value == pytest.approx(3.81, abs=0.002)
    assert c.ci[0] < 3.81 < c.ci[1] and c.fraction > 0.95
    far = SizeSeries(256, P0, 5.0 + noise, None, "y")
    none = crossing(a, far, n_boot=50)
    assert np.isnan(none.value) and none.fraction == 0.0
    assert "none" in str(none)


def test_level_point_of_a_fraction():
    s = bernoulli_series(256, 400, 5)
    est = level_point(s, 0.5, n_boot=200)
    assert est.value == pytest.approx(P_STAR, abs=0.01)
    assert est.ci[0] <= est.value <= est.ci[1]


def test_series_validation():
    with pytest.raises(ValueError, match="shape"):
        SizeSeries(64, P0, np.zeros((2, 3)), None)
    with pytest.raises(ValueError, match="increase"):
        SizeSeries(64, P0[::-1], np.zeros((2, P0.size)), None)
    with pytest.raises(ValueError, match="two sizes"):
        collapse([bernoulli_series(64, 5, 0)])


def test_series_from_a_sweep_match_its_summaries(tmp_path):
    sw = Sweep({"p0": [3.70, 3.80]}, n_cells=16, seeds=2, edges_per_tissue=3, settings={"K": 4})
    res = sw.run(tmp_path / "s.sqlite", executor="serial", progress=False)
    g = size_series(res, "G")
    assert g.values.shape == (2, 2) and list(g.seeds) == [1, 2]
    np.testing.assert_allclose(g.mean(), res.column("mean_G"), rtol=1e-12)
    assert np.all(g.values > RIGID_G_TOL)  # rigid below the transition
    assert np.all(np.diff(g.values, axis=1) < 0)  # and softer at the larger p0
    rigid = size_series(res, "rigid")
    np.testing.assert_array_equal(rigid.mean(), res.column("n_rigid") / res.column("n_G"))
    du = size_series(res, "mean_du")
    for j, p in enumerate(res):
        if all(t.valid.sum() == 3 for t in p.tissues):
            assert du.mean()[j] == pytest.approx(p.mean_du, rel=1e-12)
    with pytest.raises(ValueError, match="unknown observable"):
        size_series(res, "q")


def test_the_two_largest_sizes_collapse_where_a_small_size_off_scaling_spoils_all_three():
    from intercalate.analysis.rigidity_sizes import collapse_groups

    assert collapse_groups([1024, 64, 256]) == [[64, 256, 1024], [256, 1024]]
    assert collapse_groups([256, 64]) == [[64, 256]] and collapse_groups([64]) == []
    fine = np.round(np.arange(3.70, 3.9001, 0.002), 4)
    # the smallest size's step sits 0.03 higher (a correction to scaling); the two largest
    # follow the master curve
    off = SizeSeries(64, fine, [master(fine - 0.03, 64)], None, "exact")
    big = [SizeSeries(n, fine, [master(fine, n)], None, "exact") for n in (256, 1024)]
    every = collapse([off, *big], steps=(71, 41), n_boot=0)
    two = collapse(big, steps=(71, 41), n_boot=0)
    assert two.p0_star == pytest.approx(P_STAR, abs=two.details["p0_step"])
    assert two.quality < 1e-3 < every.quality
    assert abs(every.p0_star - P_STAR) > two.details["p0_step"]


def test_the_grid_collapse_quality_equals_the_pointwise_one():
    from intercalate.analysis.rigidity_sizes import collapse_quality_grid

    series = [bernoulli_series(n, t, s) for n, t, s in ((64, 30, 1), (256, 20, 2), (1024, 8, 3))]
    curves = [(s.n_cells, s.p0, s.mean(), s.se()) for s in series]
    y = curves[1][2].copy()
    y[[0, 7]] = np.nan  # a point not measured
    curves[1] = (256, curves[1][1], y, curves[1][3])
    grid = np.linspace(3.70, 3.95, 26)
    # (with floor 0 a point where both standard errors vanish divides by ~0: ill-conditioned,
    # so the exact comparison is done with the report's floor and with smooth curves)
    smooth = [(n, P0, master(P0, n), 0.01 + 0.0 * P0) for n in (64, 256, 1024)]
    for cs, floor in ((curves, 0.02), (curves, 0.1), (smooth, 0.0)):
        for a in (0.0, 0.3, 1.0):
            q, n = collapse_quality_grid(cs, grid, a, floor)
            for k, p in enumerate(grid):
                q1, n1 = collapse_quality(cs, p, a, floor)
                assert n[k] == n1
                if n1:
                    assert q[k] == pytest.approx(q1, rel=1e-10)
                else:
                    assert np.isnan(q[k]) and np.isnan(q1)
    # a grid beyond every curve: no pair, NaN
    q, n = collapse_quality_grid(curves[:2], np.array([10.0]), 1.0)
    assert n[0] == 0 and np.isnan(q[0]) and np.isnan(collapse_quality(curves[:2], 10.0, 1.0)[0])

"""The vanishing-barrier analysis (`intercalate.analysis.rigidity_barriers`): the estimators
on synthetic sweep results with known answers."""

import numpy as np
import pytest

from intercalate.analysis.rigidity_barriers import estimate_p0_star, fit_vanishing_power
from intercalate.survey.sweep import PointSummary, Sweep, SweepResult, TissueResult

# -- the estimators, on synthetic results with known answers --------------------------------


def _synthetic(p0s, n_cells, seeds, fn, noise=0.0, rng=None):
    sw = Sweep({"p0": list(p0s)}, n_cells=n_cells, seeds=seeds)
    rng = rng or np.random.default_rng(0)
    points = []
    for pt in sw.points:
        p0 = pt.values["p0"]
        tissues = []
        for spec in pt.specs:
            du = np.maximum(fn(p0, n_cells) * (1 + noise * rng.standard_normal(20)), 0.0)
            tissues.append(
                TissueResult(spec, 0.0, p0, False, np.arange(20), du, np.full(20, "ok"), du)
            )
        stats = dict.fromkeys(
            (
                "n_valid",
                "mean_du",
                "se_du",
                "frac_zero",
                "se_frac_zero",
                "energy_per_cell",
                "se_energy_per_cell",
                "shape_index",
                "se_shape_index",
                "n_floppy",
                "n_floppy_zero",
            ),
            0,
        )
        points.append(
            PointSummary(
                values={"p0": p0},
                label=pt.label,
                n_cells=n_cells,
                kappa=1.0,
                p0=p0,
                n_tissues=len(tissues),
                counts={},
                zero_tol=1e-8,
                floppy_tol=1e-10,
                tissues=tissues,
                **stats,
            )
        )
    return SweepResult(sw, points)


def test_fit_recovers_a_known_transition():
    x = np.linspace(3.6, 3.9, 16)
    f = fit_vanishing_power(x, 0.8 * np.clip(3.812 - x, 0, None) ** 1.3)
    assert f["p_star"] == pytest.approx(3.812, abs=1e-4)
    assert f["beta"] == pytest.approx(1.3, abs=1e-3)
    fixed = fit_vanishing_power(x, 0.8 * np.clip(3.812 - x, 0, None) ** 1.3, beta=1.3)
    assert fixed["beta"] == 1.3 and fixed["A"] == pytest.approx(0.8, rel=1e-3)


def test_fit_converges_to_the_exact_parameters_of_noise_free_weighted_data():
    # the study's case: a window below p0* (no point beyond it), weights 1/sigma, and an
    # exponent below 1 (infinite slope at p0*): the exact Jacobian takes every fit to the
    # least-squares minimum, here the data's own parameters
    x = np.linspace(3.70, 3.84, 8)
    for a, p_star, beta in ((0.5, 3.863, 1.7), (2.0, 3.90, 0.6), (0.1, 3.845, 3.0)):
        y = a * (p_star - x) ** beta
        f = fit_vanishing_power(x, y, 0.01 * y + 1e-4)
        assert f["p_star"] == pytest.approx(p_star, abs=1e-7)
        assert f["beta"] == pytest.approx(beta, rel=1e-6)
        assert f["A"] == pytest.approx(a, rel=1e-5)
        assert f["cost"] < 1e-16


def test_p0_star_estimate_brackets_the_truth_and_sizes_cross():
    def small(p0, n):  # finite-size roundings of one transition at 3.81: the curves cross
        w, a = (0.02, 0.45) if n == 64 else (0.01, 0.5)
        return a * (w * np.log1p(np.exp((3.81 - p0) / w))) ** 1.2

    p0s = np.round(np.arange(3.60, 3.901, 0.02), 3)
    r64 = _synthetic(p0s, 64, 12, small, noise=0.05)
    r256 = _synthetic(p0s, 256, 6, small, noise=0.05)
    est = estimate_p0_star(r64, r256, n_boot=60, crossing_observables=("mean_du",))
    fit = est["fit"]
    assert fit.ci[0] <= fit.value <= fit.ci[1]
    assert 3.76 < fit.value < 3.86
    cross = est["crossing_mean_du"]
    assert cross is not None and 3.7 < cross.value < 3.9
    assert cross.details["fraction"] > 0.5


def test_without_bootstrap_every_estimate_is_a_number_and_says_so():
    """``n_boot=0`` (the README check recomputes the points that way): the estimates exist,
    their intervals are undefined, and the share of replicates that locate them is 1 (the
    point estimate itself), not a NaN from an empty mean."""
    import warnings

    def small(p0, n):  # as above, with barriers below 1e-4 vanishing
        w, a = (0.02, 0.45) if n == 64 else (0.01, 0.5)
        return np.maximum(a * (w * np.log1p(np.exp((3.81 - p0) / w))) ** 1.2 - 1e-4, 0.0)

    p0s = np.round(np.arange(3.60, 3.901, 0.02), 3)
    r64 = _synthetic(p0s, 64, 12, small, noise=0.05)
    r256 = _synthetic(p0s, 256, 6, small, noise=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        est = estimate_p0_star(
            r64, r256, n_boot=0, crossing_observables=("mean_du",), zero_level=0.5
        )
    for key in ("crossing_mean_du", "zero_level"):
        assert est[key] is not None, key
        assert np.isfinite(est[key].value)
        assert est[key].details["fraction"] == 1.0
        assert est[key].n_boot == 0


def test_separated_neighbours_counts_pairs_inside_the_window_with_errors():
    from intercalate.analysis.rigidity_barriers import separated_neighbours

    p0 = [3.70, 3.74, 3.76, 3.78, 3.84, 3.86]
    mean = [0.12, 0.08, 0.079, None, 0.005, 0.004]
    se = [0.01, 0.01, 0.01, 0.01, 0.001, 0.001]
    r = separated_neighbours(p0, mean, se, window=(3.70, 3.84), z=2.0)
    # 3.70-3.74 separated (z = 2.83), 3.74-3.76 not (0.07); the pairs with 3.78 have no mean
    # and 3.84-3.86 lies outside the window
    assert r["n_pairs"] == 2 and r["n_separated"] == 1
    assert [q[:2] for q in r["pairs"]] == [[3.70, 3.74], [3.74, 3.76]]
    assert r["pairs"][0][2] == pytest.approx(0.04 / np.hypot(0.01, 0.01))
    # equal means with no error are not separated; different ones are
    flat = separated_neighbours([3.8, 3.81], [0.0, 0.0], [0.0, 0.0])
    assert flat["n_pairs"] == 1 and flat["n_separated"] == 0
    assert separated_neighbours([3.8, 3.81], [0.1, 0.0], [0.0, 0.0])["n_separated"] == 1


# -- paired differences of neighbouring points ----------------------------------------------


def _paired_result(p0s, per_point):
    """A result-like object: ``per_point[i][seed] = [(cells, du, kind), ...]``."""
    from types import SimpleNamespace

    sw = Sweep({"p0": list(p0s)}, n_cells=16, seeds=len(per_point[0]))
    points = []
    for pt, rows in zip(sw.points, per_point, strict=True):
        tissues = []
        for spec in pt.specs:
            mine = rows.get(spec.seed, [])
            cells = np.array([c for c, _, _ in mine], dtype=np.int64).reshape(-1, 2)
            du = np.array([d for _, d, _ in mine], dtype=float)
            kinds = np.array([k for _, _, k in mine], dtype=str)
            tissues.append(
                TissueResult(
                    spec, 0.0, 3.8, False, np.arange(len(mine)), du, kinds, du, cells=cells
                )
            )
        points.append(SimpleNamespace(values=pt.values, p0=pt.values["p0"], tissues=tissues))
    return SimpleNamespace(points=points)


def test_paired_neighbours_cancel_the_tissue_spread_that_hides_a_small_step():
    """Three tissues whose barriers differ by 0.1 from one to the next and all fall by 0.01
    (+- 0.001) from 3.70 to 3.74: the points' own intervals overlap, their paired
    difference is many standard errors from zero. Hand-computed mean and cluster s.e."""
    from intercalate.analysis.rigidity_barriers import (
        cluster_mean,
        paired_neighbours,
        separated_neighbours,
    )

    base = {1: 0.10, 2: 0.20, 3: 0.30}
    step = {1: -0.011, 2: -0.010, 3: -0.009}
    a = {s: [((0, 1), b, "ok"), ((2, 5), b + 0.05, "ok")] for s, b in base.items()}
    b = {
        s: [((0, 1), x + step[s], "ok"), ((2, 5), x + 0.05 + step[s], "ok")]
        for s, x in base.items()
    }
    study = _paired_result([3.70, 3.74], [a, b])
    r = paired_neighbours(study, study, window=(3.70, 3.74))
    (q,) = r["pairs"]
    assert q["p0"] == [3.70, 3.74] and q["n_tissues"] == 3
    assert q["n_matched"] == q["n_wanted"] == 6
    assert q["mean"] == pytest.approx(-0.010)
    # equal cluster sizes: the cluster s.e. is sqrt(t/(t-1)) * std(cluster means, ddof=0)/sqrt(t)
    means = np.array(list(step.values()))
    se = np.sqrt(3 / 2) * means.std() / np.sqrt(3)
    assert q["se"] == pytest.approx(se)
    assert q["z"] == pytest.approx(0.010 / se) and r["n_separated"] == 1
    # the same data point by point: the 0.1 spread between tissues hides the step
    ma, sa = cluster_mean([np.array([d for _, d, _ in a[s]]) for s in a])
    mb, sb = cluster_mean([np.array([d for _, d, _ in b[s]]) for s in b])
    assert separated_neighbours([3.70, 3.74], [ma, mb], [sa, sb])["n_separated"] == 0


def test_paired_neighbours_pair_by_cells_and_count_what_is_left_out():
    """Pairs are named by cells, not by position; a contact without a valid row at the other
    point (lost, failed) is counted in n_wanted and left out of the mean; rows computed only
    for pairing (in ``every``, not in ``study``) complete a pair; pairs outside the window
    are not counted."""
    from intercalate.analysis.rigidity_barriers import paired_neighbours

    a = {1: [((0, 1), 0.5, "ok"), ((3, 4), 0.4, "ok")], 2: [((7, 9), 0.3, "ok")]}
    b = {1: [((3, 4), 0.2, "ok"), ((0, 1), np.nan, "failed")], 2: [((1, 2), 0.9, "ok")]}
    c = {1: [((0, 1), 0.1, "ok")], 2: [((7, 9), 0.1, "ok")]}
    study = _paired_result([3.70, 3.74, 3.90], [a, b, c])
    # pairing rows stored at 3.74: seed 2's (7, 9) and (1, 2) at 3.70
    b_every = {1: b[1], 2: [*b[2], ((7, 9), 0.25, "ok")]}
    a_every = {1: a[1], 2: [*a[2], ((1, 2), 0.8, "ok")]}
    every = _paired_result([3.70, 3.74, 3.90], [a_every, b_every, c])
    r = paired_neighbours(study, every, window=(3.70, 3.80))
    assert r["n_pairs"] == 1
    (q,) = r["pairs"]
    # wanted: seed 1 {(0,1), (3,4)}, seed 2 {(7,9), (1,2)}; (0,1) failed at 3.74
    assert q["n_wanted"] == 4 and q["n_matched"] == 3 and q["n_tissues"] == 2
    # pooled: (0.2 - 0.4) + (0.25 - 0.3) + (0.9 - 0.8) over 3 rows
    assert q["mean"] == pytest.approx((-0.2 - 0.05 + 0.1) / 3)
    # without the pairing rows only seed 1's (3, 4) matches: one tissue, no s.e., no verdict
    alone = paired_neighbours(study, study, window=(3.70, 3.80))["pairs"][0]
    assert alone["n_matched"] == 1 and alone["z"] is None
    assert paired_neighbours(study, study, window=(3.70, 3.80))["n_separated"] == 0

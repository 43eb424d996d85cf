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

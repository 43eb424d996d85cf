"""Caged random walks: estimator exactness, the cage, the exact MSD, plateau and slope 1."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

from intercalate.analysis import walks
from intercalate.analysis.sgr import SGRModel
from intercalate.analysis.trap import NoSteadyStateError, TrapModel
from intercalate.analysis.walks import (
    CagedWalk,
    brute_force_moments,
    displacement_moments,
    non_gaussian_parameter,
)


def test_doctests():
    assert doctest.testmod(walks).failed == 0


# ---------------------------------------------------------------------------- estimators
@pytest.mark.parametrize("n_frames", [2, 3, 17, 64, 101])
def test_fft_estimator_equals_brute_force(n_frames):
    rng = np.random.default_rng(n_frames)
    pos = np.cumsum(rng.standard_t(3, size=(4, n_frames, 2)), axis=1) + [30.0, -12.0]
    lags = np.arange(1, n_frames)
    ref = brute_force_moments(pos, lags)
    for method in ("fft", "direct"):
        got = displacement_moments(pos, lags, method=method, batch=3)
        np.testing.assert_allclose(got.msd, ref.msd, rtol=1e-11)
        np.testing.assert_allclose(got.r4, ref.r4, rtol=1e-11)
        np.testing.assert_array_equal(got.pairs, ref.pairs)
        np.testing.assert_allclose(got.alpha2, non_gaussian_parameter(ref.msd, ref.r4), 1e-9)


def test_origin_stride():
    rng = np.random.default_rng(1)
    pos = rng.normal(size=(3, 50, 2))
    d = displacement_moments(pos, [1, 7, 49], method="direct", origin_stride=4)
    assert list(d.pairs) == [3 * len(range(0, 49, 4)), 3 * len(range(0, 43, 4)), 3]
    exact = displacement_moments(pos, [49])
    assert d.msd[-1] == pytest.approx(exact.msd[0])


def test_fft_guard_against_cancellation():
    # a long drifting track with tiny jitter: |r|^4 ~ 1e16 against dr^4 ~ 1e-8 at lag 1
    rng = np.random.default_rng(2)
    n = 4000
    drift = np.stack([np.linspace(0, 1e4, n), np.zeros(n)], axis=-1)
    pos = (drift + 1e-2 * rng.normal(size=(n, 2)))[None]
    lags = np.array([1, 2, 10, 1000])
    fft = displacement_moments(pos, lags)
    direct = displacement_moments(pos, lags, method="direct")
    np.testing.assert_allclose(fft.msd, direct.msd, rtol=1e-9)
    np.testing.assert_allclose(fft.r4, direct.r4, rtol=1e-9)


def test_gaussian_walk_has_zero_alpha2():
    rng = np.random.default_rng(3)
    pos = np.cumsum(rng.normal(size=(200, 1000, 2)), axis=1)
    d = displacement_moments(pos, [1, 5, 50])
    np.testing.assert_allclose(d.msd, 2.0 * d.lags, rtol=0.03)
    assert np.all(np.abs(d.alpha2) < 0.05)


def test_merge_and_input_checks():
    rng = np.random.default_rng(4)
    pos = rng.normal(size=(6, 30, 2))
    lags = [1, 5, 20]
    whole = displacement_moments(pos, lags)
    parts = displacement_moments(pos[:2], lags).merge(displacement_moments(pos[2:], lags))
    np.testing.assert_allclose(parts.msd, whole.msd, rtol=1e-12)
    np.testing.assert_allclose(parts.r4, whole.r4, rtol=1e-12)
    with pytest.raises(ValueError):
        displacement_moments(pos[..., :1], lags)
    with pytest.raises(ValueError):
        displacement_moments(pos, [0, 1])
    with pytest.raises(ValueError):
        displacement_moments(pos, [30])


# ---------------------------------------------------------------------------- the walk
MODEL = SGRModel(eps=1.005, b=0.01)  # Fig. 4(c,d) parameters, tau ~ 16


@pytest.fixture(scope="module")
def walk():
    return CagedWalk(MODEL, cage_size=0.1)


@pytest.fixture(scope="module")
def tracks(walk):
    return walk.simulate(300, 3000, seed=12)


def test_cage_is_a_real_cage(walk, tracks):
    eta = tracks.positions - tracks.centres
    r2 = np.sum(eta**2, axis=-1)
    # |eta|^2 / cage^2 ~ chi-squared(2): mean 2, P(> 4 ln 10) = 1e-4 ... bounded, no drift
    assert r2.mean() / walk.cage_size**2 == pytest.approx(2.0, rel=0.01)
    assert np.mean(r2 > (walk.cage_size**2) * 2 * math.log(1e4)) < 3e-4
    # the centre moves only at escapes, and by hop_size per escape
    steps = np.diff(tracks.centres, axis=1)
    moved = np.any(steps != 0, axis=-1)
    np.testing.assert_array_equal(moved, tracks.escapes[:, 1:] > 0)
    k = tracks.escapes[:, 1:] > 0
    per_comp = (steps[k] ** 2).sum() / (2 * tracks.escapes[:, 1:][k].sum())
    assert per_comp == pytest.approx(walk.hop_size**2, rel=0.02)


def test_cage_persistence_is_C(walk, tracks):
    # from the first frame (a random moment of the steady state), the probability that the
    # cell is still in its first cage after k frames is the model's C(k dt)
    first = np.argmax(np.cumsum(tracks.escapes, axis=1) > 0, axis=1)
    n = tracks.escapes.shape[0]
    for k in (1, 5, 16, 40):
        still = np.mean((first > k) | (tracks.escapes.sum(axis=1) == 0))
        c = float(MODEL.correlation(k * walk.dt))
        assert still == pytest.approx(c, abs=4.5 * math.sqrt(c * (1 - c) / n))


def test_msd_exact_formula(walk, tracks):
    d = tracks.moments(np.array([1, 3, 10, 30, 100, 300]))
    np.testing.assert_allclose(d.msd, walk.msd_exact(d.time), rtol=0.03)
    assert walk.msd_exact(0.0) == 0.0
    assert walk.diffusion_coefficient == pytest.approx(walk.hop_size**2 / (2 * MODEL.mean_lifetime))


def test_plateau_before_tau_and_slope_one_after(walk):
    tau = walk.tau
    assert walk.crossover_time == pytest.approx(tau, rel=1e-12)  # matched scales (default)
    # well before tau: frames of dt = 0.1 resolve the plateau
    fine = CagedWalk(MODEL, cage_size=walk.cage_size, hop_size=walk.hop_size, dt=0.1)
    d = fine.moments(200, 1000, seed=16)
    early = d.time <= tau / 10
    slope = np.gradient(np.log(d.msd), np.log(d.time))
    assert early.sum() >= 10
    assert np.all(slope[early] < 0.12)  # sub-diffusive plateau 4 cage^2
    np.testing.assert_allclose(d.msd[early], 4 * walk.cage_size**2, rtol=0.12)
    # well after tau (and well below the track length, so many origins): slope 1
    d = walk.moments(400, 6000, seed=13)
    logt, logm = np.log(d.time), np.log(d.msd)
    slope = np.gradient(logm, logt)
    late = (d.time >= 30 * tau) & (d.time <= 1500)
    assert late.sum() > 5
    assert np.all(np.abs(slope[late] - 1) < 0.1)
    assert np.polyfit(logt[late], logm[late], 1)[0] == pytest.approx(1.0, abs=0.04)
    # alpha2 vanishes for a Gaussian; here it peaks between the plateau and diffusion,
    # within a factor 4 of tau for matched scales, and decays at long times
    a2 = d.alpha2
    t_peak = d.time[np.argmax(a2)]
    assert tau / 4 < t_peak < 4 * tau
    assert a2.max() > 0.2 and a2[(d.time >= 60 * tau) & (d.time <= 1500)].max() < 0.3 * a2.max()


def test_larger_hops_end_the_plateau_earlier():
    w = CagedWalk(MODEL, cage_size=0.1, hop_size=0.5)
    assert w.crossover_time < w.tau / 20
    d = w.moments(200, 2000, np.array([1, 2, 5, 100, 1000]), seed=14)
    np.testing.assert_allclose(d.msd, w.msd_exact(d.time), rtol=0.05)


def test_trap_model_walk_stationary_start():
    m = TrapModel(eps=1.32)
    w = CagedWalk(m, cage_size=0.2)
    tr = w.simulate(200, 2000, seed=15)
    d = tr.moments(np.array([1, 10, 100]))
    # heavy-tailed counts (x < 2: infinite variance of N): looser statistical tolerance
    np.testing.assert_allclose(d.msd, w.msd_exact(d.time), rtol=0.1)
    with pytest.raises(NoSteadyStateError):
        CagedWalk(TrapModel(eps=0.9))

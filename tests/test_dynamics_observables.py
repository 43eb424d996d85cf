"""Tests of intercalate.dynamics.observables against closed forms for random walks."""

import numpy as np
import pytest

from intercalate.dynamics import Dynamics
from intercalate.dynamics.observables import (
    alpha2,
    log_lags,
    mean_shape_index,
    msd,
    self_intermediate,
    t1_rate,
    tau_alpha,
)
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue


def _walk(n=4000, cells=64, s=0.05, seed=0):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(0, s, (n, cells, 2)), axis=0), s


def test_gaussian_walk_msd_alpha2_and_fs_closed_forms():
    c, s = _walk()
    lags = np.array([1, 5, 40, 200])
    m = msd(c, lags, remove_drift=False)
    assert np.allclose(m, 2 * s**2 * lags, rtol=0.05)
    assert np.all(np.abs(alpha2(c, lags, remove_drift=False)) < 0.05)
    q = 2 * np.pi
    # Gaussian displacements: F_s = exp(-q^2 <dr^2> / 4) in 2-D
    fs = self_intermediate(c, q, lags, remove_drift=False)
    assert np.allclose(fs, np.exp(-(q**2) * 2 * s**2 * lags / 4), atol=0.02)


def test_alpha2_of_a_two_speed_mixture_is_positive():
    rng = np.random.default_rng(1)
    steps = rng.normal(0, 1, (3000, 100, 2))
    steps[:, :50] *= 0.2  # half the cells slow
    c = np.cumsum(steps, axis=0)
    r = np.array([1.0**2, 0.2**2])
    expected = (np.mean(r**2) * 2 * 4) / (2 * (2 * np.mean(r)) ** 2) - 1  # <r^4>=8s^4 in 2-D
    assert abs(alpha2(c, [10], remove_drift=False)[0] - expected) < 0.05


def test_drift_removal_cancels_a_common_translation():
    c, _ = _walk(n=500, cells=30)
    shifted = c + np.linspace(0, 50, 500)[:, None, None]
    lags = [3, 30]
    assert np.allclose(msd(shifted, lags), msd(c, lags), rtol=1e-10)


def test_tau_alpha_interpolates_and_flags_no_crossing():
    t = np.logspace(-1, 2, 40)
    tau = 3.0
    r = tau_alpha(t, np.exp(-t / tau))
    assert r.reached and abs(r.tau - tau) / tau < 0.02
    r = tau_alpha(t, np.full_like(t, 0.9))
    assert not r.reached and r.tau == t[-1]
    with pytest.raises(ValueError):
        tau_alpha(t, t[:-1])


def test_t1_rate_and_poisson_interval():
    table = np.zeros((20, 6))
    r = t1_rate(table, 10.0, 4)
    assert r["rate"] == 2.0 and r["rate_per_cell"] == 0.5
    lo, hi = r["rate_interval"]
    assert lo < 2.0 < hi and 1.0 < lo and hi < 3.5
    assert t1_rate(np.zeros((0, 6)), 5.0, 4)["rate_interval"][0] == 0.0


def test_log_lags_and_shape_index():
    lags = log_lags(1000)
    assert lags[0] == 1 and lags[-1] == 999 and np.all(np.diff(lags) > 0)
    with pytest.raises(ValueError):
        log_lags(1)
    with pytest.raises(ValueError):
        mean_shape_index([])


def test_cell_centres_are_unwrapped_across_the_box():
    t = voronoi_tissue(16, seed=3)
    # the whole tissue carried across the box by hand while it relaxes
    sim = Dynamics(VertexModel(p0=3.8), t, T=0.0, dt=0.01, sample_every=5)
    shift = np.array([0.013, -0.007])
    for _ in range(300):
        sim.state.x += shift  # rigid translation between steps: centres follow it
        sim.run(5)
    s = sim.take_samples()
    moved = s["centres"][-1] - s["centres"][0]
    drift = 300 * shift
    assert np.linalg.norm(drift) > 0.5 * t.box.min()
    assert np.allclose(moved.mean(axis=0), drift, atol=0.05)
    assert mean_shape_index(s["shape"]) > 3.7

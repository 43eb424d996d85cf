"""Tests of intercalate.dynamics.integrator: force balance, T = 0 limit, Boltzmann sampling,
active/Brownian identity, stability handling, topology changes."""

import numpy as np
import pytest

from intercalate import topology as topo
from intercalate.dynamics import Dynamics, DynamicsError, DynamicsSettings
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer, State

MODEL = VertexModel(kappa=1.0, p0=3.6)


@pytest.fixture(scope="module")
def relaxed():
    res = Minimizer(MODEL).relax(voronoi_tissue(8, seed=3))
    assert res.converged
    return res


def _fd_hessian(model, tissue, h=1e-6):
    x0 = tissue.vertices.ravel()
    n = len(x0)
    H = np.zeros((n, n))
    for i in range(n):
        cols = []
        for s in (1.0, -1.0):
            t = tissue.copy()
            x = x0.copy()
            x[i] += s * h
            t.vertices = x.reshape(-1, 2)
            cols.append(model.gradient(t).ravel())
        H[:, i] = (cols[0] - cols[1]) / (2 * h)
    return 0.5 * (H + H.T)


def test_one_step_is_minus_mu_dt_gradient():
    t = voronoi_tissue(16, seed=5)
    mu, dt = 0.7, 1e-3
    sim = Dynamics(MODEL, t, T=0.0, mu=mu, dt=dt, sample_every=1)
    sim.run(1)
    expected = t.vertices - mu * dt * MODEL.gradient(t)
    assert np.allclose(sim.state.x, expected, atol=1e-14, rtol=0)


def test_zero_temperature_ends_at_the_minimisers_minimum(relaxed):
    t = relaxed.tissue
    rng = np.random.default_rng(0)
    start = t.copy()
    start.vertices = t.vertices + rng.normal(0, 0.02, t.vertices.shape)
    sim = Dynamics(MODEL, start, T=0.0, dt=0.02, sample_every=100)
    energies = []
    for _ in range(20):
        sim.run(500)
        energies.append(sim.energy)
    # gradient flow: energy never rises between samples
    e = sim.take_samples()["energy"]
    assert np.all(np.diff(e) <= 1e-13)  # rounding at the minimum
    assert abs(sim.energy - relaxed.energy) < 1e-9
    assert np.max(np.abs(MODEL.gradient(sim.tissue))) < 1e-9
    # same positions up to the translation zero mode
    d = sim.state.x - t.vertices
    d -= t.box * np.round(d / t.box)
    assert np.max(np.abs(d - d.mean(axis=0))) < 1e-7


def test_brownian_run_samples_boltzmann_equipartition(relaxed):
    """<U - U_min> at low T against the harmonic (Hessian) prediction.

    Near a minimum U = U_min + sum_i k_i y_i^2 / 2 over normal modes. Euler-Maruyama with
    step dt has the stationary variance T / (k (1 - mu k dt / 2)) for mode k, so
    <U - U_min> = sum over the non-zero modes of T / (2 (1 - mu k dt / 2)); the two
    translation modes (k = 0) carry no potential energy. Without the dt factor this is
    (2V - 2) T / 2, the equipartition value.
    """
    t = relaxed.tissue
    k = np.linalg.eigvalsh(_fd_hessian(MODEL, t))
    assert np.sum(np.abs(k) < 1e-6) == 2  # exactly the translations
    k = k[np.abs(k) > 1e-6]
    assert k.min() > 0
    T, dt, mu = 1e-6, 0.01, 1.0
    predicted = np.sum(T / (2 * (1 - mu * k * dt / 2)))
    equipartition = len(k) * T / 2
    assert abs(predicted / equipartition - 1) > 0.02  # the test can tell them apart
    sim = Dynamics(MODEL, t, T=T, dt=dt, mu=mu, seed=11, sample_every=5)
    sim.run(1000)
    sim.take_samples()
    sim.run(150_000)
    assert sim.merges == 0 and not sim.t1_events
    du = sim.take_samples()["energy"] - relaxed.energy
    measured = du.mean()
    # blocks of 3000 samples (>> the slowest mode's correlation time 1/k_min / dt / 5)
    blocks = du[: len(du) // 3000 * 3000].reshape(-1, 3000).mean(axis=1)
    err = blocks.std(ddof=1) / np.sqrt(len(blocks))
    assert abs(measured - predicted) < max(4 * err, 0.005 * predicted)
    assert err < 0.02 * predicted


def test_active_at_zero_speed_is_brownian_bitwise():
    t = voronoi_tissue(16, seed=2)
    a = Dynamics(MODEL, t, T=0.01, dt=0.01, seed=4)
    b = Dynamics(MODEL, t, T=0.01, dt=0.01, seed=4, v0=0.0, Dr=3.0)
    a.run(600)
    b.run(600)
    assert np.array_equal(a.state.x, b.state.x)
    assert [e.gained for e in a.t1_events] == [e.gained for e in b.t1_events]
    # and the polarities did diffuse in b
    assert not np.array_equal(a.theta, b.theta)


def test_active_drift_is_the_mean_polarity_of_the_vertex_cells():
    t = voronoi_tissue(16, seed=2)
    v0, dt = 0.3, 1e-3
    sim = Dynamics(MODEL, t, T=0.0, v0=v0, Dr=0.0, dt=dt)
    theta = sim.theta.copy()
    sim.run(1)
    n = np.column_stack([np.cos(theta), np.sin(theta)])
    nbar = np.zeros((t.n_vertices, 2))
    for c, verts in enumerate(t.cells):
        nbar[verts] += n[c] / 3.0
    expected = t.vertices + dt * (-MODEL.gradient(t) + v0 * nbar)
    assert np.allclose(sim.state.x, expected, atol=1e-14, rtol=0)


def test_same_seed_same_trajectory_different_seed_not():
    t = voronoi_tissue(16, seed=2)
    runs = []
    for seed in (1, 1, 2):
        s = Dynamics(MODEL, t, T=0.005, dt=0.01, seed=seed, v0=0.1)
        s.run(300)
        runs.append(s.state.x.copy())
    assert np.array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])


def test_unstable_step_raises_a_clear_error_or_is_halved():
    t = voronoi_tissue(16, seed=1)  # unrelaxed: large forces
    with pytest.raises(DynamicsError, match="lower dt or pass adaptive=True"):
        Dynamics(MODEL, t, T=0.0, dt=0.5).run(5)
    sim = Dynamics(MODEL, t, T=1e-4, dt=0.5, adaptive=True, max_drift=0.05)
    sim.run(5)
    assert sim.refined_steps > 0
    assert np.isfinite(sim.energy) and np.all(sim.tissue.areas() > 0)
    assert sim.energy < MODEL.energy(t)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="dt"):
        DynamicsSettings(dt=0.0)
    with pytest.raises(ValueError, match="T"):
        DynamicsSettings(T=-1.0)
    with pytest.raises(ValueError, match="split_length"):
        DynamicsSettings(merge_length=1e-3, split_length=1e-4)
    assert DynamicsSettings.from_json(DynamicsSettings(T=0.1).to_json()) == DynamicsSettings(T=0.1)


def test_four_fold_vertex_opens_along_the_forces(relaxed):
    t = relaxed.tissue
    e = int(np.argmin(t.edge_lengths))
    pair = tuple(sorted(int(c) for c in t.edge_cells[e]))
    sim = Dynamics(MODEL, t, T=0.0, dt=0.01)
    sim.close_edge(pair)
    merged = sim.tissue
    assert merged.vertex_degrees().max() == 4 and sim.merges == 1
    sim.run(3000)
    assert sim.splits >= 1
    final = sim.tissue
    final.check()
    assert final.vertex_degrees().max() == 3
    assert sim.energy < MODEL.energy(merged)
    assert abs(sim.energy - MODEL.energy(final)) < 1e-12
    after = topo.adjacency_pairs(final.cells)
    if pair in after:
        assert not sim.t1_events
    else:
        # the pair lost its edge for good: one T1, from that pair to the new one
        assert len(sim.t1_events) == 1
        assert sim.t1_events[0].lost == pair
        assert {sim.t1_events[0].gained} == after - topo.adjacency_pairs(t.cells)


def test_t1s_count_from_the_first_three_fold_topology(relaxed):
    t = relaxed.tissue
    st = State.from_tissue(t)
    e = int(np.argmin(t.edge_lengths))
    Minimizer(MODEL).merge(st, *(int(v) for v in t.edges[e]))
    start = st.to_tissue()[0]
    sim = Dynamics(MODEL, start, T=0.0, dt=0.01)
    assert sim.reference_pairs is None
    sim.run(2000)
    assert sim.splits >= 1 and not sim.t1_events
    assert sim.reference_pairs == topo.adjacency_pairs(sim.state.cells)
    with pytest.raises(ValueError, match="share no edge"):
        far = next(
            (i, j)
            for i in range(8)
            for j in range(8)
            if i < j and (i, j) not in sim.reference_pairs
        )
        sim.close_edge(far)


def test_hot_run_keeps_a_valid_tiling_and_counts_t1s():
    t = Minimizer(MODEL).relax(voronoi_tissue(16, seed=7)).tissue
    sim = Dynamics(VertexModel(kappa=1.0, p0=3.9), t, T=0.02, dt=0.01, seed=1)
    sim.run(3000)
    final = sim.tissue
    final.check()
    assert topo.euler_characteristic(final.cells, final.n_vertices) == 0
    assert sim.merges > 0 and len(sim.t1_events) > 0
    assert abs(sim.energy - VertexModel(kappa=1.0, p0=3.9).energy(final)) < 1e-9
    # every recorded T1 gained pair shares an edge at the time, and most have a lost pair
    ev = sim.t1_array()
    assert ev.shape[1] == 6
    assert np.all(np.diff(ev[:, 0]) >= 0)
    assert np.mean(ev[:, 2] >= 0) > 0.8
    # the incremental neighbour bookkeeping agrees with a recount from scratch
    while sim.tissue.vertex_degrees().max() > 3:
        sim.run(1)
    assert sim.reference_pairs == topo.adjacency_pairs(sim.state.cells)
    # and replaying the T1 table from the start gives the final neighbours
    pairs = topo.adjacency_pairs(t.cells)
    for e in sim.t1_events:
        pairs.discard(e.lost)
        pairs.add(e.gained)
    assert pairs == topo.adjacency_pairs(sim.state.cells)

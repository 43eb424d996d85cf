"""Q_S statistics, Aboav-Weaire and edge-length statistics (`intercalate.analysis.topology`)
on cases with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import Delaunay

from intercalate.analysis.topology import (
    aboav_weaire,
    barrier_vs_length,
    edge_length_statistics,
    merge_tissues,
    q_s_from_sides,
    qs_barrier_histogram,
    qs_statistics,
)


def periodic_voronoi_edges(n_cells: int, seed: int):
    """Cell pairs of a periodic Poisson-Voronoi tiling of the unit square (Delaunay of the
    3x3-tiled points), one row per shared edge."""
    rng = np.random.default_rng(seed)
    p = rng.random((n_cells, 2))
    shifts = [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)]
    tiled = np.concatenate([p + s for s in shifts])
    ids = np.tile(np.arange(n_cells), len(shifts))
    indptr, indices = Delaunay(tiled).vertex_neighbor_vertices
    centre = shifts.index((0, 0)) * n_cells
    rows = []
    for a in range(centre, centre + n_cells):
        for b in indices[indptr[a] : indptr[a + 1]]:
            if ids[a] < ids[b]:  # each periodic edge is seen from both of its cells
                rows.append((ids[a], ids[b]))
    return np.array(rows)


def honeycomb_edges(nx: int, ny: int):
    """Cell pairs of a periodic honeycomb of nx * ny hexagons (a triangular lattice of cell
    centres: each cell has neighbours at (1, 0), (0, 1) and (-1, 1))."""
    cell = lambda i, j: (i % nx) * ny + (j % ny)  # noqa: E731
    rows = [
        (cell(i, j), cell(i + di, j + dj))
        for i in range(nx)
        for j in range(ny)
        for di, dj in ((1, 0), (0, 1), (-1, 1))
    ]
    return np.array(rows)


# --------------------------------------------------------------------------------------------
# Q_S
# --------------------------------------------------------------------------------------------


def test_q_s_from_sides():
    np.testing.assert_array_equal(q_s_from_sides([5, 7, 6, 4], [5, 7, 6, 8]), [2, -2, 0, 0])


def test_qs_statistics_by_hand():
    q = np.array([2, 0, 0, 1, 1, 1, 2, np.nan, 0])
    du = np.array([0.1, 3.0, 5.0, 2.0, 1.0, 3.0, 0.3, 9.0, np.nan])
    st = qs_statistics(q, du, n_boot=500, seed=0)
    np.testing.assert_array_equal(st.q, [0, 1, 2])
    np.testing.assert_array_equal(st.count, [2, 3, 2])
    assert st.n == 7  # the rows with a NaN are left out
    np.testing.assert_allclose(st.f, [2 / 7, 3 / 7, 2 / 7])
    np.testing.assert_allclose(st.mean, [4.0, 2.0, 0.2])
    np.testing.assert_allclose(st.std, [np.sqrt(2), 1.0, np.sqrt(0.02)])
    np.testing.assert_allclose(st.sem, st.std / np.sqrt(st.count))
    assert np.all(st.ci_low <= st.mean) and np.all(st.mean <= st.ci_high)
    assert st.decreasing(min_count=2)
    assert not st.decreasing(min_count=3)  # a single group is no trend
    assert st.spearman < 0 and st.slope < 0
    assert "Spearman" in st.table()
    scaled = qs_statistics(q, du, scale="mean", n_boot=0)
    np.testing.assert_allclose(scaled.mean * scaled.scale, st.mean)
    assert np.all(np.isnan(scaled.ci_low))


def test_qs_statistics_detects_a_falling_trend():
    rng = np.random.default_rng(1)
    q = rng.integers(-2, 4, 3000)
    du = rng.exponential(np.exp(-0.6 * q))
    st = qs_statistics(q, du, seed=2)
    assert st.decreasing()
    np.testing.assert_allclose(st.mean, np.exp(-0.6 * st.q), rtol=0.2)
    assert st.spearman_pvalue < 1e-10
    # no trend: means equal within errors, no significant correlation
    flat = qs_statistics(q, rng.exponential(1.0, q.size), seed=3)
    assert flat.spearman_pvalue > 1e-3


def test_qs_statistics_rejects_non_integer_q_s():
    with pytest.raises(ValueError, match="integers"):
        qs_statistics([0.5, 1.0], [1.0, 2.0])


def test_joint_histogram_marginals():
    rng = np.random.default_rng(4)
    q = rng.integers(-1, 3, 2000).astype(float)  # a survey table stores Q_S as float
    du = rng.exponential(1.0 + q + 1)
    h = qs_barrier_histogram(q, du, bins=20)
    w = np.diff(h.edges)
    assert np.sum(h.joint * w) == pytest.approx(1.0)
    np.testing.assert_allclose(np.sum(h.joint * w, axis=1), h.f)
    np.testing.assert_allclose(np.sum(h.conditional * w, axis=1), 1.0)
    np.testing.assert_allclose(h.marginal, h.joint.sum(axis=0))
    np.testing.assert_array_equal(h.q, [-1, 0, 1, 2])
    np.testing.assert_allclose(h.f, np.bincount(q.astype(int) + 1) / q.size)
    assert h.scale == pytest.approx(du.mean())
    assert h.counts.sum() == q.size


# --------------------------------------------------------------------------------------------
# Aboav-Weaire
# --------------------------------------------------------------------------------------------


def test_aboav_weaire_honeycomb():
    edges = honeycomb_edges(4, 5)
    aw = aboav_weaire(edges)
    np.testing.assert_array_equal(aw.n, [6])
    np.testing.assert_array_equal(aw.count, [20])
    np.testing.assert_allclose(aw.m, [6.0])
    assert aw.mu2 == 0 and aw.mean_sides == 6
    assert np.isnan(aw.a)  # one class of cells fixes no line
    assert aw.weaire_sum == pytest.approx(36.0)


def test_aboav_weaire_by_hand():
    # cells 0..3: 0-1, 0-2, 0-3, 1-2, 2-3 -> sides 3, 2, 3, 2
    edges = [(0, 1), (0, 2), (0, 3), (1, 2), (2, 3)]
    aw = aboav_weaire(edges)
    np.testing.assert_array_equal(aw.sides, [3, 2, 3, 2])
    # m_0 = (2 + 3 + 2)/3, m_2 = (3 + 2 + 2)/3, m_1 = m_3 = (3 + 3)/2
    np.testing.assert_allclose(aw.m_cell, [7 / 3, 3, 7 / 3, 3])
    np.testing.assert_array_equal(aw.n, [2, 3])
    np.testing.assert_allclose(aw.m, [3.0, 7 / 3])
    np.testing.assert_allclose(aw.nm, [6.0, 7.0])
    # n m(n) = n + 4 exactly: slope 6 - a = 1, intercept 6 a + mu2 = 4
    assert aw.a == pytest.approx(5.0)
    assert aw.mu2_fit == pytest.approx(4.0 - 30.0)
    assert aw.r2 == pytest.approx(1.0)
    assert aw.mu2 == pytest.approx(0.25)  # sides 2, 3, 2, 3 about their mean 2.5
    assert aw.weaire_sum == pytest.approx(np.mean(aw.sides**2))  # Weaire's identity
    # neighbour lists give the same
    nb = [[1, 2, 3], [0, 2], [0, 1, 3], [0, 2]]
    aw2 = aboav_weaire(neighbours=nb)
    np.testing.assert_allclose(aw2.m_cell, aw.m_cell)


def test_aboav_weaire_repeated_neighbours_and_self_contact():
    # cell 0 shares two edges with cell 1 and one with its own periodic image
    aw = aboav_weaire([(0, 1), (0, 1), (0, 0), (1, 2)])
    np.testing.assert_array_equal(aw.sides, [4, 3, 1])
    assert aw.m_cell[0] == pytest.approx((3 + 3 + 4 + 4) / 4)
    assert aw.m_cell[1] == pytest.approx((4 + 4 + 1) / 3)
    # given sides differ from the listed edges (an incomplete list): neighbours averaged
    aw = aboav_weaire([(0, 1)], sides=[6, 5, 7])
    assert aw.m_cell[0] == 5 and aw.m_cell[1] == 6 and np.isnan(aw.m_cell[2])
    np.testing.assert_array_equal(aw.n, [5, 6])
    with pytest.raises(ValueError):
        aboav_weaire([(0, 5)], sides=[6, 6])
    with pytest.raises(ValueError):
        aboav_weaire()


def test_aboav_weaire_poisson_voronoi():
    edges = periodic_voronoi_edges(600, seed=3)
    aw = aboav_weaire(edges)
    assert aw.mean_sides == pytest.approx(6.0)  # Euler, periodic
    # Poisson-Voronoi: mu2 = 1.781 in the infinite limit; one 600-cell sample scatters by
    # about 0.1, so the band is wide but still excludes a wrong estimator (honeycomb: 0)
    assert 1.4 < aw.mu2 < 2.2
    assert 0.2 < aw.a < 1.2
    assert aw.m[aw.n == 4][0] > aw.m[aw.n == 8][0]  # small cells have large neighbours
    assert aw.weaire_sum == pytest.approx(np.mean(aw.sides**2))
    # with every edge listed and <n> = 6 the free fit's mu2 is the measured one
    assert aw.mu2_fit == pytest.approx(aw.mu2)
    assert aw.a_mu2_fixed == pytest.approx(aw.a)
    np.testing.assert_allclose(aw.predict_nm(aw.n), aw.predict_nm(aw.n, mu2_fixed=True))


def test_merge_tissues():
    e1 = honeycomb_edges(2, 3)
    e2 = periodic_voronoi_edges(50, seed=1)
    s1 = aboav_weaire(e1).sides
    s2 = aboav_weaire(e2).sides
    edges, sides = merge_tissues([e1, e2], [s1, s2])
    assert sides.size == 56 and edges.shape == (len(e1) + len(e2), 2)
    aw = aboav_weaire(edges, sides)
    np.testing.assert_array_equal(aw.sides, np.concatenate([s1, s2]))
    edges_only, none = merge_tissues([e1, e2])
    assert none is None
    np.testing.assert_array_equal(edges_only, edges)


# --------------------------------------------------------------------------------------------
# edge lengths
# --------------------------------------------------------------------------------------------


def test_length_distribution_gaussian_and_not():
    rng = np.random.default_rng(7)
    g = edge_length_statistics(rng.normal(0.6, 0.15, 1500), n_sim=300, seed=8)
    assert g.mean == pytest.approx(0.6, abs=0.02)
    assert g.std == pytest.approx(0.15, rel=0.1)
    assert g.ks_pvalue > 0.01 and g.ad_pvalue > 0.01 and g.shapiro_pvalue > 0.01
    assert abs(g.skewness) < 0.3
    assert np.sum(g.histogram.density * g.histogram.widths) == pytest.approx(1.0)
    e = edge_length_statistics(rng.exponential(0.6, 1500), n_sim=300, seed=9)
    assert e.ks_pvalue < 0.01 and e.ad_pvalue < 0.01 and e.shapiro_pvalue < 0.01
    assert e.skewness > 1


def test_length_test_p_values_are_calibrated():
    """Under a true Gaussian (parameters estimated) the AD p-value is roughly uniform."""
    rng = np.random.default_rng(10)
    p = [
        edge_length_statistics(rng.normal(1, 2, 200), n_sim=200, seed=s).ad_pvalue
        for s in range(40)
    ]
    assert 0.3 < np.mean(p) < 0.7
    assert np.mean(np.array(p) < 0.1) < 0.25


def test_barrier_vs_length_quadratic():
    rng = np.random.default_rng(11)
    L = rng.uniform(0.1, 1.2, 2000)
    du = 0.4 * L**2 * rng.lognormal(0.0, 0.1, L.size)
    fit = barrier_vs_length(L, du)
    assert fit.exponent == pytest.approx(2.0, abs=4 * fit.exponent_se + 0.01)
    assert fit.k == pytest.approx(0.4 * np.exp(0.005), rel=0.03)
    b0, b1, b2 = fit.coef
    assert abs(b0) < 0.02 and abs(b1) < 0.05 and b2 == pytest.approx(0.4, rel=0.1)
    assert fit.r2 > 0.9
    ok = fit.bin_count > 1
    np.testing.assert_allclose(
        fit.bin_mean[ok], fit.predict(fit.bin_centers[ok]), rtol=0.15, atol=0.01
    )
    assert fit.predict(2.0, "power") == pytest.approx(fit.prefactor * 2.0**fit.exponent)
    with pytest.raises(ValueError):
        fit.predict(1.0, "cubic")
    # a linear law is told apart
    lin = barrier_vs_length(L, 0.4 * L)
    assert lin.exponent == pytest.approx(1.0)

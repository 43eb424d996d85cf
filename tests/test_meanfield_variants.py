"""Mean-field variants: free outer vertices, perimeter only, the hexagonal environment."""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from intercalate import meanfield_variants as mv
from intercalate.energy import PerimeterElasticity, VertexModel
from intercalate.generate import honeycomb
from intercalate.geometry import regular_polygon_perimeter
from intercalate.locality import restricted_barrier
from intercalate.meanfield import FourCellCluster, cluster_for_qs, du_mf


def _best_regular(n, kappa=1.0, p0=3.722):
    """Lowest energy of a regular n-gon of any area (independent 1-D minimisation)."""
    q = regular_polygon_perimeter(n, 1.0)
    r = minimize_scalar(
        lambda a: kappa * (q * np.sqrt(a) - p0) ** 2 + (a - 1) ** 2,
        bounds=(0.5, 1.5),
        method="bounded",
        options={"xatol": 1e-12},
    )
    return float(r.fun)


def test_cluster_mesh_of_four_hexagons_is_connected():
    x, cells, a, b = mv.cluster_mesh(FourCellCluster())
    assert len(x) == 16 and [len(c) for c in cells] == [6, 6, 6, 6]
    L = FourCellCluster().edge
    assert np.allclose(x[a], (0, -L / 2)) and np.allclose(x[b], (0, L / 2))
    # Q_S = -2: heptagons at the ends do not tile with the hexagons; only the T1 ends shared
    x2, cells2, _, _ = mv.cluster_mesh(cluster_for_qs(-2))
    assert len(x2) == 6 + 6 + 7 + 7 - 2 - 2  # a and b are each in three cells


def test_free_cluster_barrier_bounds():
    """Free four hexagons: the start is four best regular hexagons, the four-fold state lies
    above two best pentagons and two best hexagons, and the barrier is far below the pinned."""
    b, lengths, en, fmax = mv.free_cluster_barrier(FourCellCluster(), K=6)
    hexa, pent = _best_regular(6), _best_regular(5)
    assert fmax < 1e-8
    assert en[0] == pytest.approx(4 * hexa, abs=1e-12)
    assert lengths[-1] == 0 and lengths[0] == pytest.approx(FourCellCluster().edge, rel=1e-3)
    assert en[-1] >= 2 * pent + 2 * hexa - 1e-12
    assert np.all(np.diff(en) >= -1e-12)  # uphill all the way to the four-fold state
    assert 0 < b < 0.05 * du_mf(0)


def test_perimeter_only_is_the_pinned_honeycomb_without_area_terms():
    """Closed form against the tissue route: only the edge's vertices free in a honeycomb."""
    m = VertexModel(terms=(PerimeterElasticity(1.0, 3.722),))
    rp = restricted_barrier(honeycomb(4, 4), m, 0, "edge", K=8)
    assert rp.converged
    assert rp.barrier == pytest.approx(mv.perimeter_only_barrier(FourCellCluster()), rel=1e-9)
    assert mv.perimeter_only_barrier(FourCellCluster()) < du_mf(0)


def test_variant_table_has_every_variant():
    tab = mv.variant_table(q_values=(0,), K=6)
    assert tab["pinned"][0] == pytest.approx(float(du_mf(0)))
    assert tab["pinned_unit_area"][0] == pytest.approx(tab["pinned"][0])  # hexagons: same
    assert 0 < tab["outer_free"][0] < tab["perimeter_only"][0] < tab["pinned"][0]

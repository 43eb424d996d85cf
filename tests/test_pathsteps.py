"""The named steps of a path (`intercalate.pathsteps`), shared by `T1Path` and the rosette."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate import topology as topo
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.pathsteps import (
    EdgeStepper,
    close_edge,
    same_by_cells,
    same_positions,
    set_length,
    shrink_edge,
)
from intercalate.workstate import State

MODEL = VertexModel(p0=3.7)


@pytest.fixture(scope="module")
def relaxed():
    res = Minimizer(MODEL, topology="fixed").relax(voronoi_tissue(16, seed=3))
    assert res.converged, res.reason
    return res.tissue


def test_set_length_keeps_midpoint_and_direction(relaxed):
    st = State.from_tissue(relaxed)
    a, b = (int(v) for v in relaxed.edges[1])
    d0 = st.edge_vector(a, b)
    m0 = st.x[a] + 0.5 * d0
    set_length(st, a, b, 0.123)
    d1 = st.edge_vector(a, b)
    assert np.linalg.norm(d1) == pytest.approx(0.123, rel=1e-14)
    np.testing.assert_allclose(st.x[a] + 0.5 * d1, m0, atol=1e-14)
    np.testing.assert_allclose(d1 / np.linalg.norm(d1), d0 / np.linalg.norm(d0), atol=1e-14)


@pytest.mark.parametrize("linear", [False, True])
def test_shrink_then_close_gives_the_four_fold_state(relaxed, linear):
    """K - 1 constrained steps at L (1 - k/K), each at its length; then one merged vertex
    with four cells, relaxed while pinned; the energy rises towards it (a barrier)."""
    st = State.from_tissue(relaxed)
    a, b = (int(v) for v in relaxed.edges[3])
    L = float(np.linalg.norm(st.edge_vector(a, b)))
    mini = Minimizer(MODEL, topology="fixed")
    ref = topo.adjacency_pairs(st.cells)
    stepper = EdgeStepper(mini, st, linear=linear)
    seen = []

    def on_step(k, lk, res, con):
        assert res.converged, res.reason
        assert con.length == lk
        assert np.linalg.norm(st.edge_vector(a, b)) == pytest.approx(lk, rel=1e-12)
        seen.append((k, lk, res.energy))

    K = 5
    shrink_edge(stepper, a, b, L, K, ref, ref, on_step)
    assert [k for k, _, _ in seen] == [1, 2, 3, 4]
    np.testing.assert_allclose([lk for _, lk, _ in seen], L * (1 - np.arange(1, K) / K))
    res = close_edge(stepper, a, b, ref, ref)
    assert res.converged, res.reason
    assert topo.vertex_degrees(st.cells, len(st.x))[a] == 4
    assert res.energy > MODEL.energy(relaxed)


def test_same_state_tests_ignore_translations_and_vertex_ids(relaxed):
    s1 = State.from_tissue(relaxed)
    s2 = s1.copy()
    s2.x = s2.x + np.array([0.3, -0.2])
    assert same_positions(s1, s2, s2.x) and same_by_cells(s1, s2)
    # the same configuration with two vertex ids exchanged
    perm = np.arange(len(s1.x))
    perm[[0, 5]] = perm[[5, 0]]
    s3 = State(s1.x[perm], [perm[c] for c in s1.cells], s1.box)
    # vertex v of s1 is vertex perm^-1[v] of s3: ids differ, cells around them do not
    assert not same_positions(s3, s1, s1.x)
    assert same_by_cells(s3, s1)
    s4 = s1.copy()
    s4.x[2] += 1e-3
    assert not same_by_cells(s4, s1)

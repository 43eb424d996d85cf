"""The minimiser's working state (`intercalate.workstate`): coordinates, merges and splits."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate import topology as topo
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.workstate import (
    Coordinates,
    EdgeLength,
    State,
    cells_at,
    joined,
    merge_vertices,
    split_rates,
    split_valid,
    split_vertex,
)

MODEL = VertexModel(p0=3.7)


@pytest.fixture(scope="module")
def relaxed():
    res = Minimizer(MODEL).relax(voronoi_tissue(16, seed=3))
    assert res.converged, res.reason
    return res.tissue


def test_constrained_coordinates_keep_the_length_and_pull_is_the_chain_rule(relaxed):
    """Any ``z`` unpacks to a state with the constrained length exactly, and ``pull`` is the
    gradient in ``z`` (checked against central finite differences of the energy)."""
    st = State.from_tissue(relaxed)
    a, b = (int(v) for v in relaxed.edges[4])
    con = EdgeLength(a, b, 0.37)
    coords = Coordinates(st, con)
    mini = Minimizer(MODEL, kernel="numpy")
    z = coords.pack(st)
    rng = np.random.default_rng(0)
    z = z + 1e-3 * rng.standard_normal(z.size)
    x = coords.unpack(z, st.x)
    d = x[b] - x[a]
    d -= st.box * np.round(d / st.box)
    assert np.linalg.norm(d) == pytest.approx(0.37, rel=1e-13)
    _, g = mini.evaluate(x, st)
    gz = coords.pull(g, z)
    h = 1e-6
    for i in rng.choice(z.size, 8, replace=False).tolist() + [z.size - 3, z.size - 1]:
        dz = np.zeros_like(z)
        dz[i] = h
        ep = mini.evaluate(coords.unpack(z + dz, st.x), st)[0]
        em = mini.evaluate(coords.unpack(z - dz, st.x), st)[0]
        assert gz[i] == pytest.approx((ep - em) / (2 * h), abs=1e-7)


def test_snapshot_has_its_own_positions_and_the_same_cells(relaxed):
    st = State.from_tissue(relaxed)
    snap = st.snapshot()
    assert all(c is d for c, d in zip(snap.cells, st.cells, strict=True))
    snap.x[0] += 1.0
    assert not np.array_equal(snap.x[0], st.x[0])


def test_merge_then_split_restores_the_neighbours(relaxed):
    """An edge merged into a four-fold vertex and split back the old way gives back the
    starting adjacency; the split direction and length are those asked for."""
    st = State.from_tissue(relaxed)
    before = topo.adjacency_pairs(st.cells)
    a, b = (int(v) for v in relaxed.edges[2])
    pair = tuple(sorted(c for c in range(relaxed.n_cells) if joined([st.cells[c]], a, b)))
    mid = st.x[a] + 0.5 * st.edge_vector(a, b)
    ev = merge_vertices(st, a, b)
    assert ev.kind == "merge" and ev.cells == pair and ev.vertex == a
    np.testing.assert_allclose(st.x[a], mid, atol=1e-15)
    assert len(cells_at(st, a)) == 4
    assert merge_vertices(st, a, b) is None  # no longer an edge
    opened = [r for r in split_rates(Minimizer(MODEL), st, a) if tuple(sorted(r[1])) == pair]
    assert len(opened) == 1
    _, p, u = opened[0]
    nb = split_vertex(st, a, p, u, 1e-3)
    assert topo.adjacency_pairs(st.cells) == before
    np.testing.assert_allclose(np.linalg.norm(st.edge_vector(a, nb)), 1e-3, rtol=1e-12)
    assert split_valid(st, a, nb)


def test_a_pinned_vertex_survives_a_merge_and_two_pinned_refuse(relaxed):
    st = State.from_tissue(relaxed)
    a, b = (int(v) for v in relaxed.edges[6])
    assert merge_vertices(st.copy(), a, b, pinned={a, b}) == "two pinned vertices met"
    ev = merge_vertices(st, a, b, pinned={b})
    assert ev.vertex == b


def test_split_rate_is_the_energy_slope_of_opening_with_per_cell_parameters():
    """The local rate (only the fan's cells are measured) against finite differences of the
    tissue's energy, with per-cell p0 and a line tension (every coefficient per cell)."""
    from intercalate.energy import AreaElasticity, LineTension, PerimeterElasticity

    p0 = np.linspace(3.5, 3.8, 16)
    model = VertexModel(
        terms=(AreaElasticity(1.0, 1.0), PerimeterElasticity(1.0, p0), LineTension(0.05))
    )
    t = Minimizer(model).relax(voronoi_tissue(16, seed=3)).tissue
    st = State.from_tissue(t)
    a, b = (int(v) for v in t.edges[4])
    assert merge_vertices(st, a, b) is not None
    mini = Minimizer(model, kernel="numpy")
    e0 = mini.evaluate(st.x, st)[0]
    for rate, pair, u in split_rates(mini, st, a):
        if u is None:
            continue
        slopes = []
        for delta in (1e-6, 2e-6):
            s = st.copy()
            split_vertex(s, a, pair, u, delta)
            slopes.append((mini.evaluate(s.x, s)[0] - e0) / delta)
        # first order: (E(delta) - E0) / delta = rate + O(delta); extrapolate delta -> 0
        assert abs((2 * slopes[0] - slopes[1]) - rate) < 1e-5 * max(1.0, abs(rate))


def test_snapshot_keeps_the_frozen_vertices():
    from intercalate.generate import honeycomb
    from intercalate.workstate import State

    st = State.from_tissue(honeycomb(4, 4))
    st.frozen = frozenset({1, 2})
    snap = st.snapshot()
    assert snap.frozen == st.frozen and snap.copy().frozen == st.frozen
    snap.x[0] += 1.0
    assert st.x[0, 0] != snap.x[0, 0]

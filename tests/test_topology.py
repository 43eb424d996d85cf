"""The combinatorics of tilings (`intercalate.topology`): counts that must hold on any torus
tiling (Euler characteristic 0, 3N edges of a trivalent tiling), and what merge, split and the
T1 flip do to them, on a honeycomb and on random Voronoi tilings."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate import topology as topo
from intercalate.generate import honeycomb, voronoi_tissue


def tilings():
    return [honeycomb(4, 4), voronoi_tissue(16, seed=3), voronoi_tissue(25, seed=8)]


@pytest.mark.parametrize("t", tilings(), ids=["honeycomb", "voronoi16", "voronoi25"])
def test_counts_of_a_trivalent_torus_tiling(t):
    cells, nv = t.cells, t.n_vertices
    edges, edge_cells = topo.edge_table(cells)[:2]
    assert len(edges) == 3 * len(cells) == sum(len(c) for c in cells) // 2
    assert np.all(edge_cells[:, 0] != edge_cells[:, 1])
    assert topo.euler_characteristic(cells, nv) == 0
    assert np.all(topo.vertex_degrees(cells, nv) == 3)
    fans = topo.fan_map(cells, nv)
    assert all(sorted(fans[v]) == sorted(vc) for v, vc in enumerate(topo.vertex_cells(cells, nv)))
    corner_vertex = topo.corner_arrays(cells)[0]
    assert len(corner_vertex) == sum(len(c) for c in cells)


@pytest.mark.parametrize("t", tilings()[1:], ids=["voronoi16", "voronoi25"])
def test_adjacency_views_agree(t):
    cells = t.cells
    pairs = topo.adjacency_pairs(cells)
    nb = topo.neighbour_lists(cells)
    assert all(i < j for i, j in pairs)
    assert {(i, j) for i in range(len(cells)) for j in nb[i] if i < j} == pairs
    for i in range(len(cells)):
        for j in range(len(cells)):
            if i != j:
                assert topo.cells_share_edge(cells, i, j) == ((min(i, j), max(i, j)) in pairs)
    # sides = number of neighbours when no two cells share two edges
    assert [len(c) for c in cells] == [len(n) for n in nb]


def test_merge_makes_a_fourfold_vertex_and_a_split_undoes_it():
    t = voronoi_tissue(16, seed=3)
    cells, nv = t.cells, t.n_vertices
    a, b = (int(x) for x in t.edges[5])
    merged = topo.merge_edge(cells, a, b)
    deg = topo.vertex_degrees(merged, nv)
    assert deg[a] == 4 and deg[b] == 0
    assert sum(len(c) for c in merged) == sum(len(c) for c in cells) - 2
    assert topo.euler_characteristic(merged, nv) == 0
    fan = topo.ring(merged, a)
    assert len(fan) == 4
    for k in range(4):  # consecutive sectors share their bounding ray
        assert fan[(k + 1) % 4][2] == fan[k][1]
    options = topo.split_options([c for c, _, _ in fan])
    assert len(options) == 2
    for pair in options:
        split = topo.split_vertex(merged, a, b, pair)
        assert np.all(topo.vertex_degrees(split, nv) == 3)
        assert topo.euler_characteristic(split, nv) == 0
        assert len(topo.edge_table(split)[0]) == 3 * len(cells)
        assert topo.cells_share_edge(split, *pair)
    # the compacted merged tiling has one vertex fewer and the same Euler characteristic
    small, keep = topo.compact(merged, nv)
    assert len(keep) == nv - 1 and b not in keep
    assert topo.euler_characteristic(small, nv - 1) == 0


def test_t1_flip_swaps_the_neighbours_and_keeps_the_counts():
    t = voronoi_tissue(25, seed=8)
    cells, nv = t.cells, t.n_vertices
    flipped = 0
    for k in range(t.n_edges):
        a, b = (int(x) for x in t.edges[k])
        try:
            new, roles = topo.t1_flip(cells, a, b)
        except topo.TopologyError:
            continue
        flipped += 1
        e1, e2, s1, s2 = (roles[r] for r in ("E1", "E2", "S1", "S2"))
        assert roles == topo.t1_roles(cells, a, b)
        assert not topo.cells_share_edge(new, e1, e2) and topo.cells_share_edge(new, s1, s2)
        sides = [len(c) for c in cells]
        new_sides = [len(c) for c in new]
        assert new_sides[e1] == sides[e1] - 1 and new_sides[e2] == sides[e2] - 1
        assert new_sides[s1] == sides[s1] + 1 and new_sides[s2] == sides[s2] + 1
        before, after = topo.adjacency_pairs(cells), topo.adjacency_pairs(new)
        assert before - after == {tuple(sorted((e1, e2)))}
        assert after - before == {tuple(sorted((s1, s2)))}
        assert topo.euler_characteristic(new, nv) == 0
        assert np.all(topo.vertex_degrees(new, nv) == 3)
        # flipping the new edge back restores the neighbours
        back, _ = topo.t1_flip(new, a, b)
        assert topo.adjacency_pairs(back) == before
    assert flipped > 10


def test_t1_of_a_non_edge_is_refused():
    t = honeycomb(4, 4)
    cells = t.cells
    a = int(cells[0][0])
    far = next(int(v) for v in cells[len(cells) // 2] if v not in set(cells[0].tolist()))
    with pytest.raises(topo.TopologyError):
        topo.t1_roles(cells, a, far)
    with pytest.raises(topo.TopologyError):
        topo.t1_allowed(cells, a, far)


def test_shared_edge_is_the_edge_tables_and_works_on_an_open_tiling():
    t = voronoi_tissue(32, seed=4)
    for e in range(0, t.n_edges, 5):
        c1, c2 = (int(c) for c in t.edge_cells[e])
        assert topo.shared_edge(t.cells, c1, c2) == tuple(int(v) for v in t.edges[e])
    # an open tiling (the first cell and its neighbours): no edge table, the pair still found
    c1, c2 = (int(c) for c in t.edge_cells[0])
    keep = sorted({c1, c2, *topo.neighbour_lists(t.cells)[c1]})
    part = [t.cells[c] for c in keep]
    with pytest.raises(topo.TopologyError):
        topo.edge_table(part)
    got = topo.shared_edge(part, keep.index(c1), keep.index(c2))
    assert got == tuple(int(v) for v in t.edges[0])
    far = next(c for c in range(t.n_cells) if c != c1 and c not in keep)
    with pytest.raises(topo.TopologyError, match="share 0 edges"):
        topo.shared_edge(t.cells, c1, far)


def test_allowed_t1_edges_leave_out_exactly_the_refused_ones():
    """A 16-cell Poisson tissue where some T1s are refused (S1 and S2 already neighbours):
    the allowed edges are the ones whose flip gives a valid tiling, the others refuse."""
    t = voronoi_tissue(16, seed=1, method="poisson")
    allowed = topo.allowed_t1_edges(t.cells, t.edges)
    assert 0 < len(allowed) < t.n_edges and allowed == sorted(allowed)
    for e, (a, b) in enumerate(t.edges):
        if e in allowed:
            cells, roles = topo.t1_flip(t.cells, int(a), int(b))
            assert topo.cells_share_edge(cells, roles["S1"], roles["S2"])
        else:
            with pytest.raises(topo.TopologyError, match="refused"):
                topo.t1_flip(t.cells, int(a), int(b))


def test_cells_at_is_the_scan_of_every_cell():
    t = voronoi_tissue(25, seed=8)
    cells = t.cells
    for v in (0, 7, 31, t.n_vertices - 1):
        assert topo.cells_at(cells, v)[0] == [c for c, vs in enumerate(cells) if v in vs]
    assert topo.cells_at([], 3) == [[]]

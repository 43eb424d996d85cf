import numpy as np
import pytest

from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.geometry import HEXAGON_SHAPE_INDEX, polygon_area, polygon_perimeter
from intercalate.tissue import Tissue
from intercalate.topology import TopologyError


def square_grid(n=3, side=1.0):
    """n x n square cells on a torus: every vertex four-fold."""
    verts = np.array([(i * side, j * side) for j in range(n) for i in range(n)], float)
    cells = []
    for j in range(n):
        for i in range(n):
            v = lambda a, b: (b % n) * n + (a % n)  # noqa: E731
            cells.append([v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)])
    return verts, cells, (n * side, n * side)


def test_tissue_is_backed_by_polydata_with_box():
    t = honeycomb(4, 4)
    assert t.mesh.n_cells == 16
    assert np.allclose(t.mesh.points[:, 2], 0)
    assert np.allclose(t.mesh.field_data["box"], t.box)
    # vertices is a view of the mesh points
    assert np.shares_memory(t.vertices, np.asarray(t.mesh.points))


def test_geometry_matches_unwrapped_polygons():
    t = voronoi_tissue(30, seed=3)
    polys = t.unwrapped_polygons()
    assert np.allclose([polygon_area(p) for p in polys], t.areas(), atol=1e-12)
    assert np.allclose([polygon_perimeter(p) for p in polys], t.perimeters(), atol=1e-12)
    assert t.areas().sum() == pytest.approx(t.box.prod(), rel=1e-12)
    # some cells cross the box edge
    spans = np.array([np.ptp(p, axis=0) for p in polys])
    lo = np.array([p.min(axis=0) for p in polys])
    assert np.any(lo < 0) or np.any(lo + spans > t.box)


def test_honeycomb_geometry():
    t = honeycomb(6, 6)
    assert np.allclose(t.areas(), 1.0)
    assert np.allclose(t.shape_indices(), HEXAGON_SHAPE_INDEX)
    assert np.all(t.neighbour_counts() == 6)
    assert np.all(t.vertex_degrees() == 3)
    assert t.n_edges == 3 * t.n_cells


def test_edges_cells_and_ends():
    t = voronoi_tissue(40, seed=0)
    e, ec = t.edges, t.edge_cells
    assert len(e) == t.n_vertices * 3 // 2
    ends = t.edge_end_cells()
    for k in range(0, len(e), 7):
        i, j = ec[k]
        assert t.edge(i, j) == k
        assert t.edge(j, i) == k
        s1, s2 = ends[k]
        assert e[k, 0] in t.cells[s1] and e[k, 1] in t.cells[s2]
        assert s1 not in (i, j) and s2 not in (i, j)
    with pytest.raises(ValueError, match="do not share an edge"):
        far = [c for c in range(t.n_cells) if c not in t.neighbours()[0] and c != 0][0]
        t.edge(0, far)
    with pytest.raises(ValueError, match="not in the tissue"):
        t.edge(0, 999)
    with pytest.raises(ValueError, match="not in the tissue"):
        t.resolve_edge(10_000)


def test_from_polygons_round_trip_and_four_fold_vertices():
    verts, cells, box = square_grid(3)
    t = Tissue.from_polygons(verts, cells, box)
    assert np.allclose(t.areas(), 1.0)
    assert np.all(t.vertex_degrees() == 4)
    with pytest.raises(TopologyError, match="more than three-fold"):
        t.check(allow_multifold=False)


def test_unwrapped_mesh_has_whole_cells():
    t = voronoi_tissue(20, seed=5)
    mesh = t.unwrapped_mesh()
    assert mesh.n_cells == t.n_cells
    assert np.allclose(mesh.compute_cell_sizes()["Area"], t.areas())


@pytest.mark.parametrize(
    "make, message",
    [
        (
            lambda v, c, b: Tissue(np.where(np.arange(len(v))[:, None] == 2, np.nan, v), c, b),
            "finite",
        ),
        (lambda v, c, b: Tissue(v, c, (0.0, 3.0)), "positive"),
        (lambda v, c, b: Tissue(v, c, (-1.0, 3.0)), "positive"),
        (lambda v, c, b: Tissue(v, [cc[::-1] for cc in c], b), "counter-clockwise|non-positive"),
        (lambda v, c, b: Tissue(v, c[:-1], b), "other side|not a closed|add up"),
        (lambda v, c, b: Tissue(v, [c[0][:2]] + c[1:], b), "sides"),
        (lambda v, c, b: Tissue(v, c + [[0, 1, 99]], b), "outside"),
        (lambda v, c, b: Tissue(v, c + [c[0]], b), "appears in cells|overlap"),
    ],
)
def test_bad_tilings_are_refused_clearly(make, message):
    verts, cells, box = square_grid(3)
    with pytest.raises(ValueError, match=message):
        make(verts, cells, box)


def test_setting_vertices_rewraps_and_validates():
    t = honeycomb(4, 4)
    x = t.vertices + t.box  # a whole periodic image
    t.vertices = x
    assert np.all(t.vertices < t.box) and np.all(t.vertices >= 0)
    assert np.allclose(t.areas(), 1.0)
    with pytest.raises(ValueError, match="finite"):
        bad = t.vertices.copy()
        bad[0, 0] = np.inf
        t.vertices = bad


def test_t1_swap_on_the_mesh():
    t = voronoi_tissue(36, seed=2)
    e = 5
    i, j = (int(c) for c in t.edge_cells[e])
    s1, s2 = (int(c) for c in t.edge_end_cells()[e])
    z = t.neighbour_counts()
    flipped = t.t1(e)
    flipped.check()
    z2 = flipped.neighbour_counts()
    assert z2[i] == z[i] - 1 and z2[j] == z[j] - 1
    assert z2[s1] == z[s1] + 1 and z2[s2] == z[s2] + 1
    new = flipped.edge(s1, s2)
    assert flipped.edge_lengths()[new] == pytest.approx(t.edge_lengths()[e])
    with pytest.raises(ValueError, match="do not share"):
        flipped.edge(i, j)
    # the input is unchanged and the box area is kept
    assert t.edge(i, j) == e
    assert flipped.areas().sum() == pytest.approx(t.box.prod())
    # flipping back restores the neighbour counts
    back = flipped.t1((s1, s2))
    assert np.array_equal(back.neighbour_counts(), z)


def test_t1_refusals():
    from intercalate.generate import honeycomb as hc

    # in a 2 x 2 honeycomb S1 and S2 already share an edge
    with pytest.raises(TopologyError, match="share two"):
        hc(2, 2).t1(0)
    verts, cells, box = square_grid(3)
    with pytest.raises(TopologyError, match="three-fold"):
        Tissue(verts, cells, box).t1(0)


def _plain(t):
    return t.vertices.copy(), [c.tolist() for c in t.cells], t.box


def test_from_polygons_refuses_coincident_vertices():
    v, cells, box = _plain(honeycomb(4, 4))
    Tissue.from_polygons(v, cells, box)  # the honeycomb itself is fine
    v[1] = v[0]
    with pytest.raises(TopologyError, match="vertices 0 and 1 are at the same point"):
        Tissue.from_polygons(v, cells, box)


def test_float_vertex_indices_are_refused_not_truncated():
    v, cells, box = _plain(honeycomb(4, 4))
    whole = [[float(i) for i in c] for c in cells]
    assert Tissue.from_polygons(v, whole, box).n_cells == 16  # 3.0 is the index 3
    whole[2][1] += 0.5
    with pytest.raises(ValueError, match="cell 2 has non-integer vertex indices"):
        Tissue.from_polygons(v, whole, box)

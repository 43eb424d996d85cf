"""The four-cell mean-field model of a T1 barrier (issue 4)."""

from __future__ import annotations

import re
import runpy
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from intercalate.geometry import (  # noqa: E402
    HEXAGON_UNIT_EDGE,
    polygon_area,
    regular_polygon_perimeter,
)
from intercalate.meanfield import (  # noqa: E402
    ROLES,
    FourCellCluster,
    cell_energy,
    cluster_for_qs,
    compare_barriers,
    du_mf,
    du_mf_cells,
    even_split,
    qs_splits,
    rescale_traces,
    topological_charge,
    unit_area_edge,
)

ROOT = Path(__file__).resolve().parents[1]
L = HEXAGON_UNIT_EDGE
CLUSTERS = [
    FourCellCluster(),
    FourCellCluster((5, 5)),
    FourCellCluster((4, 7), (5, 8)),
    FourCellCluster((9, 6), (3, 6)),
    FourCellCluster((4, 7), (5, 8), start="unit_area"),
    FourCellCluster((6, 6), (8, 3), start="unit_area"),
]


def interior_angles(xy):
    """Interior angles of a counter-clockwise polygon, from its vertex coordinates."""
    prev, nxt = np.roll(xy, 1, axis=0) - xy, np.roll(xy, -1, axis=0) - xy
    cross = prev[:, 0] * nxt[:, 1] - prev[:, 1] * nxt[:, 0]
    # angle from the edge to the next vertex round to the edge to the previous, inside the cell
    return np.mod(np.arctan2(-cross, np.einsum("ij,ij->i", prev, nxt)), 2 * np.pi)


def edge_lengths(xy):
    return np.linalg.norm(np.roll(xy, -1, axis=0) - xy, axis=1)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# --- geometry -----------------------------------------------------------------------------
@pytest.mark.parametrize("cluster", CLUSTERS, ids=str)
def test_start_is_the_regular_polygons_it_claims(cluster):
    for name, n, xy in zip(ROLES, cluster.sides, cluster.polygons(L).values(), strict=True):
        side = L if cluster.start == "edge" else np.sqrt(4 * np.tan(np.pi / n) / n)
        area = n * side**2 / (4 * np.tan(np.pi / n))
        if cluster.start == "unit_area":
            assert area == pytest.approx(1.0, rel=1e-13)
        assert xy.shape == (n, 2), name
        np.testing.assert_allclose(edge_lengths(xy), side, rtol=1e-13)
        np.testing.assert_allclose(interior_angles(xy), np.pi * (1 - 2 / n), rtol=1e-13)
        assert polygon_area(xy) == pytest.approx(area, rel=1e-13)  # positive: counter-clockwise
        assert edge_lengths(xy).sum() == pytest.approx(regular_polygon_perimeter(n, area))


def index_of(xy, p):
    """Index of the vertex of ``xy`` at ``p`` (None if there is none)."""
    hit = np.flatnonzero(np.linalg.norm(xy - np.asarray(p), axis=1) < 1e-12)
    return int(hit[0]) if hit.size else None


@pytest.mark.parametrize("l_over_L", [1.0, 0.6, 0.0, -0.4, -1.0])
def test_only_the_t1_vertices_move(l_over_L):
    c = FourCellCluster((5, 7), (4, 6))
    l = l_over_L * L
    t1_start = [(0.0, L / 2), (0.0, -L / 2)]
    t1_now = [(0.0, l / 2), (0.0, -l / 2)] if l >= 0 else [(l / 2, 0.0), (-l / 2, 0.0)]
    start, now = c.polygons(L), c.polygons(l)
    for name in ROLES:
        fixed = [
            v for v in start[name] if all(index_of(np.array([v]), p) is None for p in t1_start)
        ]
        assert all(index_of(now[name], v) is not None for v in fixed), name  # none of them moved
        moved = [v for v in now[name] if all(index_of(np.array([v]), f) is None for f in fixed)]
        assert all(any(index_of(np.array([v]), p) is not None for p in t1_now) for v in moved)
    # the shared cells lose a vertex after the flip and the end cells gain one
    expected = list(c.sides) if l >= 0 else [5 - 1, 7 - 1, 4 + 1, 6 + 1]
    assert [len(now[k]) for k in ROLES] == expected


def test_honeycomb_cluster_tiles_exactly_along_the_path():
    """With all Z = 6 the per-cell construction is a real T1 in a honeycomb patch."""
    c = FourCellCluster()

    def edges(xy):
        v = [tuple(p) for p in np.round(xy, 12) + 0.0]
        return {frozenset((v[i], v[(i + 1) % len(v)])) for i in range(len(v))}

    for l in np.linspace(L, -L, 9):
        if l == 0:
            continue
        e = {k: edges(xy) for k, xy in c.polygons(l).items()}
        shared_pair, end_pair = e["shared1"] & e["shared2"], e["end1"] & e["end2"]
        assert len(shared_pair) == (1 if l > 0 else 0)
        assert len(end_pair) == (0 if l > 0 else 1)
        for s in ("shared1", "shared2"):
            for t in ("end1", "end2"):
                assert len(e[s] & e[t]) == 1, (s, t, l)  # each shared cell borders each end cell
        assert c.shapes(l)[0].sum() == pytest.approx(4.0, rel=1e-13)  # total area conserved


def test_nonhexagonal_cells_do_not_tile():
    """The mean field is per cell: the angles at an end vertex sum to 2 pi only for Z = 6."""
    c = FourCellCluster((5, 5))
    polys = c.polygons(L)
    a = (0.0, L / 2)  # both shared cells and end1 meet here
    total = sum(interior_angles(polys[k])[index_of(polys[k], a)] for k in ROLES[:3])
    assert total == pytest.approx(np.pi * (3 - 2 / 5 - 2 / 5 - 2 / 6))
    assert total != pytest.approx(2 * np.pi)


# --- energy -----------------------------------------------------------------------------
def test_start_energy_matches_regular_polygon_closed_form():
    kappa, p0 = 1.0, 3.722
    hexagon = 4 * (kappa * (6 * L - p0) ** 2 + (3 * np.sqrt(3) / 2 * L**2 - 1) ** 2)
    assert hexagon == pytest.approx(4 * (6 * L - p0) ** 2, abs=1e-15)  # unit-area hexagons
    for method in ("closed", "polygons"):
        assert FourCellCluster().energy(L, kappa, p0, method=method) == pytest.approx(
            hexagon, abs=1e-14
        )
    c = FourCellCluster((4, 7), (5, 8))
    for kappa, p0 in [(1.0, 3.722), (10.0, 3.5)]:  # kappa weighs the perimeter term
        expected = sum(
            kappa * (n * L - p0) ** 2 + (n * L**2 / (4 * np.tan(np.pi / n)) - 1) ** 2
            for n in c.sides
        )
        assert c.energy(L, kappa, p0) == pytest.approx(expected, rel=1e-13)


def test_cell_energy_is_the_vertex_model_energy():
    """The mean field uses the simulation's energy, so the two barriers are comparable."""
    from intercalate.energy import VertexModel

    rng = np.random.default_rng(4)
    a, p = rng.uniform(0.3, 2.0, 50), rng.uniform(2.5, 5.0, 50)
    for kappa, p0 in [(1.0, 3.722), (0.1, 3.9), (10.0, 3.5)]:
        u, _, _ = VertexModel(kappa=kappa, p0=p0).coefficients(a, p)
        np.testing.assert_allclose(cell_energy(a, p, kappa, p0), u, rtol=1e-14)


@pytest.mark.parametrize("cluster", CLUSTERS, ids=str)
@pytest.mark.parametrize("kappa, p0", [(1.0, 3.722), (10.0, 3.5), (0.5, 3.9)])
def test_closed_form_equals_direct_polygon_evaluation(cluster, kappa, p0):
    l = np.concatenate([np.linspace(L, -L, 23), [0.0, 1e-9, -1e-9]])
    closed = cluster.energy(l, kappa, p0)
    direct = cluster.energy(l, kappa, p0, method="polygons")
    np.testing.assert_allclose(closed, direct, rtol=1e-12, atol=1e-13)


def test_honeycomb_barrier_by_hand():
    """At the fourfold vertex each shared hexagon has lost two triangles of area
    (sqrt(3)/8) L^2, i.e. 1/6 in all, and has edges 3 L + 2 (sqrt(7)/2) L. Each end
    hexagon has gained 1/6 and has edges 4 L + sqrt(7) L."""
    p0 = 3.722
    shared = (1 / 6) ** 2 + ((3 + np.sqrt(7)) * L - p0) ** 2
    end = (1 / 6) ** 2 + ((4 + np.sqrt(7)) * L - p0) ** 2
    expected = 2 * shared + 2 * end - 4 * (6 * L - p0) ** 2
    l_max, du = FourCellCluster().saddle(1.0, p0)
    assert (l_max, du) == (0.0, pytest.approx(expected, rel=1e-12))
    assert du_mf(0) == pytest.approx(expected, rel=1e-12)


def barrier_by_polygons(cluster, kappa=1.0, p0=3.722, n=65):
    """The pre-flip barrier from the vertex coordinates on a grid (the second route).

    The grid holds both ends, l = 0 and l = L, where these paths peak."""
    u = cluster.energy(np.linspace(0.0, cluster.edge, n), kappa, p0, method="polygons")
    return u.max() - u[-1]


def test_qs_is_the_topological_charge_of_the_end_cells():
    """Q_S = (6 - Z_S1) + (6 - Z_S2) on the end cells, as in transition.T1Path."""
    assert topological_charge(5, 7) == 0 and topological_charge(4, 5) == 3
    for q in range(-4, 5):
        z = even_split(q)
        assert abs(z[0] - z[1]) <= 1 and (6 - z[0]) + (6 - z[1]) == q
        assert cluster_for_qs(q).z_ends == z and cluster_for_qs(q).z_shared == (6, 6)
        assert cluster_for_qs(q).q_s == q and cluster_for_qs(q).q_shared == 0
        assert cluster_for_qs(q, q_on="shared").z_shared == z
        assert cluster_for_qs(q, q_on="shared").q_shared == q
    for q in range(-6, 7):
        for z1, z2 in qs_splits(q):
            assert z1 <= z2 and (6 - z1) + (6 - z2) == q and 4 <= z1 and z2 <= 9


def test_du_mf_decreases_with_qs():
    """The default reading: barriers fall with Q_S and vanish for Q_S >= 1, as simulated."""
    q = np.arange(-4, 5)
    du = du_mf(q, 1.0, 3.722)
    assert np.all(du >= 0)
    assert np.all(np.diff(du) <= 0)
    assert np.all(np.diff(du[q <= 1]) < 0)  # strictly while there is a barrier
    assert np.all(du[q < 1] > 0) and np.all(du[q >= 1] == 0)
    for qq, d in zip(q, du, strict=True):  # the closed form agrees with the polygons
        assert d == pytest.approx(barrier_by_polygons(cluster_for_qs(qq)), abs=1e-5), qq
    # a downhill path has no barrier: the maximum is the start. A regular pentagon of edge L
    # has area < 1 and p < p0, so pulling its vertex out (an end cell) lowers its energy.
    assert FourCellCluster((6, 6), (5, 5)).saddle() == (L, 0.0)
    a, p = FourCellCluster((6, 6), (5, 5)).shapes(np.array([L, 0.0]))
    assert a[0, 2] < 1 and a[1, 2] > a[0, 2] and p[0, 2] < 3.722 < 3.722 + p[1, 2] - p[0, 2]


def test_shared_reading_rises_with_the_shared_charge():
    """Q_S put on the cells sharing the edge makes du_mf grow with it."""
    q = np.arange(-4, 5)
    du = du_mf(q, q_on="shared")
    assert np.all(np.diff(du) >= 0) and du[0] == 0 and du[-1] > du[-2] > 0
    assert du_mf(0, q_on="shared") == du_mf(0)  # the two readings agree for the honeycomb
    for qq in (-1, 2):
        assert du_mf(qq, q_on="shared") == pytest.approx(
            barrier_by_polygons(cluster_for_qs(qq, q_on="shared")), abs=1e-5
        )


def test_unit_area_start():
    """Each cell starts as the unit-area regular polygon; for hexagons nothing changes."""
    assert unit_area_edge(6) == pytest.approx(L, rel=1e-14)
    assert unit_area_edge(5) > L > unit_area_edge(7)
    hexes = FourCellCluster(start="unit_area")
    ls = np.linspace(L, -L, 9)
    np.testing.assert_allclose(hexes.energy(ls), FourCellCluster().energy(ls), atol=1e-12)
    c = FourCellCluster((6, 6), (5, 7), start="unit_area")
    a, _ = c.shapes(L)
    np.testing.assert_allclose(a, 1.0, rtol=1e-13)
    assert c.barrier() == pytest.approx(barrier_by_polygons(c), abs=1e-5)
    # from unit area, a cell with few sides is stiffer: the trend in Q_S reverses
    du = du_mf(np.arange(-4, 5), start="unit_area")
    assert np.all(np.diff(du) > 0)
    with pytest.raises(ValueError):
        FourCellCluster(start="relaxed")


def test_du_mf_cells_takes_all_four_side_numbers():
    ze1, ze2, zs1, zs2 = (
        [6, 5, 7, 3, 6, -1],
        [6, 6, 5, 6, 6, 6],
        [6, 7, 5, 6, 2, 6],
        [6, 6, 6, 6, 6, 6],
    )
    got = du_mf_cells(ze1, ze2, zs1, zs2)
    for i in range(3):
        c = FourCellCluster((ze1[i], ze2[i]), (zs1[i], zs2[i]))
        assert got[i] == c.barrier()
    assert got[0] == du_mf(0)
    assert np.isnan(got[3:]).all()  # a shared triangle, an end "2-gon", a missing side number
    ua = du_mf_cells([5], [6], [7], [6], start="unit_area")
    assert ua[0] == FourCellCluster((5, 6), (7, 6), start="unit_area").barrier()
    with pytest.raises(ValueError):
        du_mf_cells([6, 6], [6], [6], [6])


@pytest.mark.parametrize("q_on", ["ends", "shared"])
def test_unequal_split_at_the_same_qs(q_on):
    assert qs_splits(2) == [(4, 6), (5, 5)]
    assert qs_splits(-4) == [(7, 9), (8, 8)]
    for q in range(-4, 5):
        even = cluster_for_qs(q, q_on=q_on).barrier()
        other = [cluster_for_qs(q, sp, q_on=q_on).barrier() for sp in qs_splits(q)]
        if q_on == "shared":  # the shared cell's rise to the fourfold vertex is convex in Z
            assert all(b >= even - 1e-12 for b in other), q
        else:  # the end cell's is concave: the even split has the highest barrier
            assert all(b <= even + 1e-12 for b in other), q
    assert cluster_for_qs(-1, (5, 8)).barrier() < cluster_for_qs(-1).barrier()
    assert cluster_for_qs(2, (4, 6), q_on="shared").barrier() > du_mf(2, q_on="shared") > 0
    with pytest.raises(ValueError):
        cluster_for_qs(2, (4, 5))  # charge 3, not 2


def test_profile_symmetries_follow_the_geometry():
    l = np.linspace(L, -L, 31)
    # exchanging the two shared (or the two end) cells is a mirror of the cluster
    a, b = (4, 7), (5, 8)
    for swapped, pair, flip in [
        (FourCellCluster(a[::-1], b), ("shared1", "shared2"), [-1.0, 1.0]),
        (FourCellCluster(a, b[::-1]), ("end1", "end2"), [1.0, -1.0]),
    ]:
        for x in (0.7 * L, 0.0, -0.5 * L):
            mine, theirs = FourCellCluster(a, b).polygons(x), swapped.polygons(x)
            for k, m in zip(pair, pair[::-1], strict=True):
                assert {tuple(v) for v in np.round(mine[k] * flip, 12) + 0.0} == {
                    tuple(v) for v in np.round(theirs[m], 12) + 0.0
                }
        np.testing.assert_allclose(FourCellCluster(a, b).energy(l), swapped.energy(l), rtol=1e-14)
    # l -> -l is no symmetry: the pinned outer vertices form a sqrt(3) L x 2 L rectangle ...
    c = FourCellCluster()
    outer = np.array([c.polygons(L)[k][i] for k, i in (("shared1", 1), ("shared1", -2))])
    np.testing.assert_allclose(np.abs(outer), [[np.sqrt(3) / 2 * L, L]] * 2, rtol=1e-13)
    u = c.energy(l)
    assert not np.allclose(u, u[::-1])
    # ... the two branches meet at the fourfold vertex, and the pinned post-flip branch climbs
    assert c.energy(1e-12) == pytest.approx(c.energy(-1e-12), abs=1e-10)
    assert np.all(np.diff(c.energy(np.linspace(0, -L, 21))) > 0)


def test_bad_input():
    with pytest.raises(ValueError):
        FourCellCluster((3, 6))  # a shared triangle cannot lose a side
    with pytest.raises(ValueError):
        FourCellCluster().energy(1.01 * L)
    with pytest.raises(ValueError):
        FourCellCluster().energy(0.5, method="mesh")
    with pytest.raises(ValueError):
        cluster_for_qs(0, q_on="middle")


# --- comparison with simulation -------------------------------------------------------------
def synthetic_traces():
    """Traces e = e0 + B (1 - x^2) on x = l / L in [1, -1]: peak B at the flip."""
    x = np.linspace(1, -1, 41)
    return [(x * L0, e0 + B * (1 - x**2), L0) for L0, e0, B in [(0.5, 3.0, 0.2), (1.1, -7.0, 2.5)]]


def test_rescale_traces_collapses_synthetic_traces():
    x = np.linspace(1, -1, 41)
    for xs, ys in rescale_traces(synthetic_traces()):
        np.testing.assert_allclose(xs, x, rtol=1e-14)
        np.testing.assert_allclose(ys, 1 - x**2, atol=1e-14)
    # an external energy scale (e.g. du_mf of each trace's Q_S) rescales by that instead
    (_, y1), (_, y2) = rescale_traces(synthetic_traces(), barriers=[0.4, 2.5])
    np.testing.assert_allclose(y1.max(), 0.5)
    np.testing.assert_allclose(y2.max(), 1.0)


def test_rescale_traces_drops_barrierless_traces():
    flat = (np.linspace(1, -1, 5), np.linspace(0, -1, 5), 1.0)
    with pytest.warns(UserWarning, match="dropped 1"):
        out = rescale_traces([*synthetic_traces(), flat])
    assert len(out) == 2
    with pytest.raises(ValueError):
        rescale_traces([(np.arange(3.0), np.arange(4.0), 1.0)])
    with pytest.raises(ValueError):
        rescale_traces(synthetic_traces(), barriers=[1.0])


def test_compare_barriers_on_synthetic_data():
    """Two samples c du_mf +- d per Q_S: mean c du_mf, s.e. d, ratio c."""
    c, d = 0.3, 0.01
    q = np.array([-2, -2, 0, 0, 2])
    mf = du_mf(q)
    du = c * mf + d * np.array([1, -1, 1, -1, 0]) + np.array([0, 0, 0, 0, 0.05])
    t = compare_barriers(q, du, 1.0, 3.722, q_values=[-3, -2, 0, 2])
    np.testing.assert_array_equal(t.q_s, [-3, -2, 0, 2])
    np.testing.assert_array_equal(t.count, [0, 2, 2, 1])
    np.testing.assert_allclose(t.du_mf, du_mf([-3, -2, 0, 2]))
    np.testing.assert_allclose(t.du_mean[1:], [c * mf[0], c * mf[2], 0.05])
    np.testing.assert_allclose(t.du_sem[1:3], d)
    np.testing.assert_allclose(t.ratio[1:3], c)
    assert np.isnan(t.du_mean[0]) and np.isnan(t.du_sem[3])
    assert np.isnan(t.ratio[3])  # du_mf(2) = 0: no ratio
    assert t.du_mf_edges is None
    md = t.to_markdown()
    assert md.splitlines()[0].startswith("| Q_S | du_mf | mean simulated du ± s.e. | n |")
    assert f"| -2 | {du_mf(-2):.3f} | {c * mf[0]:.3f} ± {d:.3f} | 2 | {c:.3f} |" in md
    assert f"| -3 | {du_mf(-3):.3f} | — | 0 | — |" in md
    # per-edge mean-field barriers are averaged per row, NaNs left out
    per_edge = np.array([1.0, 3.0, np.nan, 0.5, 0.2])
    t = compare_barriers(q, du, q_values=[-3, -2, 0, 2], du_mf_edges=per_edge)
    np.testing.assert_allclose(t.du_mf_edges[1:], [2.0, 0.5, 0.2])
    np.testing.assert_allclose(t.ratio_edges[1:], t.du_mean[1:] / [2.0, 0.5, 0.2])
    assert np.isnan(t.du_mf_edges[0]) and "per-edge du_mf" in t.to_markdown()
    with pytest.raises(ValueError):
        compare_barriers([10.5], [0.1])
    with pytest.raises(ValueError):
        compare_barriers(q, du, du_mf_edges=per_edge[:3])


# --- documentation and gallery -----------------------------------------------------------
def test_readme_table_matches_the_module():
    text = (ROOT / "docs" / "guide" / "meanfield.md").read_text()
    text = text.split("<!-- table:start -->")[1].split("<!-- table:end -->")[0]
    rows = re.findall(r"^\| (-?\d+) \| ([\d.]+) \|", text, flags=re.M)
    assert len(rows) >= 9
    for q, value in rows:
        assert float(value) == pytest.approx(float(du_mf(int(q))), abs=6e-4), q


def test_gallery_script_runs_without_a_survey(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("INTERCALATE_OUT", raising=False)
    monkeypatch.setitem(sys.modules, "intercalate.survey", None)  # import fails: guarded cell off
    runpy.run_path(str(ROOT / "gallery" / "plot_fig2a_meanfield.py"), run_name="__main__")
    assert sorted(p.name for p in (tmp_path / "out" / "gallery").iterdir()) == [
        "fig2a_meanfield.png",
        "fig2c_meanfield.png",
        "meanfield_cluster.png",
    ]

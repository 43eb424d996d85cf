"""Locality of T1 barriers: rings, energy shares, restricted relaxations."""

import numpy as np
import pytest

from intercalate import locality as lo
from intercalate.energy import VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.meanfield import FourCellCluster
from intercalate.minimize import Minimizer, State
from intercalate.transition import T1Path


@pytest.fixture(scope="module")
def relaxed32():
    m = VertexModel(1.0, 3.722)
    res = Minimizer(m, topology="fixed").relax(voronoi_tissue(32, seed=7))
    assert res.converged
    return res.tissue, m


def _t1_edges(t, n):
    from intercalate.topology import allowed_t1_edges

    return allowed_t1_edges(t.cells, t.edges)[:n]


def test_cell_rings_on_the_honeycomb():
    t = honeycomb(8, 8)
    e = 0
    a, b = (int(v) for v in t.edges[e])
    from intercalate.topology import t1_roles

    four = list(t1_roles(t.cells, a, b).values())
    rings = lo.cell_rings(t.cells, four, 3)
    # four cells in a rhombus: 10 cells around them, then 16, then 22
    assert np.bincount(rings).tolist() == [4, 10, 16, 22, 12]
    nb = t.neighbours()
    for c in range(t.n_cells):  # neighbours differ by at most one ring
        assert all(abs(int(rings[c]) - int(rings[n])) <= 1 for n in nb[c])
    with pytest.raises(ValueError, match="at least one cell"):
        lo.cell_rings(t.cells, [])


def test_frozen_vertices_stay_put(relaxed32):
    t, m = relaxed32
    st = State.from_tissue(t)
    rng = np.random.default_rng(1)
    st.x += 0.02 * rng.standard_normal(st.x.shape)
    frozen = np.arange(0, t.n_vertices, 2)
    st.frozen = frozenset(int(v) for v in frozen)
    x_before = st.x.copy()
    res = Minimizer(m, topology="fixed").minimize(st)
    assert res.converged
    assert np.array_equal(st.x[frozen], x_before[frozen])
    free = np.arange(1, t.n_vertices, 2)
    assert np.abs(st.x[free] - x_before[free]).max() > 1e-3
    # the free vertices are relaxed (forces on them vanish), the frozen ones are not
    g = m.gradient(st.to_tissue(validate=False)[0])
    assert np.abs(g[free]).max() < 1e-8
    assert np.abs(g[frozen]).max() > 1e-4
    assert st.copy().frozen == st.frozen


def test_unrestricted_shrink_matches_t1path(relaxed32):
    t, m = relaxed32
    mini = Minimizer(m, topology="fixed")
    path = T1Path(m, K=8, minimizer=mini, find_saddle=False, relax_start=False)
    for e in _t1_edges(t, 3):
        r = path.run(t, e)
        rp = lo.restricted_barrier(t, m, e, None, K=8, minimizer=mini)
        assert rp.converged
        assert np.allclose(rp.energies, r.energies[: r.flip_index + 1], atol=1e-9)
        assert rp.barrier == pytest.approx(r.barrier, abs=1e-9)


def test_restricted_barriers_fall_as_the_free_region_grows(relaxed32):
    t, m = relaxed32
    for e in _t1_edges(t, 4):
        paths = [lo.restricted_barrier(t, m, e, lev, K=8) for lev in lo.LEVELS]
        assert all(p.converged for p in paths)
        n_free = [p.n_free for p in paths]
        assert n_free == sorted(n_free) and n_free[0] == 2
        # nested free sets: each state's constrained minimum can only go down
        en = np.array([p.energies for p in paths])
        assert np.all(np.diff(en, axis=0) <= 1e-8)
        assert paths[0].barrier > paths[-1].barrier


def test_pinned_honeycomb_is_the_four_cell_mean_field():
    """Only the edge's vertices free in a honeycomb: exactly the paper's pinned cluster."""
    t, m = honeycomb(4, 4), VertexModel(1.0, 3.722)
    rp = lo.restricted_barrier(t, m, 0, "edge", K=10)
    mf = FourCellCluster()
    expected = mf.energy(rp.lengths, 1.0, 3.722) - mf.energy(mf.edge, 1.0, 3.722)
    assert np.allclose(rp.energies - rp.energies[0], expected, atol=1e-10)
    assert rp.barrier == pytest.approx(mf.barrier(1.0, 3.722), rel=1e-9)


def test_energy_shares_add_up(relaxed32):
    t, m = relaxed32
    path = T1Path(m, K=6)
    e = _t1_edges(t, 1)[0]
    row = lo.edge_locality(t, m, e, path, levels=("edge", None), n_rings=6)
    assert sum(row["ring_sizes"][:7]) == t.n_cells  # six rings cover 32 cells
    assert row["share_6"] == pytest.approx(1.0, abs=1e-9)
    assert row["abs_share_6"] == pytest.approx(1.0, abs=1e-9)
    assert 0 < row["abs_share_0"] < 1
    assert row["barrier_all"] == pytest.approx(row["shrink_barrier"], abs=1e-8)
    assert row["barrier_edge"] > row["barrier_all"]
    s = lo.summarize_locality([row], levels=("edge", None), n_rings=6)
    assert s["n"] == 1 and s["barrier"]["all"][0] == pytest.approx(1.0)
    # the ring sums of the energy change are the total change, state by state
    r = path.run(t, e)
    signed, absolute = lo.ring_energy_changes(m, r.states, lo.cell_rings(t.cells, [0], 2))
    assert np.allclose(signed.sum(axis=1), r.energies - r.energies[0], atol=1e-10)
    assert np.all(absolute >= np.abs(signed) - 1e-15)


def test_bad_level_is_refused(relaxed32):
    t, _ = relaxed32
    with pytest.raises(ValueError, match="level"):
        lo.free_vertices(t, _t1_edges(t, 1)[0], -1)


def test_the_embedded_rows_give_the_guides_tables():
    """gallery/data/locality_rows.json.gz (read by the gallery instead of ten minutes of
    computing) is the run behind docs/guide/locality.md: its summary is the guide's table."""
    import gzip
    import json
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    with gzip.open(root / "gallery" / "data" / "locality_rows.json.gz", "rt") as fh:
        rows = [
            {k: (np.asarray(v) if isinstance(v, list) else v) for k, v in r.items()}
            for r in json.load(fh)
        ]
    guide = (root / "docs" / "guide" / "locality.md").read_text()
    s = lo.summarize_locality(rows)
    n_flagged = sum(r["flagged"] for r in rows)
    assert f"{len(rows)} edges, 0 T1s refused" in guide
    assert f"{n_flagged} of the {len(rows)} are *flagged*" in guide
    assert f"Over the {s['n_shares']} edges with a barrier above `1e-3`" in guide
    names = ["the four cells", "+ ring 1", "+ ring 2", "+ ring 3"]
    for k, name in enumerate(names):
        a, b = s["share"][k], s["abs_share"][k]
        cells = f"| {name} | {a[0]:.3f} ({a[1]:.3f}) | {b[0]:.3f} ({b[1]:.3f}) |"
        assert cells in guide, cells
    for n, (mean, med) in s["barrier"].items():
        pattern = rf"\| {s['mean_barrier'][n]:.4f} \| {mean:.2f}( \({med:.2f}\))? \|"
        assert re.search(pattern, guide), n

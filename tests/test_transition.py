import numpy as np
import pytest

from intercalate import topology as topo
from intercalate.energy import VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.pathsteps import set_length
from intercalate.tissue import Tissue
from intercalate.transition import T1Path


def edge_classes(t):
    """Edge indices grouped by orientation (angle mod pi, rounded)."""
    v = t.edge_vectors()
    ang = np.round(np.degrees(np.arctan2(v[:, 1], v[:, 0])) % 180.0).astype(int) % 180
    return {a: np.flatnonzero(ang == a) for a in np.unique(ang)}


def check_path(res, model):
    assert res.converged, res.reason
    assert np.all(np.isfinite(res.energies))
    assert res.barrier >= 0 and np.isfinite(res.barrier)
    assert res.protocol_barrier >= res.barrier - 1e-12
    # states are valid tilings; the T1 happened: S1 and S2 share an edge after the flip
    for i in (0, res.flip_index, len(res.states) - 1):
        res.tissue(i).check()
    last = res.states[-1]
    assert topo.cells_share_edge(last.cells, res.roles["S1"], res.roles["S2"])
    assert not topo.cells_share_edge(last.cells, res.roles["E1"], res.roles["E2"])
    # energies recorded equal an independent evaluation of each state
    for i in (1, res.flip_index, len(res.states) - 2):
        assert model.energy(res.tissue(i)) == pytest.approx(res.energies[i], abs=1e-11)


@pytest.fixture(scope="module")
def honeycomb_barriers():
    model = VertexModel()
    t = honeycomb(8, 8)
    path = T1Path(model, K=8)
    out = {}
    for ang, idx in edge_classes(t).items():
        out[ang] = [path.run(t, int(e)) for e in idx[:2]]
    return t, out


def test_honeycomb_barrier_same_for_every_edge_of_one_orientation(honeycomb_barriers):
    _, out = honeycomb_barriers
    assert len(out) == 3
    for runs in out.values():
        assert runs[0].barrier == pytest.approx(runs[1].barrier, rel=1e-7)


def test_honeycomb_trace_peaks_at_the_four_fold_point(honeycomb_barriers):
    _, out = honeycomb_barriers
    for runs in out.values():
        r = runs[0]
        check_path(r, VertexModel())
        assert r.barrier_length == 0.0
        i0 = r.flip_index
        assert r.lengths[i0] == 0.0
        # cusp: E(l) ~ E(0) - c |l| near l = 0 on the shrinking side, with c > 0
        h = -r.lengths[i0 - 1]
        c1 = (r.energies[i0] - r.energies[i0 - 1]) / h
        c2 = (r.energies[i0] - r.energies[i0 - 2]) / (2 * h)
        assert c1 > 0 and c2 > 0
        assert c1 == pytest.approx(c2, rel=0.3)
        # the regular honeycomb is a zero-energy minimum only at p0 = 3.72242; here U_A > 0
        assert r.u_a > 0


def test_rectangular_box_breaks_sixfold_symmetry_and_gap_closes(honeycomb_barriers):
    _, out = honeycomb_barriers
    vertical = out[90][0].barrier
    slanted = out[30][0].barrier
    assert out[150][0].barrier == pytest.approx(slanted, rel=1e-7)
    gap8 = abs(vertical - slanted) / slanted
    assert 0.005 < gap8 < 0.1  # "a few per cent"
    big = honeycomb(12, 12)
    cls = edge_classes(big)
    path = T1Path(VertexModel(), K=4)
    gap12 = abs(path.run(big, int(cls[90][0])).barrier - path.run(big, int(cls[30][0])).barrier)
    gap12 /= slanted
    assert gap12 < 0.7 * gap8


def test_barrier_converges_with_k():
    model = VertexModel(p0=3.6)
    t = honeycomb(4, 4)
    b = [T1Path(model, K=k).run(t, 0) for k in (2, 4, 8)]
    assert abs(b[2].barrier - b[1].barrier) <= abs(b[1].barrier - b[0].barrier) + 1e-9
    assert b[2].barrier == pytest.approx(b[1].barrier, rel=1e-6)
    # the forced protocol's maximum sits at l = +L for every K (an end point, so exact)
    p = [r.protocol_barrier for r in b]
    assert p[0] == pytest.approx(p[2], rel=1e-6)
    # the hair-opened four-fold state falls into C: the saddle is the T1 point for every K
    coarse = [T1Path(model, K=k).run(t, 0) for k in (4, 8, 16)]
    assert all(r.saddle_step == r.flip_index for r in coarse)
    # the mean-field-like limit: a stiffer honeycomb has a larger barrier
    assert b[2].barrier > T1Path(VertexModel(p0=3.7), K=8).run(t, 0).barrier


def test_random_tissue_barriers(relaxed64):
    model = VertexModel()
    path = T1Path(model, K=10)
    t2 = Minimizer(model).relax(voronoi_tissue(64, seed=1)).tissue
    for e in (0, 3, 17, 42, 100):
        r = path.run(relaxed64, e)
        check_path(r, model)
        # reproducible from the seed
        assert path.run(t2, e).barrier == r.barrier
        # the constraint held exactly at every shrinking state
        a, b = relaxed64.edges[e]
        for i in range(1, r.flip_index):
            st = r.states[i]
            assert np.linalg.norm(st.edge_vector(a, b)) == pytest.approx(-r.lengths[i], rel=1e-12)
        assert r.q_s == (6 - r.z["S1"]) + (6 - r.z["S2"])


def test_every_edge_of_a_small_tissue():
    model = VertexModel()
    t = Minimizer(model).relax(voronoi_tissue(16, seed=4)).tissue
    path = T1Path(model, K=6)
    done = refused = 0
    for e in range(t.n_edges):
        try:
            r = path.run(t, e)
        except topo.TopologyError as exc:
            assert "refused" in str(exc) or "three-fold" in str(exc)
            refused += 1
            continue
        assert r.converged, r.reason
        assert 0 <= r.barrier < 1 and np.isfinite(r.protocol_barrier)
        r.final.check()
        done += 1
    assert done > 0.8 * t.n_edges


def test_edge_addressed_by_cells(relaxed64):
    i, j = relaxed64.edge_cells[7]
    r = T1Path(VertexModel(), K=4).run(relaxed64, (int(i), int(j)))
    assert {r.roles["E1"], r.roles["E2"]} == {int(i), int(j)}
    with pytest.raises(ValueError, match="not in the tissue"):
        T1Path(VertexModel()).run(relaxed64, 5000)
    with pytest.raises(ValueError, match="do not share"):
        T1Path(VertexModel()).run(relaxed64, (0, 0))


def test_refusals():
    model = VertexModel()
    # S1 and S2 already neighbours: a tiny 4-cell honeycomb
    t = honeycomb(2, 2)
    with pytest.raises(topo.TopologyError, match="refused"):
        T1Path(model).run(t, 0)
    with pytest.raises(ValueError, match="K"):
        T1Path(model, K=0)


# ------------------------------------------------------------------------- hard cases
def test_tiny_starting_edge(relaxed64):
    model = VertexModel()
    t = relaxed64.copy()
    e = 11
    a, b = (int(v) for v in t.edges[e])
    from intercalate.minimize import State

    st = State.from_tissue(t)
    set_length(st, a, b, 5e-7)
    t_short = Tissue(st.x, st.cells, st.box)
    assert t_short.edge_lengths()[e] < 1e-6
    r = T1Path(model, K=6, relax_start=True).run(t_short, e)
    assert r.converged, r.reason
    assert np.all(np.isfinite(r.energies)) and r.barrier >= 0
    r.final.check()
    with pytest.raises(ValueError, match="needs a relaxed tissue"):  # forced short: not A
        T1Path(model, K=6, relax_start=False).run(t_short, e)


def test_four_fold_vertex_at_the_t1_point(relaxed64):
    r = T1Path(VertexModel(), K=6).run(relaxed64, 21)
    st = r.states[r.flip_index]
    deg = topo.vertex_degrees(st.cells, len(st.x))
    common = set.intersection(*(set(st.cells[r.roles[k]].tolist()) for k in r.roles))
    assert len(common) == 1 and deg[common.pop()] == 4
    assert np.isfinite(r.energies[r.flip_index])


def test_edge_crossing_the_box(relaxed64):
    t = relaxed64
    raw = t.vertices[t.edges[:, 1]] - t.vertices[t.edges[:, 0]]
    crossing = np.flatnonzero(np.any(np.abs(raw) > t.box / 2, axis=1))
    assert len(crossing)
    r = T1Path(VertexModel(), K=6).run(t, int(crossing[0]))
    check_path(r, VertexModel())


def test_triangle_and_nine_gon_cells():
    model = VertexModel()
    for seed in range(40):
        t = voronoi_tissue(64, seed=seed, method="poisson")
        z = t.neighbour_counts()
        if z.min() <= 3 and z.max() >= 9:
            break
    else:
        pytest.fail("no Poisson tissue with both a triangle and a 9-gon in 40 seeds")
    relaxed = Minimizer(model).relax(t)
    assert relaxed.converged, relaxed.reason
    rt = relaxed.tissue
    z = rt.neighbour_counts()
    path = T1Path(model, K=6)
    for target in (int(np.argmin(z)), int(np.argmax(z))):
        nb = rt.neighbours()[target]
        ran = 0
        for other in nb[:3]:
            try:
                r = path.run(rt, (target, other))
            except topo.TopologyError as exc:
                assert "refused" in str(exc)
                continue
            assert r.converged, r.reason
            assert np.isfinite(r.barrier)
            ran += 1
        assert ran or z[target] <= 3


@pytest.mark.parametrize("kwargs", [dict(p0=3.95), dict(kappa=0.01), dict(kappa=100.0)])
def test_extreme_parameters_give_finite_barriers(kwargs):
    model = VertexModel(**kwargs)
    t = Minimizer(model).relax(voronoi_tissue(25, seed=2)).tissue
    r = T1Path(model, K=6).run(t, 4)
    assert r.converged, r.reason
    assert np.all(np.isfinite(r.energies))
    if kwargs.get("p0") == 3.95:
        # soft, fluid-like tissue: essentially no barrier
        assert r.barrier < 1e-6


def test_four_cell_box_and_large_tissue():
    model = VertexModel()
    for seed in range(10):
        t = Minimizer(model).relax(voronoi_tissue(4, seed=seed)).tissue
        for e in range(t.n_edges):
            try:
                r = T1Path(model, K=4).run(t, e)
            except topo.TopologyError:
                continue
            assert r.converged and np.isfinite(r.barrier)
            break
    big = Minimizer(model).relax(voronoi_tissue(1000, seed=3)).tissue
    r = T1Path(model, K=4).run(big, 10)
    assert r.converged, r.reason
    check_path(r, model)


def test_passive_t1_option(relaxed64):
    model = VertexModel()
    r = T1Path(model, K=6, passive_t1=True).run(relaxed64, 4)
    assert r.converged
    assert r.barrier >= 0


def test_four_fold_vertex_at_a_constrained_end_reopens_without_cycling():
    """Regression: a four-fold vertex at an end of the constrained edge must split with the
    constraint's reaction force on the half that keeps the edge (it used to cycle)."""
    from intercalate.recipe import SurveySettings, TissueSpec, model_for, relax

    spec = TissueSpec(16, seed=2)
    t = relax(spec).tissue
    settings = SurveySettings(K=6, warm_start="previous", path_ftol=None, refine_saddle=0)
    path = settings.path(model_for(spec))
    r = path.run(t, 3)
    assert r.converged, r.reason
    assert any(e.kind == "split" for e in r.events)
    check_path(r, VertexModel())


def test_other_edge_closes_into_a_stable_four_fold_vertex_and_reopens():
    """On seed 3, edge 6: the edge between cells 14 and 26 closes at step 5 and stays a
    four-fold vertex (its tension holds it shut) for the rest of the forced path; released,
    it reopens."""
    model = VertexModel()
    t = Minimizer(model).relax(voronoi_tissue(64, seed=3)).tissue
    # the reference protocol (the default preset's warm starts reach another, equal, path)
    r = T1Path(model, K=10, warm_start="previous", path_ftol=None, refine_saddle=0).run(t, 6)
    assert r.converged, r.reason
    merges = [ev for ev in r.events if ev.kind == "merge" and ev.cells == (14, 26)]
    assert merges and r.flagged
    step = merges[0].step
    for k in range(step, len(r.states)):
        st = r.states[k]
        assert not topo.cells_share_edge(st.cells, 14, 26)
        assert topo.vertex_degrees(st.cells, len(st.x)).max() >= 4
        assert np.isfinite(r.energies[k])
    assert topo.cells_share_edge(r.final_state.cells, 14, 26)
    r.final.check()

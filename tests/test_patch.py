"""T1 barriers on local patches (intercalate.patch): exactness, wrapping, the far-field check."""

import numpy as np
import pytest

from intercalate import pathsteps as steps
from intercalate import topology as topo
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.locality import free_vertices
from intercalate.minimize import Minimizer, State
from intercalate.patch import (
    FarField,
    TissueTables,
    delicate_path,
    edge_patch,
    fragile_path,
    local_barrier,
    past_four_fold,
    patch_barrier,
    patch_model,
)
from intercalate.transition import T1Path

MODEL = VertexModel(kappa=1.0, p0=3.722)


def _relaxed(n, seed):
    res = Minimizer(MODEL, topology="fixed").relax(voronoi_tissue(n, seed=seed))
    assert res.converged
    return res.tissue


@pytest.fixture(scope="module")
def relaxed256():
    return _relaxed(256, 3)


def _allowed_edges(t):
    return topo.allowed_t1_edges(t.cells, t.edges)


def _crossing_edge(t):
    """An allowed edge whose two ends lie on opposite sides of the periodic box."""
    raw = t.vertices[t.edges[:, 1]] - t.vertices[t.edges[:, 0]]
    for e in _allowed_edges(t):
        if np.any(np.abs(raw[e]) > 0.5 * t.box):
            return e
    raise AssertionError("no edge across the box")


def _gradient(x, cells, box):
    st = State(x, cells, box)
    return Minimizer(MODEL).evaluate(st.x, st)


@pytest.mark.parametrize("rings", [0, 2])
def test_patch_energy_and_gradient_are_the_tissues(relaxed256, rings):
    t = relaxed256
    e = _crossing_edge(t)
    p = edge_patch(t, e, rings)
    assert not p.whole
    free = np.setdiff1d(np.arange(len(p.vertices)), p.held)
    rng = np.random.default_rng(0)
    dx = np.zeros_like(p.tissue.vertices)
    dx[free] = 0.02 * rng.standard_normal((len(free), 2))
    xp = p.tissue.vertices + dx
    xt = t.vertices.copy()
    xt[p.vertices] = xp
    e_p0, _ = _gradient(p.tissue.vertices, p.tissue.cells, t.box)
    e_p1, g_p = _gradient(xp, p.tissue.cells, t.box)
    e_t0, _ = _gradient(t.vertices, t.cells, t.box)
    e_t1, g_t = _gradient(xt, t.cells, t.box)
    # moving free vertices changes the patch energy as it changes the tissue's
    assert abs((e_p1 - e_p0) - (e_t1 - e_t0)) < 1e-12 * max(1.0, e_t1)
    assert np.max(np.abs(g_p[free] - g_t[p.vertices[free]])) < 1e-12
    # and the free vertices are exactly those of the cells within the rings
    assert np.array_equal(p.vertices[free], free_vertices(t, e, rings))


def test_patch_barrier_is_the_held_tissue_barrier_across_the_box(relaxed256):
    # the path on the patch is the path on the whole tissue with the rim (and all beyond)
    # held: same barrier, whatever the tissue outside the patch
    t = relaxed256
    e = _crossing_edge(t)
    path = T1Path(MODEL)
    pb = patch_barrier(t, e, 2, path)
    assert not pb.patch.whole and pb.result.converged
    p = pb.patch
    pair = tuple(int(c) for c in p.cells[list(p.edge_cells)])
    assert t.resolve_edge(pair) == e
    outside = np.setdiff1d(np.arange(t.n_vertices), p.vertices)
    held = np.concatenate([p.vertices[p.held], outside])
    ref = path.run(t, pair, held=held)
    assert abs(pb.barrier - ref.barrier) < 1e-10
    assert pb.result.q_s == ref.q_s
    # the held vertices did not move, on any recorded state
    for st in pb.result.states:
        assert np.array_equal(st.x[p.held], p.tissue.vertices[p.held])


def test_rings_covering_the_tissue_give_t1paths_barrier(relaxed64):
    t = relaxed64
    path = T1Path(MODEL)
    e = _allowed_edges(t)[3]
    p = edge_patch(t, e, 20)
    assert p.whole and len(p.held) == 0 and p.n_cells == t.n_cells
    full = path.run(t, e).barrier
    assert abs(patch_barrier(t, e, 20, path).barrier - full) < 1e-10
    r = local_barrier(t, MODEL, e, rings=20, max_rings=20)
    assert r.whole and r.trusted and r.error == 0.0
    assert abs(r.barrier - full) < 1e-10


def test_tiny_tissue_patch_wraps_onto_itself():
    t = _relaxed(16, 2)
    e = _allowed_edges(t)[0]
    # one ring around the four cells and its rim reach around a 4 x 4 box
    p = edge_patch(t, e, 1)
    assert p.whole
    r = local_barrier(t, MODEL, e, rings=1)
    assert r.whole and "around the box" in r.reason
    assert abs(r.barrier - T1Path(MODEL).run(t, e).barrier) < 1e-10


def _euler_characteristic(cells):
    """V - E + F of an open tiling (a disc has 1, an annulus round the torus 0)."""
    cv, _, cn, _, _ = topo.corner_arrays(cells)
    edges = {(min(a, b), max(a, b)) for a, b in zip(cv.tolist(), cv[cn].tolist(), strict=True)}
    return len(set(cv.tolist())) - len(edges) + len(cells)


def test_every_patch_that_is_kept_is_a_disc(relaxed64):
    # the wrap test unwraps the patch by a breadth-first tree; a patch that reaches round
    # the torus is an annulus (Euler characteristic 0), so every patch kept must be a disc,
    # and growing the rings must hit the wrap before the patch is all the cells
    t = relaxed64
    tables = TissueTables(t)
    seen_wrap = 0
    for e in _allowed_edges(t)[::9]:
        for rings in range(6):
            p = edge_patch(t, e, rings, tables=tables)
            if p.whole:
                ring = tables.rings(list(topo.t1_roles(t.cells, *t.edges[e]).values()), rings)
                seen_wrap += len(ring) < t.n_cells
                break
            assert _euler_characteristic(p.tissue.cells) == 1
    assert seen_wrap > 0


def test_error_shrinks_as_rings_grow_and_estimate_tracks_it(relaxed256):
    t = relaxed256
    path = T1Path(MODEL)
    ff = FarField(t, MODEL)
    tables = TissueTables(t, MODEL)
    for e in _allowed_edges(t)[10:12]:
        full = path.run(t, e).barrier
        errs, ests = [], []
        for rings in (1, 2, 3):
            pb = patch_barrier(t, e, rings, path, tables=tables)
            assert not pb.patch.whole and pb.ok
            # the tables give the patch that the tissue alone gives
            assert np.array_equal(pb.patch.cells, edge_patch(t, e, rings).cells)
            errs.append(pb.barrier - full)
            ests.append(ff.energy(pb.rim_vertices, pb.rim_forces))
        # holding the rim raises the barrier, less and less as the patch grows
        assert errs[0] > errs[1] > errs[2] > 0
        # the far-field estimate is of the size of the true excess, and not below it by much
        for err, est in zip(errs, ests, strict=True):
            assert 0.8 * err <= est <= 2.0 * err


def test_patch_not_trusted_when_the_far_field_moves(relaxed256):
    t = relaxed256
    tables = TissueTables(t, MODEL)
    e = next(
        e
        for e in _allowed_edges(t)[20:]
        if not delicate_path(patch_barrier(t, e, 1, T1Path(MODEL), tables=tables).result)
    )
    full = T1Path(MODEL).run(t, e).barrier
    # one ring: the rim holds back a relaxation of several per cent; at 1% the patch is
    # not trusted, so the answer falls back on the whole tissue (exact)
    for correct in (False, True):
        r = local_barrier(
            t, MODEL, e, rings=1, max_rings=1, rtol=1e-2, correct=correct, tables=tables
        )
        assert r.whole and "no patch" in r.reason and r.attempts == 2
        assert abs(r.barrier - full) < 1e-10
    # a trusted patch barrier is within (about) its tolerance of the full one
    r = local_barrier(t, MODEL, e, rings=1, max_rings=8, rtol=5e-2, correct=False, tables=tables)
    assert r.trusted and not r.whole and r.error <= 5e-2 * r.barrier
    assert 0 <= r.barrier - full <= 1.5 * 5e-2 * full
    assert abs(r.corrected - full) < abs(r.barrier - full)
    # the corrected barrier of two patches that agree within 1%
    r = local_barrier(t, MODEL, e, rings=1, max_rings=8, rtol=1e-2, tables=tables)
    assert r.trusted and not r.whole and r.attempts >= 2 and r.error <= 1e-2 * r.barrier
    assert abs(r.barrier - full) <= 1.5e-2 * full
    assert r.raw > r.barrier


def test_per_cell_parameters_are_restricted_to_the_patch(relaxed256):
    t = relaxed256
    p0 = np.full(t.n_cells, 3.722)
    m = VertexModel(kappa=1.0, p0=p0)
    e = _allowed_edges(t)[5]
    p = edge_patch(t, e, 1)
    pm = patch_model(m, p.cells)
    assert pm.terms[1].p0.shape == (p.n_cells,)
    assert patch_model(MODEL, p.cells) is MODEL
    b1 = patch_barrier(t, e, 1, T1Path(m)).barrier
    b2 = patch_barrier(t, e, 1, T1Path(MODEL)).barrier
    assert abs(b1 - b2) < 1e-10


def test_held_run_needs_a_cell_pair(relaxed64):
    t = relaxed64
    with pytest.raises(ValueError, match="pair of cells"):
        T1Path(MODEL).run(t, 0, held=[1])
    with pytest.raises(ValueError, match="rings"):
        edge_patch(t, 0, -1)


def test_delicate_patch_paths_need_a_second_patch_or_the_whole_tissue(relaxed256):
    t = relaxed256
    path = T1Path(MODEL)
    tables = TissueTables(t, MODEL)
    found = {}
    for e in _allowed_edges(t):
        r = patch_barrier(t, e, 2, path, tables=tables).result
        if r.converged and delicate_path(r):
            found.setdefault(fragile_path(r), e)
        if len(found) == 2:
            break
    assert len(found) == 2, "no fragile and non-fragile delicate paths"
    for fragile, e in found.items():
        # within any tolerance, one patch alone is not trusted
        r = local_barrier(
            t, MODEL, e, rings=2, max_rings=2, rtol=10.0, correct=False, tables=tables
        )
        assert r.whole
        assert ("fragile" in r.reason) == fragile
        if not fragile:
            # with room for a second patch, two agree
            r = local_barrier(
                t, MODEL, e, rings=2, max_rings=4, rtol=10.0, correct=False, tables=tables
            )
            assert r.trusted and not r.whole and r.rings > 2


# Edges of relaxed256 whose 2-ring patch path is fragile (found by scanning its allowed edges
# at 2 rings; each test first checks that the edge still is what it stands for). PAST_EDGE and
# TRAP_EDGE run past the four-fold point only with the saddle test comparing vertex ids
# (match_by_cells=False: what every patch path did before the rim was matched by id).
SPLIT_EDGE = 223  # a closed edge reopens on the 2-ring patch; larger patches are not fragile
PAST_EDGE = 45  # by ids, past the four-fold point on 2 rings, not on 3 and 4
TRAP_EDGE = 478  # by ids, past the four-fold point on 2..4 rings, 3 and 4 agree 30% too high
BY_IDS = T1Path(MODEL, match_by_cells=False)


def _kind(r):
    return "past" if past_four_fold(r) else "split" if fragile_path(r) else "-"


def test_saddle_test_matches_a_patch_by_cells_with_the_rim_by_id(relaxed256):
    t = relaxed256
    p = edge_patch(t, TRAP_EDGE, 2)
    a = State(p.tissue.vertices, p.tissue.cells, p.tissue.box)
    a.frozen = frozenset(p.held.tolist())
    assert steps.vertex_keys(a) is None  # outer rim vertices share their one or two cells
    b = a.copy()
    assert steps.same_by_cells(a, b)
    b.x[p.held[0]] += 1e-3  # a held vertex moved
    assert not steps.same_by_cells(a, b)
    b = a.copy()
    free = np.setdiff1d(np.arange(len(a.x)), p.held)
    b.x[free[0]] += 1e-3
    assert not steps.same_by_cells(a, b)
    b = a.copy()
    b.frozen = frozenset()
    assert not steps.same_by_cells(a, b)
    # so a patch's release is found in C although merges and splits renumbered vertices: the
    # saddle is the four-fold point, as on the whole tissue, not a later, higher state
    path = T1Path(MODEL)
    tables = TissueTables(t, MODEL)
    full = path.run(t, TRAP_EDGE)
    assert full.saddle_step == full.flip_index
    for rings in (2, 3):
        assert _kind(patch_barrier(t, TRAP_EDGE, rings, BY_IDS, tables=tables).result) == "past"
        pb = patch_barrier(t, TRAP_EDGE, rings, path, tables=tables)
        assert pb.ok and pb.result.saddle_step == pb.result.flip_index
        corrected = pb.barrier - tables.far_field.energy(pb.rim_vertices, pb.rim_forces)
        assert abs(corrected - full.barrier) <= 0.02 * full.barrier


@pytest.mark.parametrize(
    "e, kind, path", [(SPLIT_EDGE, "split", None), (PAST_EDGE, "past", BY_IDS)]
)
def test_fragile_patch_path_escalates_to_the_whole_tissues_barrier(relaxed256, e, kind, path):
    t = relaxed256
    path = path or T1Path(MODEL)
    tables = TissueTables(t, MODEL)
    assert e in _allowed_edges(t)
    assert _kind(patch_barrier(t, e, 2, path, tables=tables).result) == kind
    rtol = 1e-2
    r = local_barrier(t, MODEL, e, rings=2, rtol=rtol, tables=tables, path=path)
    assert r.trusted and not r.whole and r.rings >= 4
    assert r.reason.startswith("ok after fragile patch paths at 2 rings")
    assert r.attempts == r.rings - 1  # patches 2..rings, no whole tissue
    assert not fragile_path(r.result)
    full = T1Path(MODEL).run(t, e).barrier
    assert abs(r.barrier - full) <= rtol * full
    # without room to escalate, the whole tissue, as before
    r = local_barrier(
        t, MODEL, e, rings=2, rtol=rtol, tables=tables, path=path, max_rings=2, fragile_rings=2
    )
    assert r.whole and "fragile" in r.reason and r.barrier == path.run(t, e).barrier


def test_patches_agreeing_past_the_four_fold_point_are_not_trusted(relaxed256):
    t = relaxed256
    e, rtol, path = TRAP_EDGE, 1e-2, BY_IDS
    tables = TissueTables(t, MODEL)
    full = T1Path(MODEL).run(t, e).barrier
    corrected = []
    for rings in (2, 3, 4):
        pb = patch_barrier(t, e, rings, path, tables=tables)
        assert pb.ok and _kind(pb.result) == "past"
        corrected.append(pb.barrier - tables.far_field.energy(pb.rim_vertices, pb.rim_forces))
    # the trap: two successive patches agree within rtol, on a branch far above the tissue's
    assert abs(corrected[2] - corrected[1]) <= rtol * corrected[2]
    assert corrected[2] > (1 + 10 * rtol) * full
    r = local_barrier(t, MODEL, e, rings=2, rtol=rtol, tables=tables, path=path, fragile_rings=4)
    assert r.whole and r.barrier == path.run(t, e).barrier
    assert "4 rings: the saddle past the four-fold point" in r.reason
    assert r.attempts == 4  # 2, 3 and 4 rings, then the whole tissue
    with pytest.raises(ValueError, match="fragile_rings"):
        local_barrier(t, MODEL, e, tables=tables, path=path, fragile_rings=-1)


@pytest.mark.parametrize("p0, edge", [(3.84, 0), (3.95, 100)], ids=["nearly-floppy", "floppy"])
def test_local_barrier_near_and_past_the_rigidity_transition_is_never_silently_wrong(p0, edge):
    # soft tissues: the far field is large and slow to decay, and the floppy one has zero
    # barriers; a local barrier is either within rtol of the whole tissue's, or that barrier
    from intercalate.recipe import TissueSpec, model_for, relax

    spec = TissueSpec(256, seed=2, params={"kappa": 1.0, "p0": p0})
    t, model = relax(spec, "default").tissue, model_for(spec)
    path = T1Path.from_accuracy(model, "default")
    rtol = 1e-2
    r = local_barrier(t, model, edge, rings=2, max_rings=4, rtol=rtol, path=path)
    full = path.run(t, edge)
    assert full.converged and r.trusted and np.isfinite(r.barrier) and np.isfinite(r.error)
    if r.whole:
        assert r.barrier == full.barrier and r.error == 0.0
    else:
        assert abs(r.barrier - full.barrier) <= rtol * full.barrier + 10 * path.minimizer.ftol
    if p0 == 3.95:  # floppy: a zero barrier, not noise
        assert r.barrier < 1e-10
    else:  # soft: the far-field estimate is not small, so the whole tissue at once
        assert r.whole and r.attempts == 2 and "far-field estimate" in r.reason
    with pytest.raises(ValueError, match="far_field_limit"):
        local_barrier(t, model, edge, far_field_limit=0.0, path=path)

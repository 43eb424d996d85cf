import numpy as np
import pytest

from intercalate import preconditioner as pc
from intercalate.energy import VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.hessian import hessian, translation_modes
from intercalate.minimize import Coordinates, EdgeLength, Minimizer, State
from intercalate.tissue import Tissue
from intercalate.transition import T1Path


def same_up_to_translation(x1, x2, box, tol):
    d = x1 - x2
    d -= box * np.round(d / box)
    d -= d.mean(axis=0)
    return np.abs(d).max() < tol


def jacobian(coords, z, x0, eps=1e-7):
    """dx/dz by central differences of Coordinates.unpack (independent of the solve)."""
    cols = []
    for i in range(len(z)):
        zp, zm = z.copy(), z.copy()
        zp[i] += eps
        zm[i] -= eps
        cols.append((coords.unpack(zp, x0) - coords.unpack(zm, x0)).ravel() / (2 * eps))
    return np.column_stack(cols)


def held_edge_state(t, edge: int, length):
    """The state of ``t`` with edge ``edge`` set to ``length`` about its midpoint, and that
    constraint (``None``: the state as it is, no constraint)."""
    st = State.from_tissue(t)
    if length is None:
        return st, None
    a, b = (int(v) for v in t.edges[edge])
    d = st.edge_vector(a, b)
    m, u = st.x[a] + 0.5 * d, d / np.linalg.norm(d)
    st.x[a], st.x[b] = m - 0.5 * length * u, m + 0.5 * length * u
    return st, EdgeLength(a, b, length)


@pytest.mark.parametrize("length", [None, 0.2, 0.002])
def test_solve_is_the_inverse_of_the_hessian_in_the_minimisers_coordinates(length):
    model = VertexModel(p0=3.7)
    t = Minimizer(model).relax(voronoi_tissue(16, seed=1)).tissue
    st, con = held_edge_state(t, 3, length)
    if length is not None:
        # a path state: relaxed with the edge held at its length
        assert Minimizer(model, topology="fixed").minimize(st, constraint=con).converged
    coords = Coordinates(st, con)
    z = coords.pack(st)
    x = coords.unpack(z, st.x)
    mini = Minimizer(model, "plbfgs")
    pre, _ = pc.preconditioner_for(mini, st, coords, x)
    assert pre.ok
    # independent: the dense Hessian, shifted as the factor is, carried by dx/dz
    h = hessian(model, x, st.corners, st.box).toarray()
    h += pre.shift * np.eye(len(h))
    jac = jacobian(coords, z, st.x)
    hz = jac.T @ h @ jac
    rng = np.random.default_rng(0)
    r = rng.standard_normal(len(z))
    # without the translations, as every gradient (else p is ~1/shift along them)
    modes = translation_modes(coords, len(z))
    r -= modes @ (modes.T @ r)
    p = pre.solve(r, coords, z, pre.layout(coords))
    assert np.allclose(hz @ p, r, rtol=1e-6, atol=1e-6 * np.abs(r).max())


def test_plbfgs_finds_the_lbfgs_minimum_with_fewer_evaluations():
    model = VertexModel(p0=3.75)
    t = voronoi_tissue(64, seed=2)
    a = Minimizer(model, "lbfgs", ftol=1e-10).relax(t)
    b = Minimizer(model, "plbfgs", ftol=1e-10).relax(t)
    assert a.converged and b.converged and b.certified
    assert abs(a.energy - b.energy) < 1e-10
    assert same_up_to_translation(a.state.x, b.state.x, t.box, 1e-6)
    assert b.evaluations < a.evaluations


def test_plbfgs_keeps_the_edge_constraint_exact():
    model = VertexModel(p0=3.7)
    t = Minimizer(model).relax(voronoi_tissue(16, seed=1)).tissue
    a_, b_ = (int(v) for v in t.edges[2])
    out = []
    for method in ("lbfgs", "plbfgs"):
        st = State.from_tissue(t)
        con = EdgeLength(a_, b_, 0.1)
        d = st.edge_vector(a_, b_)
        m = st.x[a_] + 0.5 * d
        st.x[a_], st.x[b_] = m - 0.05 * d / np.linalg.norm(d), m + 0.05 * d / np.linalg.norm(d)
        r = Minimizer(model, method, ftol=1e-10, topology="fixed").minimize(st, constraint=con)
        assert r.converged
        assert abs(np.linalg.norm(st.edge_vector(a_, b_)) - 0.1) < 1e-12
        out.append((r.energy, st.x.copy()))
    assert abs(out[0][0] - out[1][0]) < 1e-10
    assert same_up_to_translation(out[0][1], out[1][1], t.box, 1e-6)


def paths(model, method, **kw):
    from dataclasses import replace

    from intercalate.presets import PRESETS

    return replace(PRESETS["default"], method=method).t1_path(model, **kw)


@pytest.mark.parametrize("seed", [1, 3])
def test_plbfgs_barriers_equal_lbfgs_barriers(seed):
    model = VertexModel()
    t = Minimizer(model, topology="fixed").relax(voronoi_tissue(16, seed=seed)).tissue
    ref, new = paths(model, "lbfgs"), paths(model, "plbfgs")
    for edge in range(0, t.n_edges, 7):
        a, b = ref.run(t, edge), new.run(t, edge)
        assert a.converged and b.converged
        assert abs(a.barrier - b.barrier) < 1e-10
        assert abs(a.u_c - b.u_c) < 1e-10
        assert a.saddle_step == b.saddle_step


def test_plbfgs_barriers_with_merges_on_the_path():
    model = VertexModel(p0=3.6)
    t = honeycomb(4, 4)
    rng = np.random.default_rng(0)
    t = Tissue(t.vertices + 0.03 * rng.standard_normal(t.vertices.shape), t.cells, t.box)
    for edge in (0, 5):
        a = T1Path(model, K=8).run(t, edge)
        b = T1Path(model, K=8, minimizer=Minimizer(model, "plbfgs", topology="fixed")).run(t, edge)
        assert a.converged and b.converged
        assert abs(a.barrier - b.barrier) < 1e-9
        assert abs(a.u_c - b.u_c) < 1e-9


def test_one_factorisation_serves_every_step_of_a_path_layout(monkeypatch):
    """Builds per path do not grow with K: the factors are reused along the path."""
    model = VertexModel()
    t = Minimizer(model, topology="fixed").relax(voronoi_tissue(16, seed=1)).tissue
    builds = []
    orig = pc.HessianPreconditioner.__init__

    def counting(self, *args, **kwargs):
        builds.append(1)
        orig(self, *args, **kwargs)

    monkeypatch.setattr(pc.HessianPreconditioner, "__init__", counting)
    counts = {}
    for K in (5, 40):
        builds.clear()
        path = T1Path(model, K=K, minimizer=Minimizer(model, "plbfgs", topology="fixed"))
        res = path.run(t, 4)
        assert res.converged
        counts[K] = len(builds)
    assert counts[40] <= counts[5] + 2
    assert counts[40] < 40


@pytest.mark.parametrize("kappa", [0.01, 100.0])
def test_extreme_kappa_plbfgs_matches_lbfgs(kappa):
    model = VertexModel(kappa=kappa, p0=3.7)
    t = Minimizer(model, ftol=1e-4).relax(voronoi_tissue(16, seed=6)).tissue
    a = Minimizer(model, "lbfgs", ftol=1e-10).relax(t)
    b = Minimizer(model, "plbfgs", ftol=1e-10).relax(t)
    assert a.converged and b.converged and b.certified
    assert abs(a.energy - b.energy) < 1e-9 * max(1.0, a.energy)


def test_tissue_with_a_triangle_plbfgs():
    model = VertexModel(p0=3.7)
    for seed in range(40):
        t = voronoi_tissue(64, seed=seed, method="poisson")
        if t.neighbour_counts().min() <= 3:
            break
    else:
        pytest.fail("no Poisson tissue with a triangle in 40 seeds")
    a = Minimizer(model, "lbfgs", ftol=1e-10).relax(t)
    b = Minimizer(model, "plbfgs", ftol=1e-10).relax(t)
    assert a.converged and b.converged and b.certified
    if len(a.state.cells) == len(b.state.cells) and all(
        np.array_equal(c1, c2) for c1, c2 in zip(a.state.cells, b.state.cells, strict=True)
    ):
        assert abs(a.energy - b.energy) < 1e-9


def test_near_floppy_tissue_plbfgs():
    """p0 = 3.84 (nearly floppy): the relaxation and a path converge and match Newton."""
    model = VertexModel(p0=3.84)
    t = voronoi_tissue(64, seed=2)
    n = Minimizer(model, "newton").relax(t)
    p = Minimizer(model, "plbfgs").relax(t)
    assert n.converged and p.converged and p.certified
    assert abs(n.energy - p.energy) < 1e-9
    a = paths(model, "newton").run(n.tissue, 0)
    b = paths(model, "plbfgs").run(n.tissue, 0)
    assert a.converged and b.converged, b.reason
    assert abs(a.barrier - b.barrier) < 1e-10


def test_four_fold_start_and_floppy_tissue():
    # a floppy tissue (p0 = 3.95): zero barriers, as with the other methods
    model = VertexModel(p0=3.95)
    r = Minimizer(model, "plbfgs", ftol=1e-10).relax(voronoi_tissue(16, seed=1))
    assert r.converged
    res = T1Path(model, K=5, minimizer=Minimizer(model, "plbfgs", topology="fixed")).run(
        r.tissue, 0
    )
    assert res.converged and res.barrier < 1e-10


@pytest.mark.slow
def test_large_tissue_plbfgs_evaluations_do_not_grow_with_n():
    model = VertexModel()
    evals = {}
    for n in (64, 1024):
        t = Minimizer(model, topology="fixed").relax(voronoi_tissue(n, seed=1)).tissue
        ref, new = paths(model, "lbfgs"), paths(model, "plbfgs")
        got = []
        for edge in np.linspace(0, t.n_edges - 1, 5).astype(int)[1:-1]:
            a, b = ref.run(t, int(edge)), new.run(t, int(edge))
            assert a.converged and b.converged
            assert abs(a.barrier - b.barrier) < 1e-10
            got.append((a.evaluations, b.evaluations))
        evals[n] = np.median(np.array(got), axis=0)
    # L-BFGS needs more evaluations on the larger tissue; the preconditioned one does not
    assert evals[1024][1] < 2 * evals[64][1]
    assert 4 * evals[1024][1] < evals[1024][0]


# --------------------------------------------------------------------------- compiled loop
def _stretch_both(model, state, con, ftol=1e-10):
    """The compiled and the Python preconditioned stretch from the same state."""
    out = []
    for fn in (pc.plbfgs_stretch_compiled, pc.plbfgs_stretch_python):
        mini = Minimizer(model, "plbfgs", ftol=ftol, topology="fixed")
        st = state.copy()
        coords = Coordinates(st, con)
        prot = set() if con is None else {tuple(sorted((con.a, con.b)))}
        out.append((fn(mini, st, coords, prot), st))
    return out


@pytest.mark.parametrize("length", [None, 0.05])
def test_compiled_stretch_reaches_the_python_stretchs_point(length):
    """Same status, energy and positions; the iterates differ only by the solves' rounding."""
    pytest.importorskip("numba")
    model = VertexModel(p0=3.7)
    t = Minimizer(model).relax(voronoi_tissue(16, seed=2)).tissue
    st, con = held_edge_state(t, 5, length)
    (rc, sc), (rp, sp_) = _stretch_both(model, st, con)
    assert rc[0] == rp[0] == "converged"
    assert abs(rc[1] - rp[1]) < 1e-12
    assert rc[2] < 1e-10
    assert same_up_to_translation(sc.x, sp_.x, t.box, 1e-8)
    # iteration counts equal up to a few steps where the rounding of the solves tells
    assert abs(rc[3] - rp[3]) <= max(3, rp[3] // 5)


def test_compiled_stretch_rebuilds_its_factor_on_a_long_relaxation(monkeypatch):
    """A start far from the minimum runs past ``refresh_iterations``: new factors, the same
    minimum as the Python loop."""
    pytest.importorskip("numba")
    monkeypatch.setitem(pc.PRECONDITIONER_OPTIONS, "refresh_iterations", 5)
    model = VertexModel(p0=3.7)
    st = State.from_tissue(voronoi_tissue(16, seed=4))
    builds = []
    orig = pc.HessianPreconditioner.__init__

    def counting(self, *args, **kwargs):
        builds.append(1)
        orig(self, *args, **kwargs)

    monkeypatch.setattr(pc.HessianPreconditioner, "__init__", counting)
    out = []
    for fn in (pc.plbfgs_stretch_compiled, pc.plbfgs_stretch_python):
        builds.clear()
        s = st.copy()
        r = fn(Minimizer(model, "plbfgs", ftol=1e-9), s, Coordinates(s, None), set())
        out.append((r, len(builds)))
    (rc, nc), (rp, npy) = out
    assert rc[3] > 10  # more than two refresh periods
    assert nc == 1 + (rc[3] - 1) // 5  # a new factor every 5 iterations
    assert npy == 1 + (rp[3] - 1) // 5
    assert rc[0] == rp[0]
    if rc[0] == "converged":
        assert abs(rc[1] - rp[1]) < 1e-10
    else:  # an edge closed (a merge event) on both
        assert rc[0] == "event" and rc[5] == rp[5]


@pytest.mark.parametrize("seed", [1, 2])
def test_compiled_plbfgs_barriers_equal_the_python_loops(monkeypatch, seed):
    """Whole T1 paths (merges, releases, saddle tests) with either loop: barriers to 1e-10."""
    pytest.importorskip("numba")
    model = VertexModel()
    t = Minimizer(model, topology="fixed").relax(voronoi_tissue(16, seed=seed)).tissue
    got = {}
    for name in ("compiled", "python"):
        if name == "python":
            monkeypatch.setattr(pc, "plbfgs_stretch_compiled", pc.plbfgs_stretch_python)
        path = paths(model, "plbfgs")
        got[name] = [path.run(t, e) for e in range(0, t.n_edges, 5)]
    for a, b in zip(got["compiled"], got["python"], strict=True):
        assert a.converged and b.converged
        assert abs(a.barrier - b.barrier) < 1e-10
        assert abs(a.u_c - b.u_c) < 1e-10
        assert a.saddle_step == b.saddle_step


def test_factor_arrays_reproduce_the_factor():
    """The arrays handed to the compiled solve rebuild the shifted Hessian: Pr^T L U Pc^T
    (strict triangles, diagonals apart)."""
    model = VertexModel(p0=3.7)
    t = Minimizer(model).relax(voronoi_tissue(16, seed=1)).tissue
    st = State.from_tissue(t)
    h = hessian(model, st.x, st.corners, st.box)
    movable = np.arange(len(st.x))
    pre = pc.HessianPreconditioner(h, movable)
    lp, li, lx, ld, up, ui, ux, ud, pr, pcol = pre.factor_arrays()
    import scipy.sparse as sp

    n = h.shape[0]
    lo = sp.csc_matrix((lx, li, lp), shape=(n, n)).toarray() + np.diag(ld)
    uu = sp.csc_matrix((ux, ui, up), shape=(n, n)).toarray() + np.diag(ud)
    assert np.allclose(np.triu(lo, 1), 0) and np.allclose(np.tril(uu, -1), 0)
    prm = np.zeros((n, n))
    prm[pr, np.arange(n)] = 1.0
    pcm = np.zeros((n, n))
    pcm[np.arange(n), pcol] = 1.0
    want = h.toarray() + pre.shift * np.eye(n)
    assert np.allclose(prm.T @ lo @ uu @ pcm.T, want, atol=1e-10 * np.abs(want).max())


def _sorted_triangle(m, lower):
    """The construction ``factor_arrays`` used before ``strict_triangle``: scipy's own
    triangle, converted and sorted by row within each column."""
    import scipy.sparse as sp

    m = m.tocsc()
    strict = (sp.tril(m, -1) if lower else sp.triu(m, 1)).tocsc()
    strict.sort_indices()
    return (
        strict.indptr.astype(np.int64),
        strict.indices.astype(np.int64),
        strict.data.astype(np.float64),
        m.diagonal().astype(np.float64),
    )


def test_strict_triangle_holds_scipys_entries_column_by_column():
    model = VertexModel(p0=3.7)
    t = Minimizer(model).relax(voronoi_tissue(16, seed=2)).tissue
    st = State.from_tissue(t)
    pre = pc.HessianPreconditioner(hessian(model, st.x, st.corners, st.box), np.arange(len(st.x)))
    for m, lower in ((pre.lu.L, True), (pre.lu.U, False)):
        got, want = pc.strict_triangle(m, lower), _sorted_triangle(m, lower)
        np.testing.assert_array_equal(got[0], want[0])  # the same count in every column
        np.testing.assert_array_equal(got[3], want[3])  # the diagonal
        for j in range(len(got[0]) - 1):
            a, b = slice(got[0][j], got[0][j + 1]), slice(want[0][j], want[0][j + 1])
            order = np.argsort(got[1][a])
            np.testing.assert_array_equal(got[1][a][order], want[1][b])
            np.testing.assert_array_equal(got[2][a][order], want[2][b])


def test_unsorted_factor_columns_change_no_bit_of_a_relaxation(monkeypatch):
    """The compiled solve updates distinct rows from one column: the order of a column's
    entries cannot change a bit, so SuperLU's order (no sort) relaxes bitwise as the sorted."""
    model = VertexModel(p0=3.8)
    start = voronoi_tissue(64, seed=3)
    got = {}
    for name in ("unsorted", "sorted"):
        if name == "sorted":
            monkeypatch.setattr(pc, "strict_triangle", _sorted_triangle)
        r = Minimizer(model, "plbfgs", ftol=1e-10).relax(start)
        got[name] = (r.energy, r.iterations, r.tissue.vertices.copy())
    assert got["unsorted"][:2] == got["sorted"][:2]
    np.testing.assert_array_equal(got["unsorted"][2], got["sorted"][2])


def test_a_plbfgs_barrier_does_not_depend_on_the_paths_run_before_it():
    """One T1Path for several edges (as a survey worker runs a chunk) gives each edge the
    barrier a fresh T1Path gives it, bitwise. On this flat landscape (64 cells, p0 3.84) the
    factors a path reuses decide its branch: edge 18 had 1.1e-3 after another edge and
    1.7e-4 alone, when the paths after the first shared one cache between the minimiser
    and its step copy."""
    from intercalate.presets import PRESETS
    from intercalate.recipe import TissueSpec, model_for, relax

    spec = TissueSpec(64, seed=1, params={"p0": 3.84, "kappa": 1.0})
    t, model = relax(spec).tissue, model_for(spec)

    def path():
        mini = PRESETS["default"].minimizer(model)
        mini.method = "plbfgs"
        return T1Path(model, minimizer=mini)

    alone = path().run(t, 18)
    shared = path()
    first = shared.run(t, 0)
    after = shared.run(t, 18)
    assert alone.converged and after.converged and first.converged
    assert after.barrier == alone.barrier
    assert after.evaluations == alone.evaluations

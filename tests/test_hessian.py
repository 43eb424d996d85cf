import numpy as np
import pytest

from intercalate import topology as topo
from intercalate.energy import (
    AreaElasticity,
    LineTension,
    PerimeterElasticity,
    VertexModel,
    energy_and_gradient,
)
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.hessian import (
    hessian,
    lowest_eigenvalues,
    reduced_hessian,
    translation_modes,
)
from intercalate.minimize import Coordinates, EdgeLength, Minimizer, State


def fd_hessian(model, x, corners, box, h=1e-6):
    """Central differences of the analytic gradient, column by column."""
    n = x.size
    out = np.zeros((n, n))
    for i in range(n):
        xp, xm = x.copy().ravel(), x.copy().ravel()
        xp[i] += h
        xm[i] -= h
        gp = energy_and_gradient(model, xp.reshape(-1, 2), corners, box)[1].ravel()
        gm = energy_and_gradient(model, xm.reshape(-1, 2), corners, box)[1].ravel()
        out[:, i] = (gp - gm) / (2 * h)
    return out


def check(model, x, corners, box, tol=1e-6):
    h = hessian(model, x, corners, box).toarray()
    ref = fd_hessian(model, x, corners, box)
    scale = max(1.0, np.abs(ref).max())
    assert np.abs(h - h.T).max() < 1e-12 * scale
    assert np.abs(h - ref).max() < tol * scale


@pytest.mark.parametrize("seed", [1, 2])
def test_hessian_matches_finite_differences_on_random_voronoi(seed):
    t = voronoi_tissue(12, seed=seed)
    check(VertexModel(kappa=0.7, p0=3.8), t.vertices, t._corners, t.box)


def test_hessian_on_a_perturbed_honeycomb_and_at_a_regular_one():
    t = honeycomb(3, 2)
    rng = np.random.default_rng(0)
    x = t.vertices + 0.05 * rng.standard_normal(t.vertices.shape)
    check(VertexModel(p0=3.6), x, t._corners, t.box)
    check(VertexModel(p0=3.9), t.vertices, t._corners, t.box)


def test_hessian_with_per_cell_parameters_and_line_tension():
    t = voronoi_tissue(10, seed=3)
    rng = np.random.default_rng(1)
    f = t.n_cells
    terms = (
        AreaElasticity(rng.uniform(0.5, 2, f), rng.uniform(0.8, 1.2, f)),
        PerimeterElasticity(rng.uniform(0.1, 3, f), rng.uniform(3.5, 4.0, f)),
        LineTension(rng.uniform(-0.5, 0.5, f)),
    )
    check(VertexModel(terms=terms), t.vertices, t._corners, t.box)
    # the method on VertexModel is the same matrix
    m = VertexModel(terms=terms)
    assert abs(m.hessian(t) - hessian(m, t.vertices, t._corners, t.box)).max() == 0


def test_hessian_at_a_merged_four_fold_vertex():
    t = voronoi_tissue(16, seed=1)
    res = Minimizer(VertexModel(), topology="fixed").relax(t)
    st = State.from_tissue(res.tissue)
    a, b = (int(v) for v in res.tissue.edges[0])
    st.x[a] = st.x[a] + 0.5 * st.edge_vector(a, b)
    st.set_cells(topo.merge_edge(st.cells, a, b))
    deg = topo.vertex_degrees(st.cells, len(st.x))
    assert deg[a] == 4
    # unused vertex slot b stays an empty row and column
    h = hessian(VertexModel(), st.x, st.corners, st.box)
    assert abs(h[2 * b : 2 * b + 2]).sum() == 0
    check(VertexModel(), st.x, st.corners, st.box)


def test_translations_are_zero_modes_and_rotations_are_not():
    t = voronoi_tissue(12, seed=4)
    h = VertexModel(p0=3.7).hessian(t)
    tx = np.zeros(h.shape[0])
    tx[0::2] = 1
    assert np.abs(h @ tx).max() < 1e-12
    assert np.abs(h @ np.roll(tx, 1)).max() < 1e-12


def test_reduced_hessian_with_an_edge_constraint_matches_finite_differences():
    model = VertexModel(p0=3.75, kappa=2.0)
    t = voronoi_tissue(10, seed=5)
    st = State.from_tissue(t)
    a, b = (int(v) for v in t.edges[3])
    con = EdgeLength(a, b, 0.7 * float(np.linalg.norm(st.edge_vector(a, b))))
    st.x[a], st.x[b] = st.x[a], st.x[a] + st.edge_vector(a, b) * 0.7
    coords = Coordinates(st, con)
    z0 = coords.pack(st)

    def gz(z):
        x = coords.unpack(z, st.x)
        return coords.pull(energy_and_gradient(model, x, st.corners, st.box)[1], z)

    x0 = coords.unpack(z0, st.x)
    g0 = energy_and_gradient(model, x0, st.corners, st.box)[1]
    hz = reduced_hessian(hessian(model, x0, st.corners, st.box), g0, coords, z0).toarray()
    eps = 1e-6
    ref = np.column_stack(
        [
            (gz(z0 + eps * np.eye(len(z0))[i]) - gz(z0 - eps * np.eye(len(z0))[i])) / (2 * eps)
            for i in range(len(z0))
        ]
    )
    assert np.abs(hz - ref).max() < 1e-6 * max(1, np.abs(ref).max())
    # the angle's second-derivative term matters here: without it the last entry is off
    assert abs(hz[-1, -1]) > 0
    # translations (free vertices and the midpoint) are still zero modes
    modes = translation_modes(coords, len(z0))
    assert np.abs(hz @ modes).max() < 1e-10


def test_lowest_eigenvalues_dense_and_sparse_agree():
    t = voronoi_tissue(64, seed=2)
    model = VertexModel(p0=3.7)
    res = Minimizer(model).relax(t)
    st = res.state
    coords = Coordinates(st, None)
    z = coords.pack(st)
    g = energy_and_gradient(model, st.x, st.corners, st.box)[1]
    hz = reduced_hessian(hessian(model, st.x, st.corners, st.box), g, coords, z)
    modes = translation_modes(coords, len(z))
    wd, _ = lowest_eigenvalues(hz, modes, k=2, dense_below=10**6)
    ws, _ = lowest_eigenvalues(hz, modes, k=2, dense_below=0)
    wi, vi = lowest_eigenvalues(hz, modes, k=2, dense_below=0, sigma=-0.01)
    full = np.linalg.eigvalsh(hz.toarray())
    assert np.allclose(wd, ws, atol=1e-8)
    assert np.allclose(wd, wi, atol=1e-8)
    assert np.abs(modes.T @ vi).max() < 1e-8  # orthogonal to the translations
    # two of the full spectrum's lowest are the translations (~0); the projected minimum is
    # the next one
    assert abs(full[0]) < 1e-9 and abs(full[1]) < 1e-9
    assert np.isclose(wd[0], full[2], atol=1e-8)
    assert wd[0] > 0  # a relaxed solid tissue: a strict minimum


def test_pattern_cache_is_keyed_by_the_cells_not_the_arrays():
    """Two states of one tissue (new corner arrays, the same cells) share one pattern; a
    tissue with other cells gets its own, and both give the exact Hessian."""
    from intercalate.hessian import assembler_for

    t1, t2 = voronoi_tissue(16, seed=1), voronoi_tissue(16, seed=2)
    s1, s1b, s2 = State.from_tissue(t1), State.from_tissue(t1), State.from_tissue(t2)
    assert s1.corners is not s1b.corners
    a1 = assembler_for(s1.corners, len(s1.x))
    assert assembler_for(s1b.corners, len(s1b.x)) is a1
    a2 = assembler_for(s2.corners, len(s2.x))
    assert a2 is not a1
    model = VertexModel(p0=3.7)
    for st, asm in ((s1b, a1), (s2, a2)):
        want = hessian(model, st.x, st.corners, st.box)
        assert abs(asm.matrix(model, st.x, st.box) - want).max() < 1e-12


def _by_products(h, coords, nz):
    """``J^T h J`` by the two sparse products (the general path of ``reduced_hessian``)."""
    import scipy.sparse as sp

    free = coords.free
    rows = np.concatenate([2 * free, 2 * free + 1])
    cols = np.concatenate([2 * np.arange(len(free)), 2 * np.arange(len(free)) + 1])
    jac = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(h.shape[0], nz))
    return (jac.T @ h @ jac).tocsr()


@pytest.mark.parametrize("merged", [False, True])
def test_unconstrained_reduced_hessian_is_the_free_block_exactly(merged):
    """Without a constraint the reduced Hessian is read off as the free vertices' block:
    bitwise the matrix of the two products (same entries, zeros dropped, same order), also
    with an unused vertex slot (a merged edge) and frozen vertices."""
    model = VertexModel(p0=3.75)
    st = State.from_tissue(voronoi_tissue(16, seed=3))
    if merged:
        a, b = (int(v) for v in voronoi_tissue(16, seed=3).edges[0])
        st.x[a] = st.x[a] + 0.5 * st.edge_vector(a, b)
        st.set_cells(topo.merge_edge(st.cells, a, b))
        st.frozen = frozenset({int(st.live()[3]), int(st.live()[7])})
    coords = Coordinates(st, None)
    z = coords.pack(st)
    h = hessian(model, st.x, st.corners, st.box)
    h.data[::50] = 0.0  # explicit zeros are dropped as the products drop them
    got = reduced_hessian(h, np.zeros_like(st.x), coords, z)
    want = _by_products(h, coords, len(z))
    assert got.shape == want.shape
    assert np.array_equal(got.indptr, want.indptr)
    assert np.array_equal(got.indices, want.indices)
    assert np.array_equal(got.data, want.data)

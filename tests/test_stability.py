import numpy as np
import pytest

from intercalate import topology as topo
from intercalate.energy import VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.minimize import Coordinates, Minimizer, State
from intercalate.stability import (
    certify,
    escape_saddle,
    hessian_index,
    hessian_scale,
    lowest_eigenpair,
    reduced_hessian_of,
    zero_eigenvalue_tol,
)


@pytest.mark.parametrize("method", ["lbfgs", "newton"])
def test_symmetric_honeycomb_saddle_is_never_reported_as_a_minimum(method):
    model = VertexModel(p0=3.8)
    t = honeycomb(8, 8)
    # the regular honeycomb is stationary (zero force) at U = 0.3852 ...
    assert np.abs(model.gradient(t)).max() < 1e-12
    assert abs(model.energy(t) - 0.3852) < 1e-4
    # ... but a saddle: without certification the minimiser stops there
    plain = Minimizer(model, method, certify=False).relax(t)
    assert plain.converged and plain.energy > 0.38 and plain.certificate is None
    mini = Minimizer(model, method)
    st = State.from_tissue(t)
    cert = certify(mini, st, Coordinates(st, None), model.energy(t))
    assert cert.kind == "saddle" and not cert.certified
    assert cert.index > 0 and cert.min_eigenvalue < -1.0
    # relaxed with certification it leaves the saddle and reaches the floppy ground state
    res = mini.relax(t)
    assert res.converged and res.certified
    assert res.escapes >= 1
    assert res.energy < 1e-12


def test_lowest_eigenvalue_matches_a_dense_independent_computation():
    model = VertexModel(p0=3.7)
    res = Minimizer(model).relax(voronoi_tissue(16, seed=3))
    assert res.certificate.kind == "minimum"
    st = res.state
    hz, z, _ = reduced_hessian_of(Minimizer(model), st, Coordinates(st, None))
    w = np.linalg.eigvalsh(hz.toarray())
    # two translations at zero, then the certified lowest eigenvalue
    assert np.abs(w[:2]).max() < 1e-9
    assert np.isclose(res.min_eigenvalue, w[2], rtol=1e-8)
    assert res.index == 0


def test_floppy_tissue_is_certified_as_a_global_minimum_by_its_energy():
    model = VertexModel(p0=3.95)
    res = Minimizer(model, "newton", ftol=1e-8).relax(voronoi_tissue(16, seed=1))
    assert res.converged and res.energy <= 1e-16
    assert res.certificate.kind == "global minimum"
    assert np.isnan(res.min_eigenvalue)


def test_four_fold_pinned_state_is_certified_on_the_merged_manifold():
    model = VertexModel()
    t = Minimizer(model, topology="fixed").relax(voronoi_tissue(16, seed=1)).tissue
    st = State.from_tissue(t)
    a, b = (int(v) for v in t.edges[0])
    st.x[a] = st.x[a] + 0.5 * st.edge_vector(a, b)
    st.set_cells(topo.merge_edge(st.cells, a, b))
    mini = Minimizer(model, topology="fixed")
    res = mini.minimize(st, pinned={a}, certify=True)
    assert res.converged
    assert res.certificate.certified
    assert "merged manifold" in res.certificate.note
    assert "pinned" in res.certificate.note


def test_escape_saddle_lowers_the_energy_and_refuses_at_a_minimum():
    model = VertexModel(p0=3.8)
    t = honeycomb(4, 4)
    mini = Minimizer(model)
    st = State.from_tissue(t)
    e0 = model.energy(t)
    assert escape_saddle(mini, st, Coordinates(st, None))
    assert model.energy(st.to_tissue()[0]) < e0
    mini = Minimizer(VertexModel(p0=3.7))
    res = mini.relax(voronoi_tissue(16, seed=2))
    assert res.certificate.kind == "minimum"
    st = res.state
    x = st.x.copy()
    assert not escape_saddle(mini, st, Coordinates(st, None))
    assert np.array_equal(st.x, x)


def test_hessian_index_counts_negative_eigenvalues_of_the_free_energy():
    from intercalate.stability import hessian_index

    model = VertexModel(p0=3.8)
    mini = Minimizer(model)
    st = State.from_tissue(honeycomb(4, 4))
    hz, _, _ = reduced_hessian_of(mini, st, Coordinates(st, None))
    w = np.linalg.eigvalsh(hz.toarray())
    assert hessian_index(mini, st) == np.count_nonzero(w < -1e-6) > 0
    res = Minimizer(VertexModel(p0=3.7)).relax(voronoi_tissue(16, seed=2))
    assert hessian_index(Minimizer(VertexModel(p0=3.7)), res.state) == 0


def test_inertia_only_certificate_gives_the_same_kind():
    cases = [
        (VertexModel(p0=3.8), State.from_tissue(honeycomb(4, 4))),
        (
            VertexModel(p0=3.7),
            Minimizer(VertexModel(p0=3.7)).relax(voronoi_tissue(16, seed=2)).state,
        ),
        (
            VertexModel(p0=3.95),
            Minimizer(VertexModel(p0=3.95)).relax(voronoi_tissue(16, seed=4)).state,
        ),
    ]
    kinds = []
    for model, st in cases:
        mini = Minimizer(model)
        e = mini.full_evaluation(st.x, st)[0]
        full = certify(mini, st, Coordinates(st, None), e)
        fast = certify(mini, st, Coordinates(st, None), e, eigenvalue=False)
        assert full.kind == fast.kind
        assert np.isnan(fast.min_eigenvalue)
        kinds.append(full.kind)
    assert kinds[:2] == ["saddle", "minimum"]


def stall_sparse_eigensolver(monkeypatch) -> list:
    """Make ``stability.lowest_eigenvalues`` fail like a stalled Lanczos whenever it would
    use the sparse solver (the matrix above ``dense_below``); the ``dense_below`` of every
    call is appended to the returned list."""
    from scipy.sparse.linalg import ArpackNoConvergence

    import intercalate.stability as stab

    real = stab.lowest_eigenvalues
    calls = []

    def stalled(hz, modes=None, k=1, dense_below=64, sigma=None, tol=1e-8, maxiter=None):
        calls.append(dense_below)
        if dense_below < hz.shape[0]:
            raise ArpackNoConvergence("no convergence", np.zeros(0), np.zeros((0, 0)))
        return real(hz, modes, k=k, dense_below=dense_below, sigma=sigma, tol=tol)

    monkeypatch.setattr(stab, "lowest_eigenvalues", stalled)
    return calls


def test_a_stalled_shift_invert_falls_back_on_dense_eigenvalues(monkeypatch):
    # ARPACK can fail to converge near a cluster of zero eigenvalues (a relaxed 64-cell
    # tissue at p0 = 3.84, seed 11, did): the certificate then comes from dense eigh

    import intercalate.stability as stab

    model = VertexModel(p0=3.7)
    res = Minimizer(model).relax(voronoi_tissue(64, seed=3))
    st, mini = res.state, Minimizer(model)
    coords = Coordinates(st, None)
    ref = certify(mini, st, coords, res.energy)
    calls = stall_sparse_eigensolver(monkeypatch)
    monkeypatch.setattr(stab, "_CERTIFICATES", type(stab._CERTIFICATES)())  # not the cached one
    got = certify(mini, st, coords, res.energy)
    assert len(calls) == 2 and calls[1] >= 128  # the sparse try, then the dense one
    assert got.kind == ref.kind == "minimum"
    assert np.isclose(got.min_eigenvalue, ref.min_eigenvalue, rtol=1e-6)


def test_a_certificate_is_computed_once_per_state_not_once_per_copy(monkeypatch):
    """Two working states of one relaxed tissue (new arrays, the same content): the second
    certificate costs no factorisation; a state moved by 1e-9 or another ftol gets its own."""
    import intercalate.stability as stab

    model = VertexModel(p0=3.7)
    t = Minimizer(model).relax(voronoi_tissue(16, seed=5)).tissue
    calls = []
    orig = stab.factor_with_inertia

    def counted(a):
        calls.append(1)
        return orig(a)

    monkeypatch.setattr(stab, "factor_with_inertia", counted)
    mini = Minimizer(model)

    def cert(st, m=mini):
        return certify(m, st, Coordinates(st, None), float(model.energy(t)), eigenvalue=False)

    first = cert(State.from_tissue(t))
    n = len(calls)
    assert n >= 1 and first.kind == "minimum"
    assert cert(State.from_tissue(t)) == first and len(calls) == n
    moved = State.from_tissue(t)
    moved.x = moved.x + 1e-9
    assert cert(moved).kind == "minimum" and len(calls) > n
    n = len(calls)
    cert(State.from_tissue(t), Minimizer(model, ftol=1e-7))
    assert len(calls) > n
    # a saddle stays a saddle however often it is asked
    h = honeycomb(4, 4)
    sad = Minimizer(VertexModel(p0=3.8))
    for _ in range(2):
        s = State.from_tissue(h)
        c = certify(sad, s, Coordinates(s, None), float(VertexModel(p0=3.8).energy(h)))
        assert c.kind == "saddle"


def test_certificate_and_index_use_the_one_zero_eigenvalue_rule():
    """``tol = 1e-8 * largest diagonal entry + ftol``, the band the moduli use too."""
    model = VertexModel(p0=3.7)
    mini = Minimizer(model, ftol=1e-9)
    res = mini.relax(voronoi_tissue(16, seed=3))
    st = res.state
    coords = Coordinates(st, None)
    hz, _, _ = reduced_hessian_of(mini, st, coords)
    tol = zero_eigenvalue_tol(hessian_scale(hz), 1e-9)
    assert tol == pytest.approx(1e-8 * np.abs(hz.diagonal()).max() + 1e-9, rel=1e-12)
    cert = certify(mini, st, coords, res.energy)
    assert cert.tol == pytest.approx(tol, rel=1e-12) and cert.kind == "minimum"
    w = np.linalg.eigvalsh(hz.toarray())
    assert hessian_index(mini, st) == int(np.sum(w < -tol)) == 0


def test_escape_saddle_survives_a_stalled_lanczos(monkeypatch):
    # the saddle's eigenvector by Lanczos can stall like the certificate's (a 64-cell T1 path
    # at p0 = 3.88, seed 5, edge 76, failed on "ARPACK error -1: No convergence"): dense eigh

    model = VertexModel(p0=3.8)
    mini = Minimizer(model)
    calls = stall_sparse_eigensolver(monkeypatch)
    t = honeycomb(6, 6)  # 72 vertices, 144 coordinates: above the dense cut of 64
    st = State.from_tissue(t)
    assert escape_saddle(mini, st, Coordinates(st, None))
    assert len(calls) == 2 and calls[1] >= 144  # the sparse try, then the dense one
    assert model.energy(st.to_tissue()[0]) < model.energy(t)


def test_shifted_is_the_sparse_sum_bitwise():
    """``shifted(h, s)`` is ``h + s I`` entry for entry, the form the factorisation reads
    (its CSC arrays), for both signs, and for a matrix with a diagonal entry missing."""
    import scipy.sparse as sp

    from intercalate.hessian import hessian, reduced_hessian
    from intercalate.stability import shifted

    model = VertexModel(p0=3.7)
    st = State.from_tissue(voronoi_tissue(16, seed=2))
    coords = Coordinates(st, None)
    z = coords.pack(st)
    hz = reduced_hessian(hessian(model, st.x, st.corners, st.box), None, coords, z)
    n = hz.shape[0]
    holed = hz.tolil()
    holed[3, 3] = 0.0
    holed = holed.tocsr()
    holed.eliminate_zeros()
    for h in (hz, holed):
        for s in (1e-7, -1e-7, 0.25):
            want = (
                h - (-s) * sp.identity(n, format="csc") if s < 0 else h + s * sp.identity(n)
            ).tocsc()
            got = shifted(h, s).tocsc()
            assert np.array_equal(got.indptr, want.indptr)
            assert np.array_equal(got.indices, want.indices)
            assert np.array_equal(got.data, want.data)


def _crowded_saddle_hessian(n=600, seed=0):
    """A sparse symmetric matrix with the spectrum of the flat landscape near ``p0*`` (a
    1024-cell T1 path at ``p0 = 3.86``): three eigenvalues just below ``-tol``, hundreds
    within ``1e-8`` of zero, the rest spread from zero to 10; eigenvectors mixed by sparse
    rotations."""
    import scipy.sparse as sp

    rng = np.random.default_rng(seed)
    d = np.r_[
        [-2.3e-7, -1.5e-7, -1.2e-7],
        rng.uniform(-1e-8, 1e-8, 230),
        10.0 * rng.uniform(0.0, 1.0, n - 233) ** 4,  # a continuum down to zero
    ]
    h = sp.diags(d).tocsr()
    for _ in range(3):  # random Givens rotations on disjoint pairs: sparse and orthogonal
        perm = rng.permutation(n)
        i, j = perm[: n // 2], perm[n // 2 :]
        c = np.cos(rng.uniform(0, np.pi, n // 2))
        sn = np.sqrt(1 - c**2)
        g = sp.coo_matrix(
            (np.r_[c, c, sn, -sn], (np.r_[i, j, i, j], np.r_[i, j, j, i])), shape=(n, n)
        ).tocsr()
        h = (g @ h @ g.T).tocsr()
    return h, d.min()


def test_lowest_eigenpair_of_a_crowded_saddle_by_spectrum_slicing(monkeypatch):
    """Hundreds of eigenvalues near zero (where Lanczos for the smallest took minutes a call):
    the lowest eigenpair equals dense ``eigh``'s, with a handful of factorisations."""
    import intercalate.stability as stab
    from intercalate.hessian import lowest_eigenvalues

    h, lowest = _crowded_saddle_hessian()
    n = h.shape[0]
    modes = np.zeros((n, 2))
    modes[:, 0] = 1.0
    modes[::2, 1], modes[1::2, 1] = 1.0, -1.0
    modes /= np.linalg.norm(modes, axis=0)
    tol = 1e-7
    factorisations = []
    real = stab.factor_with_inertia
    monkeypatch.setattr(stab, "factor_with_inertia", lambda a: factorisations.append(1) or real(a))
    for m in (np.zeros((n, 0)), modes):
        factorisations.clear()
        value, vector = lowest_eigenpair(h, m, tol, hessian_scale(h))
        w, v = lowest_eigenvalues(h, m, k=1, dense_below=n)
        assert value == pytest.approx(w[0], rel=1e-6)
        assert abs(vector @ v[:, 0]) == pytest.approx(1.0, abs=1e-8)
        # the inertia at -tol, then -2 tol and -4 tol (the lowest is -2.3 tol)
        assert len(factorisations) <= 3
    assert lowest_eigenpair(h, np.zeros((n, 0)), tol, hessian_scale(h))[0] == pytest.approx(
        lowest, rel=1e-6
    )


def test_lowest_eigenpair_without_a_negative_and_with_unknown_inertia(monkeypatch):
    """No eigenvalue below ``-tol``: the shift below the spectrum, as the certificate's;
    a factorisation that cannot count: a short Lanczos run, then dense ``eigh``."""
    import intercalate.stability as stab
    from intercalate.hessian import lowest_eigenvalues

    h, _ = _crowded_saddle_hessian(seed=1)
    n = h.shape[0]
    shifted_up = (h + 3e-7 * stab.sp.identity(n)).tocsr()  # every eigenvalue above -tol
    value, vector = lowest_eigenpair(shifted_up, np.zeros((n, 0)), 1e-7, hessian_scale(h))
    w, v = lowest_eigenvalues(shifted_up, np.zeros((n, 0)), k=1, dense_below=n)
    # (a shift far below a crowded bottom resolves the value to well within the rule's tol,
    # which is all a minimum's certificate reads)
    assert value == pytest.approx(w[0], abs=1e-3 * 1e-7)
    monkeypatch.setattr(stab, "factor_with_inertia", lambda a: (None, -1))
    calls = stall_sparse_eigensolver(monkeypatch)
    value, vector = lowest_eigenpair(h, np.zeros((n, 0)), 1e-7, hessian_scale(h))
    assert calls == [64, n]  # the short sparse try, then the dense one
    w, v = lowest_eigenvalues(h, np.zeros((n, 0)), k=1, dense_below=n)
    assert value == pytest.approx(w[0], rel=1e-9)

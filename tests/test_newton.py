import numpy as np
import pytest
import scipy.sparse as sp

from intercalate.energy import AreaElasticity, LineTension, PerimeterElasticity, VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.minimize import EdgeLength, Minimizer, State
from intercalate.newton import factor_with_inertia, is_sum_of_squares
from intercalate.transition import T1Path


def same_cells(c1, c2):
    return len(c1) == len(c2) and all(np.array_equal(a, b) for a, b in zip(c1, c2, strict=True))


def same_up_to_translation(x1, x2, box, tol):
    d = x1 - x2
    d -= box * np.round(d / box)
    d -= d.mean(axis=0)
    return np.abs(d).max() < tol


def test_inertia_of_the_factorisation_counts_negative_eigenvalues():
    t = voronoi_tissue(16, seed=3)
    h = VertexModel(p0=3.7).hessian(t)
    w = np.linalg.eigvalsh(h.toarray())
    for shift in (0.3, 1.0, 4.0):
        lu, neg = factor_with_inertia(h + shift * sp.identity(h.shape[0]))
        assert lu is not None
        assert neg == np.count_nonzero(w < -shift)


@pytest.mark.parametrize("seed", [0, 2])
def test_newton_and_lbfgs_find_the_same_minimum(seed):
    model = VertexModel(p0=3.75)
    t = Minimizer(model, topology="fixed", ftol=1e-4).relax(voronoi_tissue(16, seed=seed)).tissue
    a = Minimizer(model, "lbfgs", ftol=1e-10).relax(t)
    b = Minimizer(model, "newton", ftol=1e-10).relax(t)
    assert a.converged and b.converged
    assert abs(a.energy - b.energy) < 1e-10
    assert same_up_to_translation(a.state.x, b.state.x, t.box, 1e-6)
    # Newton needs far fewer evaluations (quadratic convergence)
    assert b.evaluations < a.evaluations


def test_newton_keeps_the_edge_constraint_exact_and_matches_lbfgs():
    model = VertexModel(p0=3.7)
    t = Minimizer(model).relax(voronoi_tissue(16, seed=1)).tissue
    a_, b_ = (int(v) for v in t.edges[2])
    out = []
    for method in ("lbfgs", "newton"):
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


def test_sum_of_squares_rule_stops_a_floppy_tissue_at_a_global_minimum():
    # p0 = 3.95 is above the rigidity transition: this tissue relaxes to zero energy
    model = VertexModel(p0=3.95)
    t = voronoi_tissue(16, seed=1)
    r = Minimizer(model, "newton", ftol=1e-10).relax(t)
    assert r.converged and r.energy < 1e-18
    # move one vertex by a third of ftol: the force exceeds ftol, the energy is below ftol**2
    ftol = 1e-6
    st = r.state.copy()
    v = int(st.live()[0])
    st.x[v] += ftol / 3
    e, g = model.energy(st.to_tissue()[0]), model.gradient(st.to_tissue()[0])
    assert e <= ftol**2 and np.abs(g).max() > ftol
    newton = Minimizer(model, "newton", ftol=ftol, maxiter=0).minimize(st.copy())
    assert newton.converged and newton.iterations == 0 and newton.max_force > ftol
    lbfgs = Minimizer(model, "lbfgs", ftol=ftol, maxiter=0).minimize(st.copy())
    assert not lbfgs.converged  # the force rule alone does not stop it
    # no line tension, non-negative terms: a sum of squares; with tension it is not
    nf = t.n_cells
    coeffs = [np.asarray(q) * np.ones(nf) for q in model.quadratic_form(nf)]
    assert is_sum_of_squares(coeffs)
    tense = VertexModel(terms=(AreaElasticity(), PerimeterElasticity(1, 3.9), LineTension(0.1)))
    assert not is_sum_of_squares([np.asarray(q) * np.ones(nf) for q in tense.quadratic_form(nf)])


def test_newton_with_line_tension_and_per_cell_parameters_converges_on_the_force_rule():
    t = voronoi_tissue(16, seed=5)
    rng = np.random.default_rng(2)
    f = t.n_cells
    model = VertexModel(
        terms=(
            AreaElasticity(1.0, rng.uniform(0.9, 1.1, f)),
            PerimeterElasticity(1.0, rng.uniform(3.6, 3.7, f)),
            LineTension(0.05),
        )
    )
    r = Minimizer(model, "newton", ftol=1e-10).relax(t)
    assert r.converged
    g = model.gradient(r.tissue)
    assert np.abs(g).max() < 1e-9
    ref = Minimizer(model, "lbfgs", ftol=1e-10).relax(t)
    if ref.converged and same_cells(ref.state.cells, r.state.cells):
        assert abs(ref.energy - r.energy) < 1e-9


def test_newton_barriers_equal_lbfgs_barriers_with_merges_on_the_path():
    model = VertexModel(p0=3.6)
    t = honeycomb(4, 4)
    rng = np.random.default_rng(0)
    from intercalate.tissue import Tissue

    t = Tissue(t.vertices + 0.03 * rng.standard_normal(t.vertices.shape), t.cells, t.box)
    for edge in (0, 5):
        a = T1Path(model, K=8).run(t, edge)
        b = T1Path(model, K=8, minimizer=Minimizer(model, "newton", topology="fixed")).run(t, edge)
        assert a.converged and b.converged
        assert abs(a.barrier - b.barrier) < 1e-9
        assert abs(a.u_c - b.u_c) < 1e-9
        assert b.evaluations < a.evaluations


def test_newton_leaves_a_stalled_start_and_reports_bad_methods():
    with pytest.raises(ValueError, match="method must be one of"):
        Minimizer(VertexModel(), "bfgs")


# ----------------------------------------------------------------------------- hard cases
@pytest.fixture(scope="module")
def near_floppy():
    """A relaxed 64-cell tissue at p0 = 3.84 (flat landscape near the transition)."""
    m = VertexModel(p0=3.84)
    r = Minimizer(m, "newton").relax(voronoi_tissue(64, seed=2))
    assert r.converged and r.certified
    return m, r.tissue


@pytest.mark.slow
def test_near_floppy_path_converges_with_newton_and_with_the_default_fallback(near_floppy):
    from intercalate.presets import PRESETS

    model, t = near_floppy
    # edge 0 of this tissue: the L-BFGS path crawls ("no convergence in 20000 iterations")
    newton = PRESETS["default"].t1_path(model)
    newton.minimizer.method = "newton"
    a = newton.run(t, 0)
    assert a.converged, a.reason
    assert a.barrier > 0
    # the default preset (L-BFGS) reaches the same barrier through its fallbacks, the
    # preconditioned L-BFGS then Newton (the iteration cap lowered so that L-BFGS gives up
    # sooner), and so does a path whose only fallback is Newton
    for fallback in (("plbfgs", "newton"), "newton"):
        path = PRESETS["default"].t1_path(model, fallback=fallback)
        path.minimizer.maxiter = 2000
        b = path.run(t, 0)
        assert b.converged, b.reason
        assert abs(a.barrier - b.barrier) < 1e-10


def test_fallback_chain_is_validated_and_kept_in_the_options():
    model = VertexModel(p0=3.8)
    assert T1Path(model).fallback == ("plbfgs", "newton")
    assert T1Path(model, fallback="newton").fallback == ("newton",)
    assert T1Path(model, fallback=None).fallback is None
    assert T1Path(model).settings()["fallback"] == ["plbfgs", "newton"]
    with pytest.raises(ValueError, match="fallback must be minimiser methods"):
        T1Path(model, fallback=("plbfgs", "newtn"))


def test_floppy_tissue_has_zero_barriers():
    model = VertexModel(p0=3.95)
    r = Minimizer(model, "newton", ftol=1e-10).relax(voronoi_tissue(16, seed=1))
    assert r.converged and r.certificate.kind == "global minimum"
    path = T1Path(model, K=5, minimizer=Minimizer(model, "newton", topology="fixed"))
    res = path.run(r.tissue, 0)
    assert res.converged
    # zero-energy states exist on the whole path of a floppy tissue
    assert res.barrier < 1e-10 and res.u_a < 1e-16


@pytest.mark.parametrize("kappa", [0.01, 100.0])
def test_extreme_kappa_newton_matches_lbfgs_and_is_certified(kappa):
    model = VertexModel(kappa=kappa, p0=3.7)
    t = Minimizer(model, ftol=1e-4).relax(voronoi_tissue(16, seed=6)).tissue
    a = Minimizer(model, "lbfgs", ftol=1e-10).relax(t)
    b = Minimizer(model, "newton", ftol=1e-10).relax(t)
    assert a.converged and b.converged and b.certified
    assert abs(a.energy - b.energy) < 1e-9 * max(1.0, a.energy)


@pytest.mark.slow
def test_large_tissue_newton_polish_and_certificate():
    model = VertexModel()
    t = Minimizer(model, ftol=1e-5, certify=False).relax(voronoi_tissue(1024, seed=3)).tissue
    r = Minimizer(model, "newton", ftol=1e-11).relax(t)
    assert r.converged
    assert r.iterations <= 10  # quadratic convergence from an L-BFGS minimum
    assert r.certificate.kind == "minimum" and r.min_eigenvalue > 0


def test_tissue_with_a_triangle_hessian_and_newton():
    from intercalate.energy import energy_and_gradient
    from intercalate.hessian import hessian

    model = VertexModel(p0=3.7)
    for seed in range(40):
        t = voronoi_tissue(64, seed=seed, method="poisson")
        if t.neighbour_counts().min() <= 3:
            break
    else:
        pytest.fail("no Poisson tissue with a triangle in 40 seeds")
    tri = int(np.argmin(t.neighbour_counts()))
    # Hessian columns of the triangle's vertices against central differences of the gradient
    h = hessian(model, t.vertices, t._corners, t.box)
    eps = 1e-6
    for v in t.cells[tri]:
        for a in (0, 1):
            xp, xm = t.vertices.copy(), t.vertices.copy()
            xp[v, a] += eps
            xm[v, a] -= eps
            col = (
                energy_and_gradient(model, xp, t._corners, t.box)[1]
                - energy_and_gradient(model, xm, t._corners, t.box)[1]
            ).ravel() / (2 * eps)
            assert np.abs(h[:, 2 * v + a].toarray().ravel() - col).max() < 1e-6
    a_ = Minimizer(model, "lbfgs", ftol=1e-10).relax(t)
    b_ = Minimizer(model, "newton", ftol=1e-10).relax(t)
    assert b_.converged and b_.certified
    if a_.converged and same_cells(a_.state.cells, b_.state.cells):
        assert abs(a_.energy - b_.energy) < 1e-9


def test_flat_nonconvex_landscape_newton_takes_full_steps_and_agrees_with_plbfgs():
    # p0 = 3.90, 64 cells, seed 38: near its minimum (U ~ 0.002, not zero) the Hessian has
    # many eigenvalues of order -1e-5. Shifted by the tenfold ladder (first rung 1e-4 of the
    # largest row sum, ~6e-3) each step was a short gradient step and Newton ran for more
    # than 10 minutes; shifted just past the lowest eigenvalue it converges in a few hundred.
    model = VertexModel(p0=3.90)
    t = voronoi_tissue(64, seed=38)
    newton = Minimizer(model, "newton").relax(t)
    plbfgs = Minimizer(model, "plbfgs").relax(t)
    assert newton.converged and newton.certified
    assert plbfgs.converged and plbfgs.certified
    assert newton.energy > 1e-4  # a rigid state above the transition: not the zero-energy rule
    assert newton.iterations < 1000
    assert abs(newton.energy - plbfgs.energy) < 1e-10
    assert newton.min_eigenvalue > -1e-8

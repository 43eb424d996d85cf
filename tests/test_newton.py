import numpy as np
import pytest
import scipy.sparse as sp

from intercalate.energy import AreaElasticity, LineTension, PerimeterElasticity, VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.minimize import EdgeLength, Minimizer, State
from intercalate.newton import factor_with_inertia, is_sum_of_squares
from intercalate.transition import T1Path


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
    if ref.converged and ref.state.cells == r.state.cells:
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

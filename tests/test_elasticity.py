"""Moduli and stress from the linear response, against finite strain and closed forms."""

import numpy as np
import pytest

from intercalate import elasticity as el
from intercalate import topology as topo
from intercalate.energy import VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.geometry import HEXAGON_SHAPE_INDEX as PH
from intercalate.geometry import HEXAGON_UNIT_EDGE as L_HEX
from intercalate.minimize import Minimizer
from intercalate.tissue import Tissue

KINDS = sorted(el.STRAIN_PATHS)


def _relaxed(n, seed, p0=3.722, kappa=1.0):
    m = VertexModel(kappa, p0)
    res = Minimizer(m, ftol=1e-12, topology="fixed").relax(voronoi_tissue(n, seed=seed))
    assert res.converged
    return res.tissue, m


@pytest.fixture(scope="module")
def tissue16():
    return _relaxed(16, 3)


@pytest.mark.parametrize("kind", KINDS)
def test_strain_derivatives_match_finite_differences(tissue16, kind):
    t, m = tissue16
    S, T, _ = el.STRAIN_PATHS[kind]
    d1, d2, xi = el.strain_derivatives(m, t, S, T)
    h = 1e-4
    ep, gp = el.strained_energy_gradient(m, t, el.strain_path(kind, h))
    em, gm = el.strained_energy_gradient(m, t, el.strain_path(kind, -h))
    e0, _ = el.strained_energy_gradient(m, t, np.eye(2))
    # the paths are smooth in eps: central differences are exact to O(h**2)
    assert d1 == pytest.approx((ep - em) / (2 * h), rel=1e-5, abs=1e-7)
    assert d2 == pytest.approx((ep + em - 2 * e0) / h**2, rel=1e-5)
    assert np.abs(xi - (gp - gm) / (2 * h)).max() < 1e-5 * max(1.0, np.abs(xi).max())
    assert np.abs(xi).max() > 1e-2  # a random tissue is pushed off-affinely


def test_strained_energy_gradient_is_exact(tissue16):
    t, m = tissue16
    F = np.array([[1.03, 0.02], [-0.01, 0.98]])
    x = t.vertices + 0.01 * np.random.default_rng(0).standard_normal(t.vertices.shape)
    e, g = el.strained_energy_gradient(m, t, F, x)
    h = 1e-6
    num = np.zeros_like(g)
    for v in range(len(x)):
        for a in range(2):
            xp, xm = x.copy(), x.copy()
            xp[v, a] += h
            xm[v, a] -= h
            num[v, a] = (
                el.strained_energy_gradient(m, t, F, xp)[0]
                - el.strained_energy_gradient(m, t, F, xm)[0]
            ) / (2 * h)
    assert np.abs(g - num).max() < 1e-7
    # a diagonal F is a rectangular box: the same as the model on the deformed tissue
    Fd = np.diag([1.05, 1 / 1.05])
    td = Tissue(t.vertices @ Fd.T, t.cells, t.box @ Fd.T)
    assert el.strained_energy_gradient(m, t, Fd)[0] == pytest.approx(m.energy(td), rel=1e-12)


def _finite_strain_modulus(t, m, kind, h=2.5e-4):
    """Relaxed second difference at h and 2h, Richardson-extrapolated (removes eps**4)."""
    _, _, c = el.STRAIN_PATHS[kind]
    area = float(np.prod(t.box))
    e0 = el.relax_under_strain(t, m, np.eye(2))[0]
    out = []
    for eps in (h, 2 * h):
        ep, _, fp = el.relax_under_strain(t, m, el.strain_path(kind, eps))
        em, _, fm = el.relax_under_strain(t, m, el.strain_path(kind, -eps))
        assert max(fp, fm) < 1e-9
        out.append((ep + em - 2 * e0) / eps**2 / (2 * c * area))
    return (4 * out[0] - out[1]) / 3


@pytest.mark.parametrize("kind", KINDS)
def test_moduli_match_finite_strain_with_relaxation(tissue16, kind):
    t, m = tissue16
    r = el.modulus(t, m, kind)
    assert r.certified, r.message
    assert r.nonaffine > 1e-3 * r.affine  # the relaxation matters
    assert r.modulus == pytest.approx(_finite_strain_modulus(t, m, kind), rel=1e-6)


@pytest.mark.parametrize(("n", "seed", "kind"), [(32, 5, "pure_shear"), (64, 2, "bulk")])
def test_moduli_match_the_minimizer_in_a_strained_box(n, seed, kind):
    """Relax at +-eps with the box itself strained (the package's minimiser)."""
    t, m = _relaxed(n, seed)
    r = el.modulus(t, m, kind)
    _, _, c = el.STRAIN_PATHS[kind]
    mini = Minimizer(m, ftol=1e-11, topology="fixed")
    energies = {}
    eps = 2e-3
    for e in (-eps, 0.0, eps):
        F = el.strain_path(kind, e)
        res = mini.relax(Tissue(t.vertices @ F.T, t.cells, t.box @ F.T))
        assert res.converged and not res.events
        energies[e] = res.energy
    fd = (energies[eps] + energies[-eps] - 2 * energies[0.0]) / eps**2 / (2 * c * r.box_area)
    assert r.modulus == pytest.approx(fd, rel=3e-4)


@pytest.mark.parametrize(("kappa", "p0"), [(1.0, 3.6), (0.5, 3.0), (2.0, 3.7)])
def test_honeycomb_closed_forms(kappa, p0):
    """Dry-foam shear modulus, bulk modulus and tension of the regular honeycomb.

    Areas stay 1 under pure shear and every cell's perimeter is the same, so
    ``E - E0 = gamma dL`` with ``gamma = 4 kappa (p_hex - p0)`` the tension of an edge
    (both cells' perimeter terms). For three edges ``l`` at 120 degrees, the relaxed length
    change per cell is ``(3 l / 2) eps**2`` (the sublattice shift removes the transverse
    term), so ``2 G eps**2 = gamma 3 l eps**2 / 2``: ``G = 3 gamma l / 4 = gamma / (2 sqrt(3)
    l)`` because ``l**2 = 2 / (3 sqrt(3))``. Dilation: ``K = kappa p_hex**2 / 2 + 2``.
    """
    t = honeycomb(4, 4)
    m = VertexModel(kappa, p0)
    gamma = 4 * kappa * (PH - p0)
    g = el.shear_modulus(t, m)
    assert g.certified, g.message
    assert g.modulus == pytest.approx(gamma / (2 * np.sqrt(3) * L_HEX), rel=1e-10)
    assert el.simple_shear_modulus(t, m).modulus == pytest.approx(g.modulus, rel=1e-10)
    assert el.bulk_modulus(t, m).modulus == pytest.approx(kappa * PH**2 / 2 + 2, rel=1e-10)
    st = el.residual_stress(t, m)
    assert st.tension == pytest.approx(kappa * PH * (PH - p0), rel=1e-10)
    assert st.shear_stress < 1e-12
    assert np.abs(st.area_part).max() < 1e-12


def test_honeycomb_above_the_hexagon_is_a_saddle_and_says_so():
    r = el.shear_modulus(honeycomb(4, 4), VertexModel(1.0, 3.9))
    assert not r.certified
    assert "not a minimum" in r.message


@pytest.mark.parametrize("seed", [0, 2])
def test_floppy_tissues_have_no_shear_modulus(seed):
    t, m = _relaxed(32, seed, p0=3.95)
    r = el.shear_modulus(t, m)
    assert r.certified, r.message
    assert r.n_zero_modes > 2  # floppy modes beyond the two translations
    assert abs(r.modulus) < 1e-10 * r.affine / (4 * r.box_area)
    assert r.affine > 1.0  # the affine part alone is large: all of it relaxes


def test_residual_stress_is_the_strain_derivative(tissue16):
    t, m = tissue16
    st = el.residual_stress(t, m)
    area = float(np.prod(t.box))
    for S in (np.diag([1.0, 0.0]), np.array([[0.0, 1.0], [0.0, 0.0]]), np.eye(2)):
        d1, _, _ = el.strain_derivatives(m, t, S)
        assert d1 == pytest.approx(area * float(np.sum(st.sigma * S)), rel=1e-12)
    assert st.pressure == -st.tension


def test_four_fold_vertex_state():
    """A merged (four-fold) state at fixed topology: formula against finite strain."""
    t0, m = _relaxed(16, 4)
    k = int(np.argmin(t0.edge_lengths()))
    a, b = (int(v) for v in t0.edges[k])
    cells = topo.merge_edge(t0.cells, a, b)
    x = t0.vertices.copy()
    d = t0.edge_vectors()[k]
    x[a] = x[a] + 0.5 * d
    cells, keep = topo.compact(cells, len(x))
    t = Tissue(x[keep], cells, t0.box)
    e, xr, f = el.relax_under_strain(t, m, np.eye(2))
    t = Tissue(xr, cells, t0.box)
    assert t.vertex_degrees().max() == 4 and f < 1e-10
    for kind in ("pure_shear", "simple_shear"):
        r = el.modulus(t, m, kind)
        assert r.certified, r.message
        assert r.modulus == pytest.approx(_finite_strain_modulus(t, m, kind), rel=1e-6)


def test_unknown_strain_is_refused(tissue16):
    t, m = tissue16
    with pytest.raises(ValueError, match="unknown strain"):
        el.modulus(t, m, "twist")
    with pytest.raises(ValueError, match="unknown strain"):
        el.strain_path("twist", 0.1)


def test_scan_goes_from_rigid_to_floppy():
    rows = el.shear_modulus_scan(voronoi_tissue(16, seed=2), [3.70, 3.95])
    assert [r["certified"] for r in rows] == [True, True]
    assert rows[0]["rigid"] and rows[0]["n_zero_modes"] == 2 and rows[0]["G"] > 1e-3
    assert not rows[1]["rigid"] and rows[1]["n_zero_modes"] > 2
    assert rows[1]["energy_per_cell"] < 1e-15
    assert rows[0]["G_simple"] > 0 and rows[0]["K"] > rows[0]["G"]


@pytest.mark.parametrize("kind", KINDS)
def test_sparse_linear_response_equals_the_dense_one(kind):
    # the sparse route pins one vertex instead of projecting the translations out
    t, m = _relaxed(64, 5, p0=3.74)
    dense = el.modulus(t, m, kind, solver="dense")
    sparse = el.modulus(t, m, kind, solver="sparse")
    assert sparse.extra["solver"] == "sparse" and dense.extra["solver"] == "dense"
    assert sparse.certified and dense.certified
    assert sparse.modulus == pytest.approx(dense.modulus, rel=1e-9)
    assert sparse.nonaffine == pytest.approx(dense.nonaffine, rel=1e-9)
    assert sparse.nonaffine > 1e-3 * sparse.affine  # the relaxation is not negligible
    # the pinned Hessian's lowest eigenvalue lies between 0 and the lowest non-zero one
    assert 0 < sparse.min_eigenvalue <= dense.min_eigenvalue * (1 + 1e-6)
    assert sparse.null_overlap < 1e-10


def test_sparse_route_falls_back_on_dense_for_floppy_modes():
    t, m = _relaxed(32, 0, p0=3.95)
    r = el.shear_modulus(t, m, solver="sparse")
    assert r.extra["solver"] == "dense"  # the inertia test saw the floppy modes
    assert r.n_zero_modes > 2 and abs(r.modulus) < 1e-10 * r.affine
    with pytest.raises(ValueError, match="unknown solver"):
        el.shear_modulus(t, m, solver="cholesky")


def test_shear_response_row():
    t, m = _relaxed(16, 3, p0=3.70)
    row = el.shear_response(t, m)
    g = el.shear_modulus(t, m)
    assert row["G"] == pytest.approx(g.modulus, rel=1e-12) and row["G_certified"]
    assert row["tension"] == pytest.approx(el.residual_stress(t, m).tension)
    assert row["G_zero_modes"] == 2 and row["G_solver"] == "dense"
    assert row["G_zero_tol"] == pytest.approx(g.extra["zero_tol"]) and row["G_zero_tol"] > 0
    floppy = el.shear_response(t, m, floppy=True)
    assert floppy["G"] == 0.0 and floppy["G_solver"] == "floppy" and floppy["G_certified"]


def _with_one_eigenvalue(h, dof, xi, value):
    """``h`` with the one eigenvector of least overlap with ``xi`` moved to ``value``.

    The eigenvector is taken among the non-translation ones, so the modulus must not
    change whether the mode is projected out (zero) or kept; only the sign rule decides.
    """
    hl = h[np.ix_(dof, dof)]
    w, v = np.linalg.eigh(hl)
    b = xi / np.linalg.norm(xi)
    keep = np.flatnonzero(np.abs(w) > 1e-6)  # not the translations
    k = keep[np.argmin(np.abs(v[:, keep].T @ b))]
    assert abs(v[:, k] @ b) < 1e-10  # a mode the shear does not push along (symmetry)
    out = h.copy()
    out[np.ix_(dof, dof)] += (value - w[k]) * np.outer(v[:, k], v[:, k])
    return out


def test_one_zero_eigenvalue_rule_with_the_relaxation_certificate():
    """The modulus's zero band is the relaxation certificate's (``stability``).

    A Hessian eigenvalue inside ``[-tol, tol]`` (``tol = 1e-8 * max diag + ftol``) is a
    zero mode of the modulus, as the relaxation counts it floppy (a degenerate minimum),
    not a reason to reject the state; below ``-tol`` the state is not a minimum for both.
    Before, the modulus used ``1e-9`` of the largest eigenvalue: the -0.5 tol case failed.
    """
    from intercalate.minimize import Coordinates, State
    from intercalate.stability import certify, hessian_scale, zero_eigenvalue_tol

    t, m = honeycomb(4, 4), VertexModel(1.0, 3.6)
    ftol = 1e-9
    h = m.hessian(t).toarray()
    live = np.unique(np.concatenate(t.cells))
    dof = np.column_stack([2 * live, 2 * live + 1]).ravel()
    tol = zero_eigenvalue_tol(hessian_scale(h, dof), ftol)
    # the relaxation's certificate computes the same band on the same state
    mini = Minimizer(m, ftol=ftol)
    st = State.from_tissue(t)
    cert = certify(mini, st, Coordinates(st, None), m.energy(t))
    assert cert.kind == "minimum"
    assert cert.tol == pytest.approx(tol, rel=1e-12)
    _, _, xi = el.strain_derivatives(m, t, *el.STRAIN_PATHS["pure_shear"][:2])
    ref = el.shear_modulus(t, m, ftol=ftol)
    assert ref.certified and ref.n_zero_modes == 2
    inside = el.shear_modulus(
        t, m, ftol=ftol, hessian=_with_one_eigenvalue(h, dof, xi[live].ravel(), -0.5 * tol)
    )
    assert inside.certified, inside.message
    assert inside.n_zero_modes == 3
    assert inside.modulus == pytest.approx(ref.modulus, rel=1e-9)
    below = el.shear_modulus(
        t, m, ftol=ftol, hessian=_with_one_eigenvalue(h, dof, xi[live].ravel(), -2 * tol)
    )
    assert not below.certified and "not a minimum: Hessian eigenvalue" in below.message
    # the sparse route applies the same band: the inertia test sends the mode to dense
    sp_inside = el.shear_modulus(
        t,
        m,
        ftol=ftol,
        solver="sparse",
        hessian=_with_one_eigenvalue(h, dof, xi[live].ravel(), 0.5 * tol),
    )
    assert sp_inside.extra["solver"] == "dense" and sp_inside.n_zero_modes == 3
    assert sp_inside.certified and sp_inside.modulus == pytest.approx(ref.modulus, rel=1e-9)
    assert inside.extra["zero_tol"] == pytest.approx(tol)

import numpy as np
import pytest

from intercalate.energy import (
    AreaElasticity,
    LineTension,
    PerimeterElasticity,
    VertexModel,
    energy_and_gradient,
)
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.geometry import HEXAGON_SHAPE_INDEX
from intercalate.minimize import select_kernel
from intercalate.tissue import Tissue


def fd_gradient(model, t, h=1e-6):
    x = t.vertices.copy()
    g = np.zeros_like(x)
    for v in range(len(x)):
        for c in range(2):
            xp, xm = x.copy(), x.copy()
            xp[v, c] += h
            xm[v, c] -= h
            g[v, c] = (
                energy_and_gradient(model, xp, t._corners, t.box)[0]
                - energy_and_gradient(model, xm, t._corners, t.box)[0]
            ) / (2 * h)
    return g


def test_regular_honeycomb_has_zero_energy_and_gradient():
    m = VertexModel(kappa=1.0, p0=HEXAGON_SHAPE_INDEX)
    t = honeycomb(8, 8)
    assert m.energy(t) < 1e-24
    assert np.abs(m.gradient(t)).max() < 1e-12


def test_cell_energy_closed_form_for_regular_polygons():
    # a honeycomb scaled to area a: each cell u = kappa (p - p0)^2 + (a - 1)^2
    for area in (0.8, 1.3):
        t = honeycomb(4, 4, area=area)
        m = VertexModel(kappa=0.7, p0=3.722)
        p = HEXAGON_SHAPE_INDEX * np.sqrt(area)
        expected = 0.7 * (p - 3.722) ** 2 + (area - 1) ** 2
        assert np.allclose(m.cell_energies(t), expected, rtol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_gradient_matches_central_differences(seed):
    t = voronoi_tissue(16, seed=seed, method="poisson")
    m = VertexModel(kappa=0.8, p0=3.8, a0=np.linspace(0.8, 1.2, 16))
    g = m.gradient(t)
    num = fd_gradient(m, t)
    assert np.allclose(g, num, rtol=1e-6, atol=1e-8 * np.abs(g).max())
    # some cells cross the box: their vertices are on both sides
    lo = np.array([p.min(axis=0) for p in t.unwrapped_polygons()])
    assert np.any(lo < 0)


def test_dimensional_model_gradient_and_conversion():
    t = voronoi_tissue(16, seed=4)
    xi, gamma, beta, A0 = 0.3, -2.1, 1.7, 1.0
    dim = VertexModel.from_dimensional(xi, gamma, beta, A0)
    num = fd_gradient(dim, t)
    assert np.allclose(dim.gradient(t), num, rtol=1e-6, atol=1e-9)
    conv = VertexModel.dimensionless(xi, gamma, beta, A0)
    assert conv["kappa"] == pytest.approx(xi / (beta * A0))
    assert conv["p0"] == pytest.approx(-gamma / (2 * xi))
    nd = VertexModel(kappa=conv["kappa"], p0=conv["p0"])
    # U_dim = beta A0^2 (u_nd + N * offset)
    u_dim = dim.energy(t)
    u_nd = nd.energy(t)
    n = t.n_cells
    assert u_dim == pytest.approx(
        conv["energy_unit"] * (u_nd + n * conv["offset_per_cell"]), rel=1e-12
    )


def test_dimensional_conversion_with_non_unit_area():
    # a tissue scaled by s = sqrt(A0) has the same dimensionless energy
    A0 = 2.5
    xi, gamma, beta = 0.4, -3.0, 0.9
    conv = VertexModel.dimensionless(xi, gamma, beta, A0)
    t1 = voronoi_tissue(9, seed=1)
    s = np.sqrt(A0)
    t2 = Tissue(t1.vertices * s, t1.cells, t1.box * s)
    u_dim = VertexModel.from_dimensional(xi, gamma, beta, A0).energy(t2)
    u_nd = VertexModel(conv["kappa"], conv["p0"]).energy(t1)
    assert u_dim == pytest.approx(conv["energy_unit"] * (u_nd + 9 * conv["offset_per_cell"]))


def test_energy_invariances():
    t = voronoi_tissue(25, seed=2)
    m = VertexModel()
    e0 = m.energy(t)
    # rigid translation
    t2 = Tissue(t.vertices + np.array([0.37, -1.91]), t.cells, t.box)
    assert m.energy(t2) == pytest.approx(e0, rel=1e-13)
    # re-wrapping: move each vertex by a random whole number of boxes
    rng = np.random.default_rng(0)
    shift = rng.integers(-2, 3, size=(t.n_vertices, 2)) * t.box
    t3 = Tissue(t.vertices + shift, t.cells, t.box)
    assert m.energy(t3) == pytest.approx(e0, rel=1e-13)
    # relabelling cells (and rotating each cell's vertex list)
    perm = rng.permutation(t.n_cells)
    cells = [np.roll(t.cells[i], 2) for i in perm]
    t4 = Tissue(t.vertices, cells, t.box)
    assert m.energy(t4) == pytest.approx(e0, rel=1e-13)
    # relabelling vertices
    vp = rng.permutation(t.n_vertices)
    inv = np.argsort(vp)
    t5 = Tissue(t.vertices[vp], [inv[c] for c in t.cells], t.box)
    assert m.energy(t5) == pytest.approx(e0, rel=1e-13)


def test_terms_are_separate_and_sum():
    t = voronoi_tissue(16, seed=3)
    a, p = t.areas(), t.perimeters()
    terms = [AreaElasticity(2.0, 0.9), PerimeterElasticity(0.5, 3.5), LineTension(0.2)]
    m = VertexModel(terms=terms)
    expected = 2.0 * (a - 0.9) ** 2 + 0.5 * (p - 3.5) ** 2 + 0.2 * p
    assert np.allclose(m.cell_energies(t), expected)
    only_tension = VertexModel(terms=[LineTension(1.0)])
    assert only_tension.energy(t) == pytest.approx(p.sum())


def test_compiled_kernel_agrees_with_numpy():
    name, kern = select_kernel("auto")
    if name != "numba":
        pytest.fail("numba is part of the default install ([fast] extra) but did not import")
    t = voronoi_tissue(64, seed=5)
    m = VertexModel(kappa=0.6, p0=3.9, a0=np.linspace(0.9, 1.1, 64))
    qf = tuple(np.asarray(q, float) * np.ones(64) for q in m.quadratic_form(64))
    e1, g1, *_ = kern(qf, t.vertices, t._corners, t.box)
    e2, g2 = energy_and_gradient(m, t.vertices, t._corners, t.box)
    assert e1 == pytest.approx(e2, rel=1e-12)
    assert np.allclose(g1, g2, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(kappa=-1.0), "non-negative"),
        (dict(kappa=np.nan), "finite"),
        (dict(p0=np.inf), "finite"),
        (dict(a0=0.0), "positive"),
    ],
)
def test_bad_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        VertexModel(**kwargs)


def test_per_cell_parameter_shape_is_checked():
    m = VertexModel(a0=np.ones(5))
    with pytest.raises(ValueError, match="cells"):
        m.energy(honeycomb(4, 4))

"""_kernels.py, the one compiled energy and gradient: the same numbers as the numpy kernel of
energy.py (to rounding), its pieces (corner geometry, then energy and gradient into the
caller's arrays) give exactly what the whole kernel gives, the areas and perimeters are the
tissue's, and a tissue translated by a box vector (the periodic images) has the same energy."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate import _kernels
from intercalate.energy import (
    AreaElasticity,
    LineTension,
    PerimeterElasticity,
    VertexModel,
    cell_geometry,
    energy_gradient_geometry,
)
from intercalate.generate import voronoi_tissue


def setup(n=36, seed=5):
    t = voronoi_tissue(n, seed=seed)
    terms = [
        AreaElasticity(1.0, np.linspace(0.9, 1.1, n)),
        PerimeterElasticity(0.6, 3.9),
        LineTension(0.05),
    ]
    m = VertexModel(terms=terms)
    ka, a0, kp, p0, lam = (np.asarray(q, float) * np.ones(n) for q in m.quadratic_form(n))
    return t, m, (ka, a0, kp, p0, lam)


def test_the_compiled_kernel_is_the_numpy_kernel_to_rounding():
    t, m, qf = setup()
    x = np.ascontiguousarray(t.vertices)
    e, g, d, length, area, perim = _kernels.kernel(x, *t._corners, np.asarray(t.box), *qf)
    e2, g2, d2, l2, a2, p2 = energy_gradient_geometry(m, x, t._corners, np.asarray(t.box))
    assert e == pytest.approx(e2, rel=1e-12)
    assert np.allclose(g, g2, rtol=1e-12, atol=1e-13)
    assert np.allclose(area, t.areas(), atol=1e-13) and np.allclose(perim, t.perimeters())
    assert np.allclose(length, np.hypot(d[:, 0], d[:, 1]), rtol=1e-15, atol=0)


def test_the_pieces_are_the_whole_kernel_bitwise():
    t, _, qf = setup(25, 3)
    x = np.ascontiguousarray(t.vertices)
    cv, cc, cn, cp, off = t._corners
    nc, nf = cv.shape[0], off.shape[0] - 1
    d, length = np.empty((nc, 2)), np.empty(nc)
    area, perim, ua, up = (np.empty(nf) for _ in range(4))
    g = np.full((len(x), 2), np.nan)  # the pieces must overwrite every entry
    box = np.asarray(t.box, float)
    _kernels.corner_geometry(x, cv, cn, off, box, d, length, area, perim)
    e = _kernels.energy_gradient_into(cv, cc, cp, d, length, area, perim, *qf, ua, up, g)
    e2, g2, *_ = _kernels.kernel(x, cv, cc, cn, cp, off, box, *qf)
    assert e == e2 and np.array_equal(g, g2)
    d_np, l_np, a_np, p_np = cell_geometry(x, t._corners, box)  # the numpy geometry
    assert np.allclose(d, d_np, rtol=0, atol=1e-14) and np.allclose(length, l_np, atol=1e-14)
    assert np.allclose(area, a_np, atol=1e-13) and np.allclose(perim, p_np, atol=1e-13)


def test_periodic_images_have_the_same_energy():
    t, _, qf = setup(16, 2)
    box = np.asarray(t.box, float)
    x = np.ascontiguousarray(t.vertices)
    shifted = x.copy()
    shifted[::3] += box  # every third vertex moved to a periodic image
    e, g, *_ = _kernels.kernel(x, *t._corners, box, *qf)
    e2, g2, *_ = _kernels.kernel(shifted, *t._corners, box, *qf)
    assert e2 == pytest.approx(e, rel=1e-12) and np.allclose(g2, g, atol=1e-12)


def test_the_wrapper_takes_the_models_form():
    t, m, qf = setup(16, 4)
    out = _kernels.numba_energy_gradient_geometry(qf, t.vertices, t._corners, t.box)
    assert out[0] == pytest.approx(m.energy(t), rel=1e-12)

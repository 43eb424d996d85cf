"""The integrator's compiled kernels (dynamics/kernels.py): the energy and gradient are the
minimiser's (the same compiled code of ``_kernels.py``, bitwise), the gradient is the energy's
(central differences), the centroids are the polygon centroids, and a kernel compiled against
an older ``_kernels.py`` is recompiled (the source stamp)."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate import _kernels
from intercalate.dynamics import kernels as K
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue

MODEL = VertexModel(kappa=1.0, p0=3.7)


def arrays(tissue, model=MODEL):
    from intercalate.dynamics.integrator import Dynamics

    sim = Dynamics(model, tissue, T=0.0, dt=1e-3)
    a = sim._arrays()
    return sim, (a.cv, a.cc, a.cn, a.cp, a.off), np.asarray(tissue.box, float), sim.coeffs


def test_energy_and_gradient_are_the_minimisers_kernel_bitwise():
    t = voronoi_tissue(16, seed=4)
    sim, corners, box, coeffs = arrays(t)
    x = np.ascontiguousarray(sim.state.x)
    e, g = K.energy_gradient(x, *corners, box, *coeffs)
    e2, g2, *_ = _kernels.kernel(x, *corners, box, *coeffs)
    assert e == e2 and np.array_equal(g, g2)
    assert e == pytest.approx(MODEL.energy(t), rel=1e-12)


def test_the_gradient_is_the_derivative_of_the_energy():
    t = voronoi_tissue(16, seed=7)
    sim, corners, box, coeffs = arrays(t)
    x = np.ascontiguousarray(sim.state.x)
    _, g = K.energy_gradient(x, *corners, box, *coeffs)
    h = 1e-6
    rng = np.random.default_rng(1)
    for _ in range(5):
        v, c = int(rng.integers(len(x))), int(rng.integers(2))
        xp, xm = x.copy(), x.copy()
        xp[v, c] += h
        xm[v, c] -= h
        ep = K.energy_gradient(xp, *corners, box, *coeffs)[0]
        em = K.energy_gradient(xm, *corners, box, *coeffs)[0]
        assert g[v, c] == pytest.approx((ep - em) / (2 * h), abs=1e-7)


def test_centres_are_polygon_centroids_inside_the_box():
    t = voronoi_tissue(16, seed=2)
    sim, (cv, cc, cn, cp, off), box, _ = arrays(t)
    centres, area, perim = K.centres_shapes(np.ascontiguousarray(sim.state.x), cv, cn, off, box)
    assert np.allclose(area, t.areas(), rtol=0, atol=1e-12)
    assert np.allclose(perim, t.perimeters(), rtol=0, atol=1e-12)
    assert np.all((centres >= 0) & (centres < box))
    assert area.sum() == pytest.approx(box[0] * box[1], rel=1e-12)


def test_a_kernel_built_against_an_older_kernels_file_is_recompiled():
    class Compiled:
        def __init__(self):
            self.stamp, self.recompiled = 12345, 0

        def __call__(self, *args):
            return (self.stamp, "result", *args)

        def recompile(self):
            self.recompiled += 1
            self.stamp = _kernels.KERNEL_STAMP

    fn = Compiled()
    assert K._fresh(fn, (1, 2)) == ("result", 1, 2) and fn.recompiled == 1
    assert K._fresh(fn, (3,)) == ("result", 3) and fn.recompiled == 1  # fresh now: no rebuild


def test_the_stamp_follows_the_kernel_source(tmp_path):
    f = tmp_path / "k.py"
    f.write_text("a = 1\n")
    s1 = _kernels.source_stamp(f)
    f.write_text("a = 2\n")
    assert _kernels.source_stamp(f) != s1 and s1 != 0
    assert _kernels.source_stamp(tmp_path / "missing.py") == 0
    assert _kernels.KERNEL_STAMP == _kernels.source_stamp(_kernels.__file__)

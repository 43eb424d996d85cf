"""The rosette pathway (`intercalate.pathways`): symmetry on a honeycomb, and on a random
tissue the one inequality that holds in general (the rosette passes through the four-fold
state of its first edge's T1, so its barrier is at least that T1's barrier up to there)."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate.energy import VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.pathways import (
    RosettePath,
    compare_rosette,
    rosette_partners,
    t1_fourfold_barrier,
)
from intercalate.topology import TopologyError
from intercalate.transition import T1Path

K = 4


@pytest.fixture(scope="module")
def hexagons():
    h = honeycomb(4, 4)
    d = h.edge_vectors()
    vertical = [k for k in range(h.n_edges) if abs(d[k, 0]) < 1e-12]
    return h, vertical


@pytest.fixture(scope="module")
def random16():
    model = VertexModel(p0=3.722)
    res = Minimizer(model).relax(voronoi_tissue(16, seed=1))
    assert res.converged
    return res.tissue, model


def test_honeycomb_rosettes_of_an_edge_are_all_equal(hexagons):
    """The four-fold state of a box-aligned edge has its two mirror lines as symmetries,
    and they map the four edges at the four-fold vertex onto each other."""
    h, vertical = hexagons
    model = VertexModel(p0=3.6)
    c = compare_rosette(h, model, vertical[0], K=K)
    ros = c["rosettes"]
    assert len(ros) == 4 and all("error" not in r and r["converged"] for r in ros)
    b = np.array([r["barrier"] for r in ros])
    assert np.ptp(b) < 1e-9 * b.max()
    assert np.ptp([r["u_five"] for r in ros]) < 1e-9
    # the four second edges are mirror images of each other: equal T1 barriers too
    t2 = np.array([r["t1_e2"] for r in ros])
    assert np.ptp(t2) < 1e-9
    # a translate of the first edge gives the same rosette
    other = compare_rosette(
        h, model, vertical[3], K=K, partners=rosette_partners(h, vertical[3])[:1]
    )
    assert other["rosettes"][0]["barrier"] == pytest.approx(b[0], rel=1e-9)
    # stage 1 is the T1 path of e1 up to its four-fold state (here also its saddle)
    assert c["saddle_at_fourfold"]
    for r in ros:
        assert r["stage1_barrier"] == pytest.approx(c["t1_e1_fourfold"], rel=1e-10)
        assert r["barrier"] >= r["stage1_barrier"] >= c["t1_e1"] - 1e-12
        assert len(r["cells"]) == 5 and len(set(r["cells"])) == 5


def test_rosette_on_a_random_tissue(random16):
    tissue, model = random16
    mini = Minimizer(model, topology="fixed")
    rp = RosettePath(model, K=K, minimizer=mini)
    t1 = T1Path(model, K=K, minimizer=mini, warm_start="previous", path_ftol=None, refine_saddle=0)
    checked = 0
    for e1 in (0, 5):
        r1 = t1.run(tissue, e1)
        four = t1_fourfold_barrier(r1)
        for e2 in rosette_partners(tissue, e1):
            try:
                r = rp.run(tissue, e1, e2)
            except TopologyError:
                continue
            checked += 1
            assert r.converged, r.reason
            # the same minimiser calls as the T1 path up to its four-fold state
            n1 = K + 1
            np.testing.assert_allclose(r.energies[:n1], r1.energies[:n1], rtol=0, atol=1e-12)
            assert r.stage1_barrier == pytest.approx(four, abs=1e-12)
            assert r.barrier >= r.stage1_barrier
            assert r.u_four == pytest.approx(r1.energies[r1.flip_index], abs=1e-12)
            # the trace: 2K + 1 states, abscissa increasing, ending in the five-fold state
            assert r.energies.size == 2 * K + 1 and np.all(np.diff(r.lengths) > 0)
            assert r.u_five == r.energies[-1]
            assert list(r.stage) == [1] * (K + 1) + [2] * K
            final = r.final
            assert final.vertex_degrees().max() == 5
            assert len(set(r.cells)) == 5
    assert checked >= 4


def test_rosette_refuses_edges_that_do_not_meet(random16):
    tissue, model = random16
    a, b = tissue.edges[0]
    far = next(
        k for k, (p, q) in enumerate(tissue.edges) if not ({int(p), int(q)} & {int(a), int(b)})
    )
    with pytest.raises(TopologyError, match="do not share a vertex"):
        RosettePath(model, K=K).run(tissue, 0, far)
    with pytest.raises(TopologyError):
        RosettePath(model, K=K).run(tissue, 0, 0)
    assert len(rosette_partners(tissue, 0)) == 4

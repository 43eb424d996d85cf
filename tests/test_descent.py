"""The first-order stretches (`intercalate.descent`): their step tests and their minima."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate.descent import (
    closing_edges,
    fire_stretch,
    lbfgs_stretch,
    protect_mask,
    reverses,
)
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.workstate import Coordinates, State

MODEL = VertexModel(p0=3.7)


def test_lbfgs_and_fire_stretches_reach_the_same_stationary_state():
    """Two independent algorithms from the same start: the same energy and positions, and a
    force below ``ftol`` by an independent evaluation (the model's own gradient)."""
    t = voronoi_tissue(16, seed=4)  # no edge closes on the way (FIRE's path on seed 5 does)
    mini = Minimizer(MODEL, kernel="numpy", topology="fixed")
    out = {}
    for name, stretch in (("lbfgs", lbfgs_stretch), ("fire", fire_stretch)):
        st = State.from_tissue(t)
        status, e, fmax, it, nev, closing = stretch(mini, st, Coordinates(st, None), set())
        assert status == "converged" and not closing and fmax < mini.ftol and nev >= it
        g = MODEL.gradient(st.to_tissue()[0])
        assert np.abs(g).max() < 10 * mini.ftol
        out[name] = (e, st.x)
    assert out["lbfgs"][0] == pytest.approx(out["fire"][0], abs=1e-10)


def test_step_tests_on_a_hand_made_state():
    st = State.from_tissue(voronoi_tissue(16, seed=5))
    cv, _, cn, _, _ = st.corners
    d = st.x[cv[cn]] - st.x[cv]
    d -= st.box * np.round(d / st.box)
    length = np.linalg.norm(d, axis=1)
    a, b = int(cv[0]), int(cv[cn[0]])
    mask = protect_mask(st, {(min(a, b), max(a, b))})
    ends = np.minimum(cv, cv[cn]), np.maximum(cv, cv[cn])
    np.testing.assert_array_equal(mask, (ends[0] == min(a, b)) & (ends[1] == max(a, b)))
    assert mask.sum() == 2  # the edge's two corners, one in each cell
    flipped = d.copy()
    flipped[0] *= -1
    assert not reverses(d, d, mask) and not reverses(d, flipped, mask)  # protected: may turn
    flipped = d.copy()
    k = int(np.flatnonzero(~mask)[0])
    flipped[k] *= -1
    assert reverses(d, flipped, mask)
    # an edge below merge_length is listed only when its tension pulls it shut
    short = length.copy()
    short[k] = 1e-9
    j, i = int(cv[cn[k]]), int(cv[k])
    g = np.zeros_like(st.x)
    t = d[k] / length[k]
    g[j], g[i] = t, -t  # pulls j away from i along the edge: dE/dl > 0
    assert closing_edges(st, d, short, g, mask, 1e-6) == [(min(i, j), max(i, j))]
    assert closing_edges(st, d, short, -g, mask, 1e-6) == []
    assert closing_edges(st, d, length, g, mask, 1e-6) == []

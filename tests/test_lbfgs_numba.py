"""The compiled L-BFGS loop against the Python loop ``Minimizer._lbfgs``: same iterates."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from intercalate._lbfgs_numba import numba_lbfgs  # noqa: E402
from intercalate.energy import VertexModel  # noqa: E402
from intercalate.generate import voronoi_tissue  # noqa: E402
from intercalate.minimize import Coordinates, EdgeLength, Minimizer, State  # noqa: E402
from intercalate.pathsteps import set_length  # noqa: E402
from intercalate.transition import T1Path  # noqa: E402

MODEL = VertexModel()


@pytest.fixture(scope="module")
def relaxed():
    res = Minimizer(MODEL).relax(voronoi_tissue(64, seed=1))
    assert res.converged
    return res.tissue


@pytest.fixture(scope="module")
def raw():
    """Unrelaxed Voronoi tissue whose first stretch ends in merge events."""
    return voronoi_tissue(64, seed=0)


def _constrained(tissue, edge, factor):
    """State with ``edge`` shrunk to ``factor`` of its length, as ``T1Path`` sets it up."""
    state = State.from_tissue(tissue)
    a, b = (int(v) for v in tissue.edges[edge])
    length = factor * float(np.linalg.norm(state.edge_vector(a, b)))
    set_length(state, a, b, length)
    return state, EdgeLength(a, b, length)


def _protect(constraint, extra=()):
    """The protect set as ``Minimizer.minimize`` builds it."""
    out = {tuple(sorted(p)) for p in extra}
    if constraint is not None:
        out.add(tuple(sorted((constraint.a, constraint.b))))
    return out


def _compare(mini, state, constraint=None, protect=()):
    """Run both loops on copies of ``state``; assert they agree; return the Python result."""
    prot = _protect(constraint, protect)
    s_py, s_nb = state.copy(), state.copy()
    r_py = mini._lbfgs_python(s_py, Coordinates(s_py, constraint), prot)
    r_nb = numba_lbfgs(mini, s_nb, Coordinates(s_nb, constraint), prot)
    status, e, fmax, it, nev, closing = r_nb
    assert status == r_py[0]
    assert e == pytest.approx(r_py[1], rel=1e-10, abs=0)
    assert fmax == pytest.approx(r_py[2], rel=1e-6, abs=1e-12)
    assert (it, nev) == (r_py[3], r_py[4])
    assert closing == r_py[5]
    assert all(type(v) is int for pair in closing for v in pair)
    assert isinstance(e, float) and isinstance(fmax, float)
    np.testing.assert_allclose(s_nb.x, s_py.x, rtol=0, atol=1e-8)
    if constraint is not None:
        d = s_nb.edge_vector(constraint.a, constraint.b)
        assert np.linalg.norm(d) == pytest.approx(constraint.length, rel=1e-12)
    return r_py


def test_relaxed_tissue_is_converged_at_once(relaxed):
    r = _compare(Minimizer(MODEL), State.from_tissue(relaxed))
    assert r[0] == "converged" and r[3] == 0


@pytest.mark.parametrize("edge", [0, 17])
@pytest.mark.parametrize("factor", [0.6, 0.1])
def test_relaxed_tissue_with_constraint(relaxed, edge, factor):
    state, con = _constrained(relaxed, edge, factor)
    r = _compare(Minimizer(MODEL, topology="fixed"), state, con)
    assert r[0] == "converged" and r[3] > 20


def test_relaxed_tissue_with_constraint_and_protected_pair(relaxed):
    state, con = _constrained(relaxed, 5, 0.3)
    other = tuple(int(v) for v in relaxed.edges[40])
    r = _compare(Minimizer(MODEL), state, con, protect=[other])
    assert r[0] == "converged"


def test_unrelaxed_tissue_gives_the_same_event(raw):
    r = _compare(Minimizer(MODEL), State.from_tissue(raw))
    assert r[0] == "event" and r[5]


def test_several_edges_closing_at_once_come_shortest_first():
    mini = Minimizer(MODEL, merge_length=0.03)
    state = State.from_tissue(voronoi_tissue(64, seed=3))
    r = _compare(mini, state)
    assert r[0] == "event" and len(r[5]) >= 2
    after = state.copy()
    numba_lbfgs(mini, after, Coordinates(after, None), set())
    lengths = [np.linalg.norm(after.edge_vector(a, b)) for a, b in r[5]]
    assert lengths == sorted(lengths)


def test_protected_closing_edge_is_skipped():
    """Protect the shortest of the edges that close together: the others are still reported."""
    mini = Minimizer(MODEL, merge_length=0.03)
    state = State.from_tissue(voronoi_tissue(64, seed=3))
    first = _compare(mini, state)[5]
    r = _compare(mini, state, protect=first[:1])
    assert r[0] == "event" and first[0] not in r[5] and r[5]


def test_short_edge_pushed_open_is_not_closing(relaxed):
    """An edge below ``merge_length`` that its tension opens is not reported (pull test)."""
    state = State.from_tissue(relaxed)
    a, b = (int(v) for v in relaxed.edges[0])
    set_length(state, a, b, 0.005)
    r = _compare(Minimizer(MODEL, merge_length=0.05, max_step=0.002), state)
    assert r[0] == "converged"


def test_protected_edge_pulled_shut(raw):
    """A protected edge that its tension pulls to zero: the same outcome, whatever it is.

    (The compiled kernel uses numpy's error model: an edge of length exactly 0 gives an
    infinite or NaN energy, which the inversion guard refuses, as in the Python loop.)
    """
    mini = Minimizer(MODEL, maxiter=500)
    state = State.from_tissue(raw)
    first = _compare(mini, state)[5]
    try:
        mini._lbfgs_python(state.copy(), Coordinates(state, None), set(first))
    except ZeroDivisionError:
        with pytest.raises(ZeroDivisionError):
            numba_lbfgs(mini, state.copy(), Coordinates(state, None), set(first))
    else:
        _compare(mini, state, protect=first)


def test_unrelaxed_tissue_with_constraint(raw):
    state, con = _constrained(raw, 3, 0.5)
    _compare(Minimizer(MODEL), state, con)


def test_maxiter(relaxed):
    state, con = _constrained(relaxed, 0, 0.4)
    r = _compare(Minimizer(MODEL, maxiter=15), state, con)
    assert r[0] == "maxiter" and r[3] == 15


@pytest.mark.parametrize("memory", [0, 1, 3])
def test_short_memory_wraps_the_history(relaxed, memory):
    state, con = _constrained(relaxed, 17, 0.5)
    _compare(Minimizer(MODEL, memory=memory, maxiter=400), state, con)


def test_small_max_step_and_merge_length(raw):
    _compare(Minimizer(MODEL, max_step=0.01, merge_length=1e-3), State.from_tissue(raw))


def test_inverted_start_stalls_and_leaves_state_alone(relaxed):
    state = State.from_tissue(relaxed)
    c = state.cells[0]
    state.x[c] = state.x[c][::-1].copy()  # turn cell 0 inside out
    x = state.x.copy()
    r_py = Minimizer(MODEL)._lbfgs_python(state.copy(), Coordinates(state, None), set())
    r = numba_lbfgs(Minimizer(MODEL), state, Coordinates(state, None), set())
    assert r == r_py == ("stalled", np.inf, np.inf, 0, 1, [])
    assert np.array_equal(state.x, x)


def test_whole_relaxation_with_events(raw, monkeypatch):
    """``relax`` with merges and splits (several stretches) goes the same way."""
    monkeypatch.setattr(Minimizer, "_lbfgs", Minimizer._lbfgs_python)
    ref = Minimizer(MODEL).relax(raw)
    monkeypatch.setattr(Minimizer, "_lbfgs", numba_lbfgs)
    res = Minimizer(MODEL).relax(raw)
    assert res.converged == ref.converged and res.reason == ref.reason
    assert [(e.kind, e.cells) for e in res.events] == [(e.kind, e.cells) for e in ref.events]
    assert ref.events and (res.iterations, res.evaluations) == (ref.iterations, ref.evaluations)
    assert res.energy == pytest.approx(ref.energy, rel=1e-10, abs=0)
    np.testing.assert_allclose(res.state.x, ref.state.x, rtol=0, atol=1e-8)


def test_t1_barriers_agree(relaxed, monkeypatch):
    monkeypatch.setattr(Minimizer, "_lbfgs", Minimizer._lbfgs_python)
    ref = [T1Path(MODEL, K=10).run(relaxed, e) for e in (0, 7, 30)]
    monkeypatch.setattr(Minimizer, "_lbfgs", numba_lbfgs)
    for e, r0 in zip((0, 7, 30), ref, strict=True):
        r = T1Path(MODEL, K=10).run(relaxed, e)
        assert r.converged and r0.converged
        assert r.barrier == pytest.approx(r0.barrier, rel=0, abs=1e-8)
        assert r.protocol_barrier == pytest.approx(r0.protocol_barrier, rel=0, abs=1e-8)
        assert r.evaluations == r0.evaluations
        np.testing.assert_allclose(r.energies, r0.energies, rtol=1e-10, atol=0)


def test_loop_built_against_an_older_kernel_is_rebuilt(relaxed, monkeypatch):
    """numba's cache misses edits to ``_kernels.py``: the wrapper notices and recompiles."""
    import intercalate._lbfgs_numba as mod

    assert mod._KERNEL_STAMP != 0
    real = mod._lbfgs_loop
    calls = []

    class StaleLoop:
        stale = True

        def __call__(self, *args):
            calls.append("call")
            out = real(*args)
            return (out[0] + 1, *out[1:]) if self.stale else out

        def recompile(self):
            calls.append("recompile")
            self.stale = False

    state, con = _constrained(relaxed, 0, 0.5)
    ref = numba_lbfgs(Minimizer(MODEL), state.copy(), Coordinates(state, con), _protect(con))
    monkeypatch.setattr(mod, "_lbfgs_loop", StaleLoop())
    r = numba_lbfgs(Minimizer(MODEL), state.copy(), Coordinates(state, con), _protect(con))
    assert calls == ["call", "recompile", "call"]
    assert r == ref

"""Accuracy presets: they exist, are ordered, and the fast path gives the reference barriers."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.presets import DEFAULT_PRESET, PRESETS, Accuracy, resolve_accuracy
from intercalate.topology import TopologyError
from intercalate.transition import T1Path

MODEL = VertexModel()


def reference_path(model, K, ftol, **kw):
    """The reference protocol: every step relaxed to ``ftol``, warm start = previous state,
    and (unless asked) the saddle test by vertex ids, as before ``match_by_cells``."""
    mini = Minimizer(model, ftol=ftol, topology="fixed")
    kw.setdefault("match_by_cells", False)
    kw.setdefault("refine_saddle", 0)
    return T1Path(model, K=K, minimizer=mini, warm_start="previous", path_ftol=None, **kw)


def test_presets_exist_and_are_ordered():
    assert set(PRESETS) == {"fast", "default", "precise"}
    assert DEFAULT_PRESET == "default"
    f, d, p = (PRESETS[n] for n in ("fast", "default", "precise"))
    assert f.K <= d.K <= p.K
    assert f.tolerance >= d.tolerance >= p.tolerance
    assert f.refine_saddle <= d.refine_saddle <= p.refine_saddle
    for name, a in PRESETS.items():
        assert a.name == name
        assert a.method in ("lbfgs", "fire")
        assert set(a.to_dict()) == {
            "K",
            "tolerance",
            "method",
            "warm_start",
            "path_ftol",
            "refine_saddle",
            "match_by_cells",
        }


def test_resolve_accuracy_keeps_the_preset_options():
    assert resolve_accuracy(None) == PRESETS["default"]
    assert resolve_accuracy("precise") is PRESETS["precise"]
    a = resolve_accuracy({"preset": "precise", "K": 7})
    assert (a.K, a.name) == (7, "precise+custom")
    b = PRESETS["precise"]
    assert (a.tolerance, a.refine_saddle, a.warm_start, a.path_ftol) == (
        b.tolerance,
        b.refine_saddle,
        b.warm_start,
        b.path_ftol,
    )
    c = resolve_accuracy({"K": 5, "tolerance": 1e-7, "refine_saddle": 3})
    assert (c.K, c.tolerance, c.refine_saddle, c.name) == (5, 1e-7, 3, "custom")
    with pytest.raises(ValueError, match="unknown accuracy key 'steps'"):
        resolve_accuracy({"preset": "fast", "steps": 3})
    with pytest.raises(ValueError, match="unknown accuracy preset"):
        resolve_accuracy("fastest")
    with pytest.raises(ValueError, match="needs K and tolerance"):
        resolve_accuracy({"K": 5})
    for bad in (
        {"method": "bfgs"},
        {"warm_start": "cubic"},
        {"path_ftol": -1.0},
        {"refine_saddle": -1},
        {"refine_saddle": True},
    ):
        with pytest.raises(ValueError):
            Accuracy(5, 1e-8, **bad)


def test_an_explicit_accuracy_runs_the_default_protocol_everywhere():
    """One default: ``{K, tolerance}`` alone means the default preset's options at that K and
    tolerance, whether built directly, resolved (scenes) or read as survey settings."""
    from intercalate.task import SurveySettings

    d = PRESETS[DEFAULT_PRESET].to_dict()
    for a in (
        Accuracy(4, 1e-7),
        resolve_accuracy({"K": 4, "tolerance": 1e-7}),
        SurveySettings.from_dict({"K": 4, "tolerance": 1e-7}).accuracy,
    ):
        assert a.to_dict() == {**d, "K": 4, "tolerance": 1e-7}


def test_t1_path_of_a_preset_has_its_settings():
    for a in PRESETS.values():
        path = a.t1_path(MODEL, passive_t1=True)
        assert isinstance(path, T1Path)
        assert (path.K, path.minimizer.ftol, path.minimizer.method) == (a.K, a.tolerance, a.method)
        assert path.minimizer.topology == "fixed" and path.passive_t1
        assert (path.warm_start, path.path_ftol, path.refine_saddle, path.match_by_cells) == (
            a.warm_start,
            a.path_ftol,
            a.refine_saddle,
            a.match_by_cells,
        )


@pytest.fixture(scope="module")
def small():
    return Minimizer(MODEL).relax(voronoi_tissue(16, seed=4)).tissue


def test_precise_is_at_least_as_accurate_as_default(small):
    """Against a tighter reference (2 x precise K, ftol 1e-11, 30 saddle bisections, C
    recognised by cells)."""
    p = PRESETS["precise"]
    ref = reference_path(MODEL, 2 * p.K, 1e-11, refine_saddle=30, match_by_cells=True)
    err = {n: [] for n in PRESETS}
    edges = [e for e in range(0, small.n_edges, 5)][:6]
    done = 0
    for e in edges:
        try:
            b_ref = ref.run(small, e).barrier
        except TopologyError:  # a refused T1 (triangle, or S cells already neighbours)
            continue
        done += 1
        for n, a in PRESETS.items():
            err[n].append(abs(a.t1_path(MODEL).run(small, e).barrier - b_ref))
    assert done >= 3
    assert max(err["precise"]) <= max(err["default"]) + 1e-10
    assert max(err["precise"]) < 1e-6


@pytest.mark.parametrize("K", [6, 10])
def test_fast_path_gives_the_reference_barriers(relaxed64, K):
    """Linear warm starts and a loose path tolerance with polished maxima (the ``T1Path``
    defaults) give the reference protocol's barriers to 1e-8: edges with the saddle at the
    four-fold point (0, 17), after the flip (10, 49) and with C unstable (2, 42)."""
    post = 0
    for e in (0, 17, 10, 49, 2, 42):
        a = reference_path(MODEL, K, 1e-9).run(relaxed64, e)
        b = T1Path(
            MODEL, K=K, warm_start="linear", path_ftol=1e-5, refine_saddle=0, match_by_cells=False
        ).run(relaxed64, e)
        assert a.converged and b.converged
        assert b.barrier == pytest.approx(a.barrier, abs=1e-8)
        assert b.protocol_barrier == pytest.approx(a.protocol_barrier, abs=1e-8)
        assert b.u_c == pytest.approx(a.u_c, abs=1e-8)
        assert b.u_a == pytest.approx(a.u_a, abs=1e-12)
        assert (b.saddle_step, b.c_stable, b.flip_index) == (
            a.saddle_step,
            a.c_stable,
            a.flip_index,
        )
        assert b.barrier_length == a.barrier_length
        np.testing.assert_allclose(b.energies, a.energies, rtol=0, atol=1e-8)
        assert b.evaluations < a.evaluations
        post += a.saddle_step is not None and a.saddle_step > a.flip_index
    assert post >= 1


def test_fast_path_with_another_edge_closing():
    """Seed 3, edge 6: the edge between cells 14 and 26 closes on the way (a flagged path)."""
    t = Minimizer(MODEL).relax(voronoi_tissue(64, seed=3)).tissue
    a = reference_path(MODEL, 10, 1e-9).run(t, 6)
    b = T1Path(MODEL, K=10, warm_start="linear", path_ftol=1e-5, refine_saddle=0).run(t, 6)
    assert a.flagged and b.flagged
    assert b.barrier == pytest.approx(a.barrier, abs=1e-8)
    assert b.protocol_barrier == pytest.approx(a.protocol_barrier, abs=1e-8)
    assert b.u_c == pytest.approx(a.u_c, abs=1e-8)
    assert b.saddle_step == a.saddle_step
    np.testing.assert_allclose(b.energies, a.energies, rtol=0, atol=1e-8)


def test_saddle_bisection_only_lowers_a_post_flip_barrier(relaxed64):
    """Bisection puts a state closer to the switching length before the first post-flip
    state that falls into C: on edge 10 (energy rising through the switch) the barrier falls;
    without a post-flip saddle nothing changes."""
    for e in (10, 0, 2):
        a = reference_path(MODEL, 10, 1e-9).run(relaxed64, e)
        b = reference_path(MODEL, 10, 1e-9, refine_saddle=6).run(relaxed64, e)
        if a.saddle_step is not None and a.saddle_step > a.flip_index:
            assert b.barrier <= a.barrier + 1e-12
            assert len(b.energies) == len(a.energies) + 6
            assert b.lengths[b.saddle_step] < a.lengths[a.saddle_step]
            assert np.all(np.diff(b.lengths) > 0)
        else:
            assert b.barrier == a.barrier and len(b.energies) == len(a.energies)


def test_same_by_cells_ignores_vertex_ids(relaxed64):
    from intercalate.minimize import State
    from intercalate.pathsteps import same_by_cells as _same_by_cells
    from intercalate.pathsteps import same_positions as _same_positions

    a = State.from_tissue(relaxed64)
    perm = np.random.default_rng(0).permutation(len(a.x))
    inv = np.argsort(perm)
    b = State(a.x[perm] + 0.3, [inv[c] for c in a.cells], a.box)  # renumbered and shifted
    assert not _same_positions(a, b, b.x)
    assert _same_by_cells(a, b) and _same_by_cells(b, a)
    c = b.copy()
    c.x[5] += 1e-3
    assert not _same_by_cells(a, c)


@pytest.mark.parametrize("e", [10, 49])
def test_match_by_cells_finds_the_saddle_at_the_four_fold_point(relaxed64, e):
    """On these flagged paths (another edge closes and reopens) the released post-flip states
    are C with renumbered vertices: the id-based test runs the saddle side on past them and
    overestimates the barrier; matched by cells, the saddle is the four-fold point and the
    barrier does not depend on K."""
    a = reference_path(MODEL, 10, 1e-9).run(relaxed64, e)
    b = reference_path(MODEL, 10, 1e-9, match_by_cells=True).run(relaxed64, e)
    c = reference_path(MODEL, 20, 1e-9, match_by_cells=True).run(relaxed64, e)
    assert a.flagged and a.saddle_step > a.flip_index
    assert b.saddle_step == b.flip_index and c.saddle_step == c.flip_index
    assert b.barrier < a.barrier
    assert b.barrier == pytest.approx(b.energies[b.flip_index] - b.u_a, abs=1e-12)
    assert c.barrier == pytest.approx(b.barrier, abs=1e-8)
    assert b.u_c == pytest.approx(a.u_c, abs=1e-10)

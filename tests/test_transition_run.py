"""One run of a T1 path step by step (``intercalate.transition_run``): the steps in order give
``T1Path.run``'s result, the start it refuses, the floppy zero, the saddle test at a loose
tolerance, the barrier state's index or kink note."""

import numpy as np
import pytest

from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.transition import T1Path
from intercalate.transition_run import T1Run, floppy_zero


def test_the_named_steps_in_order_are_the_path(relaxed16):
    """``T1Path._run`` is these calls: made by hand, they give the same barriers and trace."""
    m = VertexModel()
    path = T1Path(m, K=6)
    ref = path.run(relaxed16, 3)
    run = T1Run(path, relaxed16, 3, path.warm_start == "linear", path.path_ftol)
    run.relax_start()
    assert run.flip_index == len(run.energies) - 1 == path.K  # A, K - 1 steps, the four-fold
    run.flip()
    run.grow()
    assert len(run.energies) == 2 * path.K + 1
    run.release()
    got = run.result(run.saddle_side())
    assert got.barrier == ref.barrier and got.u_c == ref.u_c
    np.testing.assert_array_equal(got.energies, ref.energies)
    np.testing.assert_array_equal(got.lengths, ref.lengths)


def test_floppy_zero_clips_noise_only_in_a_floppy_tissue():
    assert floppy_zero(-1e-12, False, 1e-8) == 0.0  # never negative
    assert floppy_zero(5e-9, True, 1e-8) == 0.0  # noise of a floppy tissue
    assert floppy_zero(5e-9, False, 1e-8) == 5e-9  # a rigid tissue's small barrier stays
    assert floppy_zero(2e-8, True, 1e-8) == 2e-8


@pytest.fixture(scope="module")
def relaxed16():
    m = VertexModel()
    return Minimizer(m, topology="fixed").relax(voronoi_tissue(16, seed=1)).tissue


def test_relax_start_false_refuses_an_unrelaxed_tissue():
    model = VertexModel(kappa=1.0, p0=3.722)
    raw = voronoi_tissue(16, seed=2)
    with pytest.raises(ValueError, match="relax_start=False needs a relaxed tissue"):
        T1Path(model, K=4, relax_start=False).run(raw, 0)
    relaxed = Minimizer(model, topology="fixed").relax(raw).tissue
    kept = T1Path(model, K=4, relax_start=False).run(relaxed, 0)
    again = T1Path(model, K=4, relax_start=True).run(relaxed, 0)
    assert kept.u_a == pytest.approx(model.energy(relaxed), abs=1e-12)
    assert kept.barrier == pytest.approx(again.barrier, abs=1e-8)


def test_floppy_tissue_reports_noise_barriers_as_zero_and_says_floppy():
    # p0 = 4.2 is above every polygon's minimal shape index up to squares: zero energy
    model = VertexModel(kappa=1.0, p0=4.2)
    t = Minimizer(model).relax(voronoi_tissue(16, seed=1)).tissue
    assert model.energy(t) / t.n_cells < 1e-10
    path = T1Path(model, K=4)
    seen = []
    for e in range(0, t.n_edges, 4):
        r = path.run(t, e)
        assert r.floppy and r.summary()["floppy"] is True
        # noise is exactly 0; a real barrier stays above the vanishing tolerance
        assert r.barrier == 0.0 or r.barrier > 10 * path.minimizer.ftol
        seen.append(r.barrier)
    assert 0.0 in seen
    rigid = Minimizer(VertexModel(kappa=1.0, p0=3.6)).relax(voronoi_tissue(16, seed=1)).tissue
    assert not T1Path(VertexModel(kappa=1.0, p0=3.6), K=4).run(rigid, 0).floppy


@pytest.mark.parametrize("edge", [0, 7])
def test_loose_tolerance_barrier_is_within_ten_percent_of_the_tight_one(relaxed16, edge):
    # at ftol 1e-3 the released states miss C by more than the comparison tolerances; the
    # saddle test relaxes them (and C) on by a tight certified Newton before comparing, so
    # the saddle side is found and the barrier is not the maximum of the whole forced path
    m = VertexModel()
    out = {}
    for tol in (1e-3, 1e-10):
        r = T1Path(m, minimizer=Minimizer(m, ftol=tol, topology="fixed")).run(relaxed16, edge)
        assert r.converged
        out[tol] = r
    tight, loose = out[1e-10], out[1e-3]
    assert abs(loose.barrier - tight.barrier) <= 0.1 * tight.barrier
    assert loose.saddle_step == tight.saddle_step
    # the forced path goes higher than the barrier: the loose test would have reported that
    assert loose.protocol_barrier > 1.5 * tight.barrier


def test_barrier_state_index_or_kink_note(relaxed16):
    m = VertexModel()
    r = T1Path(m, minimizer=Minimizer(m, "newton", topology="fixed")).run(relaxed16, 0)
    assert r.barrier_length == 0.0 and r.barrier_index is None
    assert "kink" in r.barrier_note


def test_a_large_tissues_releases_run_in_two_stages(monkeypatch, relaxed16):
    """Above TWO_STAGE_CELLS the release into C and the saddle test's releases run L-BFGS
    and then the preconditioned L-BFGS: the same barriers (the states before the release are
    untouched), the same saddle side, C to the tolerance."""
    from intercalate import presets
    from intercalate.minimize import in_two_stages

    m = VertexModel()
    path = T1Path(m, K=6)
    ref = [path.run(relaxed16, e) for e in (0, 5, 9)]
    assert not in_two_stages(path.minimizer, relaxed16.n_cells)
    monkeypatch.setattr(presets, "TWO_STAGE_CELLS", relaxed16.n_cells - 1)
    assert in_two_stages(path.minimizer, relaxed16.n_cells)
    got = [path.run(relaxed16, e) for e in (0, 5, 9)]
    for a, b in zip(got, ref, strict=True):
        assert a.converged and b.converged
        assert a.barrier == b.barrier and a.saddle_step == b.saddle_step
        assert abs(a.u_c - b.u_c) < 1e-10
        assert a.evaluations != b.evaluations  # the releases did run another way

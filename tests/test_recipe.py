"""The recipe (``intercalate.recipe``) and end-to-end surveys with its barrier task.

Small and fast: 16-cell RSA tissues, ``K = 4`` steps, a few edges. The rows are checked
against the relaxed tissue they came from and against the T1Path conventions. The same
inputs give the same rows, through local processes, a Dask ``LocalCluster``, and a survey
that is SIGKILLed in a subprocess and resumed.
"""

from __future__ import annotations

import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from intercalate.energy import AreaElasticity, PerimeterElasticity, VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.presets import PRESETS
from intercalate.recipe import (
    ModelSpec,
    barrier_task,
    model_for,
    relax,
    select_edges,
    with_accuracy_options,
)
from intercalate.survey import (
    RESULT_FIELDS,
    DaskExecutor,
    ProcessExecutor,
    SurveySettings,
    SurveyStore,
    TissueSpec,
    comparable,
    survey,
)
from intercalate.transition import T1Path


def relaxed_tissue(spec):
    return relax(spec).tissue


SETTINGS = SurveySettings(K=4)
EDGES = [0, 3, 7, 11]


def specs(n=2, cells=16):
    return [TissueSpec(cells, seed=s) for s in range(1, n + 1)]


def quiet(**kw):
    return dict(progress=False, **kw)


@pytest.fixture(scope="module")
def serial_table():
    """The reference: 2 tissues, 4 edges each, serially in this process."""
    return survey(specs(), EDGES, SETTINGS, executor="serial", **quiet())


# -- rows --------------------------------------------------------------------------------------


def test_rows_have_the_documented_fields_and_sane_values(serial_table):
    t = serial_table
    assert t.n_rows == 2 * len(EDGES)
    assert set(t["status"]) == {"ok"}
    assert set(t["task"]) == {barrier_task.task_name}
    for name, _kind in RESULT_FIELDS:
        assert name in t, name
    for name in ("protocol_barrier", "c_stable", "flagged", "n_collapsed", "passive_t1"):
        assert name in t, name
    du, pb = t["barrier"], t["protocol_barrier"]
    assert np.all(np.isfinite(du)) and np.all(du >= 0)
    assert np.all(pb >= du - 1e-12)  # the saddle barrier never exceeds the forced protocol's
    assert np.all(t["converged"]) and np.all(t["iterations"] > 0)
    q = (6 - t["Z_S1"]) + (6 - t["Z_S2"])
    np.testing.assert_array_equal(t["Q_S"], q)
    for spec in specs():
        tissue = relaxed_tissue(spec)
        rows = t["tissue_key"] == spec.key
        e = t["edge_id"][rows]
        np.testing.assert_array_equal(e, EDGES)
        np.testing.assert_allclose(t["L"][rows], tissue.edge_lengths()[e], rtol=1e-12)
        z = tissue.neighbour_counts()
        for i in np.flatnonzero(rows):
            k = int(t["edge_id"][i])
            assert {t["E1"][i], t["E2"][i]} == set(tissue.edge_cells[k].tolist())
            assert {t["S1"][i], t["S2"][i]} == set(tissue.edge_end_cells()[k].tolist())
            for role in ("E1", "E2", "S1", "S2"):
                assert t[f"Z_{role}"][i] == z[t[role][i]], role


def test_the_trace_in_extra_is_the_path(serial_table):
    t = serial_table
    for i in range(t.n_rows):
        ex = json.loads(t["extra"][i])
        s, e = np.asarray(ex["signed_length"]), np.asarray(ex["energy"])
        assert s.shape == e.shape == (2 * int(SETTINGS.K) + 1,)
        assert s[0] == pytest.approx(-t["L"][i], rel=1e-12)  # negative before the flip
        assert s[ex["flip_index"]] == 0.0 and s[-1] == pytest.approx(t["L"][i], rel=1e-12)
        assert np.all(np.diff(s) > 0)
        assert e[0] == pytest.approx(t["U_A"][i], rel=1e-12)
        assert e.max() - e[0] == pytest.approx(t["protocol_barrier"][i], abs=1e-12)
        upto = ex["saddle_step"] if t["c_stable"][i] else ex["flip_index"]
        assert e[: upto + 1].max() - e[0] == pytest.approx(t["barrier"][i], abs=1e-12)
        assert bool(t["flagged"][i]) == (len(ex["collapsed"]) > 0)


def test_the_same_inputs_give_the_same_rows(serial_table):
    again = survey(specs(), EDGES, SETTINGS, executor="serial", chunk_size=3, **quiet())
    assert comparable(again.records()) == comparable(serial_table.records())
    other = survey(specs(), EDGES, SurveySettings(K=5), executor="serial", **quiet())
    assert comparable(other.records()) != comparable(serial_table.records())  # K matters


def test_a_refused_flip_is_a_failed_row_with_its_reason():
    """In a periodic 2 x 2 honeycomb every pair of cells already shares two edges."""
    spec = TissueSpec(4, seed=0, method="honeycomb")
    t = survey([spec], [0, 2, 99], SETTINGS, executor="serial", **quiet())
    status = dict(zip(t["edge_id"], t["status"], strict=True))
    reason = dict(zip(t["edge_id"], t["reason"], strict=True))
    assert status == {0: "failed", 2: "failed", 99: "failed"}
    for e in (0, 2):
        assert re.match(r"refused: T1 refused: cells \d+ and \d+ already share an edge", reason[e])
    assert "not in the tissue" in reason[99]
    assert np.all(np.isnan(t["barrier"]))
    L = relaxed_tissue(spec).edge_lengths()
    np.testing.assert_allclose(t["L"][:2], L[[0, 2]])  # the failed row keeps the edge length


# -- executors -----------------------------------------------------------------------------------


def test_processes_and_dask_equal_serial(serial_table, tmp_path):
    import distributed

    with ProcessExecutor(2) as ex:
        procs = survey(specs(), EDGES, SETTINGS, store=tmp_path / "p.sqlite", executor=ex,
                       chunk_size=2, **quiet())  # fmt: skip
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        with DaskExecutor(cluster) as ex:
            dask = survey(specs(), EDGES, SETTINGS, store=tmp_path / "d.sqlite", executor=ex,
                          chunk_size=2, **quiet())  # fmt: skip
    ref = comparable(serial_table.records())
    assert procs.n_rows == dask.n_rows == len(ref)
    assert comparable(procs.records()) == ref
    assert comparable(dask.records()) == ref


# -- a kill in the middle ------------------------------------------------------------------------


def _cli(store):
    code = "import sys; from intercalate.cli.survey import main; sys.exit(main(sys.argv[1:]))"
    return [
        sys.executable, "-c", code,
        "--cells", "16", "--seeds", "1-3", "--edges", "0-9",
        "--setting", "K=4", "--store", str(store),
        "--jobs", "2", "--chunk-size", "1",
    ]  # fmt: skip


def _count(store):
    try:
        with sqlite3.connect(store, timeout=5) as con:
            return con.execute("SELECT COUNT(*) FROM transitions").fetchone()[0]
    except sqlite3.OperationalError:
        return 0  # the schema is not there yet


def test_a_killed_survey_resumes_to_the_uninterrupted_rows(tmp_path):
    store = tmp_path / "killed.sqlite"
    total = 3 * 10
    proc = subprocess.Popen(
        [*_cli(store), "--quiet"],
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        t0 = time.monotonic()
        while not (store.exists() and _count(store) >= 3):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() - t0 < 60, "no rows stored in time"
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)  # the parent, which alone writes the store
        proc.wait(10)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # its workers, by process group
        except ProcessLookupError:
            pass
        proc.wait(10)
    with SurveyStore(store) as st:
        assert st.integrity_check() == "ok"
        stored = st.count()
    assert 3 <= stored < total, "the kill did not land mid-run"

    res = subprocess.run(_cli(store), capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    m = re.search(r"computed (\d+), reused (\d+) from the store", res.stderr)
    assert m, res.stderr
    assert (int(m[1]), int(m[2])) == (total - stored, stored)  # only the missing rows ran

    ref = SurveyStore()  # in memory
    survey(specs(3), list(range(10)), SETTINGS, store=ref, executor="serial", **quiet())
    with SurveyStore(store) as st:
        got = st.rows()
    assert len(got) == total
    assert comparable(got) == comparable(ref.rows())  # both ordered by key


# -- the recipe: one default, the same numbers as the explicit old code paths -----------------


RECIPE_EDGES = (0, 5, 9)


def _old_survey_path(model, K, ftol, refine, match=True, passive=False):
    """The path the survey task used to build, spelled out option by option."""
    mini = Minimizer(model, "lbfgs", ftol=ftol, maxiter=20_000, topology="fixed")
    return T1Path(
        model,
        K=K,
        minimizer=mini,
        passive_t1=passive,
        warm_start="linear",
        path_ftol=1e-5,
        refine_saddle=refine,
        match_by_cells=match,
    )


@pytest.mark.parametrize("preset", ["fast", "default"])
def test_barrier_task_matches_the_explicit_old_code_path_to_1e12(preset):
    acc = PRESETS[preset]
    spec = TissueSpec(16, seed=2, params={"p0": 3.7})
    model = VertexModel(kappa=1.0, p0=3.7)
    tissue = Minimizer(model, ftol=acc.tolerance, topology="passive")
    tissue = tissue.relax(voronoi_tissue(16, seed=2)).tissue
    old = _old_survey_path(model, acc.K, acc.tolerance, acc.refine_saddle)
    rows = list(barrier_task(spec, RECIPE_EDGES, SurveySettings(acc)))
    for e, row in zip(RECIPE_EDGES, rows, strict=True):
        r = old.run(tissue, e)
        assert row["status"] == "ok"
        assert abs(row["barrier"] - r.barrier) <= 1e-12
        assert abs(row["protocol_barrier"] - r.protocol_barrier) <= 1e-12
        assert row["evaluations"] == r.evaluations


def test_scene_terms_give_the_same_barriers_as_the_default_model():
    """A scene's explicit area + perimeter terms and the survey's default model: one model."""
    spec = TissueSpec(16, seed=3, params={"area_k": 1.0, "a0": 1.0, "kappa": 1.0, "p0": 3.722})
    plain = TissueSpec(16, seed=3)
    terms = VertexModel(terms=[AreaElasticity(1.0, 1.0), PerimeterElasticity(1.0, 3.722)])
    t = relax(plain).tissue
    settings = SurveySettings(passive_t1=True, threshold=1e-6)
    a = settings.path(model_for(spec)).run(t, 4)
    b = settings.path(terms).run(t, 4)
    c = settings.path(model_for(plain)).run(t, 4)
    assert a.barrier == b.barrier == c.barrier


def test_t1path_without_options_is_the_default_preset():
    model = VertexModel()
    plain, preset = T1Path(model), T1Path.from_accuracy(model)
    assert plain.settings() == preset.settings() == PRESETS["default"].t1_path(model).settings()
    d = PRESETS["default"]
    assert (plain.K, plain.warm_start, plain.path_ftol, plain.refine_saddle) == (
        d.K,
        d.warm_start,
        d.path_ftol,
        d.refine_saddle,
    )
    assert plain.match_by_cells and plain.minimizer.ftol == d.tolerance
    # the reference protocol is still there, spelled out
    ref = T1Path(model, K=20, warm_start="previous", path_ftol=None, refine_saddle=0)
    assert (ref.K, ref.warm_start, ref.path_ftol, ref.refine_saddle) == (20, "previous", None, 0)


def test_survey_without_settings_runs_the_default_preset():
    spec = TissueSpec(16, seed=2)
    t = survey([spec], [5], executor="serial", **quiet())
    r = PRESETS["default"].t1_path(model_for(spec)).run(relax(spec).tissue, 5)
    assert int(t["evaluations"][0]) == r.evaluations
    assert float(t["barrier"][0]) == r.barrier
    assert SurveySettings() == SurveySettings("default") == SurveySettings.from_dict({})


def test_every_accuracy_option_reaches_the_survey_path():
    s = SurveySettings(refine_saddle=3, match_by_cells=False, warm_start="previous", K=7)
    p = s.path(VertexModel())
    assert (p.refine_saddle, p.match_by_cells, p.warm_start, p.K) == (3, False, "previous", 7)
    s2 = SurveySettings.from_dict(json.loads(json.dumps(s.to_dict())))
    assert s2 == s and s2.accuracy.match_by_cells is False


def test_surveys_relax_at_the_accuracy_tolerance():
    spec = TissueSpec(16, seed=4)
    fast = relax(spec, "fast")
    direct = Minimizer(VertexModel(), ftol=1e-7).relax(voronoi_tissue(16, seed=4))
    assert fast.energy == direct.energy and fast.iterations == direct.iterations
    assert relax(spec).energy <= fast.energy + 1e-12


def test_a_relaxation_lbfgs_does_not_finish_falls_back_in_turn(monkeypatch):
    """Where the accuracy's minimiser does not converge, ``relax`` runs FALLBACK_METHODS in
    turn from the same start: here L-BFGS is made to fail, so the preconditioned L-BFGS
    relaxes the tissue, to the state that minimiser reaches on its own."""
    import dataclasses

    from intercalate.minimize import Minimizer as M
    from intercalate.presets import FALLBACK_METHODS

    assert FALLBACK_METHODS[0] == "plbfgs"
    spec = TissueSpec(16, seed=5)
    plain = relax(spec, {"preset": "fast", "tolerance": 3e-8})
    assert plain.method == "lbfgs" and plain.info()["method"] == "lbfgs"
    own = M.relax
    calls = []

    def failing_lbfgs(self, tissue, *a, **kw):
        calls.append(self.method)
        res = own(self, tissue, *a, **kw)
        if self.method == "lbfgs":
            return dataclasses.replace(res, converged=False, reason="made to fail")
        return res

    monkeypatch.setattr(M, "relax", failing_lbfgs)
    r = relax(spec, {"preset": "fast", "tolerance": 2e-8})  # not in relax's cache
    assert calls == ["lbfgs", "plbfgs"] and r.method == "plbfgs" and r.converged
    direct = Minimizer(VertexModel(), "plbfgs", ftol=2e-8).relax(voronoi_tissue(16, seed=5))
    assert r.energy == pytest.approx(direct.energy, abs=1e-12)
    # (another minimiser may end in another local minimum: on this tissue L-BFGS makes a
    # passive T1 on its way down and plbfgs does not, so their energies differ)


@pytest.mark.parametrize(
    "bad, word",
    [
        (lambda: SurveySettings(K=2.5), "K must be a positive integer"),
        (lambda: SurveySettings.from_dict({"K": 2.5}), "K must be a positive integer"),
        (lambda: SurveySettings.from_dict({"toleranse": 1e-9}), "did you mean 'tolerance'"),
        (lambda: SurveySettings(refine_sadle=2), "did you mean 'refine_saddle'"),
        (lambda: TissueSpec.from_dict({"n_cells": 4, "sed": 1}), "did you mean 'seed'"),
        (lambda: ModelSpec.from_params({"kapa": 1.0}), "did you mean 'kappa'"),
        (lambda: with_accuracy_options(PRESETS["fast"], {"k": 3}), "did you mean 'K'"),
        (lambda: ModelSpec(area_k=None, a0_spread=0.1), "a0_spread needs the area term"),
    ],
)
def test_bad_settings_are_errors_that_name_the_key(bad, word):
    with pytest.raises(ValueError, match=re.escape(word)):
        bad()


def test_survey_refuses_an_unknown_model_parameter_before_any_work():
    with pytest.raises(ValueError, match="did you mean 'p0'"):
        survey([TissueSpec(16, params={"p00": 3.8})], [0], executor="serial", **quiet())


def test_select_edges_is_the_one_edge_picker():
    t = relax(TissueSpec(16, seed=2)).tissue
    L = t.edge_lengths()
    assert select_edges(t, "shortest") == [int(np.argmin(L))]
    assert select_edges(t, "longest", single=True) == [int(np.argmax(L))]
    assert select_edges(t, "3") == [3] and select_edges(t, 3) == [3]
    i, j = (int(c) for c in t.edge_cells[3])
    assert select_edges(t, f"{i},{j}", single=True) == [3]
    assert select_edges(t, [[i, j], 5]) == [3, 5]
    with pytest.raises(ValueError, match="not in the tissue"):
        select_edges(t, 10_000)
    with pytest.raises(ValueError, match="unknown edge"):
        select_edges(t, "middle")


def test_a_large_tissue_relaxes_in_two_stages(monkeypatch):
    """Above TWO_STAGE_CELLS, L-BFGS to TWO_STAGE_FORCE and then the preconditioned L-BFGS:
    the result is a relaxed tissue (every force below the tolerance by an independent
    evaluation) that says how it was relaxed; at and below the threshold, L-BFGS alone."""
    import dataclasses

    from intercalate import presets as presets_mod
    from intercalate import recipe as rc
    from intercalate.presets import TWO_STAGE_CELLS, TWO_STAGE_FORCE
    from intercalate.workstate import State

    assert TWO_STAGE_CELLS >= 1024  # every size of the stored studies relaxes by L-BFGS alone
    spec = TissueSpec(64, seed=11)
    alone = relax(spec)
    assert alone.method == "lbfgs"
    monkeypatch.setattr(presets_mod, "TWO_STAGE_CELLS", 63)
    rc._relax.cache_clear()
    try:
        two = relax(spec)
    finally:
        rc._relax.cache_clear()
    assert two.method == "lbfgs+plbfgs" and two.info()["method"] == "lbfgs+plbfgs"
    model = model_for(spec)
    tol = PRESETS["default"].tolerance
    st = State.from_tissue(two.tissue)
    assert np.abs(Minimizer(model).evaluate(st.x, st)[1]).max() < tol
    # the first stage alone stops at TWO_STAGE_FORCE, far above the tolerance: the second
    # stage did the rest (and counted its iterations on top)
    stage = dataclasses.replace(PRESETS["default"], tolerance=TWO_STAGE_FORCE)
    first = stage.minimizer(model, topology=spec.relax).relax(voronoi_tissue(64, seed=11))
    assert two.iterations > first.iterations and first.energy > two.energy
    assert two.passive_t1 >= first.passive_t1

"""The survey runner, exercised with a seeded stand-in for the barrier task.

The stand-in computes seeded numbers per edge, so equal inputs give equal rows; its failure
modes are switched on through the spec's ``extra``. The kill test runs a survey in a
subprocess, SIGKILLs it mid-run, resumes it, and checks that the rows equal an uninterrupted
run's and that no stored row was computed twice.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from intercalate.survey import (
    DaskExecutor,
    ProcessExecutor,
    SerialExecutor,
    SurveySettings,
    SurveyStore,
    TissueSpec,
    comparable,
    failed_row,
    survey,
)
from intercalate.survey import runner as runner_mod

# -- the stand-in task ---------------------------------------------------------------------

CALLS: list[tuple[str, int]] = []  # (tissue key, edge) of every edge computed in this process


def n_edges(spec):
    return 3 * spec.n_cells  # a trivalent periodic tiling has 3N edges


def _row(spec, e, settings):
    rng = np.random.default_rng([spec.seed, e, spec.n_cells])
    cells = rng.integers(0, spec.n_cells, size=4)
    z = rng.integers(4, 9, size=4)
    return {
        "edge_id": e,
        "E1": cells[0],
        "E2": cells[1],
        "S1": cells[2],
        "S2": cells[3],
        "Z_E1": z[0],
        "Z_E2": z[1],
        "Z_S1": z[2],
        "Z_S2": z[3],
        "Q_S": float(z[2] + z[3]) / 2.0,
        "L": rng.random(),
        "barrier": rng.random() * settings.K / 100.0,
        "L_peak": rng.random() - 0.5,
        "U_A": rng.random(),
        "U_C": rng.random(),
        "converged": True,
        "iterations": int(rng.integers(10, 1000)),
        "trace_len": 12,  # an extra field: kept in the row's JSON extra
    }


def seeded_task(spec, edge_ids, settings):
    x = spec.extra
    if x.get("broken"):
        raise RuntimeError("cannot build this tissue")
    for e in range(n_edges(spec)) if edge_ids is None else edge_ids:
        CALLS.append((spec.key, e))
        if e in x.get("raise_on", ()):
            raise ValueError(f"edge {e} misbehaves")
        if e in x.get("skip", ()):
            continue
        if e in x.get("fail_on", ()):
            yield failed_row(e, "no convergence", iterations=100000)
            continue
        row = _row(spec, e, settings)
        if e in x.get("flag_on", ()):
            row.update(status="flagged", reason="passive T1 on a neighbour")
        if e in x.get("garbage_on", ()):
            row["barrier"] = "not a number"
        yield row


def _enumerate(spec, settings):
    if spec.extra.get("broken"):
        raise RuntimeError("cannot build this tissue")
    return range(n_edges(spec))


seeded_task.enumerate_edges = _enumerate


def whole_tissue_task(spec, edge_ids, settings):
    """The same task without enumerate_edges: 'all edges' runs per tissue."""
    return list(seeded_task(spec, edge_ids, settings))


def interrupting_task(spec, edge_ids, settings):
    for e in edge_ids:
        if e == 10:
            raise KeyboardInterrupt
        yield _row(spec, e, settings)


interrupting_task.enumerate_edges = _enumerate

TASK = f"{__name__}:seeded_task"


def specs(n=2, cells=4, **extra):
    return [TissueSpec(cells, seed=s, params={"p0": 3.8}, extra=extra) for s in range(1, n + 1)]


def quiet(**kw):
    return dict(progress=False, **kw)


# -- basics --------------------------------------------------------------------------------


def test_rows_and_table(tmp_path):
    sp = specs(2, cells=4, fail_on=[2], flag_on=[3])
    t = survey(sp, task_fn=seeded_task, store=tmp_path / "s.sqlite", executor="serial", **quiet())
    assert t.n_rows == 24
    assert list(t["seed"]) == [1] * 12 + [2] * 12  # ordered as the specs, then by edge
    assert list(t["edge_id"][:12]) == list(range(12))
    assert set(t["tissue_key"]) == {s.key for s in sp}
    assert t["task"][0] == TASK
    for col in ("E1", "Z_S2", "Q_S", "L", "barrier", "L_peak", "U_A", "U_C", "iterations"):
        assert col in t
    assert t["param_p0"][0] == 3.8
    assert t["status"][2] == "failed" and t["reason"][2] == "no convergence"
    assert t["status"][3] == "ok" and t["flagged"][3]  # flagged is the row's flag
    assert t["extra"][0] == '{"trace_len": 12}'
    s = t.summary
    assert (s.rows, s.ok, s.failed, s.flagged, s.computed, s.reused) == (24, 22, 2, 2, 24, 0)
    assert s.tissues == 2


def test_processes_equal_serial(tmp_path):
    sp = specs(2, cells=5, fail_on=[1])
    a = survey(sp, task_fn=seeded_task, store=tmp_path / "a.sqlite", executor="serial", **quiet())
    with ProcessExecutor(2) as ex:
        b = survey(sp, task_fn=seeded_task, store=tmp_path / "b.sqlite", executor=ex, **quiet())
    assert comparable(a.records()) == comparable(b.records())
    assert b.summary.computed == 30


def test_dask_local_cluster_equals_serial(tmp_path):
    distributed = pytest.importorskip("distributed")
    sp = specs(2, cells=4, raise_on=[5])
    local = survey(sp, task_fn=seeded_task, executor="serial", chunk_size=3, **quiet())
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        with DaskExecutor(cluster) as ex:
            dask = survey(
                sp,
                task_fn=seeded_task,
                store=tmp_path / "d.sqlite",
                executor=ex,
                chunk_size=3,
                **quiet(),
            )
    assert dask.n_rows == local.n_rows == 24
    assert comparable(dask.records()) == comparable(local.records())


def test_the_same_inputs_give_the_same_rows():
    a = survey(specs(1), task_fn=seeded_task, executor="serial", chunk_size=2, **quiet())
    b = survey(specs(1), task_fn=seeded_task, executor="serial", chunk_size=5, **quiet())
    assert comparable(a.records()) == comparable(b.records())


def test_resume_computes_only_what_is_missing(tmp_path):
    path = tmp_path / "s.sqlite"
    sp = specs(2, cells=4)
    CALLS.clear()
    first = survey(sp, [0, 1, 2], task_fn=seeded_task, store=path, executor="serial", **quiet())
    assert first.n_rows == 6 and len(CALLS) == 6
    CALLS.clear()
    full = survey(sp, task_fn=seeded_task, store=path, executor="serial", **quiet())
    assert full.n_rows == 24
    assert len(CALLS) == 18 and not {e for _, e in CALLS} & {0, 1, 2}
    assert (full.summary.computed, full.summary.reused) == (18, 6)
    CALLS.clear()
    again = survey(sp, task_fn=seeded_task, store=path, executor="serial", **quiet())
    assert CALLS == [] and again.summary.computed == 0
    assert comparable(again.records()) == comparable(full.records())
    ref = survey(sp, task_fn=seeded_task, executor="serial", **quiet())
    assert comparable(ref.records()) == comparable(full.records())


def test_settings_and_tasks_never_mix(tmp_path):
    path = tmp_path / "s.sqlite"
    sp = specs(1)
    a = survey(sp, [0, 1], task_fn=seeded_task, store=path, executor="serial", **quiet())
    b = survey(
        sp, [0, 1], {"K": 50.0}, task_fn=seeded_task, store=path, executor="serial", **quiet()
    )
    assert b.summary.computed == 2  # other settings: computed afresh
    assert np.allclose(b["barrier"], a["barrier"] * 50.0 / SurveySettings().K)
    c = survey(sp, [0, 1], task_fn=whole_tissue_task, store=path, executor="serial", **quiet())
    assert c.summary.computed == 2  # another task: computed afresh
    assert SurveyStore(path).count() == 6


def test_edge_selections():
    sp = specs(2, cells=4)
    t = survey(
        sp, {sp[0]: [1, 2], sp[1].key: None}, task_fn=seeded_task, executor="serial", **quiet()
    )
    assert list(t["edge_id"]) == [1, 2] + list(range(12))
    t = survey(sp, lambda s: [s.seed], task_fn=seeded_task, executor="serial", **quiet())
    assert list(t["edge_id"]) == [1, 2]
    with pytest.raises(ValueError):
        survey(sp, [-3], task_fn=seeded_task, executor="serial", **quiet())


# -- failures become rows ------------------------------------------------------------------------


def test_an_exception_fails_only_its_edge():
    sp = specs(1, cells=4, raise_on=[5], skip=[9], garbage_on=[2])
    CALLS.clear()
    t = survey(sp, task_fn=seeded_task, executor="serial", chunk_size=4, **quiet())
    status = dict(zip(t["edge_id"], t["status"], strict=True))
    reason = dict(zip(t["edge_id"], t["reason"], strict=True))
    assert t.n_rows == 12
    assert status[5] == "failed" and reason[5] == "ValueError: edge 5 misbehaves"
    assert status[9] == "failed" and "no row" in reason[9]
    assert status[2] == "failed" and reason[2].startswith("unstorable row: ValueError")
    assert {e for e, s in status.items() if s == "ok"} == set(range(12)) - {2, 5, 9}
    # the chunk [4, 5, 6, 7] raised at 5: 6 and 7 were computed one by one, 4 kept
    assert CALLS.count((sp[0].key, 4)) == 1 and CALLS.count((sp[0].key, 6)) == 1


def test_eager_task_that_raises():
    sp = specs(1, cells=3, raise_on=[4])
    t = survey(sp, task_fn=whole_tissue_task, executor="serial", **quiet())
    # whole-tissue mode: the task raised before returning anything
    assert list(t["edge_id"]) == [-1] and t["status"][0] == "failed"
    t2 = survey(sp, list(range(9)), task_fn=whole_tissue_task, executor="serial", **quiet())
    assert dict(zip(t2["edge_id"], t2["status"], strict=True))[4] == "failed"
    assert (t2["status"] == "ok").sum() == 8


def test_a_tissue_that_cannot_be_built(tmp_path):
    path = tmp_path / "s.sqlite"
    sp = specs(1, broken=True) + specs(1, cells=3)[:1]
    t = survey(sp, task_fn=seeded_task, store=path, executor="serial", **quiet())
    assert t.n_rows == 1 + 9
    assert (
        t["edge_id"][0] == -1
        and t["reason"][0] == "tissue failed: RuntimeError: cannot build this tissue"
    )
    again = survey(sp, task_fn=seeded_task, store=path, executor="serial", **quiet())
    assert again.summary.computed == 0  # a failure is a result: not retried...
    retry = survey(
        sp, task_fn=seeded_task, store=path, executor="serial", retry_failed=True, **quiet()
    )
    assert retry.summary.computed == 1 and retry.n_rows == 10  # ...unless asked


def test_whole_tissue_mode_resumes_per_tissue(tmp_path):
    path = tmp_path / "s.sqlite"
    sp = specs(2, cells=3, fail_on=[4])
    CALLS.clear()
    t = survey(sp, task_fn=whole_tissue_task, store=path, executor="serial", **quiet())
    assert t.n_rows == 18 and len(CALLS) == 18
    CALLS.clear()
    t2 = survey(sp, task_fn=whole_tissue_task, store=path, executor="serial", **quiet())
    assert CALLS == [] and t2.n_rows == 18
    t3 = survey(
        sp, task_fn=whole_tissue_task, store=path, executor="serial", retry_failed=True, **quiet()
    )
    assert sorted(CALLS) == sorted((s.key, 4) for s in sp)  # only the failed rows, by edge
    assert comparable(t3.records()) == comparable(t.records())


def test_default_task_missing_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(
        runner_mod, "DEFAULT_TASK", "intercalate.survey._no_such_module:barrier_task"
    )
    with pytest.raises(RuntimeError, match="pass task_fn"):
        survey(specs(1), executor="serial", **quiet())


def test_unpicklable_task_is_refused_before_any_work(tmp_path):
    with pytest.raises(TypeError, match="module-level"):
        survey(
            specs(1), task_fn=lambda s, e, c: [], store=tmp_path / "s.sqlite", executor=2, **quiet()
        )


def test_interrupt_keeps_what_was_stored(tmp_path):
    path = tmp_path / "s.sqlite"
    with pytest.raises(KeyboardInterrupt):
        survey(
            specs(1),
            task_fn=interrupting_task,
            store=path,
            executor="serial",
            chunk_size=2,
            **quiet(),
        )
    with SurveyStore(path) as st:
        assert st.count() == 10  # edges 0..9, in five chunks
    t = survey(specs(1), task_fn=seeded_task, store=path, executor="serial", **quiet())
    assert t.summary.reused == 0  # another task name: nothing shared; but the file is sound


# -- a kill in the middle ----------------------------------------------------------------------

KILL_TASK = textwrap.dedent(
    '''
    """Stand-in task for the kill test: seeded rows, slow enough to be killed mid-run."""
    import os, time
    import numpy as np

    def task(spec, edge_ids, settings):
        for e in edge_ids:
            time.sleep(float(os.environ.get("SURVEY_TEST_SLEEP", "0")))
            rng = np.random.default_rng([spec.seed, e])
            row = {"edge_id": e, "barrier": rng.random(), "L": rng.random(),
                   "E1": int(rng.integers(0, 100)), "converged": True}
            log = os.environ.get("SURVEY_TEST_LOG")
            if log:
                with open(log, "a") as fh:
                    fh.write(f"{spec.key} {e}\\n")
            yield row

    def edges(spec, settings):
        return range(3 * spec.n_cells)

    task.enumerate_edges = edges
    '''
)


@pytest.fixture(scope="module")
def kill_task_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("killtask")
    (d / "survey_killtask.py").write_text(KILL_TASK)
    return d


def _cli(store, *extra):
    code = "import sys; from intercalate.cli.survey import main; sys.exit(main(sys.argv[1:]))"
    return [
        sys.executable,
        "-c",
        code,
        "--cells", "8",
        "--seeds", "1-3",
        "--param", "p0=3.8",
        "--task", "survey_killtask:task",
        "--store", str(store),
        "--jobs", "2",
        "--chunk-size", "2",
        *extra,
    ]  # fmt: skip


def _env(task_dir, log, sleep):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(task_dir), env.get("PYTHONPATH", "")])
    env["SURVEY_TEST_LOG"] = str(log)
    env["SURVEY_TEST_SLEEP"] = str(sleep)
    return env


def _wait_for_rows(store, n, proc, timeout=60):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if store.exists():
            try:
                with sqlite3.connect(store, timeout=5) as con:
                    if con.execute("SELECT COUNT(*) FROM transitions").fetchone()[0] >= n:
                        return
            except sqlite3.OperationalError:
                pass  # schema not created yet
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    raise AssertionError("the survey stored no rows in time")


def _reap(proc):
    """Kill what is left of the subprocess's session (its workers), by process group id."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(10)


def test_store_survives_a_kill_and_resumes(tmp_path, kill_task_dir, monkeypatch):
    store, log = tmp_path / "survey.sqlite", tmp_path / "calls.log"
    total = 3 * 24
    proc = subprocess.Popen(
        _cli(store, "--quiet"),
        env=_env(kill_task_dir, log, 0.03),
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        _wait_for_rows(store, 8, proc)
        os.kill(proc.pid, signal.SIGKILL)  # the parent, which alone writes the store
        proc.wait(10)
    finally:
        _reap(proc)
    with SurveyStore(store) as st:
        assert st.integrity_check() == "ok"
        stored = {(r["tissue_key"], r["edge_id"]) for r in st.rows()}
    assert 8 <= len(stored) < total, "the kill did not land mid-run"
    computed_before = log.read_text().splitlines()
    assert {tuple(x.split()) for x in computed_before} >= {(k, str(e)) for k, e in stored}

    res = subprocess.run(
        _cli(store), env=_env(kill_task_dir, log, 0.0), capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stderr
    assert "resuming" in res.stderr and "survey done" in res.stderr
    resumed = [tuple(x.split()) for x in log.read_text().splitlines()[len(computed_before) :]]
    resumed = [(k, int(e)) for k, e in resumed]
    assert not set(resumed) & stored  # nothing that had been stored was computed again
    assert len(resumed) == len(set(resumed)) == total - len(stored)

    # the rows equal those of an uninterrupted run
    monkeypatch.syspath_prepend(str(kill_task_dir))
    monkeypatch.delenv("SURVEY_TEST_LOG", raising=False)
    monkeypatch.delenv("SURVEY_TEST_SLEEP", raising=False)
    import survey_killtask

    sp = [TissueSpec(8, seed=s, params={"p0": 3.8}) for s in (1, 2, 3)]
    ref = SurveyStore()
    survey(sp, task_fn=survey_killtask.task, store=ref, executor="serial", **quiet())
    with SurveyStore(store) as st:
        got = st.rows()
    assert len(got) == total
    assert comparable(got) == comparable(ref.rows())  # both ordered by key


def _start_slow_survey(store, log, task_dir, *extra):
    """The kill task's survey in its own session (process group), 0.05 s an item."""
    return subprocess.Popen(
        _cli(store, *extra),
        env=_env(task_dir, log, 0.05),
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_sigterm_cancels_cleanly(tmp_path, kill_task_dir):
    store, log = tmp_path / "survey.sqlite", tmp_path / "calls.log"
    proc = _start_slow_survey(store, log, kill_task_dir)
    try:
        _wait_for_rows(store, 4, proc)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
        assert time.monotonic() - t0 < 10
        assert proc.returncode == 130, err
        assert "interrupted" in err and "resume" in err
        # the workers went with it: the session's process group empties by itself
        for _ in range(100):
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.05)
        else:
            pytest.fail("worker processes outlived the interrupted survey")
    finally:
        _reap(proc)
    with SurveyStore(store) as st:
        assert st.integrity_check() == "ok"
        assert 4 <= st.count() < 72


@pytest.mark.parametrize("executor", ["processes", "dask"])
def test_sigterm_to_the_process_group_stores_no_failed_row(tmp_path, kill_task_dir, executor):
    """``timeout``, batch schedulers and ``kill -- -PGID`` signal every process: the workers
    die first, and none of their items may be stored as failed (a crashed worker), with local
    processes or a local Dask cluster (whose nanny restarts the killed workers)."""
    store, log = tmp_path / "survey.sqlite", tmp_path / "calls.log"
    proc = _start_slow_survey(store, log, kill_task_dir, "--executor", executor)
    try:
        _wait_for_rows(store, 4, proc, timeout=120)
        os.killpg(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
        assert proc.returncode == 130, err
        assert "Traceback" not in err
    finally:
        _reap(proc)
    with SurveyStore(store) as st:
        assert st.integrity_check() == "ok"
        rows = st.rows()
    assert 4 <= len(rows) < 72
    assert [r for r in rows if r["status"] != "ok"] == []


BUSY_TASK = textwrap.dedent(
    '''
    """Stand-in task whose time is spent in compiled code, where a signal surfaces as a
    SystemError ("returned a result with an exception set") instead of KeyboardInterrupt."""
    import numpy as np
    from numba import njit

    @njit(cache=True)
    def _spin(n):
        s = 0.0
        for i in range(n):
            s += np.sqrt(i + 1.0)
        out = np.zeros(2)
        out[0] = s
        return s, out

    def task(spec, edge_ids, settings):
        for e in edge_ids:
            for _ in range(20):
                _spin(3_000_000)
            rng = np.random.default_rng([spec.seed, e])
            yield {"edge_id": e, "barrier": rng.random(), "L": rng.random(), "converged": True}

    def edges(spec, settings):
        return range(3 * spec.n_cells)

    task.enumerate_edges = edges
    '''
)


def test_sigterm_inside_compiled_code_of_a_serial_survey_interrupts_it(tmp_path):
    """In a serial survey the task runs in the process that gets the signal: inside numba it
    arrives as a SystemError, which once became a failed row, and the run went on to exit 0."""
    (tmp_path / "survey_busytask.py").write_text(BUSY_TASK)
    store = tmp_path / "survey.sqlite"
    cmd = _cli(store, "--jobs", "1")
    cmd[cmd.index("survey_killtask:task")] = "survey_busytask:task"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]),
    }
    proc = subprocess.Popen(
        cmd, env=env, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    try:
        _wait_for_rows(store, 2, proc, timeout=120)
        time.sleep(0.2)  # inside the next edge's compiled loop
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130, err
        assert "interrupted" in err and "Traceback" not in err
    finally:
        _reap(proc)
    with SurveyStore(store) as st:
        rows = st.rows()
    assert 2 <= len(rows) < 72
    assert [r["reason"] for r in rows if r["status"] != "ok"] == []


# -- command line ------------------------------------------------------------------------------


def test_survey_reports_progress_and_summary(capsys):
    survey(specs(1, cells=2), task_fn=seeded_task, executor=SerialExecutor(), progress=True)
    err = capsys.readouterr().err
    assert "survey 6/6" in err and "survey done: 6 transitions of 1 tissues (ok 6" in err


def test_settings_from_a_dict():
    cfg = runner_mod._as_settings({"K": 12.0, "extra": {"a": 1, "steps": 5}})
    assert cfg == SurveySettings(K=12, extra={"a": 1, "steps": 5}) and cfg.K == 12
    with pytest.raises(ValueError, match="unknown survey setting key 'steps'"):
        runner_mod._as_settings({"K": 10.0, "steps": 5})
    with pytest.raises(ValueError, match="K must be a positive integer, got 2.5"):
        runner_mod._as_settings({"K": 2.5})


def test_check_inputs_refuses_typos_and_bad_specs_before_storing(tmp_path):
    from intercalate.recipe import barrier_task

    store = tmp_path / "s.sqlite"
    with pytest.raises(ValueError, match="tolerence"):
        survey([TissueSpec(16)], settings={"tolerence": 1e-3}, store=store, task_fn=barrier_task)
    with pytest.raises(ValueError, match="bogus"):
        survey([TissueSpec(16, seed=1, params={"bogus": 1})], store=store, task_fn=barrier_task)
    with pytest.raises(ValueError, match="tissue N15-honeycomb-s0: no periodic honeycomb"):
        survey([TissueSpec(15, method="honeycomb")], store=store, task_fn=barrier_task)
    with pytest.raises(ValueError, match="jams at 0.547"):
        survey([TissueSpec(16, packing_fraction=0.9)], store=store, task_fn=barrier_task)
    assert not store.exists()


def test_summary_counts_flagged_rows_as_the_rows_do():
    def task(spec, edge_ids, settings):
        return [{"edge_id": e, "barrier": 0.1, "flagged": e % 3 == 0} for e in edge_ids]

    table = survey(
        [TissueSpec(4, seed=1)], list(range(7)), task_fn=task, executor="serial", progress=False
    )
    assert table.summary.flagged == int(np.sum(table["flagged"])) == 3
    assert table.summary.ok == 7 and "flagged 3" in str(table.summary)


# -- CPU time beside wall time ---------------------------------------------------------------


def sleeping_task(spec, edge_ids, settings):
    """Waits without using the CPU, then burns a little: wall and CPU time differ."""
    for e in edge_ids:
        time.sleep(0.15)
        t = time.process_time()
        while time.process_time() - t < 0.02:
            pass
        yield _row(spec, e, settings)


def test_rows_store_cpu_seconds_beside_wall_seconds(tmp_path):
    store = tmp_path / "s.sqlite"
    t = survey(specs(1), [0, 1], task_fn=sleeping_task, store=store, executor="serial", **quiet())
    with sqlite3.connect(store) as db:
        rows = db.execute("select seconds, cpu_seconds from transitions").fetchall()
    assert len(rows) == 2
    for wall, cpu in rows:
        assert wall >= 0.15  # the sleep
        assert 0.02 <= cpu < 0.15  # the burn, not the sleep
    assert t.summary.cpu_seconds == pytest.approx(sum(c for _, c in rows))
    assert " CPU); store " in str(t.summary)


def test_a_store_made_before_cpu_seconds_gains_the_column(tmp_path):
    from intercalate.survey.store import ALL_FIELDS

    store = tmp_path / "old.sqlite"
    survey(specs(1), [0], task_fn=seeded_task, store=store, executor="serial", **quiet())
    with sqlite3.connect(store) as db:  # the schema of a store made before the column
        db.execute("alter table transitions drop column cpu_seconds")
        assert "cpu_seconds" not in {r[1] for r in db.execute("pragma table_info(transitions)")}
    with SurveyStore(store) as st:
        (old,) = st.rows()
        assert old["cpu_seconds"] is None and old["barrier"] is not None
    survey(specs(1), [0, 1], task_fn=seeded_task, store=store, executor="serial", **quiet())
    with sqlite3.connect(store) as db:
        cols = [r[1] for r in db.execute("pragma table_info(transitions)")]
        got = dict(db.execute("select edge_id, cpu_seconds from transitions").fetchall())
    assert set(cols) == {name for name, _ in ALL_FIELDS}
    assert got[0] is None and got[1] is not None and got[1] >= 0


def test_the_summary_says_how_local_barriers_were_computed_and_only_then():
    import json

    from intercalate.recipe import TissueSpec
    from intercalate.survey import survey

    spec = [TissueSpec(16, seed=1)]
    loc = survey(spec, [0, 3], {"K": 4, "local_rtol": 0.05}, executor="serial", progress=False)
    n_whole = sum(json.loads(x)["local_whole"] for x in loc["extra"])
    text = str(loc.summary).splitlines()
    assert len(text) == 2 and text[1] == loc.summary.local
    assert text[1].startswith(f"barriers from local patches at rtol 0.05: {2 - n_whole} of 2 ")
    assert text[1].endswith(f", {n_whole} on the whole tissue")
    plain = survey(spec, [0, 3], {"K": 4}, executor="serial", progress=False)
    assert plain.summary.local == "" and len(str(plain.summary).splitlines()) == 1

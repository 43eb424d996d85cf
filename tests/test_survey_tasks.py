"""End-to-end surveys with the real barrier task (``intercalate.survey.tasks``).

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
from intercalate.survey.tasks import barrier_task, relaxed_tissue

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
    code = "import sys; from intercalate.survey.runner import main; sys.exit(main(sys.argv[1:]))"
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

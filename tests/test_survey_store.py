"""The survey store: keys, schema, round trips, resumption bookkeeping, export."""

from __future__ import annotations

import csv
import json
import math
import os
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

from intercalate.survey.store import (
    NONDETERMINISTIC_FIELDS,
    RESULT_FIELDS,
    SurveySettings,
    SurveyStore,
    Table,
    TissueSpec,
    canonical_json,
    comparable,
    stable_key,
)

TASK = "tests:demo"


def spec(seed=1, **kw):
    kw.setdefault("params", {"p0": 3.8, "kappa": 1.0})
    return TissueSpec(16, seed=seed, **kw)


def full_row(edge_id, **kw):
    row = {
        "edge_id": edge_id,
        "E1": 1,
        "E2": 2,
        "S1": 3,
        "S2": 4,
        "Z_E1": 6,
        "Z_E2": 5,
        "Z_S1": 7,
        "Z_S2": 6,
        "Q_S": 0.25,
        "L": 0.62,
        "barrier": 0.0123456789012345,
        "L_peak": -0.1,
        "U_A": 1.5,
        "U_C": 1.6,
        "converged": True,
        "iterations": 321,
        "protocol_barrier": 0.02,
        "protocol_length": 0.6,
        "c_stable": True,
        "flagged": False,
        "n_collapsed": 0,
        "passive_t1": 0,
        "evaluations": 4321,
        "seconds": 0.5,
    }
    row.update(kw)
    return row


# -- keys ------------------------------------------------------------------------------------


def test_keys_are_stable_and_discriminating():
    a = spec()
    assert a.key == spec().key
    assert len(a.key) == 16 and int(a.key, 16) >= 0
    # equal values hash equal, whatever their Python type or dict order
    assert a.key == TissueSpec(16, seed=1, params={"kappa": 1, "p0": np.float64(3.8)}).key
    assert a == TissueSpec(16, seed=np.int64(1), params={"kappa": 1, "p0": 3.8})
    assert hash(a) == hash(spec())
    # every field matters
    others = [
        spec(seed=2),
        TissueSpec(17, seed=1, params=a.params),
        spec(method="poisson"),
        spec(packing_fraction=0.5),
        spec(params={"p0": 3.81, "kappa": 1.0}),
        spec(extra={"relax": "fire"}),
    ]
    assert len({a.key, *(o.key for o in others)}) == len(others) + 1
    assert SurveySettings().key == SurveySettings().key
    assert SurveySettings(K=12.0).key != SurveySettings().key
    assert SurveySettings(K=10.0).key == SurveySettings().key  # the default preset's K
    assert SurveySettings(extra={"n": 3}).key != SurveySettings().key


def test_key_does_not_depend_on_the_process():
    # no use of hash(): another interpreter (another PYTHONHASHSEED) gives the same key
    code = (
        "from intercalate.survey.store import TissueSpec, SurveySettings;"
        "print(TissueSpec(16, seed=1, params={'p0': 3.8, 'kappa': 1.0}).key,"
        " SurveySettings().key)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONHASHSEED": "123", "PATH": "", "PYTHONPATH": os.environ.get("PYTHONPATH", "")},
    )
    assert out.stdout.split() == [spec().key, SurveySettings().key]


def test_canonical_json():
    assert canonical_json({"b": 1.0, "a": (1, np.int32(2))}) == '{"a":[1,2],"b":1}'
    assert canonical_json({"x": 0.1}) == '{"x":0.1}'
    assert stable_key([1, 2]) == stable_key((1.0, 2))
    with pytest.raises(TypeError):
        canonical_json({"x": object()})
    with pytest.raises(TypeError):
        canonical_json({1: "non-string key"})


def test_spec_validation_and_round_trip():
    s = spec(packing_fraction=0.4, extra={"note": [1, 2]})
    assert TissueSpec.from_dict(json.loads(json.dumps(s.to_dict()))) == s
    assert s.label == "N16-rsa-s1"
    for bad in (
        dict(n_cells=0),
        dict(n_cells=2.5),
        dict(n_cells=16, method="lattice"),
        dict(n_cells=16, packing_fraction=1.2),
        dict(n_cells=16, seed=1.5),
        dict(n_cells=16, params={"f": object()}),
    ):
        with pytest.raises((TypeError, ValueError)):
            TissueSpec(**bad)
    st = SurveySettings(K=5.0, extra={"steps": 20})
    assert SurveySettings.from_dict(json.loads(json.dumps(st.to_dict()))) == st


# -- rows --------------------------------------------------------------------------------------


def test_round_trip_of_every_field(tmp_path):
    st = SurveyStore(tmp_path / "s.sqlite")
    s, cfg = spec(), SurveySettings()
    rows = [
        full_row(0, extra={"trace": [0.0, 0.1]}, note="kept"),
        full_row(1, status="failed", reason="no convergence", barrier=float("nan")),
        full_row(2, status="flagged", reason="passive T1 nearby", E1=np.int64(9)),
    ]
    assert st.put_rows(TASK, s, cfg, rows) == 3
    st.close()

    st = SurveyStore(tmp_path / "s.sqlite")  # reopened: it persisted
    got = st.rows()
    assert [r["edge_id"] for r in got] == [0, 1, 2]
    r0 = got[0]
    for name, _ in RESULT_FIELDS:
        assert r0[name] == rows[0][name], name
    assert r0["converged"] is True and r0["iterations"] == 321
    assert r0["barrier"] == 0.0123456789012345  # full precision
    assert r0["extra"] == {"trace": [0.0, 0.1], "note": "kept"}
    assert r0["params"] == {"p0": 3.8, "kappa": 1.0}
    assert (r0["n_cells"], r0["seed"], r0["method"]) == (16, 1, "rsa")
    assert r0["packing_fraction"] is None
    assert (r0["task"], r0["tissue_key"], r0["settings_key"]) == (TASK, s.key, cfg.key)
    assert r0["status"] == "ok" and r0["reason"] is None
    assert r0["seconds"] == 0.5 and r0["host"] and r0["finished_at"] > 0
    assert got[1]["barrier"] is None  # SQLite has no NaN
    assert (got[1]["status"], got[1]["reason"]) == ("failed", "no convergence")
    # a legacy status "flagged" is stored as the one meaning of flagged: ok with the flag set
    assert got[2]["E1"] == 9 and got[2]["status"] == "ok" and got[2]["flagged"] is True
    assert st.counts() == {"ok": 2, "failed": 1, "flagged": 1}
    assert st.count(status="failed") == 1
    assert st.integrity_check() == "ok"


def test_bad_rows_are_refused_whole():
    st = SurveyStore()
    s, cfg = spec(), SurveySettings()
    with pytest.raises(ValueError):
        st.put_rows(TASK, s, cfg, [full_row(0), {"barrier": 1.0}])  # no edge_id
    with pytest.raises(ValueError):
        st.put_rows(TASK, s, cfg, [full_row(0), full_row(1, status="great")])
    with pytest.raises(ValueError):
        st.put_rows(TASK, s, cfg, [full_row(0), full_row(1, iterations=2.5)])
    assert st.count() == 0  # one transaction: nothing half-written


def test_keys_separate_rows_and_replace():
    st = SurveyStore()
    a, b = spec(1), spec(2)
    c1, c2 = SurveySettings(), SurveySettings(K=1.0)
    st.put_rows(TASK, a, c1, [full_row(0), full_row(1)])
    st.put_rows(TASK, a, c2, [full_row(0)])
    st.put_rows("other:task", a, c1, [full_row(0)])
    st.put_rows(TASK, b, c1, [full_row(0)])
    assert st.count() == 5
    assert st.done_edges(TASK, a, c1) == {0, 1}
    assert st.done_edges(TASK, a, c2) == {0}
    assert st.count(task=TASK, settings_key=c1) == 3
    assert st.count(tissue_keys=[b]) == 1
    assert st.count(tissue_keys=[]) == 0
    # same key again replaces
    st.put_rows(TASK, a, c1, [full_row(1, barrier=9.0)])
    assert st.count() == 5
    assert st.rows(task=TASK, tissue_keys=[a.key], settings_key=c1.key)[1]["barrier"] == 9.0


def test_missing_and_edge_sets():
    st = SurveyStore()
    a, b, c = spec(1), spec(2), spec(3)
    cfg = SurveySettings()
    st.put_rows(TASK, a, cfg, [full_row(0), full_row(2, status="failed", reason="x")])
    assert st.missing(TASK, [a], cfg, edges=[0, 1, 2, 3]) == {a.key: [1, 3]}
    assert st.missing(TASK, [a], cfg, edges=[0, 1, 2], include_failed=False) == {a.key: [1, 2]}
    # all edges: unknown until listed
    assert st.missing(TASK, [a, b], cfg) == {a.key: None, b.key: None}
    st.put_edge_set(TASK, a, cfg, [3, 2, 1, 0, 0])
    assert st.edge_set(TASK, a, cfg) == [0, 1, 2, 3]
    assert st.missing(TASK, [a], cfg) == {a.key: [1, 3]}
    # a tissue that failed as a whole has nothing missing until its edges get listed
    st.put_rows(TASK, c, cfg, [{"edge_id": -1, "status": "failed", "reason": "bad seed"}])
    assert st.missing(TASK, [c], cfg) == {c.key: []}
    st.put_edge_set(TASK, c, cfg, [0, 1])
    assert st.missing(TASK, [c], cfg) == {c.key: [0, 1]}
    assert st.count(tissue_keys=[c]) == 0  # the whole-tissue failure row is superseded


def test_register_keeps_specs_and_settings(tmp_path):
    with SurveyStore(tmp_path / "s.sqlite") as st:
        specs = [spec(1), spec(2, extra={"a": 1})]
        st.register(specs, SurveySettings(K=3.0))
        st.register(specs, SurveySettings(K=3.0))  # idempotent
    with SurveyStore(tmp_path / "s.sqlite") as st:
        assert sorted(s.key for s in st.specs()) == sorted(s.key for s in specs)
        assert st.settings() == [SurveySettings(K=3.0)]


def test_wal_and_a_reader_during_writes(tmp_path):
    path = tmp_path / "s.sqlite"
    st = SurveyStore(path)
    mode = sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()[0]
    assert mode == "wal"
    reader = sqlite3.connect(path)
    s, cfg = spec(), SurveySettings()
    for e in range(5):
        st.put_rows(TASK, s, cfg, [full_row(e)])
        assert reader.execute("SELECT COUNT(*) FROM transitions").fetchone()[0] == e + 1


def test_schema_version_is_checked(tmp_path):
    path = tmp_path / "s.sqlite"
    SurveyStore(path).close()
    con = sqlite3.connect(path)
    con.execute("UPDATE meta SET value = '999' WHERE key = 'schema_version'")
    con.commit()
    con.close()
    with pytest.raises(RuntimeError, match="schema"):
        SurveyStore(path)


# -- table and export ----------------------------------------------------------------------------


def test_table_dtypes_and_params():
    st = SurveyStore()
    cfg = SurveySettings()
    st.put_rows(TASK, spec(1), cfg, [full_row(0), full_row(1, barrier=None, E1=None)])
    st.put_rows(TASK, spec(2, params={"p0": 3.9}), cfg, [full_row(0, converged=False)])
    t = st.table()
    assert isinstance(t, Table) and t.n_rows == 3
    # rows come ordered by key (tissue_key, then edge_id), not by insertion
    i1 = int(np.flatnonzero((t["seed"] == 1) & (t["edge_id"] == 1))[0])
    i2 = int(np.flatnonzero(t["seed"] == 2)[0])
    assert t["edge_id"].dtype == np.int64
    assert t["barrier"].dtype == float and math.isnan(t["barrier"][i1])
    assert t["E1"][i1] == -1
    assert t["converged"].dtype == bool and not t["converged"][i2]
    assert t["status"].dtype.kind == "U"
    assert "params" not in t
    assert t["param_p0"][i2] == 3.9 and t["param_p0"][i1] == 3.8
    assert math.isnan(t["param_kappa"][i2]) and t["param_kappa"][i1] == 1.0
    rec = t.records()
    assert len(rec) == 3 and isinstance(rec[0]["barrier"], float)
    assert Table.from_rows([]).n_rows == 0


def test_csv_export(tmp_path):
    st = SurveyStore()
    cfg = SurveySettings()
    st.put_rows(TASK, spec(), cfg, [full_row(0), full_row(1, barrier=None, reason="a, b")])
    st.to_csv(tmp_path / "rows.csv")
    with open(tmp_path / "rows.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2
    assert float(rows[0]["barrier"]) == 0.0123456789012345
    assert rows[1]["barrier"] == "" and rows[1]["reason"] == "a, b"
    assert rows[0]["param_p0"] == "3.8" and rows[0]["converged"] == "True"


def test_parquet_needs_pyarrow(tmp_path, monkeypatch):
    # simulate a machine without pyarrow: importing it fails
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    st = SurveyStore()
    with pytest.raises(ImportError, match="pyarrow"):
        st.to_parquet(tmp_path / "rows.parquet")


def test_parquet_export(tmp_path):
    # pyarrow is part of the project's [all] install (Parquet export of surveys)
    import pyarrow.parquet as pq

    st = SurveyStore()
    st.put_rows(TASK, spec(), SurveySettings(), [full_row(0), full_row(1)])
    st.to_parquet(tmp_path / "rows.parquet")
    assert pq.read_table(tmp_path / "rows.parquet").num_rows == 2


def test_comparable_drops_run_fields():
    st = SurveyStore()
    st.put_rows(TASK, spec(), SurveySettings(), [full_row(0)])
    (row,) = comparable(st.rows())
    assert not set(NONDETERMINISTIC_FIELDS) & set(row)
    assert row["barrier"] == full_row(0)["barrier"]


def test_store_refuses_foreign_and_damaged_files_without_touching_them(tmp_path):
    from intercalate.survey.store import StoreError

    foreign = tmp_path / "foreign.sqlite"
    con = sqlite3.connect(foreign)
    con.execute("CREATE TABLE transitions (a, b)")
    con.execute("CREATE TABLE people (name)")
    con.commit()
    con.close()
    before = foreign.read_bytes()
    with pytest.raises(StoreError, match="foreign.sqlite: an SQLite file of something else"):
        SurveyStore(foreign)
    assert foreign.read_bytes() == before
    text = tmp_path / "notes.sqlite"
    text.write_text("hello")
    with pytest.raises(StoreError, match="notes.sqlite: not an SQLite file"):
        SurveyStore(text)
    with pytest.raises(StoreError, match="does not exist"):
        SurveyStore(tmp_path / "no" / "s.sqlite")
    good = tmp_path / "good.sqlite"
    with SurveyStore(good) as st:  # a store of ours reopens
        st.put_rows("t", TissueSpec(4), SurveySettings(), [{"edge_id": 0, "barrier": 1.0}])
    with SurveyStore(good) as st:
        assert st.count() == 1
    (tmp_path / "empty.sqlite").write_bytes(b"")
    SurveyStore(tmp_path / "empty.sqlite").close()  # an empty file becomes a store

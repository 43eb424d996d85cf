"""scene/stages/sweep.py: the sweep stages on their own, with a context and inputs made here.
``sweep_run`` runs a Sweep into the context's store and reports what it computed and reused;
``sweep_point`` is that point's rows read back; ``sweep`` puts the barrier statistics beside
the sweep's summary, one CSV row per value (16-cell tissues)."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from intercalate.scene.stages import Context, Result
from intercalate.scene.stages.sweep import (
    SWEEP_COLUMNS,
    stage_sweep,
    stage_sweep_point,
    stage_sweep_run,
)
from intercalate.survey import SurveyStore
from intercalate.survey.sweep import Sweep


def ctx_for(store) -> Context:
    logs = []
    return Context(sweep_store=lambda: str(store), jobs=1, progress=False, log=logs.append)


def tiny(**kw) -> Sweep:
    return Sweep({"p0": [3.7, 3.8]}, n_cells=16, seeds=2, settings={"K": 4}, **kw)


def test_sweep_run_fills_the_store_and_a_second_run_reuses_everything(tmp_path):
    store = tmp_path / "s.sqlite"
    params = {"sweep": tiny(edges_per_tissue=1).to_dict(), "tasks": []}
    first = stage_sweep_run(params, [], ctx_for(store)).value
    assert [r["values"] for r in first["records"]] == [{"p0": 3.7}, {"p0": 3.8}]
    assert sum(s["computed"] for s in first["surveys"]) == 4 + 4  # tissue rows, then barriers
    again = stage_sweep_run(params, [], ctx_for(store)).value
    assert sum(s["computed"] for s in again["surveys"]) == 0
    assert sum(s["reused"] for s in again["surveys"]) == 8
    assert again["records"] == first["records"] and first["store"] == str(store)
    with SurveyStore(store) as st:  # the rows are the sweep's own, read with its keys
        ref = tiny(edges_per_tissue=1).collect(st)
    assert [p.mean_du for p in ref.points] == [r["mean_du"] for r in first["records"]]


def test_sweep_point_reads_its_rows_from_the_store(tmp_path, monkeypatch):
    store = tmp_path / "s.sqlite"
    sw = tiny(edges=[0, 5])
    stage_sweep_run({"sweep": sw.to_dict(), "tasks": []}, [], ctx_for(store))

    def refuse(*a, **k):
        raise AssertionError("a row was computed")

    monkeypatch.setattr("intercalate.task.barrier_row", refuse)
    res = stage_sweep_point({"sweep": sw.to_dict(), "point": 1, "task": "barrier/v3"}, [],
                            ctx_for(store))  # fmt: skip
    v = res.value
    assert v["n"] == 4 and v["tissues"] == 2 and v["counts"]["ok"] + v["counts"]["failed"] == 4
    assert sorted(set(np.asarray(v["table"]["edge_id"]).tolist())) == [0, 5]
    keys = {s.key for s in sw.points[1].specs}
    assert set(np.asarray(v["table"]["tissue_key"]).astype(str).tolist()) == keys


def record(mean_du, se, n_valid, frac_zero=0.0, failed=0, missing=0, g=0.1):
    return {"mean_du": mean_du, "se_du": se, "n_valid": n_valid, "frac_zero": frac_zero,
            "energy_per_cell": 0.01, "shape_index": 3.8, "n_floppy": 0, "mean_G": g,
            "counts": {"failed": failed, "missing": missing}}  # fmt: skip


def stats(mean_du, c, n_valid, n_zero):
    return {"mean_du": mean_du, "c": c, "c_ci": [c - 0.1, c + 0.1], "n_valid": n_valid,
            "n_zero": n_zero, "spearman": -0.5}  # fmt: skip


def csv_rows(res: Result) -> list[dict]:
    return list(csv.DictReader(io.StringIO(res.files["data/sweep.csv"].decode())))


def test_the_summary_puts_statistics_beside_the_sweep_point_by_point():
    run = Result({"records": [record(0.2, 0.01, 40), record(0.1, 0.02, 40, failed=2)]})
    inputs = [run, Result({"summary": stats(0.21, 1.1, 40, 4)}),
              Result({"summary": stats(0.11, 1.3, 38, 0)})]  # fmt: skip
    params = {"parameter": "effects.perimeter_elasticity.p0", "values": [3.7, 3.8],
              "points": [0, 1], "statistics": True}  # fmt: skip
    res = stage_sweep(params, inputs, Context())
    rows = csv_rows(res)
    assert list(rows[0]) == list(SWEEP_COLUMNS)
    assert [float(r["c"]) for r in rows] == [1.1, 1.3]
    assert float(rows[0]["zero_fraction"]) == pytest.approx(0.1)
    assert [float(r["point_mean_du"]) for r in rows] == [0.2, 0.1]
    assert rows[1]["n_failed"] == "2"
    assert res.files["figures/sweep.png"][:4] == b"\x89PNG"


def test_without_statistics_the_summary_is_the_sweeps_and_values_can_share_a_point():
    run = Result({"records": [record(0.2, 0.01, 8, frac_zero=0.25)]})
    params = {"parameter": "effects.noise.eps0", "values": [0.1, 0.2], "points": [0, 0],
              "statistics": False}  # fmt: skip
    rows = csv_rows(stage_sweep(params, [run], Context()))
    assert [r["value"] for r in rows] == ["0.1", "0.2"]
    assert all(r["c"] == "" and float(r["mean_du"]) == 0.2 for r in rows)
    assert all(float(r["zero_fraction"]) == 0.25 for r in rows)

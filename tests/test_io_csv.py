"""intercalate.io.csv: the energy trace of a path as CSV (+ JSON summary), and back."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from render_conftest_helpers import t1_path

from intercalate import io
from intercalate.io import csv as trace_csv
from intercalate.io import pvd


def test_step_time_and_csv_round_trip(tmp_path):
    model, _, res = t1_path()
    files = io.write_path(tmp_path / "steps", res, model, time="step", final=False)
    assert files.final is None
    assert Path(files.pvd).name == "t1.pvd"
    times, _ = pvd.read_collection(files.pvd)
    np.testing.assert_array_equal(times, np.arange(len(res.states)))
    tr = trace_csv.read(files.csv)
    again = trace_csv.read(trace_csv.write(tmp_path / "again.csv", tr))
    np.testing.assert_array_equal(again.energy, tr.energy)
    np.testing.assert_array_equal(again.signed_length, tr.signed_length)
    assert again.summary == tr.summary
    header = Path(files.csv).read_text().splitlines()[0]
    assert header == "step,signed_length,energy,delta_energy,phase,file"
    with pytest.raises(ValueError, match="time must be"):
        io.write_path(tmp_path / "bad", res, model, time="seconds")


def test_a_trace_without_summary_takes_its_scalars_from_the_rows():
    tr = trace_csv.EnergyTrace([-0.3, -0.1, 0.0, 0.2], [1.0, 1.5, 1.25, 0.9])
    np.testing.assert_array_equal(tr.step, [0, 1, 2, 3])
    assert tr.phase == ["A", "shrink", "fourfold", "grow"]
    assert tr.files == [""] * 4 and len(tr) == 4
    assert tr.u_a == 1.0 and tr.barrier == 0.5 and tr.barrier_length == -0.1
    assert tr.barrier_index == 1 and tr.flip_index == 2
    np.testing.assert_allclose(tr.delta_energy, [0.0, 0.5, 0.25, -0.1])
    with pytest.raises(ValueError, match="same length"):
        trace_csv.EnergyTrace([0.0, 1.0], [1.0])


def test_the_summary_overrides_and_goes_into_a_json_beside_the_csv(tmp_path):
    summary = {"u_a": 0.5, "barrier": 2.0, "barrier_length": 0.2, "flip_index": 1}
    tr = trace_csv.EnergyTrace([-0.3, -0.1, 0.2], [1.0, 1.5, 2.5], summary=summary)
    assert tr.phase == ["A", "fourfold", "grow"]  # flip_index from the summary
    assert (tr.u_a, tr.barrier, tr.barrier_length, tr.flip_index) == (0.5, 2.0, 0.2, 1)
    assert tr.barrier_index == 2
    p = trace_csv.write(tmp_path / "x_energy.csv", tr)
    assert trace_csv.summary_path(p) == str(tmp_path / "x_energy.json")
    assert json.loads(Path(trace_csv.summary_path(p)).read_text()) == summary
    back = trace_csv.read(p)
    assert back.summary == summary and back.phase == tr.phase
    np.testing.assert_array_equal(back.energy, tr.energy)  # repr() of floats: exact
    (tmp_path / "plain.csv").write_text("signed_length,energy\n-1,3\n1,2\n")
    plain = trace_csv.read(tmp_path / "plain.csv")
    assert plain.summary == {} and plain.phase == ["A", "fourfold"]
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match=r"bad\.csv: not an energy trace"):
        trace_csv.read(tmp_path / "bad.csv")


def test_a_results_trace_has_its_scalars():
    _, _, res = t1_path()
    tr = trace_csv.EnergyTrace.from_result(res)
    s = trace_csv.result_summary(res)
    assert tr.summary == s and json.loads(json.dumps(s)) == s  # JSON-ready
    assert s["n_states"] == len(res.energies) and s["flip_index"] == res.flip_index
    assert s["roles"] == {k: int(v) for k, v in res.roles.items()}
    assert tr.barrier == res.barrier and tr.flip_index == res.flip_index
    assert tr.phase[res.flip_index] == "fourfold"

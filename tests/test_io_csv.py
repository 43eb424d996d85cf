"""intercalate.io.csv: the energy trace of a path as CSV (+ JSON summary), and back."""

from __future__ import annotations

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

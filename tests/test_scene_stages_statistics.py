"""intercalate.scene.stages.statistics: the survey table as CSV, cell by cell."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from intercalate.scene.stages.base import Context, Result
from intercalate.scene.stages.statistics import csv_cell, stage_survey_csv


@pytest.mark.parametrize(
    ("v", "cell"),
    [
        (0.1, "0.1"),
        (np.float64(1 / 3), "0.333333333333"),
        (np.float32(0.5), "0.5"),
        (np.nan, ""),
        (np.inf, ""),
        (np.int64(7), 7),
        (np.bool_(True), True),
        ("ok", "ok"),
        (None, None),
    ],
)
def test_csv_cell(v, cell):
    got = csv_cell(v)
    assert got == cell and type(got) is type(cell)


def test_survey_csv_has_a_row_per_transition_without_the_machine_columns():
    table = {
        "edge_id": np.array([3, 5]),
        "barrier": np.array([0.0125, np.nan]),
        "status": np.array(["ok", "failed"]),
        "host": np.array(["a", "b"]),
        "finished_at": np.array([1.0, 2.0]),
        "extra": np.array(["{}", "{}"]),
    }
    r = stage_survey_csv({}, [Result({"table": table})], Context(progress=False))
    assert r.value == {"rows": 2} and list(r.files) == ["data/survey.csv"]
    rows = list(csv.reader(io.StringIO(r.files["data/survey.csv"].decode())))
    assert rows == [["edge_id", "barrier", "status"], ["3", "0.0125", "ok"], ["5", "", "failed"]]
    empty = stage_survey_csv({}, [Result({"table": {}})], Context(progress=False))
    assert empty.value == {"rows": 0} and empty.files["data/survey.csv"] == b"\r\n"

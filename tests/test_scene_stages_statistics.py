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


LOCAL_SCENE = """
[scene]
name = "local"
local_rtol = 0.01
[tissue]
cells = 256
seeds = [1]
[effects]
area_elasticity = true
perimeter_elasticity = { kappa = 1.0, p0 = 3.722 }
[transitions]
edges = [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55]
[outputs]
barrier_statistics = { n_boot = 20, n_sim = 10, lengths = false }
report = true
"""


def test_a_local_rtol_scene_gives_local_rows_within_rtol_of_the_whole_tissue(tmp_path):
    """256 cells (16 or 36 reach around the box: every edge would go to the whole tissue),
    12 edges; the reference is the barrier task on the whole tissue, not the scene."""
    import json

    from intercalate.scene import parse_scene, run_scene
    from intercalate.scene.planner import path_settings, tissue_spec
    from intercalate.scene.stages.statistics import LOCAL_COLUMNS
    from intercalate.task import barrier_task

    s = parse_scene(LOCAL_SCENE)
    r = run_scene(s, out=tmp_path / "out", cache=False, jobs=1, progress=False)
    assert r.exit_code == 0, r.failures
    table = r.results["survey"].value["table"]
    extra = [json.loads(x) for x in table["extra"]]
    assert len(extra) == 12 and all(set(LOCAL_COLUMNS) <= set(x) for x in extra)
    n_whole = sum(x["local_whole"] for x in extra)
    assert n_whole < 12  # patches were used: the comparison below is not whole against whole
    edges = [int(e) for e in table["edge_id"]]
    whole = {
        row["edge_id"]: row["barrier"]
        for row in barrier_task(tissue_spec(s, 1), edges, path_settings(s))
    }
    for e, b, x in zip(edges, table["barrier"], extra, strict=True):
        assert abs(b - whole[e]) <= 0.01 * abs(whole[e]), (e, b, whole[e])
        assert x["local_whole"] or x["local_error"] <= 0.01 * abs(b)
    # the report, the statistics and the CSV say how, with the count on the whole tissue
    line = r.results["survey"].value["local"]
    assert line.startswith("barriers from local patches at rtol 0.01: ")
    assert line.endswith(f", {n_whole} on the whole tissue")
    md = (tmp_path / "out" / "report.md").read_text()
    assert "surveyed barriers from local patches at rtol 0.01" in md and line in md
    assert line in (tmp_path / "out" / "report.html").read_text()
    stats = (tmp_path / "out" / "data" / "statistics.txt").read_text()
    assert stats.startswith(line)
    with open(tmp_path / "out" / "data" / "survey.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["local_whole"] for r in rows] == [str(x["local_whole"]) for x in extra]
    assert [float(r["local_raw"]) for r in rows] == pytest.approx([x["local_raw"] for x in extra])


def test_the_statistics_and_the_report_say_which_transitions_were_left_out():
    """The survey's note on failed transitions reaches the statistics' notes, which the
    report lists (the report reads the statistics stage, not the survey's)."""
    from intercalate.recipe import TissueSpec
    from intercalate.scene.report import build_report
    from intercalate.scene.stages.statistics import stage_statistics, survey_result
    from intercalate.task import SurveySettings

    ctx = Context(progress=False, jobs=1)
    survey = survey_result([TissueSpec(64, seed=1)], list(range(24)), SurveySettings(), None, ctx)
    assert survey.value["counts"]["failed"] == 0 and survey.notes == []
    left_out = "2 of 26 transitions failed (refused flips or non-convergence); left out"
    survey = Result(survey.value, notes=[left_out])  # as if two more rows had failed
    params = {"n_boot": 20, "n_sim": 10, "seed": 0}
    stats = stage_statistics(params, [survey], ctx)
    assert left_out in stats.notes
    stats.kind, stats.stage_id = "statistics", "statistics"
    scene = {"scene": {"accuracy": {"K": 10, "tolerance": 1e-9}}, "tissue": {}, "effects": {}}
    md, html = build_report({"title": "t", "scene": scene, "outputs": {}}, [stats])
    assert f"statistics: {left_out}" in md and left_out in html

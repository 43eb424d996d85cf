"""``intercalate survey`` (:mod:`intercalate.cli.survey`)."""

from __future__ import annotations

import pytest

from intercalate.cli.options import int_list
from intercalate.cli.survey import main as survey_main
from intercalate.survey import SurveyStore

#: A seeded task of the runner's tests (importable by name from the workers).
TASK = "test_survey_runner:seeded_task"


def test_command_line(tmp_path, capsys):
    store, out = tmp_path / "s.sqlite", tmp_path / "rows.csv"
    args = [
        "--cells", "3",
        "--seeds", "1-2",
        "--param", "p0=3.7,3.9",
        "--setting", "K=50",
        "--setting", "extra.steps=20",
        "--edges", "0-2,5",
        "--task", TASK,
        "--store", str(store),
        "--executor", "serial",
        "--csv", str(out),
    ]  # fmt: skip
    assert survey_main(args) == 0
    err = capsys.readouterr().err
    assert "survey done: 16 transitions of 4 tissues" in err
    lines = out.read_text().splitlines()
    assert len(lines) == 17 and "param_p0" in lines[0]
    with SurveyStore(store) as st:
        (cfg,) = st.settings()
        assert cfg.K == 50 and cfg.extra == {"steps": 20}
        assert {s.params["p0"] for s in st.specs()} == {3.7, 3.9}
    assert survey_main(args + ["--quiet"]) == 0  # resumed: nothing to do
    assert capsys.readouterr().err == ""
    spec_file = tmp_path / "specs.json"
    spec_file.write_text(
        '{"specs": [{"n_cells": 3, "seed": 9}], "settings": {"K": 50, "extra": {"steps": 20}}, '
        '"edges": [1]}'
    )
    args = [str(spec_file), "--task", TASK, "--store", str(store), "-j", "1", "-q"]
    assert survey_main(args) == 0
    with pytest.raises(SystemExit):
        survey_main(["--store", str(store)])  # no tissues
    assert survey_main(["--cells", "3", "--store", str(store), "-q", "--task", "nope:nope"]) == 1


def test_int_lists():
    assert int_list("1-3,7, 9-10") == [1, 2, 3, 7, 9, 10]


def test_the_help_names_the_default_task():
    """``--help`` spells the runner's default task out (to import no physics): the same name."""
    from intercalate.cli.survey import DEFAULT_TASK_NAME
    from intercalate.survey.runner import DEFAULT_TASK

    assert DEFAULT_TASK_NAME == DEFAULT_TASK

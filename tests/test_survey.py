"""The intercalate.survey package: its public names are the defining modules' objects."""

from __future__ import annotations

import importlib

import intercalate.survey as pkg

DEFINED_IN = {
    "executors": [
        "DaskExecutor",
        "Executor",
        "Outcome",
        "ProcessExecutor",
        "SerialExecutor",
        "WorkerCrashed",
        "available_cores",
        "make_executor",
    ],
    "progress": ["Progress"],
    "runner": ["DEFAULT_TASK", "SurveySummary", "failed_row", "resolve_task", "survey"],
    "store": [
        "NONDETERMINISTIC_FIELDS",
        "RESULT_FIELDS",
        "SurveySettings",
        "SurveyStore",
        "Table",
        "TissueSpec",
        "comparable",
    ],
}


def test_public_names_are_the_defining_modules_objects():
    names = [n for ns in DEFINED_IN.values() for n in ns]
    assert sorted(pkg.__all__) == sorted(names)
    assert len(set(pkg.__all__)) == len(pkg.__all__)
    for mod, ns in DEFINED_IN.items():
        sub = importlib.import_module(f"intercalate.survey.{mod}")
        for n in ns:
            assert getattr(pkg, n) is getattr(sub, n), (mod, n)


def test_survey_is_the_runner_function_not_a_module():
    from intercalate.survey import runner

    assert callable(pkg.survey) and pkg.survey is runner.survey
    assert pkg.survey.__module__ == "intercalate.survey.runner"


def test_star_import_gives_exactly_the_public_names():
    ns: dict = {}
    exec("from intercalate.survey import *", ns)
    assert sorted(k for k in ns if k != "__builtins__") == sorted(pkg.__all__)

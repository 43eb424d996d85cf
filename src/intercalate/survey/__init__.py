"""Surveys of T1 barriers: many tissues, every edge, in parallel, resumable.

>>> from intercalate.survey import TissueSpec, survey
>>> table = survey([TissueSpec(64, seed=s, params={"p0": 3.8}) for s in range(1, 7)],
...                store="survey.sqlite")                                  # doctest: +SKIP

The pieces: :mod:`.store` (specs, settings, keys and the SQLite store), :mod:`.executors`
(serial, local processes, Dask), :mod:`.runner` (the resumable runner and its command line)
and :mod:`.progress` (the progress bar). The barrier task is the recipe's
(:func:`intercalate.task.barrier_task`).
See docs/guide/survey.md.
"""

from __future__ import annotations

from .executors import (
    DaskExecutor,
    Executor,
    Outcome,
    ProcessExecutor,
    SerialExecutor,
    WorkerCrashed,
    available_cores,
    make_executor,
)
from .progress import Progress
from .runner import DEFAULT_TASK, SurveySummary, failed_row, resolve_task, survey
from .store import (
    NONDETERMINISTIC_FIELDS,
    RESULT_FIELDS,
    SurveySettings,
    SurveyStore,
    Table,
    TissueSpec,
    comparable,
)

__all__ = [
    "DEFAULT_TASK",
    "NONDETERMINISTIC_FIELDS",
    "RESULT_FIELDS",
    "DaskExecutor",
    "Executor",
    "Outcome",
    "ProcessExecutor",
    "Progress",
    "SerialExecutor",
    "SurveySettings",
    "SurveyStore",
    "SurveySummary",
    "Table",
    "TissueSpec",
    "WorkerCrashed",
    "available_cores",
    "comparable",
    "failed_row",
    "make_executor",
    "resolve_task",
    "survey",
]

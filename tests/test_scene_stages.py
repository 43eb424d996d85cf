"""The intercalate.scene.stages package: its public names are base's objects, the STAGES
registry maps every kind onto the defining module's function, and the report stage."""

from __future__ import annotations

import importlib

import intercalate.scene.stages as pkg
from intercalate.scene.stages import base

#: kind -> (module, function name), as the package docstring groups them
DEFINED_IN = {
    "tissue": ("paths", "stage_tissue"),
    "path": ("paths", "stage_path"),
    "trace": ("paths", "stage_trace"),
    "render": ("paths", "stage_render"),
    "paraview": ("paths", "stage_paraview"),
    "survey": ("statistics", "stage_survey"),
    "statistics": ("statistics", "stage_statistics"),
    "fig2b": ("statistics", "stage_fig2b"),
    "fig2c": ("statistics", "stage_fig2c"),
    "edge_lengths": ("statistics", "stage_edge_lengths"),
    "survey_csv": ("statistics", "stage_survey_csv"),
    "meanfield": ("statistics", "stage_meanfield"),
    "aboav_weaire": ("statistics", "stage_aboav_weaire"),
    "barrier_model": ("migration", "stage_barrier_model"),
    "trap_correlation": ("migration", "stage_trap_correlation"),
    "caging_time": ("migration", "stage_caging_time"),
    "walks": ("migration", "stage_walks"),
    "tau_contour": ("migration", "stage_tau_contour"),
    "sweep_run": ("sweep", "stage_sweep_run"),
    "sweep_point": ("sweep", "stage_sweep_point"),
    "sweep": ("sweep", "stage_sweep"),
    "dynamics": ("dynamics", "run_dynamics_stage"),
}


def test_public_names_are_bases_objects():
    assert sorted(pkg.__all__) == sorted(
        ["Context", "Result", "STAGES", "StageNotAvailable", "model_params", "TASK"]
    )
    for n in ("Context", "Result", "StageNotAvailable", "model_params", "TASK"):
        assert getattr(pkg, n) is getattr(base, n)
    assert pkg.TASK == "intercalate.recipe:barrier_task"
    module, name = pkg.TASK.split(":")
    assert callable(getattr(importlib.import_module(module), name))


def test_every_stage_kind_is_the_defining_modules_function_with_a_version_and_text():
    assert set(pkg.STAGES) == set(DEFINED_IN) | {"report"}
    for kind, (mod, name) in DEFINED_IN.items():
        fn, version, text = pkg.STAGES[kind]
        sub = importlib.import_module(f"intercalate.scene.stages.{mod}")
        assert fn is getattr(sub, name), kind
        assert isinstance(version, int) and version >= 1, kind
        assert isinstance(text, str) and text.strip() == text and text, kind
    fn, version, _ = pkg.STAGES["report"]
    assert fn is pkg.stage_report and version >= 1


def test_every_stage_kind_the_planner_can_make_is_registered():
    import inspect

    from intercalate.scene import planner

    source = inspect.getsource(planner)
    for kind in pkg.STAGES:
        assert f'"{kind}"' in source, kind  # no registered kind the planner never plans


def test_report_stage_writes_markdown_and_html(monkeypatch):
    from intercalate.scene import report

    seen = {}

    def fake(params, inputs):
        seen["args"] = (params, inputs)
        return "# T", "<h1>T</h1>"

    monkeypatch.setattr(report, "build_report", fake)
    inputs = [base.Result({"x": 1}, kind="trace"), base.Result(kind="survey")]
    r = pkg.stage_report({"title": "T"}, inputs, base.Context())
    assert seen["args"] == ({"title": "T"}, inputs)
    assert r.value == {"sections": 2}
    assert r.files == {"report.md": b"# T", "report.html": b"<h1>T</h1>"}

"""The stage functions of a scene: small, pure functions of (parameters, upstream results).

Every stage function has the signature ``fn(params, inputs, ctx) -> Result``:

``params``
    the stage's JSON-able parameters (exactly what its cache key hashes);
``inputs``
    the :class:`Result` of each upstream stage, in the order the planner lists them;
``ctx``
    a :class:`Context`: *how* to run (executor, jobs, progress, where the survey store goes),
    never *what* -- nothing in it changes a result.

A :class:`Result` holds a picklable ``value`` (numpy arrays, dicts, tissues, T1 results) and
the ``files`` the stage makes (``{relative path: bytes}``: figures, CSV, ParaView files), which
the runner writes into the output folder whether the stage ran or came from the cache.

The stages are grouped by concept: :mod:`.base` (Result, Context, helpers), :mod:`.paths`
(tissue, path, Fig. 1, ParaView), :mod:`.statistics` (survey, statistics, Fig. 2, S1),
:mod:`.migration` (Fig. 4, S3), :mod:`.dynamics` (the tissue moving), :mod:`.sweep` (the
scene's sweep, run as a :class:`~intercalate.survey.sweep.Sweep`, and its summary); the
report is here.

The physics is the package's: :mod:`intercalate.generate`, :mod:`intercalate.energy` (one term
per energy effect, and no term for an effect the scene leaves out),
:mod:`intercalate.minimize`, :mod:`intercalate.transition`, :mod:`intercalate.survey`,
:mod:`intercalate.analysis` and :mod:`intercalate.meanfield`; rendering and export are
:mod:`intercalate.render` and :mod:`intercalate.io`.
"""

from __future__ import annotations

from collections.abc import Callable

from .base import TASK, Context, Result, StageNotAvailable, model_params
from .dynamics import run_dynamics_stage as stage_dynamics
from .migration import (
    stage_barrier_model,
    stage_caging_time,
    stage_tau_contour,
    stage_trap_correlation,
    stage_walks,
)
from .paths import stage_paraview, stage_path, stage_render, stage_tissue, stage_trace
from .statistics import (
    stage_aboav_weaire,
    stage_edge_lengths,
    stage_fig2b,
    stage_fig2c,
    stage_meanfield,
    stage_statistics,
    stage_survey,
    stage_survey_csv,
)
from .sweep import stage_sweep, stage_sweep_point, stage_sweep_run

__all__ = [
    "Context",
    "Result",
    "STAGES",
    "StageNotAvailable",
    "model_params",
    "TASK",
]


def stage_report(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """report.md and report.html (see :mod:`intercalate.scene.report`)."""
    from ..report import build_report

    md, html = build_report(params, inputs)
    return Result(
        {"sections": len(inputs)}, files={"report.md": md.encode(), "report.html": html.encode()}
    )


#: Stage kinds: function, code version (part of the cache key: bump it when results change
#: meaning), and a one-line description.
STAGES: dict[str, tuple[Callable, int, str]] = {
    "tissue": (stage_tissue, 1, "generate or read, and relax, a tissue"),
    "path": (stage_path, 1, "the T1 path of one edge"),
    "trace": (stage_trace, 1, "Fig. 1 energy trace (CSV, PNG)"),
    "render": (stage_render, 1, "Fig. 1 T1 path rendered (movie, PNGs)"),
    "paraview": (stage_paraview, 1, "ParaView series (.pvd, .vtu)"),
    "survey": (stage_survey, 1, "every requested barrier of every tissue"),
    "statistics": (stage_statistics, 1, "barrier statistics (c, Q_S trend, lengths)"),
    "fig2b": (stage_fig2b, 1, "Fig. 2(b) barrier density"),
    "fig2c": (stage_fig2c, 1, "Fig. 2(c) barriers against Q_S"),
    "edge_lengths": (stage_edge_lengths, 1, "edge lengths, du against L"),
    "survey_csv": (stage_survey_csv, 1, "survey table as CSV"),
    "meanfield": (stage_meanfield, 1, "Fig. 2(a) four-cell mean field"),
    "aboav_weaire": (stage_aboav_weaire, 1, "Fig. S1 Aboav-Weaire law"),
    "barrier_model": (stage_barrier_model, 1, "barrier density of the migration models"),
    "trap_correlation": (stage_trap_correlation, 1, "Fig. 4(a) trap-model C(t)"),
    "caging_time": (stage_caging_time, 2, "Fig. 4(b) caging time"),
    "walks": (stage_walks, 2, "Fig. 4(c), 4(d) caged walks"),
    "tau_contour": (stage_tau_contour, 1, "Fig. S3 tau(x, b) contour"),
    "sweep_run": (stage_sweep_run, 1, "the sweep: every point's barriers and tissues, one store"),
    "sweep_point": (stage_sweep_point, 1, "one sweep point's survey, read from the sweep store"),
    "sweep": (stage_sweep, 2, "sweep summary"),
    "report": (stage_report, 1, "report (Markdown, HTML)"),
    "dynamics": (stage_dynamics, 1, "Brownian / active dynamics: observables, series, movie"),
}

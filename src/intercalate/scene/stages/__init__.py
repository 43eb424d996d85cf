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
:mod:`.migration` (Fig. 4, S3), :mod:`.dynamics` (the tissue moving); the sweep summary and
the report are here.

The physics is the package's: :mod:`intercalate.generate`, :mod:`intercalate.energy` (one term
per energy effect, and no term for an effect the scene leaves out),
:mod:`intercalate.minimize`, :mod:`intercalate.transition`, :mod:`intercalate.survey`,
:mod:`intercalate.analysis` and :mod:`intercalate.meanfield`; rendering and export are
:mod:`intercalate.render` and :mod:`intercalate.io`.
"""

from __future__ import annotations

import csv
import io as _io
from collections.abc import Callable

from .base import TASK, Context, Result, StageNotAvailable, model_params, png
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

__all__ = [
    "Context",
    "Result",
    "STAGES",
    "StageNotAvailable",
    "model_params",
    "TASK",
]


def stage_sweep(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """The swept parameter against <du>, c and the fraction of vanishing barriers."""
    values = params["values"]
    rows = []
    for v, r in zip(values, inputs, strict=True):
        s = r.value["summary"]
        rows.append(
            {
                "value": v,
                "mean_du": s["mean_du"],
                "c": s["c"],
                "c_lo": s["c_ci"][0],
                "c_hi": s["c_ci"][1],
                "n_valid": s["n_valid"],
                "zero_fraction": s["n_zero"] / s["n_valid"] if s["n_valid"] else None,
                "spearman": s["spearman"],
            }
        )
    name = params["parameter"]
    from ...render.figures.sweep import figure_sweep

    fig = figure_sweep(name, rows)
    buf = _io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    return Result(
        {"parameter": name, "rows": rows},
        files={"figures/sweep.png": png(fig), "data/sweep.csv": buf.getvalue().encode()},
    )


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
    "sweep": (stage_sweep, 1, "sweep summary"),
    "report": (stage_report, 1, "report (Markdown, HTML)"),
    "dynamics": (stage_dynamics, 1, "Brownian / active dynamics: observables, series, movie"),
}

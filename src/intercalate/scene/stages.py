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

The physics is the package's: :mod:`intercalate.generate`, :mod:`intercalate.energy` (one term
per energy effect, and no term for an effect the scene leaves out),
:mod:`intercalate.minimize`, :mod:`intercalate.transition`, :mod:`intercalate.survey`,
:mod:`intercalate.analysis` and :mod:`intercalate.meanfield`; rendering and export are
:mod:`intercalate.render` and :mod:`intercalate.io`.
"""

from __future__ import annotations

import io as _io
import json
import math
import os
import sys
import tempfile
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..recipe import SurveySettings, TissueSpec, model_for, relax, select_edges

__all__ = [
    "Context",
    "Result",
    "STAGES",
    "StageNotAvailable",
    "model_params",
    "TASK",
]

#: The survey task of scene surveys: the recipe's barrier task (the survey's own), so scene
#: surveys and plain surveys share their rows in one store.
TASK = "intercalate.recipe:barrier_task"


class StageNotAvailable(RuntimeError):
    """A stage needs a function another module does not (yet) provide."""


@dataclass
class Result:
    """What a stage returns: a picklable value and the files it makes.

    Attributes
    ----------
    value : any
        The data downstream stages and the report read.
    files : dict of str to bytes
        Files for the output folder, by path relative to it.
    notes : list of str
        Warnings worth showing in the report (e.g. a small sample).
    kind : str
        The stage kind (set by the runner).
    """

    value: Any = None
    files: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    kind: str = ""
    stage_id: str = ""
    point: str = ""


@dataclass
class Context:
    """How stages run (never what they compute)."""

    survey_store: Callable[[], str | None] = lambda: None
    executor: Any = None
    jobs: int | None = None
    chunk_size: int = 8
    progress: bool = True
    log: Callable[[str], None] = lambda msg: print(msg, file=sys.stderr)


# ------------------------------------------------------------------------------------------
# models
# ------------------------------------------------------------------------------------------


def model_params(effects: Mapping) -> dict:
    """The :class:`~intercalate.recipe.ModelSpec` parameters of a scene's energy effects.

    Keys: ``area_k``, ``a0`` (area elasticity; ``area_k = None`` without it), ``kappa``,
    ``p0`` (perimeter elasticity; ``kappa = None`` without it), ``gamma`` (line tension),
    ``a0_spread`` (preferred-area variation).

    Parameters
    ----------
    effects : mapping
        The scene's validated ``[effects]`` table.

    Returns
    -------
    dict
    """
    p: dict = {"area_k": None, "kappa": None}
    if "area_elasticity" in effects:
        p["area_k"] = float(effects["area_elasticity"]["k"])
        p["a0"] = float(effects["area_elasticity"]["a0"])
    if "perimeter_elasticity" in effects:
        p["kappa"] = float(effects["perimeter_elasticity"]["kappa"])
        p["p0"] = float(effects["perimeter_elasticity"]["p0"])
    if "line_tension" in effects:
        p["gamma"] = float(effects["line_tension"]["gamma"])
    if "preferred_area_variation" in effects:
        p["a0_spread"] = float(effects["preferred_area_variation"]["spread"])
    return p


# ------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------


def _png(fig, dpi: int = 150) -> bytes:
    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _figure(figsize=(5.0, 4.0), **kw):
    from matplotlib.figure import Figure

    kw.setdefault("layout", "constrained")
    return Figure(figsize=figsize, **kw)


def _json(obj) -> bytes:
    return (json.dumps(obj, indent=2, sort_keys=True, default=_jsonable) + "\n").encode()


def _jsonable(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def _read_dir(d: str | os.PathLike, prefix: str) -> dict:
    out = {}
    for p in sorted(Path(d).rglob("*")):
        if p.is_file():
            out[f"{prefix}/{p.relative_to(d).as_posix()}"] = p.read_bytes()
    return out


def _num(x) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


# ------------------------------------------------------------------------------------------
# tissue and single-path stages
# ------------------------------------------------------------------------------------------


def stage_tissue(params, inputs, ctx) -> Result:
    """Generate (or read) and relax one tissue."""
    spec = TissueSpec.from_dict(params["spec"])
    r = relax(spec, params["accuracy"])
    return Result(
        {
            "tissue": r.tissue,
            "spec": spec.to_dict(),
            "info": r.info(),
            "seed": spec.seed,
            "label": spec.label,
        }
    )


def stage_path(params, inputs, ctx) -> Result:
    """The T1 path of one edge of one tissue."""
    tres = inputs[0].value
    spec = TissueSpec.from_dict(tres["spec"])
    tissue = tres["tissue"]
    edge = select_edges(tissue, params["edge"], single=True)[0]
    path = SurveySettings.from_dict(params["settings"]).path(model_for(spec))
    res = path.run(tissue, edge)
    notes = [] if res.converged else [f"the T1 path did not converge: {res.reason}"]
    return Result(
        {
            "result": res,
            "edge": edge,
            "seed": spec.seed,
            "spec": spec.to_dict(),
            "summary": res.summary(),
        },
        notes=notes,
    )


def stage_trace(params, inputs, ctx) -> Result:
    """Fig. 1: the energy trace of the path (CSV + PNG)."""
    from ..io.csv import write as write_trace

    pv = inputs[0].value
    res = pv["result"]
    with tempfile.TemporaryDirectory(prefix="intercalate-trace-") as d:
        write_trace(Path(d) / "trace.csv", res)
        csv_bytes = (Path(d) / "trace.csv").read_bytes()
    try:
        from ..render.trace import plot_energy_trace
    except ImportError as exc:  # pragma: no cover - render is part of the package
        raise StageNotAvailable(f"the trace figure needs intercalate.render.trace ({exc})") from exc
    fig = plot_energy_trace(res, None, title=f"T1 of edge {pv['edge']} (tissue seed {pv['seed']})")
    summary = {
        k: pv["summary"][k]
        for k in ("barrier", "protocol_barrier", "L", "Q_S", "converged", "passive_t1", "flagged")
    }
    summary.update(edge=pv["edge"], seed=pv["seed"])
    return Result(
        summary,
        files={
            "data/fig1_trace.csv": csv_bytes,
            "data/fig1_path.json": _json({**pv["summary"], "edge": pv["edge"], "seed": pv["seed"]}),
            "figures/fig1_trace.png": _png(fig),
        },
    )


def _render_modules():
    try:
        from ..render import render_frame, render_path, render_tissue
    except ImportError as exc:
        raise StageNotAvailable(
            f"rendering needs intercalate.render (render_path, render_frame, render_tissue): {exc}"
        ) from exc
    return render_path, render_frame, render_tissue


def stage_render(params, inputs, ctx) -> Result:
    """Fig. 1: the path rendered (movie, the barrier frame, the relaxed tissue)."""
    render_path, render_frame, render_tissue = _render_modules()
    pv = inputs[0].value
    res = pv["result"]
    model = model_for(TissueSpec.from_dict(pv["spec"]))
    style = {"color_by": None if params["color_by"] in ("", "none") else params["color_by"]}
    files = {}
    with tempfile.TemporaryDirectory(prefix="intercalate-render-") as d:
        movie = Path(d) / f"t1.{params['format']}"
        ctx.log(f"  rendering {len(res.states)} frames ...")
        render_path(
            res,
            movie,
            fps=params["fps"],
            size=tuple(params["size"]),
            model=model,
            export_to=Path(d) / "series",
            **style,
        )
        files[f"figures/fig1_t1_path.{params['format']}"] = movie.read_bytes()
        if style["color_by"]:  # the still frames share the movie's colour range
            from ..io import read_path
            from ..render.movie import global_clim

            clim = global_clim(read_path(Path(d) / "series" / "t1.pvd"), style["color_by"])
            if clim is not None:
                style["clim"] = clim
        if params["frame"]:
            png = Path(d) / "frame.png"
            render_frame(
                Path(d) / "series" / "t1.pvd", None, png, size=tuple(params["size"]), **style
            )
            files["figures/fig1_barrier_frame.png"] = png.read_bytes()
        if params["tissue"]:
            png = Path(d) / "tissue.png"
            render_tissue(res.tissue(0), png, model=model, roles=res.roles, **style)
            files["figures/fig1_tissue.png"] = png.read_bytes()
    return Result({"frames": len(res.states), "format": params["format"]}, files=files)


def stage_paraview(params, inputs, ctx) -> Result:
    """ParaView files: the path as a .pvd series and the relaxed tissues as .vtu."""
    try:
        from .. import io as tio
    except ImportError as exc:  # pragma: no cover
        raise StageNotAvailable(f"ParaView export needs intercalate.io ({exc})") from exc
    files = {}
    written = []
    with tempfile.TemporaryDirectory(prefix="intercalate-export-") as d:
        k = 0
        if params["path"]:
            pv = inputs[0].value
            model = model_for(TissueSpec.from_dict(pv["spec"]))
            tio.write_path(Path(d) / "t1.pvd", pv["result"], model, time=params["time"])
            written.append("t1.pvd")
            k = 1
        for tr in inputs[k:]:
            tv = tr.value
            model = model_for(TissueSpec.from_dict(tv["spec"]))
            name = "tissue.vtu" if tv["spec"].get("mesh") else f"tissue_seed{tv['seed']}.vtu"
            tio.write(Path(d) / name, tv["tissue"], model=model)
            written.append(name)
        files.update(_read_dir(d, "paraview"))
    return Result({"files": written}, files=files)


# ------------------------------------------------------------------------------------------
# survey and statistics
# ------------------------------------------------------------------------------------------


def stage_survey(params, inputs, ctx) -> Result:
    """Every requested barrier of every tissue (parallel, resumable through its store)."""
    from ..survey import survey

    specs = [TissueSpec.from_dict(d) for d in params["specs"]]
    settings = SurveySettings.from_dict(params["settings"])
    edges = params["edges"]
    if edges == "all":
        edges_arg = None
    elif isinstance(edges, list) and all(isinstance(e, int) for e in edges):
        edges_arg = list(edges)
    else:
        by_key = {TissueSpec.from_dict(r.value["spec"]).key: r.value["tissue"] for r in inputs}
        edges_arg = {s.key: select_edges(by_key[s.key], edges) for s in specs}
    ex = ctx.executor
    table = survey(
        specs,
        edges_arg,
        settings,
        store=ctx.survey_store(),
        executor=ex,
        n_jobs=ctx.jobs if ex is None else None,
        task_fn=TASK,
        chunk_size=ctx.chunk_size,
        progress=ctx.progress,
    )
    cols = {k: np.asarray(v) for k, v in table.items()}
    status = cols.get("status", np.array([], dtype=str)).astype(str)
    counts = {s: int(np.sum(status == s)) for s in ("ok", "failed")}
    counts["flagged"] = table.summary.flagged  # rows with the flag set, as the summary says
    notes = []
    if counts["failed"]:
        notes.append(
            f"{counts['failed']} of {len(status)} transitions failed (refused flips "
            "or non-convergence); they are left out of the statistics"
        )
    return Result(
        {"table": cols, "n": int(len(status)), "counts": counts, "tissues": len(specs)}, notes=notes
    )


def _arrays(survey_value) -> dict:
    from ..analysis.barriers import survey_arrays

    return survey_arrays(survey_value["table"])


def stage_statistics(params, inputs, ctx) -> Result:
    """The barrier statistics (:func:`intercalate.analysis.paper.paper_numbers`): the
    exponential tail and c (all paths and clean single-T1 paths), the Q_S trend, lengths."""
    try:
        from ..analysis.paper import paper_numbers
        from ..analysis.topology import qs_statistics
    except ImportError as exc:
        raise StageNotAvailable(
            f"barrier statistics need intercalate.analysis.paper "
            f"(paper_numbers) and .topology ({exc})"
        ) from exc
    table = inputs[0].value["table"]
    a = _arrays(inputs[0].value)
    valid = a["valid"]
    n_valid = int(valid.sum())
    if n_valid < 10:
        raise RuntimeError(
            f"the barrier statistics need at least 10 valid barriers; the "
            f"survey has {n_valid} (make the tissues larger or add seeds)"
        )
    notes = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        num = paper_numbers(
            table, None, n_boot=params["n_boot"], n_sim=params["n_sim"], seed=params["seed"]
        )
        qs_scaled = qs_statistics(a["q_s"], a["du"], mask=valid, scale="mean", n_boot=0)
    for w in caught:
        msg = str(w.message)
        if msg not in notes:
            notes.append(msg)
    rep, qs, lengths, ldist = num["report"], num["qs"], num["vs_length"], num["lengths"]
    all_ = rep["all"]
    f, b = all_.fit, all_.bootstrap
    summary = {
        "n_paths": rep.n_paths,
        "n_valid": n_valid,
        "n_flagged": rep.n_flagged,
        "flagged_fraction": _num(num.get("flagged_fraction")),
        "mean_du": _num(f.mean),
        "c": _num(f.c),
        "c_ci": [_num(b.c_ci[0]), _num(b.c_ci[1])],
        "eps0": _num(f.eps0),
        "u_min": _num(f.u_min),
        "n_tail": int(f.n_tail),
        "n_zero": int(f.n_zero),
        "ks_pvalue": _num(all_.gof.ks_pvalue),
        "preferred": all_.comparison.preferred,
        "lr_pvalue": _num(all_.comparison.pvalue),
        "qs": {
            "q": qs.q.tolist(),
            "count": qs.count.tolist(),
            "mean": qs.mean.tolist(),
            "sem": qs.sem.tolist(),
            "mean_scaled": qs_scaled.mean.tolist(),
        },
        "spearman": _num(qs.spearman),
        "spearman_pvalue": _num(qs.spearman_pvalue),
        "decreasing": bool(qs.decreasing(min_count=10 if n_valid >= 300 else 3)),
        "length_exponent": _num(lengths.exponent),
        "length_exponent_se": _num(lengths.exponent_se),
        "length_r2": _num(lengths.r2),
        "L_mean": _num(ldist.mean),
        "L_std": _num(ldist.std),
        "L_skewness": _num(ldist.skewness),
        "L_ad_pvalue": _num(ldist.ad_pvalue),
    }
    if "clean" in rep.results:
        cf, cb = rep["clean"].fit, rep["clean"].bootstrap
        summary.update(
            c_clean=_num(cf.c),
            c_clean_ci=[_num(cb.c_ci[0]), _num(cb.c_ci[1])],
            mean_du_clean=_num(cf.mean),
            n_clean=int(cf.n),
        )
    text = str(rep) + "\n\nbarriers by Q_S = (6 - Z_S1) + (6 - Z_S2):\n" + qs.table() + "\n"
    return Result(
        {"summary": summary, "numbers": num, "text": text},
        notes=notes,
        files={"data/statistics.json": _json(summary), "data/statistics.txt": text.encode()},
    )


def stage_fig2b(params, inputs, ctx) -> Result:
    """Fig. 2(b): the barrier density with its exponential tail."""
    from ..analysis.figures import figure_2b

    a = _arrays(inputs[0].value)
    rep = inputs[1].value["numbers"]["report"]
    fig = figure_2b(a["du"], bootstrap=rep["all"].bootstrap, bins=params["bins"], mask=a["valid"])
    return Result({}, files={"figures/fig2b_barrier_density.png": _png(fig)})


def stage_fig2c(params, inputs, ctx) -> Result:
    """Fig. 2(c): p(Q_S, du) with the mean barrier per Q_S and the mean-field line
    (as ``gallery/plot_fig2c_qs_heatmap.py``)."""
    from ..analysis.figures import figure_2c

    a = _arrays(inputs[0].value)
    if "q_s" not in a:
        raise RuntimeError("the survey table has no Q_S (nor Z_S1, Z_S2) column")
    valid = a["valid"] & np.isfinite(a["q_s"])
    fig = figure_2c(a["q_s"], a["du"], bins=params["bins"], mask=valid)
    notes = []
    if params["meanfield"]:
        from ..meanfield import du_mf

        ax = fig.axes[0]
        mean = float(np.mean(a["du"][valid]))
        q_all = np.arange(int(np.min(a["q_s"][valid])), int(np.max(a["q_s"][valid])) + 1)
        q_line, mf = [], []
        for q in q_all:
            try:
                mf.append(float(du_mf(int(q), params["kappa"], params["p0"])))
                q_line.append(int(q))
            except ValueError as exc:  # no even split of this Q_S into polygons
                notes.append(f"no mean field at Q_S = {q}: {exc}")
        if q_line and mean > 0:
            y = np.asarray(mf) / mean
            top = ax.get_ylim()[1]
            ax.plot(q_line, y, "r:", lw=2.5, label=r"mean field $\Delta u_{\rm mf}(Q_S)$")
            ax.set_ylim(top=top)
            off = [(q, yy) for q, yy in zip(q_line, y, strict=True) if yy > top]
            if off:  # off-scale values: a marker on the frame, the value just above it
                ax.plot(
                    [q for q, _ in off],
                    [top] * len(off),
                    "r^",
                    ms=6,
                    clip_on=False,
                    label=r"mean field above the axis (value in $\langle\Delta\varepsilon\rangle$)",
                )
                for q, yy in off:
                    ax.annotate(
                        f"{yy:.0f}",
                        (q, top),
                        xytext=(0, 5),
                        textcoords="offset points",
                        ha="center",
                        va="bottom",
                        color="r",
                        fontsize="x-small",
                        annotation_clip=False,
                    )
            ax.legend(loc="upper right", fontsize="x-small", framealpha=0.85)
    return Result({}, notes=notes, files={"figures/fig2c_qs_barriers.png": _png(fig)})


def stage_edge_lengths(params, inputs, ctx) -> Result:
    """Edge lengths and du against L (the paper: the energy change is quadratic in L)."""
    from ..analysis.figures import figure_edge_lengths

    a = _arrays(inputs[0].value)
    fig = figure_edge_lengths(a["L"], a["du"], mask=a["valid"])
    return Result({}, files={"figures/edge_lengths.png": _png(fig)})


def stage_survey_csv(params, inputs, ctx) -> Result:
    """The survey table as CSV (one row per transition)."""
    import csv

    table = inputs[0].value["table"]
    skip = {"extra", "host", "finished_at"}
    names = [k for k in table if k not in skip]
    buf = _io.StringIO()
    w = csv.writer(buf)
    w.writerow(names)
    n = len(next(iter(table.values()))) if table else 0
    for i in range(n):
        w.writerow([_cell(table[k][i]) for k in names])
    return Result({"rows": n}, files={"data/survey.csv": buf.getvalue().encode()})


def _cell(v):
    if isinstance(v, (float, np.floating)):
        return "" if not np.isfinite(v) else f"{float(v):.12g}"
    if isinstance(v, np.generic):
        return v.item()
    return v


def stage_meanfield(params, inputs, ctx) -> Result:
    """Fig. 2(a): the four-cell mean field, with the survey's T1 traces rescaled by their own
    barriers (as ``gallery/plot_fig2a_meanfield.py``), and the mean barrier per Q_S against
    the mean field."""
    from ..meanfield import (
        compare_barriers,
        du_mf_cells,
        plot_barrier_vs_qs,
        plot_collapse,
        rescale_traces,
    )

    kappa, p0 = params["kappa"], params["p0"]
    q_lo, q_hi = params["q_s"]
    q_profiles = range(q_lo, q_hi + 1)
    traces, own = [], []
    table = None
    notes = []
    if inputs:
        t = inputs[0].value["table"]
        a = _arrays(inputs[0].value)
        ok = a["valid"] & np.isfinite(a.get("q_s", np.full(a["du"].shape, np.nan)))
        for extra, length, b in zip(t["extra"][ok], t["L"][ok], a["du"][ok], strict=True):
            ex = json.loads(extra or "null") or {}
            if "signed_length" in ex and "energy" in ex and length > 0 and b > 1e-3:
                # the survey's signed length is negative before the flip; the mean field's is
                # positive before it
                traces.append(
                    (
                        -np.asarray(ex["signed_length"], dtype=float),
                        np.asarray(ex["energy"], dtype=float),
                        float(length),
                    )
                )
                own.append(float(b))
        if ok.any():
            q_s = a["q_s"][ok].astype(int)
            per_edge = du_mf_cells(t["Z_E1"], t["Z_E2"], t["Z_S1"], t["Z_S2"], kappa, p0)[ok]
            q_rows = range(int(q_s.min()), int(q_s.max()) + 1)
            table = compare_barriers(
                q_s, a["du"][ok], kappa, p0, q_values=q_rows, du_mf_edges=per_edge
            )
    fig = _figure((11.0, 4.4))
    ax_a, ax_c = fig.subplots(1, 2)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plot_collapse(traces, ax_a, kappa, p0, q_s=q_profiles, barriers=own or None)
        if traces:
            scaled = rescale_traces(traces, own)
            x_grid = np.linspace(1.0, -1.0, 81)
            y_mean = np.mean([np.interp(x_grid, x[::-1], y[::-1]) for x, y in scaled], axis=0)
            ax_a.plot(x_grid, y_mean, "k-", lw=2.5, label=f"simulation, mean of {len(scaled)}")
            ax_a.set_ylim(-1.5, 3.0)
        plot_barrier_vs_qs(
            table, ax_c, kappa, p0, **({} if table is not None else {"q_s": range(q_lo, 5)})
        )
        if table is not None and table.du_mf_edges is not None:
            ax_c.plot(
                table.q_s, table.du_mf_edges, "s--", color="C1", ms=4, label="mean field per edge"
            )
            ax_c.set_yscale("symlog", linthresh=0.01)
    notes += sorted({str(w.message) for w in caught})
    ax_a.set_xlim(1.05, -1.05)
    ax_a.legend(frameon=False, fontsize=7, loc="upper left")
    ax_a.set_title(f"Fig. 2(a): {len(traces)} simulated traces over the mean field", fontsize=9)
    ax_c.legend(frameon=False, fontsize=7)
    ax_c.set_title("mean barrier per Q_S against the mean field", fontsize=9)
    summary: dict = {"traces": len(traces)}
    if table is not None:
        summary["table"] = {
            "q_s": table.q_s.tolist(),
            "du_mf": table.du_mf.tolist(),
            "du_mean": table.du_mean.tolist(),
            "count": table.count.tolist(),
        }
        summary["markdown"] = table.to_markdown()
    return Result(summary, notes=notes, files={"figures/fig2a_meanfield.png": _png(fig)})


def stage_aboav_weaire(params, inputs, ctx) -> Result:
    """Fig. S1: the Aboav-Weaire law of the relaxed tissues (pooled, and tissue by tissue)."""
    from ..analysis.figures import figure_s1
    from ..analysis.paper import aboav_weaire_of

    tissues = [r.value["tissue"] for r in inputs]
    aw, per = aboav_weaire_of(tissues, per_tissue=True)
    fig = figure_s1(aw)
    summary = {
        "a": _num(aw.a),
        "a_se": _num(aw.a_se),
        "mu2": _num(aw.mu2),
        "mu2_fit": _num(aw.mu2_fit),
        "r2": _num(aw.r2),
        "n": aw.n.tolist(),
        "m": aw.m.tolist(),
        "cells": int(len(aw.sides)),
        "mean_sides": _num(aw.mean_sides),
        "a_per_tissue": [_num(x.a) for x in per],
    }
    return Result(
        {**summary, "aw": aw, "aw_tissues": per},
        files={
            "figures/figS1_aboav_weaire.png": _png(fig),
            "data/figS1_aboav_weaire.json": _json(summary),
        },
    )


# ------------------------------------------------------------------------------------------
# migration models
# ------------------------------------------------------------------------------------------


def stage_barrier_model(params, inputs, ctx) -> Result:
    """The barrier density of the migration models: exponential, or the measured barriers."""
    if params["barriers"] == "exponential":
        return Result({"kind": "exponential", "eps0": float(params["eps0"])})
    a = _arrays(inputs[0].value)
    du = a["du"][a["valid"]]
    du = np.where(np.abs(du) <= 1e-8, 0.0, du)
    du = du[du >= 0]
    eps0 = inputs[1].value["summary"]["eps0"]
    return Result(
        {"kind": "measured", "values": du, "eps0": float(eps0)},
        notes=[
            f"migration models use the {du.size} measured barriers, with "
            f"eps0 = {eps0:.4g} from the exponential tail fit"
        ],
    )


def _density(bm: Mapping):
    from ..analysis.trap import EmpiricalBarriers, ExponentialBarriers

    if bm["kind"] == "exponential":
        return ExponentialBarriers(bm["eps0"])
    return EmpiricalBarriers(bm["values"], eps0=bm["eps0"])


def _model(bm: Mapping, x: float, b: float = 0.0):
    from ..analysis.sgr import SGRModel
    from ..analysis.trap import TrapModel

    dens = _density(bm)
    eps = float(x) * dens.eps0
    if b > 0:
        return SGRModel(eps, float(b) * dens.eps0, dens)
    return TrapModel(eps, dens)


def _tau(bm, x, b=0.0) -> float:
    if bm["kind"] == "exponential" and bm["eps0"] == 1.0:
        from ..analysis.sgr import sgr_caging_time
        from ..analysis.trap import trap_caging_time

        return float(trap_caging_time(x) if b == 0 else sgr_caging_time(x, b))
    return float(_model(bm, x, b).caging_time())


def stage_trap_correlation(params, inputs, ctx) -> Result:
    """Fig. 4(a): the trap model's stationary correlation C(t)."""
    bm = inputs[0].value
    t = np.geomspace(params["t_range"][0], params["t_range"][1], params["points"])
    fig = _figure((5.0, 3.8))
    ax = fig.add_subplot()
    curves, taus = {}, {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for x in params["x"]:
            m = _model(bm, x)
            c = np.asarray(m.correlation(t), dtype=float)
            curves[str(x)] = c
            taus[str(x)] = float(m.caging_time())
            (line,) = ax.semilogx(t, c, label=f"x = {x:g}")
            if params["kmc"]:
                from ..analysis.kmc import RegionsKMC

                kmc = RegionsKMC(m, int(params["kmc"]), seed=1).compute()
                tk = np.geomspace(max(t[0], 1e-1), min(t[-1], 1e3), 12)
                ck, err = kmc.correlation(tk)
                ax.errorbar(tk, ck, yerr=err, fmt="o", ms=3, color=line.get_color(), mfc="none")
    ax.axhline(np.exp(-1), color="k", lw=0.6, ls=":")
    ax.set_xlabel(r"$\omega_0 t$")
    ax.set_ylabel(r"$C(t)$")
    ax.set_ylim(0, 1.02)
    ax.set_title("Fig. 4(a): trap model" + (" (circles: KMC)" if params["kmc"] else ""), fontsize=9)
    ax.legend(fontsize=8, frameon=False)
    notes = sorted({str(w.message) for w in caught})
    return Result(
        {"t": t, "C": curves, "tau": taus, "kind": bm["kind"]},
        notes=notes,
        files={"figures/fig4a_trap_correlation.png": _png(fig)},
    )


def stage_caging_time(params, inputs, ctx) -> Result:
    """Fig. 4(b): caging time against x, trap model and SGR-like model for each b."""
    bm = inputs[0].value
    n = params["points"]
    x_trap = np.linspace(*params["x_range"], n)
    x_sgr = np.linspace(*params["sgr_x_range"], n)
    fig = _figure((5.0, 3.8))
    ax = fig.add_subplot()
    out: dict = {"x_trap": x_trap, "x_sgr": x_sgr}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tau_trap = np.array([_tau(bm, x) for x in x_trap])
        out["tau_trap"] = tau_trap
        ax.semilogy(x_trap, tau_trap, "k", lw=2, label="trap model (b = 0)")
        out["tau_sgr"] = {}
        for b in params["b"]:
            ctx.log(f"  caging time, b = {b:g} ({n} points) ...")
            tau = np.array([_tau(bm, x, b) for x in x_sgr])
            out["tau_sgr"][str(b)] = tau
            ax.semilogy(x_sgr, tau, label=rf"$b/\omega_0\epsilon_0$ = {b:g}")
        if params["inset"] and params["b"]:
            ins = ax.inset_axes([0.42, 0.42, 0.33, 0.3])
            b_in = np.geomspace(1e-4, 1.0, 17)
            tau_in = np.array([_tau(bm, 1.1, b) for b in b_in])
            ins.loglog(b_in, tau_in, "o-", ms=2.5, lw=1)
            fit = (b_in >= 1e-3) & (b_in <= 1e-1)
            slope, icpt = np.polyfit(np.log(b_in[fit]), np.log(tau_in[fit]), 1)
            ins.loglog(b_in[fit], np.exp(icpt) * b_in[fit] ** slope, "k--", lw=0.8)
            ins.set_title(rf"x = 1.1: $\tau\sim b^{{{slope:.2f}}}$", fontsize=7)
            ins.tick_params(labelsize=6)
            out["inset_slope"] = float(slope)
    ax.axvline(1.0, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel(r"$x = \epsilon/\epsilon_0$")
    ax.set_ylabel(r"$\omega_0 \tau$")
    ax.set_title("Fig. 4(b): caging time", fontsize=9)
    ax.legend(fontsize=7, frameon=False, loc="upper right")
    notes = sorted({str(w.message) for w in caught})
    return Result(out, notes=notes, files={"figures/fig4b_caging_time.png": _png(fig)})


def stage_walks(params, inputs, ctx) -> Result:
    """Fig. 4(c), 4(d): MSD and non-Gaussian parameter of caged random walks."""
    from ..analysis.walks import CagedWalk

    bm = inputs[0].value
    fig = _figure((9.0, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    rows = {}
    for i, x in enumerate(params["x"]):
        ctx.log(f"  walks at x = {x:g}: {params['tracks']} tracks of {params['frames']} frames")
        walk = CagedWalk(_model(bm, x, params["b"]), cage_size=params["cage_size"])
        d = walk.moments(params["tracks"], params["frames"], seed=params["seed"] + i)
        a2 = np.asarray(d.alpha2, dtype=float)
        (line,) = ax1.loglog(d.time, d.msd, label=f"x = {x:g}")
        ax1.loglog(d.time, walk.msd_exact(d.time), "--", color=line.get_color(), lw=0.7)
        ax2.semilogx(d.time, a2, color=line.get_color(), label=f"x = {x:g}")
        for ax in (ax1, ax2):
            ax.axvline(walk.tau, color=line.get_color(), lw=0.6, ls=":")
        k = int(np.nanargmax(a2)) if np.isfinite(a2).any() else 0
        rows[str(x)] = {
            "tau": walk.tau,
            "mean_lifetime": walk.mean_lifetime,
            "hop": walk.hop_size,
            "alpha2_peak_time": float(d.time[k]),
            "alpha2_peak": float(a2[k]),
            "time": d.time,
            "msd": d.msd,
            "alpha2": a2,
        }
    ax1.set_xlabel(r"$\omega_0 t$")
    ax1.set_ylabel("MSD")
    ax1.legend(fontsize=8, frameon=False)
    ax2.set_xlabel(r"$\omega_0 t$")
    ax2.set_ylabel(r"$\alpha_2$")
    model = "SGR-like" if params["b"] > 0 else "trap"
    fig.suptitle(f"Fig. 4(c), 4(d): caged walks, {model} model, b = {params['b']:g}", fontsize=9)
    return Result({"walks": rows, "b": params["b"]}, files={"figures/fig4cd_walks.png": _png(fig)})


def stage_tau_contour(params, inputs, ctx) -> Result:
    """Fig. S3: contour of log10 tau(x, b) of the SGR-like model."""
    from ..survey.progress import Progress

    bm = inputs[0].value
    nx, nb = params["resolution"]
    xs = np.linspace(*params["x_range"], nx)
    bs = np.geomspace(*params["b_range"], nb)
    tau = np.empty((nb, nx))
    bar = Progress(nb * nx, desc="tau(x, b)", enabled=ctx.progress)
    try:
        for i, b in enumerate(bs):
            for j, x in enumerate(xs):
                tau[i, j] = _tau(bm, x, b)
            bar.update(nx)
    finally:
        bar.close()
    X, B = np.meshgrid(xs, bs)
    fig = _figure((5.0, 3.8))
    ax = fig.add_subplot()
    lt = np.log10(tau)
    cs = ax.contourf(X, B, lt, levels=20, cmap="viridis")
    levels = [v for v in (0.5, 1, 1.5, 2, 3) if np.nanmin(lt) < v < np.nanmax(lt)]
    if levels:
        lines = ax.contour(X, B, lt, levels=levels, colors="w", linewidths=0.6)
        ax.clabel(lines, fmt="%g", fontsize=7)
    ax.set_yscale("log")
    ax.set_xlabel(r"$x = \epsilon/\epsilon_0$")
    ax.set_ylabel(r"$b/\omega_0\epsilon_0$")
    ax.set_title(f"Fig. S3: log10 tau ({nx} x {nb} grid)", fontsize=9)
    fig.colorbar(cs, ax=ax, label=r"$\log_{10}\,\omega_0\tau$")
    return Result(
        {"x": xs, "b": bs, "tau": tau}, files={"figures/figS3_tau_contour.png": _png(fig)}
    )


# ------------------------------------------------------------------------------------------
# sweep
# ------------------------------------------------------------------------------------------


def stage_sweep(params, inputs, ctx) -> Result:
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
    fig = _figure((9.0, 3.6))
    ax1, ax2 = fig.subplots(1, 2)
    x = np.array([float(r["value"]) for r in rows])
    mean = np.array([r["mean_du"] or np.nan for r in rows], dtype=float)
    c = np.array([r["c"] or np.nan for r in rows], dtype=float)
    lo = np.array([r["c_lo"] or np.nan for r in rows], dtype=float)
    hi = np.array([r["c_hi"] or np.nan for r in rows], dtype=float)
    ax1.plot(x, mean, "o-")
    ax1.set_xlabel(name)
    ax1.set_ylabel(r"$\langle\Delta\varepsilon\rangle$")
    ax1.set_yscale("log" if np.all(mean > 0) else "linear")
    ax2.errorbar(x, c, yerr=[np.abs(c - lo), np.abs(hi - c)], fmt="o-", capsize=2)
    ax2.axhline(1.18, color="C3", ls=":", lw=1, label="paper: c = 1.18")
    ax2.set_xlabel(name)
    ax2.set_ylabel("c")
    ax2.legend(frameon=False, fontsize="small")
    import csv

    buf = _io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    return Result(
        {"parameter": name, "rows": rows},
        files={"figures/sweep.png": _png(fig), "data/sweep.csv": buf.getvalue().encode()},
    )


def stage_report(params, inputs, ctx) -> Result:
    """report.md and report.html (see :mod:`intercalate.scene.report`)."""
    from .report import build_report

    md, html = build_report(params, inputs)
    return Result(
        {"sections": len(inputs)}, files={"report.md": md.encode(), "report.html": html.encode()}
    )


def stage_dynamics(params, inputs, ctx) -> Result:
    """Brownian / active dynamics of a relaxed tissue (:mod:`intercalate.dynamics`)."""
    from .dynamics_stage import run_dynamics_stage

    return run_dynamics_stage(params, inputs, ctx)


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
    "caging_time": (stage_caging_time, 1, "Fig. 4(b) caging time"),
    "walks": (stage_walks, 1, "Fig. 4(c), 4(d) caged walks"),
    "tau_contour": (stage_tau_contour, 1, "Fig. S3 tau(x, b) contour"),
    "sweep": (stage_sweep, 1, "sweep summary"),
    "report": (stage_report, 1, "report (Markdown, HTML)"),
    "dynamics": (stage_dynamics, 1, "Brownian / active dynamics: observables, series, movie"),
}

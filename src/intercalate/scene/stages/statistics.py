"""Stages of the barrier survey and its statistics: the survey, the statistics, Fig. 2(a)-(c),
edge lengths, Fig. S1, the survey table as CSV."""

from __future__ import annotations

import io as _io
import json
import warnings
from typing import Any

import numpy as np

from ...recipe import TissueSpec, select_edges
from ...task import SurveySettings
from .base import TASK, Context, Result, StageNotAvailable, finite_or_none, json_bytes, png

__all__ = [
    "LOCAL_COLUMNS",
    "stage_aboav_weaire",
    "stage_edge_lengths",
    "stage_fig2b",
    "stage_fig2c",
    "stage_meanfield",
    "stage_statistics",
    "stage_survey",
    "stage_survey_csv",
    "survey_arrays_of",
    "survey_result",
]


def stage_survey(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Every requested barrier of every tissue (parallel, resumable through its store)."""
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
    return survey_result(specs, edges_arg, settings, ctx.survey_store(), ctx)


def survey_result(
    specs: list[TissueSpec], edges: Any, settings: SurveySettings, store: str | None, ctx: Context
) -> Result:
    """A survey stage's result: the survey of ``specs`` into ``store`` (rows it holds are
    read, the others computed), its table as columns and its status counts.

    Parameters
    ----------
    specs : list of TissueSpec
    edges : None, list, mapping or callable
        As :func:`intercalate.survey.survey`.
    settings : SurveySettings
    store : str or None
        The SQLite store (``None``: in memory).
    ctx : Context

    Returns
    -------
    Result
        ``value``: ``table`` (column arrays), ``n``, ``counts`` (``ok``, ``failed``,
        ``flagged``), ``tissues``, and with ``settings.local_rtol`` ``local``
        (:func:`intercalate.task.local_summary` of its rows; the report states it).
    """
    from ...survey import survey

    ex = ctx.executor
    table = survey(
        specs,
        edges,
        settings,
        store=store,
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
    value = {"table": cols, "n": int(len(status)), "counts": counts, "tissues": len(specs)}
    if table.summary.local:  # barriers from local patches: how, in the survey summary's words
        value["local"] = table.summary.local
    return Result(value, notes=notes)


def survey_arrays_of(survey_value: dict) -> dict:
    """The analysis arrays of a survey stage's value (see
    :func:`intercalate.analysis.barriers.survey_arrays`)."""
    from ...analysis.barriers import survey_arrays

    return survey_arrays(survey_value["table"])


def stage_statistics(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """The barrier statistics (:func:`intercalate.analysis.paper.paper_numbers`): the
    exponential tail and c (all paths and clean single-T1 paths), the Q_S trend, lengths."""
    try:
        from ...analysis.paper import paper_numbers
        from ...analysis.topology import qs_statistics
    except ImportError as exc:
        raise StageNotAvailable(
            f"barrier statistics need intercalate.analysis.paper "
            f"(paper_numbers) and .topology ({exc})"
        ) from exc
    table = inputs[0].value["table"]
    a = survey_arrays_of(inputs[0].value)
    valid = a["valid"]
    n_valid = int(valid.sum())
    if n_valid < 10:
        raise RuntimeError(
            f"the barrier statistics need at least 10 valid barriers; the "
            f"survey has {n_valid} (make the tissues larger or add seeds)"
        )
    # the survey's notes (transitions that failed and are left out), which the report reads
    # from here
    notes = list(inputs[0].notes)
    local = inputs[0].value.get("local")  # how local barriers were computed (the report says)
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
        "flagged_fraction": finite_or_none(num.get("flagged_fraction")),
        "mean_du": finite_or_none(f.mean),
        "c": finite_or_none(f.c),
        "c_ci": [finite_or_none(b.c_ci[0]), finite_or_none(b.c_ci[1])],
        "eps0": finite_or_none(f.eps0),
        "u_min": finite_or_none(f.u_min),
        "n_tail": int(f.n_tail),
        "n_zero": int(f.n_zero),
        "ks_pvalue": finite_or_none(all_.gof.ks_pvalue),
        "preferred": all_.comparison.preferred,
        "lr_pvalue": finite_or_none(all_.comparison.pvalue),
        "qs": {
            "q": qs.q.tolist(),
            "count": qs.count.tolist(),
            "mean": qs.mean.tolist(),
            "sem": qs.sem.tolist(),
            "mean_scaled": qs_scaled.mean.tolist(),
        },
        "spearman": finite_or_none(qs.spearman),
        "spearman_pvalue": finite_or_none(qs.spearman_pvalue),
        "decreasing": bool(qs.decreasing(min_count=10 if n_valid >= 300 else 3)),
        "length_exponent": finite_or_none(lengths.exponent),
        "length_exponent_se": finite_or_none(lengths.exponent_se),
        "length_r2": finite_or_none(lengths.r2),
        "L_mean": finite_or_none(ldist.mean),
        "L_std": finite_or_none(ldist.std),
        "L_skewness": finite_or_none(ldist.skewness),
        "L_ad_pvalue": finite_or_none(ldist.ad_pvalue),
    }
    if "clean" in rep.results:
        cf, cb = rep["clean"].fit, rep["clean"].bootstrap
        summary.update(
            c_clean=finite_or_none(cf.c),
            c_clean_ci=[finite_or_none(cb.c_ci[0]), finite_or_none(cb.c_ci[1])],
            mean_du_clean=finite_or_none(cf.mean),
            n_clean=int(cf.n),
        )
    text = str(rep) + "\n\nbarriers by Q_S = (6 - Z_S1) + (6 - Z_S2):\n" + qs.table() + "\n"
    if local:
        summary["local"] = local
        text = local + "\n\n" + text
    return Result(
        {"summary": summary, "numbers": num, "text": text},
        notes=notes,
        files={"data/statistics.json": json_bytes(summary), "data/statistics.txt": text.encode()},
    )


def stage_fig2b(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. 2(b): the barrier density with its exponential tail."""
    from ...render.figures.barriers import figure_2b

    a = survey_arrays_of(inputs[0].value)
    rep = inputs[1].value["numbers"]["report"]
    fig = figure_2b(a["du"], bootstrap=rep["all"].bootstrap, bins=params["bins"], mask=a["valid"])
    return Result({}, files={"figures/fig2b_barrier_density.png": png(fig)})


def stage_fig2c(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. 2(c): p(Q_S, du) with the mean barrier per Q_S and the mean-field line
    (as ``gallery/plot_fig2c_qs_heatmap.py``)."""
    from ...render.figures.barriers import figure_2c

    a = survey_arrays_of(inputs[0].value)
    if "q_s" not in a:
        raise RuntimeError("the survey table has no Q_S (nor Z_S1, Z_S2) column")
    valid = a["valid"] & np.isfinite(a["q_s"])
    fig = figure_2c(a["q_s"], a["du"], bins=params["bins"], mask=valid)
    notes = []
    if params["meanfield"]:
        from ...meanfield import du_mf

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
            from ...render.figures.meanfield import draw_meanfield_line

            draw_meanfield_line(ax, q_line, np.asarray(mf) / mean)
    return Result({}, notes=notes, files={"figures/fig2c_qs_barriers.png": png(fig)})


def stage_edge_lengths(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Edge lengths and du against L (the paper: the energy change is quadratic in L)."""
    from ...render.figures.barriers import figure_edge_lengths

    a = survey_arrays_of(inputs[0].value)
    fig = figure_edge_lengths(a["L"], a["du"], mask=a["valid"])
    return Result({}, files={"figures/edge_lengths.png": png(fig)})


#: The ``extra`` fields of a local-patch barrier that the survey CSV adds as columns.
LOCAL_COLUMNS = ("local_whole", "local_reason", "local_error", "local_rings", "local_raw")


def stage_survey_csv(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """The survey table as CSV (one row per transition); barriers from local patches add
    :data:`LOCAL_COLUMNS` (from the rows' ``extra``)."""
    import csv

    table = inputs[0].value["table"]
    skip = {"extra", "host", "finished_at"}
    names = [k for k in table if k not in skip]
    n = len(next(iter(table.values()))) if table else 0
    local = []
    if inputs[0].value.get("local") and "extra" in table:
        extras = [json.loads(x) if isinstance(x, str) and x else {} for x in table["extra"]]
        local = [[x.get(k) for k in LOCAL_COLUMNS] for x in extras]
    buf = _io.StringIO()
    w = csv.writer(buf)
    w.writerow(names + (list(LOCAL_COLUMNS) if local else []))
    for i in range(n):
        w.writerow(
            [csv_cell(v) for v in [*(table[k][i] for k in names), *(local[i] if local else [])]]
        )
    return Result({"rows": n}, files={"data/survey.csv": buf.getvalue().encode()})


def csv_cell(v: Any) -> object:
    """A table value as a CSV cell."""
    if isinstance(v, (float, np.floating)):
        return "" if not np.isfinite(v) else f"{float(v):.12g}"
    if isinstance(v, np.generic):
        return v.item()
    return v


def stage_meanfield(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. 2(a): the four-cell mean field, with the survey's T1 traces rescaled by their own
    barriers (as ``gallery/plot_fig2a_meanfield.py``), and the mean barrier per Q_S against
    the mean field."""
    from ...meanfield import compare_barriers, du_mf_cells
    from ...render.figures.meanfield import figure_2a

    kappa, p0 = params["kappa"], params["p0"]
    q_lo, q_hi = params["q_s"]
    q_profiles = range(q_lo, q_hi + 1)
    traces, own = [], []
    table = None
    notes = []
    if inputs:
        t = inputs[0].value["table"]
        a = survey_arrays_of(inputs[0].value)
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
    fig, drawn = figure_2a(traces, own, table, kappa, p0, q_profiles, q_lo)
    notes += drawn
    summary: dict = {"traces": len(traces)}
    if table is not None:
        summary["table"] = {
            "q_s": table.q_s.tolist(),
            "du_mf": table.du_mf.tolist(),
            "du_mean": table.du_mean.tolist(),
            "count": table.count.tolist(),
        }
        summary["markdown"] = table.to_markdown()
    return Result(summary, notes=notes, files={"figures/fig2a_meanfield.png": png(fig)})


def stage_aboav_weaire(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. S1: the Aboav-Weaire law of the relaxed tissues (pooled, and tissue by tissue)."""
    from ...analysis.paper import aboav_weaire_of
    from ...render.figures.barriers import figure_s1

    tissues = [r.value["tissue"] for r in inputs]
    aw, per = aboav_weaire_of(tissues, per_tissue=True)
    fig = figure_s1(aw)
    summary = {
        "a": finite_or_none(aw.a),
        "a_se": finite_or_none(aw.a_se),
        "mu2": finite_or_none(aw.mu2),
        "mu2_fit": finite_or_none(aw.mu2_fit),
        "r2": finite_or_none(aw.r2),
        "n": aw.n.tolist(),
        "m": aw.m.tolist(),
        "cells": int(len(aw.sides)),
        "mean_sides": finite_or_none(aw.mean_sides),
        "a_per_tissue": [finite_or_none(x.a) for x in per],
    }
    return Result(
        {**summary, "aw": aw, "aw_tissues": per},
        files={
            "figures/figS1_aboav_weaire.png": png(fig),
            "data/figS1_aboav_weaire.json": json_bytes(summary),
        },
    )

"""The stages of a scene's ``[sweep]``: the :class:`~intercalate.survey.sweep.Sweep` run, each
point's survey read from its store, and the summary (CSV, figure).

``sweep_run`` runs the scene's compiled sweep (:func:`intercalate.scene.sweeps.scene_sweep`)
into the sweep store (``ctx.sweep_store()``): every barrier of every point, and a tissue row
of every tissue, through :func:`intercalate.survey.survey`, resumable. ``sweep_point`` is one
point's survey table, read from that store (the rows are there; any that are not, because
the store was moved, say, are computed by the same survey). ``sweep`` puts the points side by
side: the per-point barrier statistics (``c``, the ``Q_S`` trend) beside the sweep's own
summary (the mean over tissues with its error, floppy tissues, energy, shape index, ``G``).
"""

from __future__ import annotations

import csv
import io as _io
import math
from typing import Any

from ...keys import plain
from .base import Context, Result, png
from .statistics import survey_result

__all__ = ["SWEEP_COLUMNS", "stage_sweep", "stage_sweep_point", "stage_sweep_run"]


def _sweep(params: dict):
    from ...survey.sweep import Sweep

    return Sweep.from_dict(params["sweep"])


def stage_sweep_run(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Run (or resume) the scene's :class:`~intercalate.survey.sweep.Sweep` into its store.

    Parameters
    ----------
    params : dict
        ``sweep`` (:meth:`~intercalate.survey.sweep.Sweep.to_dict`) and ``tasks`` (the
        versioned task names, for the cache key).
    inputs : list of Result
        None.
    ctx : Context
        ``ctx.sweep_store()`` is the store.

    Returns
    -------
    Result
        ``value``: ``records`` (one
        :meth:`~intercalate.survey.sweep_results.PointSummary.as_dict` per sweep point),
        ``surveys`` (``computed`` and ``reused`` rows of each survey the run made),
        ``store`` and ``text`` (the plain-text table); with ``local_rtol`` settings,
        ``local`` (:func:`intercalate.task.local_summary` of each barrier survey).
    """
    sw = _sweep(params)
    ex = ctx.executor
    res = sw.run(
        ctx.sweep_store(),
        executor=ex,
        n_jobs=ctx.jobs if ex is None else None,
        chunk_size=ctx.chunk_size,
        progress=ctx.progress,
    )
    surveys = [
        {"rows": s.rows, "computed": s.computed, "reused": s.reused, "failed": s.failed}
        for s in res.surveys
    ]
    computed = sum(s["computed"] for s in surveys)
    reused = sum(s["reused"] for s in surveys)
    ctx.log(f"  sweep: computed {computed} rows, reused {reused} from {ctx.sweep_store()}")
    value = {
        "records": [_plain_record(r) for r in res.records()],
        "surveys": surveys,
        "store": str(ctx.sweep_store()),
        "text": res.text(),
    }
    local = [s.local for s in res.surveys if s.local]
    if local:  # barriers from local patches: how (intercalate.task.local_summary)
        value["local"] = local
    return Result(value)


def _plain_record(r: dict) -> dict:
    out = {}
    for k, v in plain(r).items():
        out[k] = None if isinstance(v, float) and not math.isfinite(v) else v
    return out


def stage_sweep_point(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """One sweep point's survey table (the value of a ``survey`` stage), from the sweep store.

    Parameters
    ----------
    params : dict
        ``sweep`` (:meth:`~intercalate.survey.sweep.Sweep.to_dict`), ``point`` (its index)
        and ``task``.
    inputs : list of Result
        The ``sweep_run`` result (it filled the store).
    ctx : Context

    Returns
    -------
    Result
        As :func:`intercalate.scene.stages.statistics.stage_survey`.
    """
    sw = _sweep(params)
    p = sw.points[int(params["point"])]
    edges = sw.edges_for if sw.selects_edges else None
    return survey_result(list(p.specs), edges, p.settings, ctx.sweep_store(), ctx)


#: Columns of ``data/sweep.csv``: the per-point barrier statistics (``c`` with its 95%
#: interval, the fraction of zero barriers and the Spearman coefficient of the ``Q_S``
#: trend, from the ``statistics`` stage; empty when the sweep computes no barriers), then
#: the sweep's summary of the point (:class:`~intercalate.survey.sweep_results.PointSummary`:
#: ``point_mean_du`` and ``point_se_du`` over tissues with the sweep's zero tolerance, and
#: the relaxed tissues).
SWEEP_COLUMNS = (
    "value", "mean_du", "c", "c_lo", "c_hi", "n_valid", "zero_fraction", "spearman",
    "point_mean_du", "point_se_du", "energy_per_cell", "shape_index", "n_floppy", "mean_G",
    "n_failed", "n_missing",
)  # fmt: skip


def _row(value: Any, stats: dict | None, rec: dict) -> dict:
    row = dict.fromkeys(SWEEP_COLUMNS)
    row["value"] = value
    if stats is not None:
        row.update(
            mean_du=stats["mean_du"],
            c=stats["c"],
            c_lo=stats["c_ci"][0],
            c_hi=stats["c_ci"][1],
            n_valid=stats["n_valid"],
            zero_fraction=stats["n_zero"] / stats["n_valid"] if stats["n_valid"] else None,
            spearman=stats["spearman"],
        )
    else:
        row.update(mean_du=rec["mean_du"], n_valid=rec["n_valid"], zero_fraction=rec["frac_zero"])
    row.update(
        point_mean_du=rec["mean_du"],
        point_se_du=rec["se_du"],
        energy_per_cell=rec["energy_per_cell"],
        shape_index=rec["shape_index"],
        n_floppy=rec["n_floppy"],
        mean_G=rec["mean_G"],
        n_failed=rec["counts"]["failed"],
        n_missing=rec["counts"]["missing"],
    )
    return row


def stage_sweep(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """The swept parameter against <du>, c and the fraction of vanishing barriers.

    Parameters
    ----------
    params : dict
        ``parameter``, ``values``, ``points`` (the sweep point of each value) and
        ``statistics`` (whether the statistics stages follow the ``sweep_run`` input).
    inputs : list of Result
        The ``sweep_run`` result, then (with ``statistics``) one ``statistics`` result per
        value.
    ctx : Context

    Returns
    -------
    Result
        ``value``: ``parameter`` and ``rows`` (:data:`SWEEP_COLUMNS`), and ``local`` as the
        ``sweep_run``'s; files ``figures/sweep.png`` and ``data/sweep.csv``.
    """
    values = params["values"]
    records = inputs[0].value["records"]
    stats = [r.value["summary"] for r in inputs[1:]] if params["statistics"] else None
    rows = [
        _row(v, None if stats is None else stats[i], records[params["points"][i]])
        for i, v in enumerate(values)
    ]
    name = params["parameter"]
    from ...render.figures.sweep import figure_sweep

    fig = figure_sweep(name, rows)
    buf = _io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(SWEEP_COLUMNS))
    w.writeheader()
    w.writerows(rows)
    value = {"parameter": name, "rows": rows}
    if inputs[0].value.get("local"):
        value["local"] = list(inputs[0].value["local"])
    return Result(
        value,
        files={"figures/sweep.png": png(fig), "data/sweep.csv": buf.getvalue().encode()},
    )

"""Stages of the migration models: the barrier density, Fig. 4(a)-(d), Fig. S3."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from .base import Context, Result, png
from .statistics import survey_arrays_of

__all__ = [
    "stage_barrier_model",
    "stage_caging_time",
    "stage_tau_contour",
    "stage_trap_correlation",
    "stage_walks",
    "walk_set",
]


def stage_barrier_model(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """The barrier density of the migration models: exponential, or the measured barriers."""
    if params["barriers"] == "exponential":
        return Result({"kind": "exponential", "eps0": float(params["eps0"])})
    a = survey_arrays_of(inputs[0].value)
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
    from ...analysis.trap import EmpiricalBarriers, ExponentialBarriers

    if bm["kind"] == "exponential":
        return ExponentialBarriers(bm["eps0"])
    return EmpiricalBarriers(bm["values"], eps0=bm["eps0"])


def _model(bm: Mapping, x: float, b: float = 0.0):
    from ...analysis.sgr import SGRModel
    from ...analysis.trap import TrapModel

    dens = _density(bm)
    eps = float(x) * dens.eps0
    if b > 0:
        return SGRModel(eps, float(b) * dens.eps0, dens)
    return TrapModel(eps, dens)


def _tau(bm, x, b=0.0) -> float:
    if bm["kind"] == "exponential" and bm["eps0"] == 1.0:
        from ...analysis.sgr import sgr_caging_time
        from ...analysis.trap import trap_caging_time

        return float(trap_caging_time(x) if b == 0 else sgr_caging_time(x, b))
    return float(_model(bm, x, b).caging_time())


def stage_trap_correlation(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. 4(a): the trap model's stationary correlation C(t)."""
    from ...render.figures.migration import figure_4a

    bm = inputs[0].value
    t = np.geomspace(params["t_range"][0], params["t_range"][1], params["points"])
    curves, taus, kmc_points = {}, {}, {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for x in params["x"]:
            m = _model(bm, x)
            c = np.asarray(m.correlation(t), dtype=float)
            curves[str(x)] = c
            taus[str(x)] = float(m.caging_time())
            if params["kmc"]:
                from ...analysis.kmc import RegionsKMC

                kmc = RegionsKMC(m, int(params["kmc"]), seed=1).compute()
                tk = np.geomspace(max(t[0], 1e-1), min(t[-1], 1e3), 12)
                ck, err = kmc.correlation(tk)
                kmc_points[str(x)] = (tk, ck, err)
        fig = figure_4a(t, curves, kmc_points or None)
    notes = sorted({str(w.message) for w in caught})
    return Result(
        {"t": t, "C": curves, "tau": taus, "kind": bm["kind"]},
        notes=notes,
        files={"figures/fig4a_trap_correlation.png": png(fig)},
    )


def stage_caging_time(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. 4(b): caging time against x, trap model and SGR-like model for each b."""
    from ...render.figures.migration import figure_4b

    bm = inputs[0].value
    n = params["points"]
    x_trap = np.linspace(*params["x_range"], n)
    x_sgr = np.linspace(*params["sgr_x_range"], n)
    out: dict = {"x_trap": x_trap, "x_sgr": x_sgr}
    inset = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tau_trap = np.array([_tau(bm, x) for x in x_trap])
        out["tau_trap"] = tau_trap
        out["tau_sgr"] = {}
        for b in params["b"]:
            ctx.log(f"  caging time, b = {b:g} ({n} points) ...")
            out["tau_sgr"][str(b)] = np.array([_tau(bm, x, b) for x in x_sgr])
        if params["inset"] and params["b"]:
            b_in = np.geomspace(1e-4, 1.0, 17)
            tau_in = np.array([_tau(bm, 1.1, b) for b in b_in])
            fit = (b_in >= 1e-3) & (b_in <= 1e-1)
            slope, icpt = np.polyfit(np.log(b_in[fit]), np.log(tau_in[fit]), 1)
            out["inset_slope"] = float(slope)
            out["inset"] = {"b": b_in, "tau": tau_in, "fit": fit, "intercept": float(icpt)}
            inset = (b_in, tau_in, fit, slope, icpt)
        fig = figure_4b(x_trap, tau_trap, x_sgr, out["tau_sgr"], inset)
    notes = sorted({str(w.message) for w in caught})
    return Result(out, notes=notes, files={"figures/fig4b_caging_time.png": png(fig)})


def walk_set(bm: Mapping, xs: Any, params: Mapping, seed: int, ctx: Context) -> dict:
    """Caged walks at each ``x`` of ``xs`` (same ``b``, tracks, frames): ``{str(x): row}``.

    Each row holds ``tau``, ``mean_lifetime``, ``hop``, the ``alpha2`` peak (time and value)
    and the curves ``time``, ``msd``, ``msd_exact`` (the renewal process's closed form) and
    ``alpha2``; the walks at the ``i``-th ``x`` use ``seed + i``.
    """
    from ...analysis.walks import CagedWalk

    rows = {}
    for i, x in enumerate(xs):
        ctx.log(f"  walks at x = {x:g}: {params['tracks']} tracks of {params['frames']} frames")
        walk = CagedWalk(_model(bm, x, params["b"]), cage_size=params["cage_size"])
        d = walk.moments(params["tracks"], params["frames"], seed=seed + i)
        a2 = np.asarray(d.alpha2, dtype=float)
        k = int(np.nanargmax(a2)) if np.isfinite(a2).any() else 0
        rows[str(x)] = {
            "tau": walk.tau,
            "mean_lifetime": walk.mean_lifetime,
            "hop": walk.hop_size,
            "alpha2_peak_time": float(d.time[k]),
            "alpha2_peak": float(a2[k]),
            "time": d.time,
            "msd": d.msd,
            "msd_exact": np.asarray(walk.msd_exact(d.time), dtype=float),
            "alpha2": a2,
        }
    return rows


def stage_walks(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. 4(c), 4(d): MSD and non-Gaussian parameter of caged random walks.

    Two sets at the same ``b``: the walks at ``x`` (the paper's parameters) and at
    ``shift_x`` (where the caging times differ); and the caging times at the smallest and
    largest ``x`` for each ramp of ``scan_b`` (how small ``b`` must be for the first set to
    shift).
    """
    from ...render.figures.migration import figure_4cd

    bm = inputs[0].value
    xs = list(params["x"])
    rows = walk_set(bm, xs, params, params["seed"], ctx)
    shift_x = list(params.get("shift_x") or [])
    shift = walk_set(bm, shift_x, params, params["seed"] + len(xs), ctx) if shift_x else {}
    scan = {"x": [min(xs), max(xs)], "b": [], "tau": []}
    if len(xs) >= 2:
        for b in params.get("scan_b") or []:
            ctx.log(f"  caging times at x = {min(xs):g}, {max(xs):g} for b = {b:g} ...")
            scan["b"].append(float(b))
            scan["tau"].append([_tau(bm, x, b) for x in scan["x"]])
    sets = [(f"the paper's x, b = {params['b']:g}", rows)]
    if shift:
        sets.append((f"x where the caging times differ, b = {params['b']:g}", shift))
    fig = figure_4cd(sets, params["b"])
    return Result(
        {"walks": rows, "shift": shift, "scan": scan, "b": params["b"]},
        files={"figures/fig4cd_walks.png": png(fig)},
    )


def stage_tau_contour(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. S3: contour of log10 tau(x, b) of the SGR-like model."""
    from ...survey.progress import Progress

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
    from ...render.figures.migration import figure_s3

    fig = figure_s3(xs, bs, tau)
    return Result({"x": xs, "b": bs, "tau": tau}, files={"figures/figS3_tau_contour.png": png(fig)})

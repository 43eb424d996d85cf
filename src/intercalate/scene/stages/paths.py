"""Stages of one tissue and one path: the relaxed tissue, the T1 path, Fig. 1 (trace and
rendering), the ParaView files."""

from __future__ import annotations

import tempfile
from pathlib import Path

from ...recipe import TissueSpec, model_for, relax, select_edges
from ...task import SurveySettings
from .base import Context, Result, StageNotAvailable, json_bytes, png, read_dir

__all__ = [
    "render_modules",
    "stage_paraview",
    "stage_path",
    "stage_render",
    "stage_tissue",
    "stage_trace",
]


def stage_tissue(params: dict, inputs: list[Result], ctx: Context) -> Result:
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


def stage_path(params: dict, inputs: list[Result], ctx: Context) -> Result:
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


def stage_trace(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. 1: the energy trace of the path (CSV + PNG)."""
    from ...io.csv import write as write_trace

    pv = inputs[0].value
    res = pv["result"]
    with tempfile.TemporaryDirectory(prefix="intercalate-trace-") as d:
        write_trace(Path(d) / "trace.csv", res)
        csv_bytes = (Path(d) / "trace.csv").read_bytes()
    try:
        from ...render.trace import plot_energy_trace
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
            "data/fig1_path.json": json_bytes(
                {**pv["summary"], "edge": pv["edge"], "seed": pv["seed"]}
            ),
            "figures/fig1_trace.png": png(fig),
        },
    )


def render_modules() -> tuple:
    """``render_path``, ``render_frame``, ``render_tissue`` (StageNotAvailable without them)."""
    try:
        from ...render import render_frame, render_path, render_tissue
    except ImportError as exc:
        raise StageNotAvailable(
            f"rendering needs intercalate.render (render_path, render_frame, render_tissue): {exc}"
        ) from exc
    return render_path, render_frame, render_tissue


def stage_render(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Fig. 1: the path rendered (movie, the barrier frame, the relaxed tissue)."""
    render_path, render_frame, render_tissue = render_modules()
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
            from ...io import read_path
            from ...render.movie import global_clim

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


def stage_paraview(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """ParaView files: the path as a .pvd series and the relaxed tissues as .vtu."""
    try:
        from ... import io as tio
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
        files.update(read_dir(d, "paraview"))
    return Result({"files": written}, files=files)

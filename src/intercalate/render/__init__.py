"""Off-screen rendering of tissues and T1 paths (pyvista + matplotlib), from exported files.

* :func:`render_tissue` -- a tissue or snapshot (``.vtu``) to PNG, coloured by a cell
  quantity, with the box, the transition's four cells and the shrinking edge;
* :func:`render_path` -- a path (``.pvd`` series, or a ``T1Result`` exported first) to GIF or
  MP4, the energy trace beside or below with a moving marker;
* :func:`plot_energy_trace` -- the Fig. 1-style energy trace (matplotlib);
* :func:`ensure_offscreen` -- the off-screen set-up (EGL, else OSMesa), probed safely.

The renderer reads what :mod:`intercalate.io` wrote and never the other way round. The
command line (``intercalate render``) is :func:`main`; until ``cli.py`` mounts it, run
``python -m intercalate.render ...``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

# Everything is imported on first use, so that `import intercalate.render` stays cheap and
# `python -m intercalate.render.backend` does not import its own module twice.
_LAZY = {
    "RenderBackendError": "backend",
    "ensure_offscreen": "backend",
    "PathFrames": "movie",
    "render_path": "movie",
    "write_movie": "movie",
    "Style": "tissue",
    "TissueScene": "tissue",
    "render_tissue": "tissue",
    "save_png": "tissue",
    "TracePanel": "trace",
    "plot_energy_trace": "trace",
}


def __getattr__(name):
    mod = _LAZY.get(name)
    if mod is None:
        if name in ("backend", "movie", "tissue", "trace"):
            return importlib.import_module(f"{__name__}.{name}")
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{mod}"), name)


__all__ = [
    "render_tissue",
    "render_path",
    "render_frame",
    "plot_energy_trace",
    "TissueScene",
    "PathFrames",
    "TracePanel",
    "Style",
    "write_movie",
    "save_png",
    "ensure_offscreen",
    "RenderBackendError",
    "add_arguments",
    "run_from_args",
    "main",
]

MOVIE_EXTS = (".gif", ".mp4", ".m4v", ".mov", ".mkv", ".webm")
FIGURE_EXTS = (".pdf", ".svg", ".eps")


def render_frame(
    source,
    index: int | None = None,
    path=None,
    *,
    size=None,
    layout: str = "right",
    backend=None,
    **style,
):
    """One composed frame (tissue + trace with its marker) of an exported path.

    ``index`` defaults to the barrier's snapshot. Returns the RGB image.
    """
    from .. import io as tio
    from .movie import PathFrames
    from .tissue import save_png

    series = source if isinstance(source, tio.PathSeries) else tio.read_path(source)
    if index is None:
        index = series.energy_trace().barrier_index
    with PathFrames(series, size, layout, backend=backend, **style) as pf:
        img = pf.frame(index)
    if path is not None:
        save_png(path, img)
    return img


def _kind(inp: str, out: str, kind: str) -> str:
    if kind != "auto":
        return kind
    ext = os.path.splitext(out)[1].lower()
    is_series = inp.lower().endswith(".pvd")
    if ext in MOVIE_EXTS:
        return "movie"
    if ext in FIGURE_EXTS or inp.lower().endswith(".csv"):
        return "trace"
    return "frame" if is_series else "tissue"


def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add ``intercalate render``'s options to ``parser``."""
    p = parser
    if not p.description:  # mounted as a subcommand without one
        p.description = (
            "Render a tissue (.vtu), a T1 path (.pvd: a movie or one frame) or an energy "
            "trace (.csv) off screen, to PNG, GIF or MP4."
        )
    p.add_argument(
        "input",
        nargs="?",
        help="a .vtu tissue/snapshot, a .pvd path series, or an energy-trace .csv",
    )
    p.add_argument(
        "-o",
        "--output",
        default=None,
        help=".png (tissue, or a frame of a .pvd), .gif/.mp4 (movie of a .pvd), "
        ".pdf/.svg (energy trace)",
    )
    p.add_argument(
        "--kind",
        default="auto",
        choices=("auto", "tissue", "frame", "movie", "trace"),
        help="what to draw (default: from the file names)",
    )
    p.add_argument(
        "--color-by",
        default="shape_index",
        help="cell quantity: shape_index (default), area, perimeter, energy, "
        "neighbour_count, preferred_area, role, cell_id, any cell array, or none",
    )
    p.add_argument("--cmap", default="viridis", help="matplotlib colour map (default viridis)")
    p.add_argument(
        "--clim",
        nargs=2,
        type=float,
        metavar=("LO", "HI"),
        default=None,
        help="colour limits (default: the data's range, over the whole path)",
    )
    p.add_argument(
        "--size",
        nargs=2,
        type=int,
        metavar=("W", "H"),
        default=None,
        help="image / frame size in pixels (default 800 800 for a tissue, "
        "960 540 for a frame or movie with --layout right)",
    )
    p.add_argument("--fps", type=float, default=8.0, help="movie frame rate (default 8)")
    p.add_argument(
        "--layout",
        default="right",
        choices=("right", "below", "none"),
        help="where the energy trace goes in a frame (default right)",
    )
    p.add_argument(
        "--frame",
        type=int,
        default=None,
        help="snapshot of a .pvd to draw as a PNG (default: the barrier)",
    )
    p.add_argument("--frames-dir", default=None, help="also write each movie frame as PNG here")
    p.add_argument(
        "--no-periodic",
        action="store_true",
        help="draw each cell once, whole, instead of tiling the box",
    )
    p.add_argument("--no-labels", action="store_true", help="no E1/E2/S1/S2 labels")
    p.add_argument("--no-roles", action="store_true", help="do not outline the four cells")
    p.add_argument("--no-edge", action="store_true", help="do not highlight the shrinking edge")
    p.add_argument("--no-scalar-bar", action="store_true", help="no colour bar")
    p.add_argument("--title", default=None, help="text in the upper left corner")
    p.add_argument(
        "--backend",
        default=None,
        choices=("auto", "egl", "osmesa", "x"),
        help="force VTK's window backend (default: EGL, then OSMesa)",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="only check the off-screen set-up (libraries, backends) and exit",
    )
    return p


def _style(args) -> dict:
    cb = None if str(args.color_by).lower() in ("none", "") else args.color_by
    st = {
        "color_by": cb,
        "cmap": args.cmap,
        "periodic": not args.no_periodic,
        "labels": not args.no_labels,
        "show_roles": not args.no_roles,
        "show_edge": not args.no_edge,
        "scalar_bar": not args.no_scalar_bar,
    }
    if args.clim:
        st["clim"] = tuple(args.clim)
    if args.title:
        st["title"] = args.title
    return st


def run_from_args(args: argparse.Namespace) -> int:
    """Render as the parsed options say; returns the exit code (0 ok, 1 error)."""
    from .backend import RenderBackendError
    from .backend import main as backend_main
    from .movie import render_path
    from .tissue import render_tissue
    from .trace import plot_energy_trace

    if args.check:
        return backend_main([] if args.backend in (None, "auto") else ["--backend", args.backend])
    if not args.input or not args.output:
        print("error: give an input file and -o OUTPUT (or --check)", file=sys.stderr)
        return 1
    backend = None if args.backend in (None, "auto") else args.backend
    kind = _kind(args.input, args.output, args.kind)
    try:
        if kind == "trace":
            plot_energy_trace(args.input, args.output)
        elif kind == "tissue":
            st = _style(args)
            if args.size:
                st["size"] = tuple(args.size)
            render_tissue(args.input, args.output, backend=backend, **st)
        elif kind == "frame":
            render_frame(
                args.input,
                args.frame,
                args.output,
                size=args.size,
                layout=args.layout,
                backend=backend,
                **_style(args),
            )
        else:
            render_path(
                args.input,
                args.output,
                fps=args.fps,
                size=args.size,
                layout=args.layout,
                frames_dir=args.frames_dir,
                backend=backend,
                **_style(args),
            )
    except RenderBackendError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except (ValueError, KeyError, FileNotFoundError, RuntimeError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"error: {msg}", file=sys.stderr)
        return 1
    print(f"wrote {args.output}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``intercalate render``; returns the exit code."""
    parser = argparse.ArgumentParser(
        prog="intercalate render",
        description="Render tissues and T1 paths exported by `intercalate export` (or any "
        "polygon tiling with its box) off-screen: PNG, GIF, MP4, and the energy trace.",
    )
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))

"""``intercalate render``: tissues and T1 paths exported by ``intercalate export`` to PNG,
GIF, MP4 and the energy trace, off screen; ``--check`` reports the off-screen backends
(``python -m intercalate.render --check`` is the same, as the Makefile uses it).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from ..render import FIGURE_EXTS, MOVIE_EXTS, backend

__all__ = ["add_arguments", "check_main", "main", "register", "run_from_args"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``render`` subcommand to an ``argparse`` subparsers object."""
    p = sub.add_parser("render", help="render tissues and T1 paths")
    add_arguments(p)
    p.set_defaults(func=run_from_args)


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
    from ..render import render_frame
    from ..render.backend import RenderBackendError
    from ..render.movie import render_path
    from ..render.tissue import render_tissue
    from ..render.trace import plot_energy_trace

    if args.check:
        return check_main([] if args.backend in (None, "auto") else ["--backend", args.backend])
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


def check_main(argv: Sequence[str] | None = None) -> int:
    """``intercalate render --check [--backend NAME]`` (and ``python -m intercalate.render
    --check``): report the off-screen backends; ``--install`` apt-gets what is missing.
    Exit 0 if one is usable."""
    p = argparse.ArgumentParser(
        prog="intercalate render --check",
        description="Check (or install) what off-screen rendering needs.",
    )
    p.add_argument(
        "--backend",
        default=None,
        choices=("auto", *backend.BACKENDS),
        help="check only this backend (default: egl and osmesa)",
    )
    p.add_argument(
        "--install", action="store_true", help="apt-get install the missing packages (as root)"
    )
    args = p.parse_args(argv)
    backends = backend.AUTO_ORDER if args.backend in (None, "auto") else (args.backend,)
    if args.install:
        libs = backend.system_libraries()
        missing = []
        for b in backends:
            missing += [x for x in backend.missing_packages(b, libs) if x not in missing]
        rc = backend.apt_install(missing)
        if rc:
            return rc
    text, works = backend.report(backends)
    print(text)
    if not works:
        print("error: no off-screen backend works (see above)", file=sys.stderr)
        return 1
    return 0

"""``intercalate export``: a tissue, or a T1 path of it, to files ParaView opens.

Examples::

    # the default tissue (64 cells, seed 1, kappa = 1, p0 = 3.722), T1 of edge 0, default preset
    intercalate export out/t1.pvd
    # another tissue and edge, the step index as time
    intercalate export out/t1.pvd --cells 256 --seed 3 --edge 17 -K 30 --time step
    # just the relaxed tissue
    intercalate export out/tissue.vtu --cells 64
    # a tissue from another code (any polygon mesh meshio reads) plus its box
    intercalate export out/tissue.vtu --input cells.obj --box 8 8 --no-relax

The relaxation and the T1 path are the recipe's (:mod:`intercalate.recipe`, default preset).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..energy import VertexModel
    from ..tissue import Tissue

__all__ = [
    "add_arguments",
    "default_model",
    "default_tissue",
    "main",
    "register",
    "run_from_args",
]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``export`` subcommand to an ``argparse`` subparsers object."""
    p = sub.add_parser("export", help="a tissue or a T1 path to files ParaView opens")
    add_arguments(p)
    p.set_defaults(func=run_from_args)


DEFAULT_CELLS = 64
DEFAULT_SEED = 1
DEFAULT_KAPPA = 1.0
DEFAULT_P0 = 3.722


def default_model(kappa: float = DEFAULT_KAPPA, p0: float = DEFAULT_P0) -> VertexModel:
    """The vertex model the examples use.

    Parameters
    ----------
    kappa : float
        Perimeter stiffness relative to area stiffness (default 1).
    p0 : float
        Target shape index (default 3.722).

    Returns
    -------
    VertexModel
    """
    from ..energy import VertexModel

    return VertexModel(kappa=kappa, p0=p0)


def default_tissue(
    n_cells: int = DEFAULT_CELLS,
    seed: int = DEFAULT_SEED,
    method: str = "rsa",
    model: VertexModel | None = None,
    relax: bool = True,
) -> Tissue:
    """The relaxed periodic Voronoi tissue the examples use (64 cells, seed 1)."""
    from ..generate import honeycomb, honeycomb_shape, voronoi_tissue
    from ..minimize import Minimizer

    if method == "honeycomb":
        t = honeycomb(*honeycomb_shape(n_cells))  # exactly n_cells, or a clear error
    else:
        t = voronoi_tissue(n_cells, seed=seed, method=method)
    if relax:
        t = Minimizer(model or default_model()).relax(t).tissue
    return t


def _edge(text: str):
    try:
        parts = [int(x) for x in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) not in (1, 2):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not an edge: give its index (12) or the two cells sharing it (3,7)"
        )
    return parts[0] if len(parts) == 1 else tuple(parts)


def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the export options to ``parser`` (for an ``export`` subcommand)."""
    p = parser
    p.add_argument("output", help="a .vtu (the tissue), or a .pvd / directory (a T1 path)")
    src = p.add_argument_group("tissue")
    src.add_argument(
        "--input",
        default=None,
        help="read the tissue from this file (.vtu or any polygon mesh meshio reads)",
    )
    src.add_argument(
        "--box",
        nargs=2,
        type=float,
        metavar=("LX", "LY"),
        default=None,
        help="periodic box of --input, if the file does not store it",
    )
    src.add_argument(
        "--cells",
        type=int,
        default=DEFAULT_CELLS,
        help=f"cells of a generated tissue (default {DEFAULT_CELLS})",
    )
    src.add_argument("--seed", type=int, default=DEFAULT_SEED, help="default 1")
    src.add_argument("--method", default="rsa", help="rsa, poisson or honeycomb (default rsa)")
    src.add_argument("--no-relax", action="store_true", help="do not relax the tissue first")
    mod = p.add_argument_group("model")
    mod.add_argument("--kappa", type=float, default=DEFAULT_KAPPA, help="default 1")
    mod.add_argument("--p0", type=float, default=DEFAULT_P0, help="default 3.722")
    path = p.add_argument_group("T1 path (when the output is a .pvd or a directory)")
    path.add_argument(
        "--edge",
        type=_edge,
        default=0,
        help="edge index or the two cells sharing it, e.g. 12 or 3,7 (default 0)",
    )
    path.add_argument(
        "--accuracy",
        default=None,
        metavar="PRESET",
        help="accuracy preset of the path: fast, default or precise (default: default)",
    )
    path.add_argument(
        "-K", type=int, default=None, help="steps to shrink the edge (default: the preset's)"
    )
    path.add_argument(
        "--time",
        choices=("length", "step"),
        default="length",
        help="ParaView time: signed edge length (default) or step index",
    )
    path.add_argument(
        "--frame",
        choices=("centred", "box", "tiled"),
        default="centred",
        help="placement of the cells: centred on the T1 edge (default), as the periodic "
        "coordinates put them (box), or centred with ghost cells around the box (tiled)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    return p


def run_from_args(args: argparse.Namespace) -> int:
    """Do the export; returns the exit code (0 done, 1 error)."""
    from .. import io
    from ..minimize import Minimizer
    from ..topology import TopologyError

    t0 = time.perf_counter()
    model = default_model(args.kappa, args.p0)
    try:
        if args.input:
            tissue = io.read(args.input, box=args.box)
            if not args.no_relax:
                tissue = Minimizer(model).relax(tissue).tissue
        else:
            tissue = default_tissue(
                args.cells, args.seed, args.method, model, relax=not args.no_relax
            )
        out = args.output
        if out.lower().endswith(".pvd") or not out.lower().endswith(tuple(_TISSUE_EXTS)):
            from ..recipe import resolve_accuracy, with_accuracy_options
            from ..transition import T1Path

            acc = resolve_accuracy(args.accuracy)
            if args.K is not None:
                acc = with_accuracy_options(acc, {"K": args.K})
            result = T1Path.from_accuracy(model, acc).run(tissue, args.edge)
            files = io.write_path(out, result, model, time=args.time, frame=args.frame)
            if not args.quiet:
                print(
                    f"wrote {files.pvd}: {len(files.snapshots)} snapshots "
                    f"(barrier {result.barrier:.6g} at l = {result.barrier_length:+.4g}), "
                    f"{files.csv}, {files.final} in {time.perf_counter() - t0:.2f} s"
                )
        else:
            io.write(out, tissue, model=model)
            if not args.quiet:
                print(f"wrote {out}: {tissue!r}")
    except (ValueError, TopologyError, OSError) as exc:
        lines = str(exc).strip().splitlines()
        print(f"intercalate: error: {lines[0] if lines else exc!r}", file=sys.stderr)
        return 1
    return 0


_TISSUE_EXTS = (".vtu", ".vtk", ".obj", ".ply", ".xdmf", ".xmf", ".off", ".stl", ".msh")


#: What ``intercalate export --help`` says first.
DESCRIPTION = (
    "Write a tissue (.vtu) or a whole T1 path (.pvd time series of .vtu snapshots, an energy "
    "CSV and a JSON summary) for ParaView. The path is drawn centred on the T1 edge; the "
    "collection's time is the signed edge length (or the step, --time step)."
)


def main(argv: Sequence[str] | None = None) -> int:
    """``intercalate export``; returns the exit code."""
    parser = argparse.ArgumentParser(prog="intercalate export", description=DESCRIPTION)
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The ``intercalate`` command line.

Subcommands: ``run`` (the default job), ``barrier`` (one edge of one tissue), ``survey``
(every barrier of many tissues), ``info`` (versions, back ends, cores); ``render`` and
``export`` when their modules are installed. ``intercalate SUBCOMMAND --help`` for each.

Exit codes: 0 success, 1 a run that failed (non-convergence, bad input), 2 usage errors,
130 interrupted.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__


def _model_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--kappa", type=float, default=1.0, help="perimeter stiffness (default 1)")
    p.add_argument("--p0", type=float, default=3.722, help="target shape index (default 3.722)")


def _tissue_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--cells", type=int, default=64, help="number of cells (default 64)")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument(
        "--method",
        choices=["rsa", "poisson"],
        default="rsa",
        help="random sequential addition (default) or Poisson points",
    )
    p.add_argument(
        "--mesh",
        type=Path,
        default=None,
        help="read the tissue from a mesh file (.vtu) instead of generating it",
    )


def _path_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "-K", "--steps", type=int, default=20, help="path steps from L to 0 (default 20)"
    )
    p.add_argument("--ftol", type=float, default=1e-9, help="force tolerance (default 1e-9)")
    p.add_argument("--minimizer", choices=["lbfgs", "fire"], default="lbfgs")
    p.add_argument(
        "--passive-t1",
        action="store_true",
        help="let other edges that close on the way reopen the other way",
    )


def _build_tissue(args):
    from .energy import VertexModel
    from .generate import voronoi_tissue
    from .minimize import Minimizer

    model = VertexModel(kappa=args.kappa, p0=args.p0)
    if args.mesh is not None:
        from .io import read

        tissue = read(args.mesh)
    else:
        tissue = voronoi_tissue(args.cells, seed=args.seed, method=args.method)
    res = Minimizer(model).relax(tissue)
    if not res.converged:
        raise RuntimeError(f"relaxing the tissue failed: {res.reason}")
    return model, res


def _pick_edge(tissue, spec: str):
    if spec in ("shortest", "longest", "median"):
        lengths = tissue.edge_lengths()
        order = np.argsort(lengths)
        return int(
            {"shortest": order[0], "longest": order[-1], "median": order[len(order) // 2]}[spec]
        )
    if "," in spec:
        i, j = (int(s) for s in spec.split(","))
        return tissue.edge(i, j)
    return int(spec)


def write_trace(path: Path, result) -> None:
    """Write a T1 path's energy trace as CSV: step, signed length, energy, energy - U_A."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["step", "signed_length", "energy", "energy_minus_UA"])
        for i, (l, e) in enumerate(zip(result.lengths, result.energies, strict=True)):
            w.writerow([i, f"{l:.12g}", f"{e:.15g}", f"{e - result.u_a:.15g}"])


def cmd_barrier(args) -> int:
    from .minimize import Minimizer
    from .transition import T1Path

    t0 = time.perf_counter()
    model, relax = _build_tissue(args)
    tissue = relax.tissue
    edge = _pick_edge(tissue, args.edge)
    mini = Minimizer(model, args.minimizer, ftol=args.ftol, topology="fixed")
    path = T1Path(model, K=args.steps, minimizer=mini, passive_t1=args.passive_t1)
    res = path.run(tissue, edge)
    out = Path(args.out)
    write_trace(out / "trace.csv", res)
    summary = res.summary()
    summary.update(
        edge=edge,
        n_cells=tissue.n_cells,
        seed=getattr(args, "seed", None),
        kappa=args.kappa,
        p0=args.p0,
        K=args.steps,
        relax_passive_t1=relax.passive_t1,
        total_seconds=time.perf_counter() - t0,
    )
    (out / "barrier.json").write_text(json.dumps(summary, indent=2, default=float))
    print(
        f"tissue: {tissue.n_cells} cells (seed {args.seed}), relaxed with "
        f"{relax.passive_t1} passive T1s, U = {relax.energy:.10f}"
    )
    r = res.roles
    print(
        f"edge {edge}: cells E1={r['E1']} E2={r['E2']} -> S1={r['S1']} S2={r['S2']}, "
        f"L = {res.L:.6f}, Q_S = {res.q_s}"
    )
    print(f"barrier (saddle)    du = {res.barrier:.10f}  at l = {res.barrier_length:+.4f}")
    print(
        f"forced protocol max du = {res.protocol_barrier:.10f}  at l = {res.protocol_length:+.4f}"
    )
    print(
        f"C is {'a new stable state' if res.c_stable else 'not stable (new edge collapsed)'}; "
        f"U_C - U_A = {res.u_c - res.u_a:+.10f}; other edges closed: {len(res.collapsed)}"
    )
    print(
        f"converged: {res.converged} ({res.reason}); {res.evaluations} energy evaluations, "
        f"{res.seconds:.2f} s"
    )
    print(f"energy trace written to {out / 'trace.csv'}")
    return 0 if res.converged else 1


def cmd_run(args) -> int:
    """The default job."""
    if args.scene is not None:
        try:
            from .scene import run_scene
        except ImportError:
            print("scenes are not available in this version", file=sys.stderr)
            return 2
        return run_scene(args.scene, out=args.out)
    ns = argparse.Namespace(
        cells=64,
        seed=1,
        method="rsa",
        mesh=None,
        kappa=1.0,
        p0=3.722,
        steps=20,
        ftol=1e-9,
        minimizer="lbfgs",
        passive_t1=False,
        edge="median",
        out=args.out,
    )
    print(
        "intercalate: default job - a relaxed 64-cell tissue (kappa 1, p0 3.722) and the "
        "T1 barrier of its median-length edge"
    )
    return cmd_barrier(ns)


def cmd_info(args) -> int:
    import platform

    import scipy

    print(f"intercalate {__version__}")
    print(f"python {platform.python_version()} on {platform.platform()}")
    print(f"numpy {np.__version__}, scipy {scipy.__version__}")
    for mod in (
        "numba",
        "pyvista",
        "vtk",
        "meshio",
        "matplotlib",
        "dask",
        "distributed",
        "imageio",
        "pyarrow",
    ):
        try:
            m = __import__(mod)
            print(f"{mod} {getattr(m, '__version__', '?')}")
        except ImportError:
            print(f"{mod}: not installed")
    from .minimize import _select_kernel

    print(f"energy kernel: {_select_kernel('auto')[0]}")
    print(f"cores: {os.cpu_count()}")
    try:
        from .render.backend import describe_backend

        print(f"render back end: {describe_backend()}")
    except Exception as exc:  # noqa: BLE001 - info must never crash
        print(f"render back end: unavailable ({exc})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="intercalate",
        description="Mechanics of confluent tissues: vertex models and T1 energy barriers.",
    )
    parser.add_argument("--version", action="version", version=f"intercalate {__version__}")
    sub = parser.add_subparsers(dest="command")

    p = sub.add_parser("run", help="run the default job (or a scene file)")
    p.add_argument("scene", nargs="?", default=None, help="scene file (TOML)")
    p.add_argument("-o", "--out", default="out", help="output folder (default ./out)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("barrier", help="the T1 barrier of one edge of one tissue")
    _tissue_args(p)
    _model_args(p)
    _path_args(p)
    p.add_argument(
        "--edge",
        default="median",
        help="edge index, 'i,j' (the cells sharing it), shortest, longest or median",
    )
    p.add_argument("-o", "--out", default="out", help="output folder (default ./out)")
    p.set_defaults(func=cmd_barrier)

    from .survey import runner

    p = sub.add_parser("survey", help="every T1 barrier of many tissues (parallel, resumable)")
    runner.add_arguments(p)
    p.set_defaults(func=runner.run_from_args)

    p = sub.add_parser("info", help="versions, energy kernel, render back end, cores")
    p.set_defaults(func=cmd_info)

    for name, module in (("render", "render"), ("export", "io")):
        try:
            mod = __import__(f"intercalate.{module}", fromlist=["add_arguments"])
            add = getattr(mod, "add_arguments", None)
            runf = getattr(mod, "run_from_args", None)
        except ImportError:
            add = runf = None
        if add and runf:
            p = sub.add_parser(name, help=f"{name} tissues and T1 paths")
            add(p)
            p.set_defaults(func=runf)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(["run", *(argv or [])])
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except (ValueError, RuntimeError) as exc:
        print(f"intercalate: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

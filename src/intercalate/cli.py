"""The ``intercalate`` command line.

Subcommands: ``run`` (a scene; without one, the built-in paper scene: the default job),
``plan`` (what a scene will compute, take from the cache, skip), ``barrier`` (one edge of one
tissue), ``survey`` (every barrier of many tissues), ``info`` (versions, back ends, cores);
``render`` and ``export`` when their modules are installed. ``intercalate SUBCOMMAND --help``
for each.

Exit codes: 0 success, 1 a run that failed (non-convergence, a store that cannot be used, a
scene output that could not be made), 2 bad input (usage errors, invalid values, missing or
damaged files, an invalid scene file: nothing ran or was stored), 130 interrupted. Errors
are one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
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
        "--accuracy",
        default=None,
        metavar="PRESET",
        help="accuracy preset: fast, default or precise (default: default)",
    )
    p.add_argument(
        "-K", "--steps", type=int, default=None, help="path steps from L to 0 (default: preset's)"
    )
    p.add_argument("--ftol", type=float, default=None, help="force tolerance (default: preset's)")
    p.add_argument("--minimizer", choices=["lbfgs", "fire"], default=None)
    p.add_argument(
        "--passive-t1",
        action="store_true",
        help="let other edges that close on the way reopen the other way",
    )


def _spec_of(args):
    """The recipe's tissue spec and accuracy of ``barrier``/``export`` options."""
    from .recipe import TissueSpec, resolve_accuracy, with_accuracy_options

    params = {"kappa": args.kappa, "p0": args.p0}
    if args.mesh is not None:
        from .io import read

        n = read(args.mesh).n_cells
        spec = TissueSpec(n, params=params, mesh=str(args.mesh))
    else:
        spec = TissueSpec(args.cells, seed=args.seed, method=args.method, params=params)
    acc = resolve_accuracy(args.accuracy)
    changes = {"K": args.steps, "tolerance": args.ftol, "method": args.minimizer}
    acc = with_accuracy_options(acc, {k: v for k, v in changes.items() if v is not None})
    return spec, acc


def write_trace(path: Path, result) -> None:
    """Write a T1 path's energy trace as CSV (:func:`intercalate.io.csv.write`)."""
    from .io.csv import write

    path.parent.mkdir(parents=True, exist_ok=True)
    write(path, result)


def cmd_barrier(args) -> int:
    from .recipe import SurveySettings, model_for, relax, select_edges

    t0 = time.perf_counter()
    spec, acc = _spec_of(args)
    relaxed = relax(spec, acc)
    tissue = relaxed.tissue
    edge = select_edges(tissue, args.edge, single=True)[0]
    path = SurveySettings(acc, passive_t1=args.passive_t1).path(model_for(spec))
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
        K=acc.K,
        accuracy=acc.to_dict(),
        accuracy_name=acc.name,
        relax_passive_t1=relaxed.passive_t1,
        total_seconds=time.perf_counter() - t0,
    )
    (out / "barrier.json").write_text(json.dumps(summary, indent=2, default=float))
    print(
        f"tissue: {tissue.n_cells} cells (seed {args.seed}), relaxed with "
        f"{relaxed.passive_t1} passive T1s, U = {relaxed.energy:.10f}; accuracy {acc.name} "
        f"(K = {acc.K}, tolerance {acc.tolerance:g})"
    )
    r = res.roles
    print(
        f"edge {edge}: cells E1={r['E1']} E2={r['E2']} -> S1={r['S1']} S2={r['S2']}, "
        f"L = {res.L:.6f}, Q_S = {res.q_s}"
    )
    print(f"barrier (saddle)    du = {res.barrier:.10f}  at l = {res.barrier_length:+.4f}")
    if res.floppy:
        print("floppy tissue (U_A = 0 to tolerance): barriers below 10 * ftol are reported as 0")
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
    print(f"wrote {out / 'trace.csv'} (energy trace) and {out / 'barrier.json'} (summary)")
    return 0 if res.converged else 1


def _scene_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "scene",
        nargs="?",
        default=None,
        help="scene file (TOML) or the name of a built-in scene; default: the paper scene",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene key, e.g. --set tissue.cells=16 --set "
        "'tissue.seeds=[1,2]' --set scene.accuracy=fast (repeatable)",
    )
    p.add_argument(
        "--cache",
        default=None,
        metavar="DIR",
        help="cache folder (default $INTERCALATE_CACHE or ~/.cache/intercalate)",
    )
    p.add_argument("--no-cache", action="store_true", help="compute everything, store nothing")
    p.add_argument("--list", action="store_true", help="list the built-in scenes and exit")


def _load_scene(args):
    """The scene of ``args`` (None and an exit code 2 on an invalid scene)."""
    from .scene import SceneError, load_scene, parse_override

    try:
        overrides = dict(parse_override(s) for s in args.set)
        return load_scene(args.scene, overrides=overrides), 0
    except SceneError as exc:
        print(f"intercalate: {exc}", file=sys.stderr)
        return None, 2


def _cache(args):
    return False if args.no_cache else args.cache


def _list_scenes() -> int:
    import textwrap

    from .scene import builtin_scenes, load_scene

    for name in builtin_scenes():
        desc = " ".join(load_scene(name).description.split())
        if name == "paper":
            desc = "(the default) " + desc
        lines = textwrap.wrap(desc, 86) or [""]
        print(f"{name:<12} {lines[0]}")
        for more in lines[1:]:
            print(f"{'':<12} {more}")
    return 0


def cmd_run(args) -> int:
    """Run a scene; with none, the built-in paper scene (the default job)."""
    if args.list:
        return _list_scenes()
    from .scene import run_scene

    scene, rc = _load_scene(args)
    if scene is None:
        return rc
    if args.scene is None:
        print(
            "intercalate: default job - the paper scene: six relaxed 64-cell tissues "
            "(kappa 1, p0 3.722), every T1 barrier, every figure, and a report"
        )
    run = run_scene(
        scene,
        out=args.out,
        cache=_cache(args),
        jobs=args.jobs,
        scheduler=args.scheduler,
        progress=not args.quiet,
    )
    if args.quiet:  # otherwise the run has said it (and its failures) already
        print(f"intercalate: scene {scene.name}: {run.stats}")
        for sid, msg in run.failures.items():
            print(f"intercalate: error: {sid}: {msg}", file=sys.stderr)
    if run.report is not None:
        print(f"report: {run.report} (and {run.out / 'report.md'})")
    elif run.files:
        print(f"outputs: {run.out}")
    return run.exit_code


def cmd_plan(args) -> int:
    """Print the stages a scene will run, take from the cache, and skip."""
    if args.list:
        return _list_scenes()
    from .scene import plan

    scene, rc = _load_scene(args)
    if scene is None:
        return rc
    print(plan(scene, _cache(args)).format(keys=args.keys))
    return 0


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
        from .render.backend import ensure_offscreen

        info = ensure_offscreen()
        print(f"render back end: {info.name} ({info.window_class})")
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

    p = sub.add_parser(
        "run",
        help="run a scene (default: the paper scene, every figure)",
        description="Run a scene: compute what its outputs need, reuse the "
        "cache, write figures, data and a report into the output folder. "
        "Without a scene, the built-in paper scene (the default job).",
    )
    _scene_args(p)
    p.add_argument("-o", "--out", default="out", help="output folder (default ./out)")
    p.add_argument(
        "-j",
        "--jobs",
        type=int,
        default=None,
        help="local processes for surveys (default: the scene's, else all cores)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run surveys on Dask: 'dask' (a local cluster) or 'tcp://host:8786'",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars or messages")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "plan",
        help="what a scene will run, take from the cache, and skip",
        description="Print the stages a scene's outputs need: those that will "
        "run, those that come from the cache, and the stage kinds skipped "
        "because no output needs them. Nothing is computed.",
    )
    _scene_args(p)
    p.add_argument("--keys", action="store_true", help="also print each stage's cache key")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("barrier", help="the T1 barrier of one edge of one tissue")
    _tissue_args(p)
    _model_args(p)
    _path_args(p)
    p.add_argument(
        "--edge",
        default="median",
        help="edge index, 'i,j' (the cells sharing it), shortest, longest or median",
    )
    p.add_argument(
        "-o",
        "--out",
        default="out",
        help="output folder for trace.csv and barrier.json (default ./out)",
    )
    p.set_defaults(func=cmd_barrier)

    from .survey import runner

    p = sub.add_parser("survey", help="every T1 barrier of many tissues (parallel, resumable)")
    runner.add_arguments(p)
    p.set_defaults(func=runner.run_from_args)

    from . import sweep as sweep_mod

    p = sub.add_parser("sweep", help="parameter sweeps over many tissues (p0 rigidity, robustness)")
    sweep_mod.add_arguments(p)
    p.set_defaults(func=sweep_mod.run_from_args)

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
    except (ValueError, OSError, RuntimeError) as exc:
        return report_error(exc)


def report_error(exc: BaseException) -> int:
    """Print one line naming the problem of ``exc``; the exit code (2 bad input, 1 a failure).

    Bad input is a ValueError (invalid values, a tissue that is not a tiling, a damaged
    file) or an OSError (a missing or unreadable file); anything else that reaches here is a
    run that failed (a RuntimeError: a relaxation that did not converge, a store that cannot
    be used).
    """
    if isinstance(exc, OSError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        msg = f"{where}{exc.strerror}"
    else:
        lines = str(exc).strip().splitlines()
        msg = lines[0] if lines else type(exc).__name__
    print(f"intercalate: error: {msg}", file=sys.stderr)
    return 2 if isinstance(exc, (ValueError, OSError)) else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

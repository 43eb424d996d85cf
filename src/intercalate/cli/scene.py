"""``intercalate run`` (a scene; without one, the built-in paper scene: the default job) and
``intercalate plan`` (what a scene will compute, take from the cache, skip)."""

from __future__ import annotations

import argparse
import sys

__all__ = ["register", "run", "run_plan", "scene_args"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``run`` and ``plan`` subcommands to an ``argparse`` subparsers object."""
    p = sub.add_parser(
        "run",
        help="run a scene (default: the paper scene, every figure)",
        description="Run a scene: compute what its outputs need, reuse the "
        "cache, write figures, data and a report into the output folder. "
        "Without a scene, the built-in paper scene (the default job).",
    )
    scene_args(p)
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
    p.set_defaults(func=run)

    p = sub.add_parser(
        "plan",
        help="what a scene will run, take from the cache, and skip",
        description="Print the stages a scene's outputs need: those that will "
        "run, those that come from the cache, and the stage kinds skipped "
        "because no output needs them. Nothing is computed.",
    )
    scene_args(p)
    p.add_argument("--keys", action="store_true", help="also print each stage's cache key")
    p.set_defaults(func=run_plan)


def scene_args(p: argparse.ArgumentParser) -> None:
    """The scene, ``--set``, ``--cache``, ``--no-cache``, ``--list``."""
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
    from ..scene import SceneError, load_scene, parse_override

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

    from ..scene import builtin_scenes, load_scene

    for name in builtin_scenes():
        desc = " ".join(load_scene(name).description.split())
        if name == "paper":
            desc = "(the default) " + desc
        lines = textwrap.wrap(desc, 86) or [""]
        print(f"{name:<12} {lines[0]}")
        for more in lines[1:]:
            print(f"{'':<12} {more}")
    return 0


def run(args: argparse.Namespace) -> int:
    """Run a scene; with none, the built-in paper scene (the default job)."""
    if args.list:
        return _list_scenes()
    from ..scene import run_scene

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


def run_plan(args: argparse.Namespace) -> int:
    """Print the stages a scene will run, take from the cache, and skip."""
    if args.list:
        return _list_scenes()
    from ..scene import plan

    scene, rc = _load_scene(args)
    if scene is None:
        return rc
    print(plan(scene, _cache(args)).format(keys=args.keys))
    return 0

"""``intercalate survey``: every T1 barrier of many tissues into a resumable SQLite store.

Exit codes: 0 when the survey finished (failed rows included), 130 when interrupted (re-run
to resume), 1 on an error before any work (a bad setting, a task that cannot be imported).
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from .options import int_list, key_values

if TYPE_CHECKING:  # pragma: no cover
    from ..recipe import TissueSpec

#: ``survey.runner.DEFAULT_TASK``, spelled out so that ``--help`` imports no physics
#: (``tests/test_cli_survey.py`` keeps the two in step).
DEFAULT_TASK_NAME = "intercalate.recipe:barrier_task"

__all__ = ["add_arguments", "main", "register", "run_from_args", "specs_from_args"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``survey`` subcommand to an ``argparse`` subparsers object."""
    p = sub.add_parser("survey", help="every T1 barrier of many tissues (parallel, resumable)")
    add_arguments(p)
    p.set_defaults(func=run_from_args)


def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the survey's options to ``parser`` (for a ``survey`` subcommand)."""
    p = parser
    p.add_argument(
        "spec_file",
        nargs="?",
        help="JSON file: a list of tissue specs, or {specs: [...], settings: {...}, edges: [...]}",
    )
    p.add_argument("--cells", default=None, help="numbers of cells, e.g. 64 or 64,100")
    p.add_argument("--seeds", default="1", help="seeds, e.g. 1-6 or 1,2,5 (default 1)")
    p.add_argument("--method", default="rsa", help="rsa, poisson or honeycomb (default rsa)")
    p.add_argument("--packing-fraction", type=float, default=None)
    p.add_argument(
        "--param",
        action="append",
        metavar="NAME=V[,V...]",
        help="model parameter; several values make a grid (repeatable)",
    )
    p.add_argument("--edges", default=None, help="edge ids, e.g. 0,3,10-20 (default all)")
    p.add_argument(
        "--setting",
        action="append",
        metavar="NAME=VALUE",
        help="survey setting, e.g. accuracy=fast, K=20, refine_saddle=4, passive_t1=true; "
        "extra.NAME=VALUE for a custom task (repeatable; an unknown name is an error)",
    )
    p.add_argument("--store", default="survey.sqlite", help="SQLite store (default survey.sqlite)")
    p.add_argument(
        "-j", "--jobs", type=int, default=None, help="local processes (default all cores)"
    )
    p.add_argument(
        "--executor",
        default=None,
        help="processes (default), serial, dask, or a Dask scheduler address tcp://host:port",
    )
    p.add_argument("--chunk-size", type=int, default=8, help="edges per task (default 8)")
    p.add_argument(
        "--task", default=None, help=f"task as module:function (default {DEFAULT_TASK_NAME})"
    )
    p.add_argument("--retry-failed", action="store_true", help="compute failed rows again")
    p.add_argument("--csv", default=None, help="also export the rows to this CSV file")
    p.add_argument("--parquet", default=None, help="also export to Parquet (needs pyarrow)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    return p


def specs_from_args(args: argparse.Namespace) -> tuple[list[TissueSpec], dict, list[int] | None]:
    """The tissues, settings and edges of a survey from parsed :func:`add_arguments` options.

    Parameters
    ----------
    args : argparse.Namespace
        ``spec_file`` (JSON: a list of tissue specs, or an object with ``specs``,
        ``settings`` and ``edges``), then ``cells`` x ``seeds`` x the ``param`` grid, and the
        ``setting`` and ``edges`` options on top.

    Returns
    -------
    specs : list of TissueSpec
    settings : dict
        Task settings (``extra.<name>`` options go into ``settings["extra"]``).
    edges : list of int or None
        The edge indices to use, if given.

    Raises
    ------
    SystemExit
        When no tissue is described.
    """
    from ..recipe import TissueSpec

    settings: dict = {}
    edges = None
    specs: list[TissueSpec] = []
    if args.spec_file:
        with open(args.spec_file) as fh:
            data = json.load(fh)
        if isinstance(data, Mapping):
            settings = dict(data.get("settings", {}))
            edges = data.get("edges")
            data = data.get("specs", [])
        try:
            specs = [TissueSpec.from_dict(d) for d in data]
        except (TypeError, AttributeError) as exc:
            raise ValueError(f"{args.spec_file}: not a list of tissue specs ({exc})") from None
    if args.cells:
        grid = key_values(args.param)
        names = sorted(grid)
        for n, seed, values in itertools.product(
            int_list(args.cells, "--cells"),
            int_list(args.seeds, "--seeds"),
            itertools.product(*(grid[k] for k in names)),
        ):
            specs.append(
                TissueSpec(
                    n,
                    seed=seed,
                    method=args.method,
                    packing_fraction=args.packing_fraction,
                    params=dict(zip(names, values, strict=True)),
                )
            )
    if not specs:
        raise SystemExit("no tissues: give a spec file or --cells (see --help)")
    for k, v in key_values(args.setting).items():
        value = v[0] if len(v) == 1 else v
        if k.startswith("extra."):  # a custom task's own setting
            settings.setdefault("extra", {})[k[len("extra.") :]] = value
        else:
            settings[k] = value
    if args.edges is not None:
        edges = int_list(args.edges, "--edges")
    return specs, settings, edges


def run_from_args(args: argparse.Namespace) -> int:
    """Run the survey described by parsed :func:`add_arguments` options; the exit code."""
    from ..survey.runner import survey

    specs, settings, edges = specs_from_args(args)
    executor = args.executor
    if executor is None and args.jobs is not None:
        executor = args.jobs
    try:
        table = survey(
            specs,
            edges,
            settings,
            store=args.store,
            executor=executor,
            task_fn=args.task,
            chunk_size=args.chunk_size,
            retry_failed=args.retry_failed,
            progress=not args.quiet,
        )
    except KeyboardInterrupt:
        print(
            "interrupted: finished rows are stored; run the same command to resume",
            file=sys.stderr,
        )
        return 130
    except (RuntimeError, ValueError) as exc:
        print(f"intercalate: error: {exc}", file=sys.stderr)
        return 1
    if args.csv:
        table.to_csv(args.csv)
    if args.parquet:
        try:
            table.to_parquet(args.parquet)
        except ImportError as exc:
            print(f"intercalate: error: {exc}", file=sys.stderr)
            return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run (or resume) a survey from the command line; returns the exit code.

    0 when the survey finished (failed rows included), 130 when interrupted (re-run to resume),
    1 on an error before any work (e.g. the task cannot be imported).
    """
    parser = argparse.ArgumentParser(
        prog="intercalate survey",
        description="Compute the T1 barriers of every edge of some tissues into a resumable "
        "SQLite store (re-run the same command to resume).",
    )
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))

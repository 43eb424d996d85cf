"""The ``intercalate`` command line: one module per subcommand.

Subcommands: ``run`` and ``plan`` (:mod:`.scene`; ``run`` without a scene is the default job),
``barrier`` (:mod:`.barrier`), ``survey`` (:mod:`.survey`), ``sweep`` (:mod:`.sweep`),
``export`` (:mod:`.export`), ``render`` (:mod:`.render`), ``paper`` (:mod:`.paper`),
``rosette`` (:mod:`.rosette`), ``info`` (:mod:`.info`). ``intercalate SUBCOMMAND --help`` for
each. Every entry point without options runs the recipe's default preset
(:mod:`intercalate.recipe`). Nothing in the package imports this package.

Exit codes: 0 success, 1 a run that failed (non-convergence, bad input, a scene output that
could not be made), 2 usage errors (including an invalid scene file: nothing ran),
130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from .. import __version__

__all__ = ["SUBCOMMANDS", "build_parser", "main"]

#: The subcommand modules, in the order ``--help`` lists them.
SUBCOMMANDS = (
    "scene", "barrier", "survey", "sweep", "export", "render", "paper", "rosette", "info"
)  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The ``intercalate`` parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="intercalate",
        description="Mechanics of confluent tissues: vertex models and T1 energy barriers.",
    )
    parser.add_argument("--version", action="version", version=f"intercalate {__version__}")
    sub = parser.add_subparsers(dest="command")
    for name in SUBCOMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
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

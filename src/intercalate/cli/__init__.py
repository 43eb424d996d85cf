"""The ``intercalate`` command line: one module per subcommand.

Subcommands: ``run`` and ``plan`` (:mod:`.scene`; ``run`` without a scene is the default job),
``barrier`` (:mod:`.barrier`), ``survey`` (:mod:`.survey`), ``sweep`` (:mod:`.sweep`),
``export`` (:mod:`.export`), ``render`` (:mod:`.render`), ``paper`` (:mod:`.paper`),
``rosette`` (:mod:`.rosette`), ``info`` (:mod:`.info`). ``intercalate SUBCOMMAND --help`` for
each. Every entry point without options runs the recipe's default preset
(:mod:`intercalate.recipe`). Nothing in the package imports this package.

Exit codes: 0 success, 1 a run that failed (non-convergence, a store that cannot be used, a
scene output that could not be made), 2 bad input (usage errors, invalid values, missing or
damaged files, an invalid scene file: nothing ran or was stored), 130 interrupted. Errors
are one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from .. import __version__

__all__ = ["SUBCOMMANDS", "build_parser", "main", "report_error"]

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
    except (ValueError, OSError, RuntimeError) as exc:
        return report_error(exc)


def report_error(exc: BaseException) -> int:
    """Print one line naming the problem of ``exc``; the exit code (2 bad input, 1 a failure).

    Bad input is a ValueError (invalid values, a tissue that is not a tiling, a damaged
    file) or an OSError (a missing or unreadable file); anything else that reaches here is a
    run that failed (a RuntimeError: a relaxation that did not converge, a store that cannot
    be used).

    Parameters
    ----------
    exc : BaseException

    Returns
    -------
    int
        The exit code.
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

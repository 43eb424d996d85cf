"""``intercalate paper``: the paper-vs-intercalate table of survey stores (``numbers``), and
the fixed-topology against passive-T1 comparison (``passive``).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["add_arguments", "main", "register", "run_from_args"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``paper`` subcommand to an ``argparse`` subparsers object."""
    p = sub.add_parser("paper", help="the paper-vs-intercalate numbers of survey stores")
    add_arguments(p)
    p.set_defaults(func=run_from_args)


def main(argv: Sequence[str] | None = None) -> int:
    """``intercalate paper``; returns the exit code."""
    p = argparse.ArgumentParser(prog="intercalate paper", description=__doc__.splitlines()[0])
    add_arguments(p)
    return run_from_args(p.parse_args(argv))


def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """``numbers STORE...`` (the side-by-side table) and ``passive FIXED PASSIVE``."""
    sub = p.add_subparsers(dest="paper_command", required=True)
    pn = sub.add_parser("numbers", help="the Paper vs intercalate table")
    pn.add_argument("stores", nargs="+", help="survey stores (sqlite)")
    pn.add_argument("--n-boot", type=int, default=2000)
    pn.add_argument("--n-sim", type=int, default=500)
    pn.add_argument("--no-tissues", action="store_true", help="skip Aboav-Weaire")
    pp = sub.add_parser("passive", help="fixed topology vs passive T1s allowed")
    pp.add_argument("fixed", help="store of the fixed-topology survey")
    pp.add_argument("passive", help="store of the survey with passive T1s allowed")
    pp.add_argument("--n-boot", type=int, default=2000)
    return p


def run_from_args(args: argparse.Namespace) -> int:
    """Print the tables :func:`add_arguments` asks for; the exit code."""
    from ..analysis.paper import (
        edge_keys,
        numbers_markdown,
        paper_numbers,
        passive_comparison,
        relaxed_tissues,
    )
    from ..survey import SurveyStore

    if args.paper_command == "numbers":
        numbers = {}
        for path in args.stores:
            with SurveyStore(path) as st:
                tab = st.table()
                specs = st.specs()
            tissues = None if args.no_tissues else relaxed_tissues(specs)
            numbers[Path(path).stem] = paper_numbers(
                tab, tissues, n_boot=args.n_boot, n_sim=args.n_sim
            )
        print(numbers_markdown(numbers))
        for name, d in numbers.items():
            print(f"\n{name}:\n{d['report']}\n{d['qs'].table()}")
        return 0
    with SurveyStore(args.fixed) as st:
        fixed = st.table()
    with SurveyStore(args.passive) as st:
        passive = st.table()
    keys = set(edge_keys(passive))
    keep = np.array([k in keys for k in edge_keys(fixed)])  # the same tissues in both
    fixed = {k: np.asarray(v)[keep] for k, v in fixed.items()}
    cmp = passive_comparison(fixed, passive, n_boot=args.n_boot)
    print(cmp.to_markdown())
    for s in cmp.sets[1:]:
        print(f"{s.name} vs {cmp.sets[0].name}: {cmp.agreement(s.name)}")
    return 0

"""Options and parsers shared by the subcommands (tissue, model, accuracy, lists of values)."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from ..recipe import Accuracy, TissueSpec

__all__ = [
    "accuracy_of",
    "int_list",
    "key_values",
    "model_args",
    "parse_value",
    "path_args",
    "spec_of",
    "tissue_args",
]


def model_args(p: argparse.ArgumentParser) -> None:
    """``--kappa``, ``--p0``."""
    p.add_argument("--kappa", type=float, default=1.0, help="perimeter stiffness (default 1)")
    p.add_argument("--p0", type=float, default=3.722, help="target shape index (default 3.722)")


def tissue_args(p: argparse.ArgumentParser) -> None:
    """``--cells``, ``--seed``, ``--method``, ``--mesh``."""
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


def path_args(p: argparse.ArgumentParser) -> None:
    """``--accuracy``, ``-K``, ``--ftol``, ``--minimizer``, ``--passive-t1``."""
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
    p.add_argument("--minimizer", choices=["lbfgs", "fire", "newton", "plbfgs"], default=None)
    p.add_argument(
        "--passive-t1",
        action="store_true",
        help="let other edges that close on the way reopen the other way",
    )


def accuracy_of(args: argparse.Namespace) -> Accuracy:
    """The accuracy of :func:`path_args` options: the preset with ``-K``/``--ftol`` on it."""
    from ..recipe import resolve_accuracy, with_accuracy_options

    acc = resolve_accuracy(args.accuracy)
    changes = {"K": args.steps, "tolerance": args.ftol, "method": args.minimizer}
    return with_accuracy_options(acc, {k: v for k, v in changes.items() if v is not None})


def spec_of(args: argparse.Namespace) -> TissueSpec:
    """The recipe's tissue spec of :func:`tissue_args` and :func:`model_args` options."""
    from ..recipe import TissueSpec

    params = {"kappa": args.kappa, "p0": args.p0}
    if args.mesh is not None:
        from ..io import read

        n = read(args.mesh).n_cells
        return TissueSpec(n, params=params, mesh=str(args.mesh))
    return TissueSpec(args.cells, seed=args.seed, method=args.method, params=params)


def int_list(text: str, what: str = "value") -> list[int]:
    """``"1-6"``, ``"0,3,5-9"`` -> list of ints; a ValueError naming ``what`` otherwise.

    Examples
    --------
    >>> int_list("0,3,5-7")
    [0, 3, 5, 6, 7]
    >>> int_list("5-1", "--seeds")
    Traceback (most recent call last):
    ...
    ValueError: --seeds: the range '5-1' is empty (write it low-high, e.g. '1-5')
    """
    out: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        a, sep, b = part.partition("-")
        try:
            lo = int(a)
            hi = int(b) if sep else lo
        except ValueError:
            raise ValueError(
                f"{what}: {part!r} is not a whole number or a range like 1-6"
            ) from None
        if hi < lo:
            raise ValueError(
                f"{what}: the range {part!r} is empty (write it low-high, e.g. '{hi}-{lo}')"
            )
        out.extend(range(lo, hi + 1))
    if not out:
        raise ValueError(f"{what}: no values in {text!r}")
    return out


def parse_value(text: str) -> Any:
    """A JSON value, else the text itself (``"20"`` -> 20, ``"fast"`` -> ``"fast"``)."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def key_values(pairs: Sequence[str] | None) -> dict[str, list[Any]]:
    """``["K=20", "p0=3.7,3.8"]`` -> ``{"K": [20], "p0": [3.7, 3.8]}``.

    Raises
    ------
    SystemExit
        For an item without ``=``.
    """
    out: dict[str, list[Any]] = {}
    for pair in pairs or ():
        if "=" not in pair:
            raise SystemExit(f"expected NAME=VALUE, got {pair!r}")
        k, v = pair.split("=", 1)
        out[k.strip()] = [parse_value(x) for x in v.split(",")]
    return out

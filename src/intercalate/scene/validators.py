"""Checks of scene values: each validator turns a TOML value into a checked one or raises.

A validator is a function ``check(value) -> value`` with a ``doc`` attribute (its type and
range, for the reference table); it raises :class:`Invalid` with a message, to which the
scene reader adds the key and line (:class:`Problem`, :class:`SceneError`). :class:`Key` and
:class:`Switch` are the entries of the schema table (``intercalate.scene.schema.SCHEMA``).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from ..presets import PRESETS, resolve_accuracy

__all__ = [
    "Problem",
    "SceneError",
    "Invalid",
    "REQUIRED",
    "RULES",
    "Key",
    "Switch",
    "describe",
    "choices_text",
    "v_int",
    "v_float",
    "v_bool",
    "v_str",
    "v_choice",
    "v_list",
    "v_pair",
    "v_accuracy",
    "edge_item",
    "v_edges",
]

#: The edge rules of ``transitions.edges`` besides indices and cell pairs.
RULES = ("shortest", "longest", "median")


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a scene: where, and what."""

    key: str
    message: str
    line: int | None = None
    source: str = "<scene>"

    def __str__(self) -> str:
        where = f"{self.source}:{self.line}" if self.line else self.source
        return f"{where}: {self.key}: {self.message}" if self.key else f"{where}: {self.message}"


class SceneError(ValueError):
    """A scene that cannot run. ``problems`` lists each one (key, line, message).

    ``str(error)`` names the file, and for each problem its line, key and what is wrong: one
    line for one problem, a head line and a line per problem for several.

    Examples
    --------
    >>> print(SceneError([Problem("tissue.cells", "must be >= 4, got 2", 3, "a.toml")], "a.toml"))
    invalid scene a.toml: a.toml:3: tissue.cells: must be >= 4, got 2
    """

    def __init__(self, problems: list[Problem] | str, source: str = "<scene>"):
        if isinstance(problems, str):
            problems = [Problem("", problems, None, source)]
        self.problems = list(problems)
        self.source = source
        n = len(self.problems)
        head = f"invalid scene {source}" + (f" ({n} problems)" if n > 1 else "")
        sep = ":\n  " if n > 1 else ": "
        super().__init__(head + sep + "\n  ".join(str(p) for p in self.problems))

    @property
    def keys(self) -> list[str]:
        """The dotted key of each problem."""
        return [p.key for p in self.problems]


class Invalid(Exception):
    """Raised by a validator; the caller adds key and line."""


#: The default of a key that has none (it must be given).
REQUIRED = object()


def describe(v: Any) -> str:
    """A value as a message shows it: its TOML text and kind, e.g. ``"16" (a string)``."""
    kind = {
        bool: "a boolean",
        int: "an integer",
        float: "a float",
        str: "a string",
        list: "an array",
        dict: "a table",
    }.get(type(v), type(v).__name__)
    text = repr(v) if not isinstance(v, dict) else "{...}"
    if isinstance(v, bool):
        text = "true" if v else "false"
    if isinstance(v, str):
        text = f'"{v}"'
    return f"{text} ({kind})"


def v_int(lo: int | None = None, hi: int | None = None) -> Callable:
    """An integer in ``[lo, hi]`` (bounds optional); booleans and floats are refused."""

    def check(v):
        if isinstance(v, bool) or not isinstance(v, int):
            raise Invalid(f"must be an integer, got {describe(v)}")
        if lo is not None and v < lo:
            raise Invalid(f"must be >= {lo}, got {v}")
        if hi is not None and v > hi:
            raise Invalid(f"must be <= {hi}, got {v}")
        return v

    check.doc = "integer" + _range_doc(lo, hi)
    return check


def _n(v) -> str:
    return str(v) if isinstance(v, int) else f"{v:g}"


def _range_doc(lo, hi, lo_open=False, hi_open=False) -> str:
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {_n(lo)}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {_n(hi)}")
    return (" " + ", ".join(parts)) if parts else ""


def v_float(
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> Callable:
    """A finite number in the range (open or closed ends), returned as float."""

    def check(v):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise Invalid(f"must be a number, got {describe(v)}")
        v = float(v)
        if not math.isfinite(v):
            raise Invalid(f"must be finite, got {v}")
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise Invalid(f"must be {'>' if lo_open else '>='} {lo:g}, got {v:g}")
        if hi is not None and (v >= hi if hi_open else v > hi):
            raise Invalid(f"must be {'<' if hi_open else '<='} {hi:g}, got {v:g}")
        return v

    check.doc = "number" + _range_doc(lo, hi, lo_open, hi_open)
    return check


def v_bool() -> Callable:
    """``true`` or ``false``."""

    def check(v):
        if not isinstance(v, bool):
            raise Invalid(f"must be true or false, got {describe(v)}")
        return v

    check.doc = "true / false"
    return check


def v_str() -> Callable:
    """A string."""

    def check(v):
        if not isinstance(v, str):
            raise Invalid(f"must be a string, got {describe(v)}")
        return v

    check.doc = "string"
    return check


def v_choice(*choices: str) -> Callable:
    """One of ``choices``; a near miss is answered with the nearest."""

    def check(v):
        if not isinstance(v, str):
            raise Invalid(f"must be one of {choices_text(choices)}, got {describe(v)}")
        if v not in choices:
            hint = difflib.get_close_matches(v, choices, n=1)
            extra = f' (did you mean "{hint[0]}"?)' if hint else ""
            raise Invalid(f'must be one of {choices_text(choices)}, got "{v}"{extra}')
        return v

    check.doc = " / ".join(f'"{c}"' for c in choices)
    return check


def choices_text(choices: Iterable) -> str:
    """``"a", "b"``: the choices as a message lists them."""
    return ", ".join(f'"{c}"' for c in choices)


def v_list(
    item: Callable,
    *,
    min_len: int = 1,
    max_len: int | None = None,
    unique: bool = False,
    scalar_ok: bool = False,
) -> Callable:
    """An array whose entries pass ``item`` (its length bounded, optionally unique; a scalar
    accepted as one entry with ``scalar_ok``).
    """

    def check(v):
        if scalar_ok and not isinstance(v, list):
            v = [v]
        if not isinstance(v, list):
            raise Invalid(f"must be an array, got {describe(v)}")
        if len(v) < min_len:
            raise Invalid(
                f"must have at least {min_len} entr{'y' if min_len == 1 else 'ies'}, got {len(v)}"
            )
        if max_len is not None and len(v) > max_len:
            raise Invalid(f"must have at most {max_len} entries, got {len(v)}")
        out = []
        for i, x in enumerate(v):
            try:
                out.append(item(x))
            except Invalid as exc:
                raise Invalid(f"entry {i + 1}: {exc}") from None
        if unique and len(set(map(repr, out))) != len(out):
            raise Invalid("entries must be different")
        return out

    check.doc = f"array of {getattr(item, 'doc', 'values')}"
    return check


def v_pair(item: Callable, *, increasing: bool = False) -> Callable:
    """A two-entry array of ``item`` (``increasing``: low < high)."""
    inner = v_list(item, min_len=2, max_len=2)

    def check(v):
        out = inner(v)
        if increasing and not out[0] < out[1]:
            raise Invalid(f"must be [low, high] with low < high, got {v}")
        return out

    check.doc = f"[a, b] of {getattr(item, 'doc', 'values')}"
    return check


def v_accuracy() -> Callable:
    """A preset name or a table of :class:`~intercalate.presets.Accuracy` fields; returns the
    resolved accuracy.
    """

    def check(v):
        if isinstance(v, str):
            if v not in PRESETS:
                raise Invalid(
                    f'unknown preset "{v}": use one of {choices_text(PRESETS)} or '
                    "a table { K = ..., tolerance = ... }"
                )
            return resolve_accuracy(v)
        if isinstance(v, dict):
            if "K" in v:
                v_int(1, 10_000)(v["K"])
            if "tolerance" in v:
                v_float(0.0, 1e-2, lo_open=True)(v["tolerance"])
            if "preset" in v:
                v_choice(*PRESETS)(v["preset"])
            try:
                return resolve_accuracy(v)
            except ValueError as exc:
                raise Invalid(str(exc)) from None
        raise Invalid(
            f"must be a preset name ({choices_text(PRESETS)}) or a table "
            f"{{ K = ..., tolerance = ... }}, got {describe(v)}"
        )

    check.doc = (
        '"fast" / "default" / "precise", or { K = int, tolerance = number } '
        "(with an optional preset, method, warm_start, path_ftol, refine_saddle)"
    )
    return check


def edge_item(v: Any) -> int | list[int]:
    """One edge: an index >= 0 or a pair ``[i, j]`` of two different cells."""
    if isinstance(v, bool):
        raise Invalid(f"an edge is an index or a pair [i, j] of cells, got {describe(v)}")
    if isinstance(v, int):
        if v < 0:
            raise Invalid(f"an edge index must be >= 0, got {v}")
        return v
    if isinstance(v, list):
        if len(v) != 2 or not all(
            isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in v
        ):
            raise Invalid(f"a pair of cells is [i, j] with two cell indices >= 0, got {v}")
        if v[0] == v[1]:
            raise Invalid(f"the two cells of an edge must differ, got {v}")
        return [int(v[0]), int(v[1])]
    raise Invalid(f"an edge is an index or a pair [i, j] of cells, got {describe(v)}")


def v_edges(allow_all: bool = True) -> Callable:
    """Edges of ``[transitions]``: a rule (``"all"`` if allowed), an index, a cell pair, or an array
    of them.
    """
    rules = (("all",) if allow_all else ()) + RULES

    def check(v):
        if isinstance(v, str):
            return v_choice(*rules)(v)
        if isinstance(v, list) and not allow_all:
            return edge_item(v)
        if isinstance(v, list):
            return v_list(edge_item, unique=True)(v)
        return edge_item(v)

    check.doc = (
        ('"all" / ' if allow_all else "")
        + '"shortest" / "longest" / "median", '
        + (
            "an edge index, an array of indices or of cell pairs [i, j]"
            if allow_all
            else "an edge index or a cell pair [i, j]"
        )
    )
    return check


@dataclass(frozen=True)
class Key:
    """One key of a section: its validator, default (``REQUIRED`` if none) and meaning."""

    check: Callable
    default: Any = None
    doc: str = ""

    @property
    def required(self) -> bool:
        """Whether the key has no default (it must be given)."""
        return self.default is REQUIRED


@dataclass(frozen=True)
class Switch:
    """An effect or output: ``true`` (defaults), a table of its keys, or ``false`` (off)."""

    keys: dict
    doc: str = ""
    table_required: bool = False  # true alone is not enough (a key has no default)

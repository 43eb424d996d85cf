"""Scene files: TOML in, a validated :class:`Scene` out, or a clear error naming key and line.

A scene names a tissue, the physics effects to include, the transitions to study and the
outputs wanted; :mod:`intercalate.scene.plan` works out what to compute. The sections::

    [scene]        name, description, accuracy ("fast" | "default" | "precise" | {K, tolerance})
    [run]          jobs, scheduler, chunk_size (how, never what: not part of any cache key)
    [tissue]       cells, seed | seeds, method, packing_fraction, relax | mesh, box
    [effects]      area_elasticity, perimeter_elasticity, line_tension,
                   preferred_area_variation, passive_t1, noise, directed_motion
    [transitions]  edges, path, path_seed
    [outputs]      trace, render, paraview, barrier_statistics, meanfield, aboav_weaire,
                   trap_correlation, caging_time, walks, tau_contour, sweep, report
    [sweep]        parameter, values

Every effect and output is a switch: ``true`` (its defaults), a table of its parameters, or
``false`` / absent (off). ``SCHEMA`` holds every key with its check, default and meaning;
:func:`schema_markdown` prints it as the reference table of the scenes page of the guide
(``docs/guide/scenes.md``).

``tomllib`` reports no positions for the values it parses, so :func:`key_lines` finds the line
of every key in the source text itself (table headers, dotted keys, inline tables). An
unknown key, a wrong type or an impossible value raises :class:`SceneError`, which lists every
problem as ``file:line: key: message`` before anything runs.
"""

from __future__ import annotations

import copy
import difflib
import math
import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..presets import PRESETS, Accuracy, resolve_accuracy

__all__ = [
    "SCHEMA",
    "Scene",
    "SceneError",
    "builtin_scene_path",
    "builtin_scenes",
    "key_lines",
    "load_scene",
    "parse_scene",
    "parse_override",
    "schema_markdown",
    "DEFAULT_X",
    "DEFAULT_B",
    "ENERGY_EFFECTS",
    "MIGRATION_OUTPUTS",
]

#: ``x = eps/eps0`` of Fig. 4(a) (the default of ``effects.noise.x``).
DEFAULT_X = (2.0, 1.32, 1.1, 1.06, 1.02)
#: ``b/(omega0 eps0)`` of Fig. 4(b) (the default of ``effects.directed_motion.b``).
DEFAULT_B = (0.1, 0.01, 0.001, 0.0001)
#: Effects that are terms of the vertex-model energy.
ENERGY_EFFECTS = ("area_elasticity", "perimeter_elasticity", "line_tension")
#: Outputs that use the migration models (and need the ``noise`` effect).
MIGRATION_OUTPUTS = ("trap_correlation", "caging_time", "walks", "tau_contour")
#: Outputs that need a tissue.
TISSUE_OUTPUTS = ("trace", "render", "paraview", "barrier_statistics", "aboav_weaire", "sweep")
RULES = ("shortest", "longest", "median")
RSA_JAMMING = 0.547


# ------------------------------------------------------------------------------------------
# errors and key positions
# ------------------------------------------------------------------------------------------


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

    ``str(error)`` names the file, and for each problem its line, key and what is wrong.
    """

    def __init__(self, problems: list[Problem] | str, source: str = "<scene>"):
        if isinstance(problems, str):
            problems = [Problem("", problems, None, source)]
        self.problems = list(problems)
        self.source = source
        n = len(self.problems)
        head = f"invalid scene {source}" + (f" ({n} problems)" if n > 1 else "")
        super().__init__(head + ":\n  " + "\n  ".join(str(p) for p in self.problems))

    @property
    def keys(self) -> list[str]:
        return [p.key for p in self.problems]


class _Invalid(Exception):
    """Raised by a validator; the caller adds key and line."""


_BARE = re.compile(r"[A-Za-z0-9_-]+")


def _split_key(text: str) -> tuple[str, ...] | None:
    """``a."b c".d`` -> ``("a", "b c", "d")``; None if it is not a TOML key."""
    parts, i, s = [], 0, text.strip()
    while i < len(s):
        while i < len(s) and s[i] in " \t":
            i += 1
        if i >= len(s):
            return None
        if s[i] in "\"'":
            q = s[i]
            j = s.find(q, i + 1)
            if j < 0:
                return None
            parts.append(s[i + 1 : j])
            i = j + 1
        else:
            m = _BARE.match(s, i)
            if not m:
                return None
            parts.append(m.group(0))
            i = m.end()
        while i < len(s) and s[i] in " \t":
            i += 1
        if i < len(s):
            if s[i] != ".":
                return None
            i += 1
    return tuple(parts) if parts else None


def _scan_value(rest: str, prefix: tuple, lineno: int, out: dict) -> tuple[int, str | None]:
    """Record the keys of inline tables in a value.

    Returns the net number of ``[`` left open on this line (negative when it closes more than
    it opens) and the delimiter of a multi-line string left open (or None).
    """
    stack: list[tuple | None] = []
    depth = 0
    key_start: int | None = None
    last_key: tuple | None = None
    i = 0
    while i < len(rest):
        c = rest[i]
        if rest.startswith('"""', i) or rest.startswith("'''", i):
            q = rest[i : i + 3]
            j = rest.find(q, i + 3)
            if j < 0:
                return depth, q
            i = j + 3
            continue
        if c in "\"'":
            j = i + 1
            while j < len(rest) and rest[j] != c:
                j += 2 if (c == '"' and rest[j] == "\\") else 1
            i = j + 1
            continue
        if c == "#":
            break
        if c == "{":
            stack.append(last_key if last_key is not None else prefix)
            key_start = i + 1
        elif c == "}":
            if stack:
                stack.pop()
            key_start = None
        elif c == "[":
            depth += 1
            stack.append(None)
        elif c == "]":
            depth -= 1
            if stack:
                stack.pop()
        elif c == ",":
            if stack and stack[-1] is not None:
                key_start = i + 1
        elif c == "=" and stack and stack[-1] is not None and key_start is not None:
            k = _split_key(rest[key_start:i])
            if k:
                last_key = stack[-1] + k
                out.setdefault(last_key, lineno)
            key_start = None
        i += 1
    return depth, None


def key_lines(text: str) -> dict[tuple[str, ...], int]:
    """The line (1-based) of every key and table header in TOML source text.

    Keys are tuples of path parts: ``("tissue", "cells")``; ``[outputs.render]`` gives
    ``("outputs", "render")``; ``render = { fps = 8 }`` under ``[outputs]`` gives both
    ``("outputs", "render")`` and ``("outputs", "render", "fps")``. Keys inside arrays of
    inline tables and inside multi-line strings are not recorded (look up their parent).

    >>> lines = key_lines("[tissue]\\ncells = 16\\n[outputs]\\nrender = { fps = 4 }\\n")
    >>> lines[("tissue", "cells")], lines[("outputs", "render", "fps")]
    (2, 4)
    """
    out: dict[tuple[str, ...], int] = {}
    table: tuple[str, ...] = ()
    depth = 0
    in_ml: str | None = None
    for lineno, line in enumerate(text.splitlines(), 1):
        if in_ml:
            j = line.find(in_ml)
            if j < 0:
                continue
            line = line[j + 3 :]
            in_ml = None
            d, in_ml = _scan_value(line, table, lineno, {})
            depth = max(0, depth + d)
            continue
        if depth > 0:  # inside a multi-line array: no keys here
            d, in_ml = _scan_value(line, table, lineno, {})
            depth = max(0, depth + d)
            continue
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        m = re.match(r"^\[\[?(.*?)\]\]?\s*(#.*)?$", s)
        if m:
            k = _split_key(m.group(1))
            if k is not None:
                table = k
                out.setdefault(table, lineno)
            continue
        eq = _find_eq(s)
        if eq is None:
            continue
        k = _split_key(s[:eq])
        if k is None:
            continue
        full = table + k
        out.setdefault(full, lineno)
        d, in_ml = _scan_value(s[eq + 1 :], full, lineno, out)
        depth = max(0, d)
    return out


def _find_eq(s: str) -> int | None:
    """Index of the ``=`` that ends the key of a key/value line (quotes respected)."""
    i = 0
    while i < len(s):
        c = s[i]
        if c in "\"'":
            j = s.find(c, i + 1)
            if j < 0:
                return None
            i = j + 1
            continue
        if c == "=":
            return i
        if c == "#":
            return None
        i += 1
    return None


# ------------------------------------------------------------------------------------------
# validators
# ------------------------------------------------------------------------------------------

_REQUIRED = object()


def _describe(v: Any) -> str:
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
    def check(v):
        if isinstance(v, bool) or not isinstance(v, int):
            raise _Invalid(f"must be an integer, got {_describe(v)}")
        if lo is not None and v < lo:
            raise _Invalid(f"must be >= {lo}, got {v}")
        if hi is not None and v > hi:
            raise _Invalid(f"must be <= {hi}, got {v}")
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
    def check(v):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise _Invalid(f"must be a number, got {_describe(v)}")
        v = float(v)
        if not math.isfinite(v):
            raise _Invalid(f"must be finite, got {v}")
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise _Invalid(f"must be {'>' if lo_open else '>='} {lo:g}, got {v:g}")
        if hi is not None and (v >= hi if hi_open else v > hi):
            raise _Invalid(f"must be {'<' if hi_open else '<='} {hi:g}, got {v:g}")
        return v

    check.doc = "number" + _range_doc(lo, hi, lo_open, hi_open)
    return check


def v_bool() -> Callable:
    def check(v):
        if not isinstance(v, bool):
            raise _Invalid(f"must be true or false, got {_describe(v)}")
        return v

    check.doc = "true / false"
    return check


def v_str() -> Callable:
    def check(v):
        if not isinstance(v, str):
            raise _Invalid(f"must be a string, got {_describe(v)}")
        return v

    check.doc = "string"
    return check


def v_choice(*choices: str) -> Callable:
    def check(v):
        if not isinstance(v, str):
            raise _Invalid(f"must be one of {_choices(choices)}, got {_describe(v)}")
        if v not in choices:
            hint = difflib.get_close_matches(v, choices, n=1)
            extra = f' (did you mean "{hint[0]}"?)' if hint else ""
            raise _Invalid(f'must be one of {_choices(choices)}, got "{v}"{extra}')
        return v

    check.doc = " / ".join(f'"{c}"' for c in choices)
    return check


def _choices(choices) -> str:
    return ", ".join(f'"{c}"' for c in choices)


def v_list(
    item: Callable,
    *,
    min_len: int = 1,
    max_len: int | None = None,
    unique: bool = False,
    scalar_ok: bool = False,
) -> Callable:
    def check(v):
        if scalar_ok and not isinstance(v, list):
            v = [v]
        if not isinstance(v, list):
            raise _Invalid(f"must be an array, got {_describe(v)}")
        if len(v) < min_len:
            raise _Invalid(
                f"must have at least {min_len} entr{'y' if min_len == 1 else 'ies'}, got {len(v)}"
            )
        if max_len is not None and len(v) > max_len:
            raise _Invalid(f"must have at most {max_len} entries, got {len(v)}")
        out = []
        for i, x in enumerate(v):
            try:
                out.append(item(x))
            except _Invalid as exc:
                raise _Invalid(f"entry {i + 1}: {exc}") from None
        if unique and len(set(map(repr, out))) != len(out):
            raise _Invalid("entries must be different")
        return out

    check.doc = f"array of {getattr(item, 'doc', 'values')}"
    return check


def v_pair(item: Callable, *, increasing: bool = False) -> Callable:
    inner = v_list(item, min_len=2, max_len=2)

    def check(v):
        out = inner(v)
        if increasing and not out[0] < out[1]:
            raise _Invalid(f"must be [low, high] with low < high, got {v}")
        return out

    check.doc = f"[a, b] of {getattr(item, 'doc', 'values')}"
    return check


def v_accuracy() -> Callable:
    def check(v):
        if isinstance(v, str):
            if v not in PRESETS:
                raise _Invalid(
                    f'unknown preset "{v}": use one of {_choices(PRESETS)} or '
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
                raise _Invalid(str(exc)) from None
        raise _Invalid(
            f"must be a preset name ({_choices(PRESETS)}) or a table "
            f"{{ K = ..., tolerance = ... }}, got {_describe(v)}"
        )

    check.doc = (
        '"fast" / "default" / "precise", or { K = int, tolerance = number } '
        "(with an optional preset, method, warm_start, path_ftol, refine_saddle)"
    )
    return check


def _edge_item(v):
    if isinstance(v, bool):
        raise _Invalid(f"an edge is an index or a pair [i, j] of cells, got {_describe(v)}")
    if isinstance(v, int):
        if v < 0:
            raise _Invalid(f"an edge index must be >= 0, got {v}")
        return v
    if isinstance(v, list):
        if len(v) != 2 or not all(
            isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in v
        ):
            raise _Invalid(f"a pair of cells is [i, j] with two cell indices >= 0, got {v}")
        if v[0] == v[1]:
            raise _Invalid(f"the two cells of an edge must differ, got {v}")
        return [int(v[0]), int(v[1])]
    raise _Invalid(f"an edge is an index or a pair [i, j] of cells, got {_describe(v)}")


def v_edges(allow_all: bool = True) -> Callable:
    rules = (("all",) if allow_all else ()) + RULES

    def check(v):
        if isinstance(v, str):
            return v_choice(*rules)(v)
        if isinstance(v, list) and not allow_all:
            return _edge_item(v)
        if isinstance(v, list):
            return v_list(_edge_item, unique=True)(v)
        return _edge_item(v)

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
    """One key of a section: its validator, default (``_REQUIRED`` if none) and meaning."""

    check: Callable
    default: Any = None
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is _REQUIRED


@dataclass(frozen=True)
class Switch:
    """An effect or output: ``true`` (defaults), a table of its keys, or ``false`` (off)."""

    keys: dict
    doc: str = ""
    table_required: bool = False  # true alone is not enough (a key has no default)


# ------------------------------------------------------------------------------------------
# the schema
# ------------------------------------------------------------------------------------------

_pos = v_float(0.0, lo_open=True)

SCHEMA: dict[str, dict] = {
    "scene": {
        "name": Key(v_str(), None, "short name (default: the file's stem)"),
        "description": Key(v_str(), "", "one paragraph, shown at the top of the report"),
        "accuracy": Key(
            v_accuracy(),
            "default",
            "accuracy preset, or explicit K and tolerance (and, optionally, the minimiser "
            "`method` and the path options of `intercalate.presets.Accuracy`); presets are "
            "provisional",
        ),
    },
    "run": {
        "jobs": Key(v_int(1, 4096), None, "local processes for surveys (default: all cores)"),
        "scheduler": Key(
            v_str(),
            None,
            'Dask scheduler for surveys: "dask" (a local cluster) or an address "tcp://host:8786"',
        ),
        "chunk_size": Key(v_int(1, 10_000), 8, "edges per survey task"),
    },
    "tissue": {
        "cells": Key(v_int(4, 1_000_000), 64, "number of cells (mean area 1)"),
        "seed": Key(v_int(0), None, "one random seed (or use seeds)"),
        "seeds": Key(
            v_list(v_int(0), unique=True), None, "random seeds, one tissue each (default [1])"
        ),
        "method": Key(
            v_choice("rsa", "poisson", "honeycomb"),
            "rsa",
            "seed points: random sequential addition, Poisson, or a honeycomb",
        ),
        "packing_fraction": Key(
            v_float(0.0, RSA_JAMMING, lo_open=True, hi_open=True),
            None,
            "RSA packing fraction (default 0.5)",
        ),
        "relax": Key(
            v_choice("passive", "fixed"),
            "passive",
            "relax the generated tissue letting edges flip (passive) or at fixed topology",
        ),
        "mesh": Key(
            v_str(),
            None,
            "read the tissue from this mesh file (relative to the scene file) instead "
            "of generating it",
        ),
        "box": Key(v_pair(_pos), None, "periodic box [Lx, Ly] of a mesh that does not store it"),
    },
    "effects": {
        "area_elasticity": Switch(
            {
                "k": Key(v_float(0.0), 1.0, "area stiffness (the energy unit: 1)"),
                "a0": Key(_pos, 1.0, "preferred area A0 (the length unit: 1)"),
            },
            "area term k (A_i - A0_i)^2",
        ),
        "perimeter_elasticity": Switch(
            {
                "kappa": Key(v_float(0.0), 1.0, "perimeter stiffness kappa"),
                "p0": Key(_pos, 3.722, "target shape index p0"),
            },
            "perimeter term kappa (P_i - p0)^2",
        ),
        "line_tension": Switch(
            {
                "gamma": Key(v_float(), _REQUIRED, "tension per unit length of cell boundary"),
            },
            "line tension gamma P_i",
            table_required=True,
        ),
        "preferred_area_variation": Switch(
            {
                "spread": Key(
                    v_float(0.0, 0.5, lo_open=True),
                    _REQUIRED,
                    "standard deviation of A0_i / A0 (normal, clipped to [0.2, 1.8], "
                    "rescaled to mean 1, seeded by the tissue seed)",
                ),
            },
            "cell-to-cell variation of the preferred area, A0 -> A0_i",
            table_required=True,
        ),
        "passive_t1": Switch(
            {
                "threshold": Key(
                    v_float(0.0, 0.1, lo_open=True),
                    1e-6,
                    "edges shorter than this while relaxing are closed, and may "
                    "reopen the other way",
                ),
            },
            "passive T1 flips of other edges along each T1 path",
        ),
        "noise": Switch(
            {
                "x": Key(
                    v_list(_pos, unique=True),
                    list(DEFAULT_X),
                    "effective temperatures x = eps/eps0 of the migration models",
                ),
                "barriers": Key(
                    v_choice("exponential", "measured"),
                    "exponential",
                    "barrier density: exponential (closed forms) or the barriers "
                    "measured by this scene's survey",
                ),
                "eps0": Key(_pos, 1.0, "eps0 of the exponential density (energy unit)"),
            },
            "noise eps of the migration models (trap, SGR)",
        ),
        "dynamics": Switch(
            {
                "T": Key(v_float(0.0), 0.01, "temperature (energy unit)"),
                "v0": Key(v_float(0.0), 0.0, "self-propulsion speed (0: Brownian)"),
                "Dr": Key(v_float(0.0), 1.0, "rotational diffusion of the polarities"),
                "dt": Key(v_float(0.0, 0.1, lo_open=True), 0.01, "time step"),
                "steps": Key(v_int(1, 100_000_000), 20000, "steps after a 10% burn-in"),
                "sample_every": Key(v_int(1), 20, "steps between samples"),
                "seed": Key(v_int(0), 0, "seed of the noise"),
                "frames": Key(v_int(0, 2000), 24, "frames of the ParaView series and movie"),
                "movie": Key(v_bool(), True, "render the frames as a GIF (needs off-screen VTK)"),
            },
            "overdamped Brownian / active dynamics of the first relaxed tissue: MSD, "
            "alpha2, F_s, T1 rate (figures, JSON), a ParaView series and a movie",
        ),
        "directed_motion": Switch(
            {
                "b": Key(
                    v_list(v_float(0.0, lo_open=True), unique=True),
                    list(DEFAULT_B),
                    "ramp rates b/(omega0 eps0) of the SGR-like model",
                ),
            },
            "directed motion b of the SGR-like model",
        ),
    },
    "transitions": {
        "edges": Key(v_edges(True), "all", "edges of every tissue whose barrier is surveyed"),
        "path": Key(
            v_edges(False),
            None,
            "the edge of the single T1 path (trace, render, paraview); default: the "
            'edges if they name one, else "median"',
        ),
        "path_seed": Key(v_int(0), None, "the tissue of the single path (default: first seed)"),
    },
    "outputs": {
        "trace": Switch({}, "Fig. 1: energy trace of the single T1 path (CSV + PNG)"),
        "render": Switch(
            {
                "format": Key(v_choice("gif", "mp4"), "gif", "movie format"),
                "fps": Key(v_float(0.1, 120.0), 8.0, "frames per second"),
                "size": Key(v_pair(v_int(64, 8192)), [960, 540], "frame size [w, h] in pixels"),
                "color_by": Key(v_str(), "shape_index", "cell colouring (see intercalate render)"),
                "frame": Key(v_bool(), True, "also a PNG of the barrier frame"),
                "tissue": Key(v_bool(), True, "also a PNG of the relaxed tissue"),
            },
            "Fig. 1: the single T1 path rendered (GIF/MP4 and PNGs)",
        ),
        "paraview": Switch(
            {
                "path": Key(v_bool(), True, "the single T1 path as a .pvd series"),
                "tissues": Key(v_bool(), True, "every relaxed tissue as .vtu"),
                "time": Key(v_choice("length", "step"), "length", "time axis of the series"),
            },
            "ParaView files",
        ),
        "barrier_statistics": Switch(
            {
                "bins": Key(v_int(3, 500), 25, "histogram bins of Fig. 2(b), 2(c)"),
                "n_boot": Key(v_int(0, 100_000), 2000, "bootstrap replicates of c"),
                "n_sim": Key(v_int(0, 100_000), 500, "synthetic samples of the goodness of fit"),
                "seed": Key(v_int(0), 1, "seed of the bootstrap and simulations"),
                "lengths": Key(v_bool(), True, "also the edge-length figure (du against L)"),
                "csv": Key(v_bool(), True, "also the survey table as CSV"),
            },
            "Fig. 2(b), 2(c): every barrier of every tissue, and their statistics",
        ),
        "meanfield": Switch(
            {
                "simulated": Key(v_bool(), True, "lay the survey's T1 traces over the mean field"),
                "q_s": Key(
                    v_pair(v_int(-6, 4), increasing=True),
                    [-4, 0],
                    "range of Q_S = (6 - Z_S1) + (6 - Z_S2) of the mean-field profiles "
                    "(the mean field has a barrier for Q_S <= 0)",
                ),
            },
            "Fig. 2(a): the four-cell mean field (with the simulated traces)",
        ),
        "aboav_weaire": Switch({}, "Fig. S1: the Aboav-Weaire law of the relaxed tissues"),
        "trap_correlation": Switch(
            {
                "x": Key(v_list(_pos, unique=True), None, "x values (default: effects.noise.x)"),
                "t_range": Key(v_pair(_pos, increasing=True), [1e-2, 1e8], "omega0 t range"),
                "points": Key(v_int(10, 100_000), 400, "times on the curve"),
                "kmc": Key(
                    v_int(0, 10_000_000), 0, "regions of a kinetic Monte Carlo check (0: none)"
                ),
            },
            "Fig. 4(a): trap-model correlation C(t)",
        ),
        "caging_time": Switch(
            {
                "x_range": Key(
                    v_pair(_pos, increasing=True),
                    [1.06, 2.5],
                    "x range of the trap-model curve (x > 1)",
                ),
                "sgr_x_range": Key(
                    v_pair(_pos, increasing=True), [0.5, 2.5], "x range of the SGR curves"
                ),
                "points": Key(v_int(3, 10_000), 41, "points on each curve"),
                "inset": Key(v_bool(), True, "inset tau(b) at x = 1.1"),
            },
            "Fig. 4(b): caging time tau(x), trap and SGR-like models",
        ),
        "walks": Switch(
            {
                "x": Key(v_list(_pos, unique=True), None, "x values (default: effects.noise.x)"),
                "b": Key(
                    v_float(0.0),
                    None,
                    "ramp b (default: the first of effects.directed_motion.b, 0 without it)",
                ),
                "tracks": Key(v_int(1, 1_000_000), 400, "walks per x"),
                "frames": Key(v_int(10, 10_000_000), 8000, "frames per walk"),
                "cage_size": Key(_pos, 0.1, "rattle amplitude in the cage"),
                "seed": Key(v_int(0), 0, "seed of the first walk set"),
                "shift_x": Key(
                    v_list(_pos, unique=True, min_len=0),
                    [1.1, 1.5, 2.0],
                    "x values of a second walk set at the same b, where the caging times "
                    "differ (the paper's shift); [] for none",
                ),
                "scan_b": Key(
                    v_list(_pos, unique=True, min_len=0),
                    [1e-4, 1e-8, 1e-12],
                    "ramps b at which the caging times at the extremes of x are compared "
                    "(how small b must be for the walks at x to shift)",
                ),
            },
            "Fig. 4(c), 4(d): MSD and non-Gaussian parameter of caged walks",
        ),
        "tau_contour": Switch(
            {
                "x_range": Key(v_pair(_pos, increasing=True), [0.4, 2.0], "x range"),
                "b_range": Key(v_pair(_pos, increasing=True), [1e-4, 1.0], "b range (log)"),
                "resolution": Key(
                    v_pair(v_int(2, 2000)),
                    [33, 25],
                    "grid [n_x, n_b] (the cost is n_x n_b caging times)",
                ),
            },
            "Fig. S3: contour of log10 tau(x, b) of the SGR-like model",
        ),
        "sweep": Switch(
            {},
            "the swept parameter against <du>, c and the fraction of small "
            "barriers (needs [sweep])",
        ),
        "report": Switch(
            {
                "title": Key(v_str(), None, "report title (default: the scene's name)"),
            },
            "report.md and report.html: every figure, and our numbers beside the paper's",
        ),
    },
    "sweep": {
        "parameter": Key(
            v_str(), _REQUIRED, 'the swept key, e.g. "effects.perimeter_elasticity.p0"'
        ),
        "values": Key(v_list(lambda v: v, unique=True), _REQUIRED, "its values"),
    },
}

SECTIONS = tuple(SCHEMA)


# ------------------------------------------------------------------------------------------
# the scene
# ------------------------------------------------------------------------------------------


@dataclass
class Scene:
    """A validated scene. Sections are plain dicts with every default filled in.

    Attributes
    ----------
    name, description : str
    source : str
        Where it came from (a path, ``builtin:NAME`` or ``<string>``).
    base_dir : Path
        Folder of relative paths (the scene file's).
    accuracy : Accuracy
        Its ``method`` is the minimiser of every relaxation (:attr:`minimizer`).
    run : dict
        ``jobs``, ``scheduler``, ``chunk_size``.
    tissue : dict
        ``cells``, ``seeds`` (list), ``method``, ``packing_fraction``, ``relax``, ``mesh``
        (absolute path or None), ``box``.
    effects : dict
        Enabled effects only: name -> parameters.
    transitions : dict
        ``edges``, ``path``, ``path_seed``.
    outputs : dict
        Requested outputs only: name -> parameters.
    sweep : dict or None
        ``parameter`` (a tuple path) and ``values``.
    text : str
        The source text.
    """

    name: str
    description: str
    source: str
    base_dir: Path
    accuracy: Accuracy
    run: dict
    tissue: dict
    effects: dict
    transitions: dict
    outputs: dict
    sweep: dict | None = None
    text: str = ""
    overrides: dict = field(default_factory=dict)

    @property
    def minimizer(self) -> str:
        """The minimiser of every relaxation: the accuracy's ``method``."""
        return getattr(self.accuracy, "method", "lbfgs")

    @property
    def seeds(self) -> list[int]:
        return list(self.tissue["seeds"])

    def needs_tissue(self) -> bool:
        """Whether any requested output needs a simulated tissue."""
        if any(o in self.outputs for o in TISSUE_OUTPUTS) or "dynamics" in self.effects:
            return True
        if "meanfield" in self.outputs and self.outputs["meanfield"]["simulated"]:
            return True
        noise = self.effects.get("noise")
        migr = any(o in self.outputs for o in MIGRATION_OUTPUTS)
        return bool(noise and noise["barriers"] == "measured" and migr)

    def with_value(self, path: tuple[str, ...], value) -> Scene:
        """A copy with one (already validated) value replaced, e.g. a sweep point."""
        s = copy.deepcopy(self)
        sec = path[0]
        target = getattr(s, sec)
        for p in path[1:-1]:
            target = target[p]
        target[path[-1]] = value
        s.sweep = None
        return s

    def to_dict(self) -> dict:
        """The resolved scene (defaults filled in), as TOML-able data."""
        d = {
            "scene": {
                "name": self.name,
                "description": self.description,
                "accuracy": self.accuracy.to_dict(),
                "minimizer": self.minimizer,
            },
            "run": {k: v for k, v in self.run.items() if v is not None},
            "tissue": {k: v for k, v in self.tissue.items() if v is not None},
            "effects": copy.deepcopy(self.effects),
            "transitions": {k: v for k, v in self.transitions.items() if v is not None},
            "outputs": {
                k: {kk: vv for kk, vv in v.items() if vv is not None}
                for k, v in self.outputs.items()
            },
        }
        if self.sweep:
            d["sweep"] = {
                "parameter": ".".join(self.sweep["parameter"]),
                "values": list(self.sweep["values"]),
            }
        return d


# ------------------------------------------------------------------------------------------
# loading
# ------------------------------------------------------------------------------------------


def _builtin_dir():
    from importlib import resources

    return resources.files("intercalate") / "data" / "scenes"


def builtin_scenes() -> dict[str, Path]:
    """The scenes shipped with the package: name -> path (``paper``, ``t1_talk`` ...)."""
    d = _builtin_dir()
    out = {}
    try:
        for entry in d.iterdir():
            if entry.name.endswith(".toml"):
                out[entry.name[:-5]] = Path(str(entry))
    except (FileNotFoundError, NotADirectoryError):  # pragma: no cover - broken install
        pass
    return dict(sorted(out.items()))


def builtin_scene_path(name: str = "paper") -> Path:
    """Path of a built-in scene (``"paper"`` is the default job)."""
    scenes = builtin_scenes()
    stem = name[:-5] if name.endswith(".toml") else name
    if stem not in scenes:
        raise SceneError(
            f"no built-in scene {name!r} (built-in: {', '.join(scenes) or 'none'})", name
        )
    return scenes[stem]


def parse_override(text: str) -> tuple[str, Any]:
    """``"tissue.cells=16"`` -> ``("tissue.cells", 16)``; the value is read as TOML (a bare
    word that is not TOML is taken as a string)."""
    if "=" not in text:
        raise SceneError(f"an override is KEY=VALUE, got {text!r}", "--set")
    key, value = text.split("=", 1)
    key = key.strip()
    try:
        v = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        v = value.strip()
    return key, v


def load_scene(
    source: str | os.PathLike | None = None, *, overrides: Mapping[str, Any] | None = None
) -> Scene:
    """Read and validate a scene.

    Parameters
    ----------
    source : path, built-in name, or None
        A TOML file; the name of a built-in scene (``"paper"``, ``"t1_talk"`` ..., see
        :func:`builtin_scenes`); ``None`` for the paper scene (the default job).
    overrides : mapping, optional
        Dotted keys and values applied on top of the file, e.g. ``{"tissue.cells": 16,
        "scene.accuracy": "fast"}``, validated like the file's own (their "line" is
        ``override``).

    Raises
    ------
    SceneError
        Listing every problem with its key and line.
    """
    if source is None:
        path, label = builtin_scene_path("paper"), "builtin:paper"
    else:
        p = Path(os.fspath(source))
        if p.exists():
            path, label = p, os.fspath(source)
        elif (
            p.suffix in ("", ".toml")
            and os.sep not in os.fspath(source)
            and p.stem in builtin_scenes()
        ):
            path, label = builtin_scene_path(p.stem), f"builtin:{p.stem}"
        else:
            names = ", ".join(builtin_scenes())
            raise SceneError(
                f"no scene file {os.fspath(source)!r} (and no built-in scene of "
                f"that name; built-in: {names})",
                os.fspath(source),
            )
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read the scene: {exc}", label) from exc
    return parse_scene(
        text,
        source=label,
        base_dir=Path(path).resolve().parent,
        overrides=overrides,
        default_name=Path(path).stem,
    )


def parse_scene(
    text: str,
    *,
    source: str = "<string>",
    base_dir: str | os.PathLike = ".",
    overrides: Mapping[str, Any] | None = None,
    default_name: str | None = None,
) -> Scene:
    """Validate scene text (see :func:`load_scene`)."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column \d+\)", msg)
        line = int(m.group(1)) if m else None
        raise SceneError([Problem("", f"not valid TOML: {msg}", line, source)], source) from None
    lines = key_lines(text)
    over_keys: set[tuple] = set()
    problems: list[Problem] = []
    for dotted, value in (overrides or {}).items():
        path = tuple(dotted.split("."))
        if not all(path):
            problems.append(Problem(dotted, "not a dotted key", None, "override"))
            continue
        _apply_override(raw, path, value)
        over_keys.add(path)
    v = _Validator(source, lines, over_keys, problems)
    scene = v.scene(raw, Path(base_dir), default_name or "scene", text)
    if v.problems:
        raise SceneError(v.problems, source)
    scene.overrides = dict(overrides or {})
    return scene


def _apply_override(raw: dict, path: tuple, value) -> None:
    """Set ``raw[path] = value``, making tables on the way (``outputs.render = true`` becomes
    a table, so that ``outputs.render.fps`` can be set); ``tissue.seed(s)`` replaces its
    alias."""
    d = raw
    for p in path[:-1]:
        if not isinstance(d.get(p), dict):
            d[p] = {}
        d = d[p]
    d[path[-1]] = value
    if path[:1] == ("tissue",) and path[-1] in ("seed", "seeds"):
        d.pop("seeds" if path[-1] == "seed" else "seed", None)


class _Validator:
    def __init__(self, source, lines, over_keys, problems):
        self.source = source
        self.lines = lines
        self.over = over_keys
        self.problems = problems

    # -- helpers --------------------------------------------------------------------------
    def line(self, path: tuple) -> int | None:
        for n in range(len(path), 0, -1):
            if path[:n] in self.lines:
                return self.lines[path[:n]]
        return None

    def err(self, path: tuple, msg: str) -> None:
        if any(path[: len(o)] == o for o in self.over):
            self.problems.append(Problem(".".join(path), msg, None, "override"))
        else:
            self.problems.append(Problem(".".join(path), msg, self.line(path), self.source))

    def unknown(self, path: tuple, key: str, known) -> None:
        hint = difflib.get_close_matches(key, list(known), n=1)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        where = f"[{'.'.join(path)}]" if path else "the top level"
        self.err(path + (key,), f"unknown key {key!r} in {where}{extra}; known: {', '.join(known)}")

    def table(self, path: tuple, raw, schema: dict) -> dict:
        """Validate a table of plain keys; returns every key (defaults filled in)."""
        if raw is None:
            raw = {}
        if not isinstance(raw, dict):
            self.err(path, f"must be a table, got {_describe(raw)}")
            raw = {}
        out = {}
        for k in raw:
            if k not in schema:
                self.unknown(path, k, schema)
        for k, spec in schema.items():
            if k in raw:
                try:
                    out[k] = spec.check(raw[k])
                except _Invalid as exc:
                    self.err(path + (k,), str(exc))
                    out[k] = None if spec.required else copy.deepcopy(spec.default)
            elif spec.required:
                self.err(path + (k,), "is required")
                out[k] = None
            else:
                out[k] = copy.deepcopy(spec.default)
        return out

    def switches(self, path: tuple, raw, schema: dict) -> dict:
        """Validate a table of switches; returns the enabled ones with their parameters."""
        if raw is None:
            raw = {}
        if not isinstance(raw, dict):
            self.err(path, f"must be a table, got {_describe(raw)}")
            return {}
        out = {}
        for k, v in raw.items():
            if k not in schema:
                self.unknown(path, k, schema)
                continue
            sw: Switch = schema[k]
            if v is False:
                continue
            if v is True:
                if sw.table_required:
                    req = [n for n, s in sw.keys.items() if s.required]
                    self.err(
                        path + (k,),
                        f"true is not enough: give its "
                        f"{', '.join(req)}, e.g. {k} = {{ {req[0]} = ... }}",
                    )
                    continue
                out[k] = {n: copy.deepcopy(s.default) for n, s in sw.keys.items()}
                continue
            if not isinstance(v, dict):
                self.err(
                    path + (k,),
                    f"must be true, false or a table of its keys "
                    f"({', '.join(sw.keys) or 'none'}), got {_describe(v)}",
                )
                continue
            out[k] = self.table(path + (k,), v, sw.keys)
        return out

    # -- the scene ------------------------------------------------------------------------
    def scene(self, raw: dict, base_dir: Path, default_name: str, text: str) -> Scene:
        for k in raw:
            if k not in SCHEMA:
                self.unknown((), k, SCHEMA)
        head = self.table(("scene",), raw.get("scene"), SCHEMA["scene"])
        run = self.table(("run",), raw.get("run"), SCHEMA["run"])
        tissue = self.table(("tissue",), raw.get("tissue"), SCHEMA["tissue"])
        effects = self.switches(("effects",), raw.get("effects"), SCHEMA["effects"])
        transitions = self.table(("transitions",), raw.get("transitions"), SCHEMA["transitions"])
        outputs = self.switches(("outputs",), raw.get("outputs"), SCHEMA["outputs"])
        sweep = None
        if "sweep" in raw:
            sweep = self.table(("sweep",), raw.get("sweep"), SCHEMA["sweep"])
        acc = head["accuracy"]
        if not isinstance(acc, Accuracy):
            acc = resolve_accuracy(None)
        scene = Scene(
            name=head["name"] or default_name,
            description=head["description"],
            source=self.source,
            base_dir=base_dir,
            accuracy=acc,
            run=run,
            tissue=tissue,
            effects=effects,
            transitions=transitions,
            outputs=outputs,
            sweep=None,
            text=text,
        )
        self.check_run(scene)
        self.check_tissue(scene, raw.get("tissue") or {}, base_dir)
        self.check_effects(scene)
        self.check_transitions(scene, raw.get("transitions") or {})
        self.check_outputs(scene)
        if sweep is not None:
            scene.sweep = self.check_sweep(scene, sweep)
        elif "sweep" in scene.outputs:
            self.err(("outputs", "sweep"), "needs a [sweep] section (parameter and values)")
        return scene

    def check_run(self, s: Scene) -> None:
        sch = s.run["scheduler"]
        if sch is not None and sch != "dask" and "://" not in sch:
            self.err(
                ("run", "scheduler"),
                f'must be "dask" or a scheduler address such as "tcp://host:8786", got "{sch}"',
            )

    def check_tissue(self, s: Scene, raw: dict, base_dir: Path) -> None:
        t = s.tissue
        path = ("tissue",)
        if "seed" in raw and "seeds" in raw:
            self.err(path + ("seeds",), "give seed or seeds, not both")
        seeds = t.pop("seeds")
        seed = t.pop("seed")
        t["seeds"] = list(seeds) if seeds else ([seed] if seed is not None else [1])
        if t["mesh"] is not None:
            for k in ("cells", "seed", "seeds", "method", "packing_fraction"):
                if k in raw:
                    self.err(
                        path + (k,),
                        f"a tissue read from a mesh file takes no {k} (remove it, or remove mesh)",
                    )
            mp = Path(t["mesh"])
            if not mp.is_absolute():
                mp = (base_dir / mp).resolve()
            if not mp.is_file():
                self.err(path + ("mesh",), f"no such file: {mp}")
            t["mesh"] = str(mp)
            t["seeds"] = [0]
        else:
            if "box" in raw:
                self.err(path + ("box",), "box is for a tissue read from a mesh file")
            if t["method"] == "honeycomb":
                n = t["cells"]
                nx = int(round(math.sqrt(n)))
                ny = n // max(nx, 1)
                if nx * ny != n or ny % 2:
                    self.err(
                        path + ("cells",),
                        f"a honeycomb of {n} cells needs nx * ny = cells with nx = "
                        f"round(sqrt(cells)) and ny even (e.g. 16, 36, 64, 100)",
                    )
                if len(t["seeds"]) > 1:
                    self.err(
                        path + ("seeds",), "a honeycomb is the same for every seed: give one seed"
                    )
            if t["packing_fraction"] is not None and t["method"] != "rsa":
                self.err(
                    path + ("packing_fraction",),
                    f'is a parameter of method "rsa", not "{t["method"]}"',
                )

    def check_effects(self, s: Scene) -> None:
        e = s.effects
        if "preferred_area_variation" in e and "area_elasticity" not in e:
            self.err(
                ("effects", "preferred_area_variation"),
                "varies the preferred area of the area term: it needs area_elasticity",
            )
        energy = [k for k in ENERGY_EFFECTS if k in e]
        if s.needs_tissue():
            if not energy:
                first = next(
                    (o for o in s.outputs if o in TISSUE_OUTPUTS or o == "meanfield"),
                    next(iter(s.outputs), ""),
                )
                self.err(
                    ("outputs", first) if first else ("effects",),
                    "needs a tissue, so the model needs an energy, and [effects] enables "
                    "none: add area_elasticity and/or perimeter_elasticity",
                )
            elif "area_elasticity" not in e and "perimeter_elasticity" not in e:
                self.err(
                    ("effects", "line_tension"),
                    "line tension alone has no minimum "
                    "(cells would shrink without bound): add area_elasticity",
                )
            area = e.get("area_elasticity")
            if area and area["k"] == 0 and "perimeter_elasticity" not in e:
                self.err(
                    ("effects", "area_elasticity", "k"),
                    "k = 0 with no perimeter term leaves no energy",
                )
        noise = e.get("noise")
        migr = [o for o in MIGRATION_OUTPUTS if o in s.outputs]
        if migr and noise is None:
            others = f" (so do {', '.join(migr[1:])})" if len(migr) > 1 else ""
            self.err(
                ("outputs", migr[0]),
                "is a migration model and needs the noise effect"
                f"{others}: add noise = {{ x = [...] }} to [effects]",
            )

    def check_transitions(self, s: Scene, raw: dict) -> None:
        tr = s.transitions
        if tr["path"] is None:
            edges = tr["edges"]
            single = (isinstance(edges, str) and edges != "all") or isinstance(edges, int)
            tr["path"] = (
                edges
                if single
                else (edges[0] if isinstance(edges, list) and len(edges) == 1 else "median")
            )
        if tr["path_seed"] is None:
            tr["path_seed"] = s.tissue["seeds"][0]
        elif tr["path_seed"] not in s.tissue["seeds"]:
            self.err(
                ("transitions", "path_seed"),
                f"must be one of the tissue's seeds {s.tissue['seeds']}, got {tr['path_seed']}",
            )
        n = s.tissue["cells"] if s.tissue["mesh"] is None else None
        if n is not None:
            ne = 3 * n  # a trivalent periodic tiling has 3N edges
            items = tr["edges"] if isinstance(tr["edges"], list) else [tr["edges"]]
            for k, it in ((("transitions", "edges"), x) for x in items):
                if isinstance(it, int) and it >= ne:
                    self.err(k, f"edge {it} is not in a tissue of {n} cells (edges 0..{ne - 1})")
                if isinstance(it, list) and max(it) >= n:
                    self.err(k, f"cell pair {it}: a tissue of {n} cells has cells 0..{n - 1}")
            p = tr["path"] if "path" in raw else None
            if isinstance(p, int) and p >= ne:
                self.err(
                    ("transitions", "path"),
                    f"edge {p} is not in a tissue of {n} cells (edges 0..{ne - 1})",
                )
            if isinstance(p, list) and max(p) >= n:
                self.err(
                    ("transitions", "path"),
                    f"cell pair {p}: a tissue of {n} cells has cells 0..{n - 1}",
                )

    def check_outputs(self, s: Scene) -> None:
        o = s.outputs
        dm = s.effects.get("directed_motion")
        if "tau_contour" in o and dm is None:
            self.err(
                ("outputs", "tau_contour"),
                "is a map over the ramp b: it needs the directed_motion effect",
            )
        if "walks" in o:
            w = o["walks"]
            if w["b"] is None:
                w["b"] = dm["b"][0] if dm else 0.0
            if w["b"] > 0 and dm is None:
                self.err(
                    ("outputs", "walks", "b"),
                    "b > 0 is directed motion: enable the directed_motion effect",
                )
            if w["x"] is None and s.effects.get("noise"):
                w["x"] = list(s.effects["noise"]["x"])
            if w["b"] == 0 and w["x"] and min(w["x"]) <= 1:
                self.err(
                    ("outputs", "walks", "x"),
                    "the trap model (b = 0) has no steady "
                    "state for x <= 1: use x > 1 or directed motion",
                )
        if "trap_correlation" in o:
            tc = o["trap_correlation"]
            if tc["x"] is None and s.effects.get("noise"):
                tc["x"] = list(s.effects["noise"]["x"])
            if tc["x"] and min(tc["x"]) <= 1:
                self.err(
                    ("outputs", "trap_correlation", "x")
                    if "x" in self._raw_keys(("outputs", "trap_correlation"))
                    else ("effects", "noise", "x"),
                    "the trap model's C(t) is stationary only for x > 1",
                )
        if "caging_time" in o and o["caging_time"]["x_range"][0] <= 1:
            self.err(
                ("outputs", "caging_time", "x_range"),
                "the trap model's caging time is finite only for x > 1: start above 1",
            )
        if "paraview" in o and not (o["paraview"]["path"] or o["paraview"]["tissues"]):
            self.err(("outputs", "paraview"), "path and tissues are both false: nothing to export")

    def _raw_keys(self, path: tuple) -> set:
        return {k[len(path)] for k in self.lines if k[: len(path)] == path and len(k) > len(path)}

    def check_sweep(self, s: Scene, sweep: dict) -> dict | None:
        param = sweep["parameter"]
        values = sweep["values"]
        if param is None or values is None:
            return None
        path = tuple(param.split("."))
        spec = _lookup(path)
        if spec is None:
            self.err(
                ("sweep", "parameter"),
                f'"{param}" is not a scalar key of [tissue] or [effects] (e.g. '
                f'"effects.perimeter_elasticity.p0", "tissue.cells")',
            )
            return None
        if path[0] == "effects" and path[1] not in s.effects:
            self.err(
                ("sweep", "parameter"), f"sweeps {param} but the effect {path[1]} is not enabled"
            )
            return None
        out = []
        for i, v in enumerate(values):
            try:
                out.append(spec.check(v))
            except _Invalid as exc:
                self.err(("sweep", "values"), f"entry {i + 1} for {param}: {exc}")
        if "sweep" not in s.outputs:
            s.outputs["sweep"] = {}
        return {"parameter": path, "values": out}


_SWEEPABLE = {("tissue", "cells"), ("tissue", "packing_fraction")}


def _lookup(path: tuple) -> Key | None:
    """The :class:`Key` of a sweepable scalar: ``tissue.cells``, ``effects.E.KEY``."""
    if path in _SWEEPABLE:
        return SCHEMA["tissue"][path[1]]
    if len(path) == 3 and path[0] == "effects" and path[1] in SCHEMA["effects"]:
        k = SCHEMA["effects"][path[1]].keys.get(path[2])
        if k is not None and not getattr(k.check, "doc", "").startswith("array"):
            return k
    return None


# ------------------------------------------------------------------------------------------
# reference
# ------------------------------------------------------------------------------------------


def _default_text(k: Key) -> str:
    if k.required:
        return "required"
    if k.default is None:
        return "-"
    if isinstance(k.default, bool):
        return "true" if k.default else "false"
    if isinstance(k.default, str):
        return f'"{k.default}"'
    return str(k.default).replace("'", '"')


def schema_markdown() -> str:
    """Every section and key of a scene as Markdown tables (for ``docs/guide/scenes.md``)."""
    out = []
    for sec, keys in SCHEMA.items():
        out.append(f"**[{sec}]**\n")
        out.append("| key | type | default | meaning |\n|---|---|---|---|")
        for name, k in keys.items():
            if isinstance(k, Switch):
                sub = "; ".join(f"`{n}` ({_default_text(s)}): {s.doc}" for n, s in k.keys.items())
                kind = "table" if k.table_required else "true / table"
                out.append(
                    f"| `{name}` | {kind} | off | {k.doc}"
                    + (f". Keys: {sub}" if sub else "")
                    + " |"
                )
            else:
                out.append(
                    f"| `{name}` | {getattr(k.check, 'doc', '')} | {_default_text(k)} | {k.doc} |"
                )
        out.append("")
    return "\n".join(out)

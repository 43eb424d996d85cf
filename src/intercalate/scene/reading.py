"""Reading scenes: TOML text in, a validated :class:`~intercalate.scene.schema.Scene` out.

``tomllib`` reports no positions for the values it parses, so :func:`key_lines` finds the line
of every key in the source text itself (table headers, dotted keys, inline tables).
:func:`load_scene` and :func:`parse_scene` read a file or text, apply ``--set`` overrides
(:func:`parse_override`) and check the result against the schema table with a
:class:`SceneReader`, which collects every problem (unknown keys with the nearest known one,
wrong types, impossible values and combinations) and raises one
:class:`~intercalate.scene.validators.SceneError` listing them as ``file:line: key: message``
before anything runs.
"""

from __future__ import annotations

import copy
import difflib
import math
import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..presets import Accuracy, resolve_accuracy
from .schema import (
    ENERGY_EFFECTS,
    MIGRATION_OUTPUTS,
    SCHEMA,
    TISSUE_OUTPUTS,
    Scene,
    sweepable_key,
)
from .validators import Invalid, Problem, SceneError, Switch, describe

__all__ = [
    "key_lines",
    "builtin_scenes",
    "builtin_scene_path",
    "parse_override",
    "load_scene",
    "parse_scene",
    "SceneReader",
]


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
    v = SceneReader(source, lines, over_keys, problems)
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


class SceneReader:
    def __init__(self, source, lines, over_keys, problems):
        self.source = source
        self.lines = lines
        self.over = over_keys
        self.problems = problems

    # -- helpers --------------------------------------------------------------------------
    def line(self, path: tuple) -> int | None:
        """Line of ``path`` (or of its nearest enclosing table) in the source text, or None."""
        for n in range(len(path), 0, -1):
            if path[:n] in self.lines:
                return self.lines[path[:n]]
        return None

    def err(self, path: tuple, msg: str) -> None:
        """Record a problem at ``path`` (named as an override when an override set it)."""
        if any(path[: len(o)] == o for o in self.over):
            self.problems.append(Problem(".".join(path), msg, None, "override"))
        else:
            self.problems.append(Problem(".".join(path), msg, self.line(path), self.source))

    def unknown(self, path: tuple, key: str, known: Iterable[str]) -> None:
        """Record an unknown ``key`` in table ``path``, with the nearest known key."""
        hint = difflib.get_close_matches(key, list(known), n=1)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        where = f"[{'.'.join(path)}]" if path else "the top level"
        self.err(path + (key,), f"unknown key {key!r} in {where}{extra}; known: {', '.join(known)}")

    def table(self, path: tuple, raw: Any, schema: dict) -> dict:
        """Validate a table of plain keys; returns every key (defaults filled in)."""
        if raw is None:
            raw = {}
        if not isinstance(raw, dict):
            self.err(path, f"must be a table, got {describe(raw)}")
            raw = {}
        out = {}
        for k in raw:
            if k not in schema:
                self.unknown(path, k, schema)
        for k, spec in schema.items():
            if k in raw:
                try:
                    out[k] = spec.check(raw[k])
                except Invalid as exc:
                    self.err(path + (k,), str(exc))
                    out[k] = None if spec.required else copy.deepcopy(spec.default)
            elif spec.required:
                self.err(path + (k,), "is required")
                out[k] = None
            else:
                out[k] = copy.deepcopy(spec.default)
        return out

    def switches(self, path: tuple, raw: Any, schema: dict) -> dict:
        """Validate a table of switches; returns the enabled ones with their parameters."""
        if raw is None:
            raw = {}
        if not isinstance(raw, dict):
            self.err(path, f"must be a table, got {describe(raw)}")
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
                    f"({', '.join(sw.keys) or 'none'}), got {describe(v)}",
                )
                continue
            out[k] = self.table(path + (k,), v, sw.keys)
        return out

    # -- the scene ------------------------------------------------------------------------
    def scene(self, raw: dict, base_dir: Path, default_name: str, text: str) -> Scene:
        """The checked :class:`~intercalate.scene.schema.Scene` of the parsed TOML ``raw`` (problems
        collected).
        """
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
            local_rtol=head["local_rtol"],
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
        """Check ``[run]``: the scheduler is "dask" or an address."""
        sch = s.run["scheduler"]
        if sch is not None and sch != "dask" and "://" not in sch:
            self.err(
                ("run", "scheduler"),
                f'must be "dask" or a scheduler address such as "tcp://host:8786", got "{sch}"',
            )

    def check_tissue(self, s: Scene, raw: dict, base_dir: Path) -> None:
        """Check ``[tissue]``: seeds, a mesh file or generation options, honeycomb sizes."""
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
        """Check ``[effects]``: an energy where a tissue is needed, the noise a migration model
        needs.
        """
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
        """Check ``[transitions]``: the path edge and its seed."""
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
        """Check ``[outputs]``: what each output needs."""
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
        """The checked ``[sweep]`` (parameter path and values), or None."""
        param = sweep["parameter"]
        values = sweep["values"]
        if param is None or values is None:
            return None
        path = tuple(param.split("."))
        spec = sweepable_key(path)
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
            except Invalid as exc:
                self.err(("sweep", "values"), f"entry {i + 1} for {param}: {exc}")
        if "sweep" not in s.outputs:
            s.outputs["sweep"] = {}
        per = sweep.get("edges_per_tissue")
        if per == 0 and "barrier_statistics" in s.outputs:
            self.err(
                ("sweep", "edges_per_tissue"),
                "0 computes no barriers, but outputs.barrier_statistics asks for them",
            )
        return {"parameter": path, "values": out, "edges_per_tissue": per}

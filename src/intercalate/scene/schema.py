"""Scene files: TOML in, a validated :class:`Scene` out, or a clear error naming key and line.

A scene names a tissue, the physics effects to include, the transitions to study and the
outputs wanted; :mod:`intercalate.scene.planner` works out what to compute. The sections::

    [scene]        name, description, accuracy ("fast" | "default" | "precise" | {K, tolerance}),
                   local_rtol
    [run]          jobs, scheduler, chunk_size (how, never what: not part of any cache key)
    [tissue]       cells, seed | seeds, method, packing_fraction, relax | mesh, box
    [effects]      area_elasticity, perimeter_elasticity, line_tension,
                   preferred_area_variation, passive_t1, noise, directed_motion
    [transitions]  edges, path, path_seed
    [outputs]      trace, render, paraview, barrier_statistics, meanfield, aboav_weaire,
                   trap_correlation, caging_time, walks, tau_contour, sweep, report
    [sweep]        parameter, values, edges_per_tissue

Every effect and output is a switch: ``true`` (its defaults), a table of its parameters, or
``false`` / absent (off). ``SCHEMA`` holds every key with its check, default and meaning;
:func:`schema_markdown` prints it as the reference table of the scenes page of the guide
(``docs/guide/scenes.md``).

Modules: this one is the schema table and the :class:`Scene` it yields; the value checks
(``v_int``, ``v_float`` ...), :class:`Key`, :class:`Switch` and the errors are
:mod:`intercalate.scene.validators`; reading TOML (the line of every key, overrides, the
check of a whole scene, :func:`~intercalate.scene.reading.load_scene`) is
:mod:`intercalate.scene.reading`. Their names are importable from here as before.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..presets import Accuracy
from .validators import (  # noqa: F401  (the table's names, importable from here as before)
    REQUIRED,
    RULES,
    Invalid,
    Key,
    Problem,
    SceneError,
    Switch,
    v_accuracy,
    v_bool,
    v_choice,
    v_edges,
    v_float,
    v_int,
    v_list,
    v_pair,
    v_str,
)

__all__ = [
    "SCHEMA",
    "Scene",
    "SceneError",
    "schema_markdown",
    "sweepable_key",
    "presets_markdown",
    "PRESETS_BEGIN",
    "PRESETS_END",
    "Key",
    "Switch",
    "Problem",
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
RSA_JAMMING = 0.547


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
            "`method` and the path options of `intercalate.presets.Accuracy`); options not "
            "given are the default preset's",
        ),
        "local_rtol": Key(
            v_float(0.0, 1.0, lo_open=True, hi_open=True),
            None,
            "compute the surveyed barriers (barrier_statistics, the measured barrier model, "
            "the mean field's traces, a sweep) on local patches of the tissue, to this "
            "relative accuracy (`intercalate.patch.local_barrier`, as `intercalate survey "
            "--setting local_rtol=...`); the single T1 path (trace, render, paraview) stays "
            "on the whole tissue; default: every barrier on the whole tissue",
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
        "store": Key(
            v_str(),
            None,
            "SQLite store of the scene's sweep (default: sweep.sqlite in the cache); "
            "intercalate sweep --store with the same grid shares its rows",
        ),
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
                "gamma": Key(v_float(), REQUIRED, "tension per unit length of cell boundary"),
            },
            "line tension gamma P_i",
            table_required=True,
        ),
        "preferred_area_variation": Switch(
            {
                "spread": Key(
                    v_float(0.0, 0.5, lo_open=True),
                    REQUIRED,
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
            v_str(), REQUIRED, 'the swept key, e.g. "effects.perimeter_elasticity.p0"'
        ),
        "values": Key(v_list(lambda v: v, unique=True), REQUIRED, "its values"),
        "edges_per_tissue": Key(
            v_int(0),
            None,
            "only this many edges of each tissue, as intercalate sweep --edges-per-tissue "
            "(nested subsets; 0: only the relaxed tissues); default: transitions.edges",
        ),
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
    local_rtol : float or None
        The relative accuracy of surveyed barriers computed on local patches (``None``: on
        the whole tissue).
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
    local_rtol: float | None = None

    @property
    def minimizer(self) -> str:
        """The minimiser of every relaxation: the accuracy's ``method``."""
        return getattr(self.accuracy, "method", "lbfgs")

    @property
    def seeds(self) -> list[int]:
        """The tissue seeds, a list."""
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

    def with_value(self, path: tuple[str, ...], value: Any) -> Scene:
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
                # only when set, so the report keys of whole-tissue scenes stay as they were
                **({} if self.local_rtol is None else {"local_rtol": self.local_rtol}),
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
            if self.sweep.get("edges_per_tissue") is not None:
                d["sweep"]["edges_per_tissue"] = self.sweep["edges_per_tissue"]
        return d


SWEEPABLE = {("tissue", "cells"), ("tissue", "packing_fraction")}


def sweepable_key(path: tuple) -> Key | None:
    """The :class:`Key` of a sweepable scalar: ``tissue.cells``, ``effects.E.KEY``."""
    if path in SWEEPABLE:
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


#: The markers of the presets table in ``docs/guide/scenes.md`` (:func:`presets_markdown`).
PRESETS_BEGIN = (
    "<!-- generated: presets (python -m intercalate.scene.readme --presets "
    "docs/guide/scenes.md) -->"
)
PRESETS_END = "<!-- end: presets -->"


def presets_markdown() -> str:
    """The accuracy presets as a Markdown table, from :data:`intercalate.presets.PRESETS`.

    Returns
    -------
    str
        One row per preset: ``K``, the tolerance, the minimiser and the path options.

    Examples
    --------
    >>> print(presets_markdown().splitlines()[0])
    | preset | `K` | tolerance | method | warm_start | path_ftol | refine_saddle | match_by_cells |
    """
    from ..presets import PRESETS

    cols = [
        "K",
        "tolerance",
        "method",
        "warm_start",
        "path_ftol",
        "refine_saddle",
        "match_by_cells",
    ]
    head = ["preset", "`K`", *cols[1:]]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * 2 + "---|" * (len(cols) - 2)]
    for name, acc in PRESETS.items():
        d = acc.to_dict()
        cells = [f"`{name}`"] + [
            ("true" if d[c] else "false")
            if isinstance(d[c], bool)
            else f"{d[c]:g}"
            if isinstance(d[c], float)
            else str(d[c])
            for c in cols
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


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


# the reading functions, importable from here as before (they import this module)
_READING = (
    "builtin_scene_path",
    "builtin_scenes",
    "key_lines",
    "load_scene",
    "parse_scene",
    "parse_override",
)


def __getattr__(name: str):
    if name in _READING:
        from . import reading

        return getattr(reading, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

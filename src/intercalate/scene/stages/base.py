"""What every stage shares: :class:`Result`, :class:`Context`, the model parameters of a
scene's effects, and small helpers for the files stages make."""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "TASK",
    "Context",
    "Result",
    "StageNotAvailable",
    "finite_or_none",
    "json_bytes",
    "jsonable",
    "model_params",
    "png",
    "read_dir",
]


#: The survey task of scene surveys: the recipe's barrier task (the survey's own), so scene
#: surveys and plain surveys share their rows in one store.
TASK = "intercalate.recipe:barrier_task"


class StageNotAvailable(RuntimeError):
    """A stage needs a function another module does not (yet) provide."""


@dataclass
class Result:
    """What a stage returns: a picklable value and the files it makes.

    Attributes
    ----------
    value : any
        The data downstream stages and the report read.
    files : dict of str to bytes
        Files for the output folder, by path relative to it.
    notes : list of str
        Warnings worth showing in the report (e.g. a small sample).
    kind : str
        The stage kind (set by the runner).
    """

    value: Any = None
    files: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    kind: str = ""
    stage_id: str = ""
    point: str = ""


@dataclass
class Context:
    """How stages run (never what they compute)."""

    survey_store: Callable[[], str | None] = lambda: None
    #: The one store of the scene's sweep (shared with ``intercalate sweep --store``).
    sweep_store: Callable[[], str | None] = lambda: None
    executor: Any = None
    jobs: int | None = None
    chunk_size: int = 8
    progress: bool = True
    log: Callable[[str], None] = lambda msg: print(msg, file=sys.stderr)


# ------------------------------------------------------------------------------------------
# models
# ------------------------------------------------------------------------------------------


def model_params(effects: Mapping) -> dict:
    """The :class:`~intercalate.recipe.ModelSpec` parameters of a scene's energy effects.

    Keys: ``area_k``, ``a0`` (area elasticity; ``area_k = None`` without it), ``kappa``,
    ``p0`` (perimeter elasticity; ``kappa = None`` without it), ``gamma`` (line tension),
    ``a0_spread`` (preferred-area variation).

    Parameters
    ----------
    effects : mapping
        The scene's validated ``[effects]`` table.

    Returns
    -------
    dict
    """
    p: dict = {"area_k": None, "kappa": None}
    if "area_elasticity" in effects:
        p["area_k"] = float(effects["area_elasticity"]["k"])
        p["a0"] = float(effects["area_elasticity"]["a0"])
    if "perimeter_elasticity" in effects:
        p["kappa"] = float(effects["perimeter_elasticity"]["kappa"])
        p["p0"] = float(effects["perimeter_elasticity"]["p0"])
    if "line_tension" in effects:
        p["gamma"] = float(effects["line_tension"]["gamma"])
    if "preferred_area_variation" in effects:
        p["a0_spread"] = float(effects["preferred_area_variation"]["spread"])
    return p


# ------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------


def png(fig: Any, dpi: int = 150) -> bytes:
    """The PNG bytes of a figure (:func:`intercalate.render.figures.png_bytes`)."""
    from ...render.figures.common import png_bytes

    return png_bytes(fig, dpi)


def json_bytes(obj: Any) -> bytes:
    """Indented, key-sorted JSON of ``obj`` as bytes (numpy values as plain numbers)."""
    return (json.dumps(obj, indent=2, sort_keys=True, default=jsonable) + "\n").encode()


def jsonable(x: Any) -> Any:
    """JSON-able form of a numpy value (anything else as text)."""
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def read_dir(d: str | os.PathLike, prefix: str) -> dict:
    """Every file under ``d`` as ``{prefix/relative path: bytes}``."""
    out = {}
    for p in sorted(Path(d).rglob("*")):
        if p.is_file():
            out[f"{prefix}/{p.relative_to(d).as_posix()}"] = p.read_bytes()
    return out


def finite_or_none(x: Any) -> float | None:
    """``float(x)`` if it is a finite number, else None (for JSON summaries)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None

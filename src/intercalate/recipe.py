"""The barrier recipe of every entry point: tissue spec -> model -> relaxed tissue -> T1 path.

One typed chain, with one default (the ``default`` accuracy preset), called by surveys, sweeps,
scenes, the command line and the gallery alike:

:class:`TissueSpec`
    what determines one tissue (cells, seed, point process, model parameters, how it relaxes,
    or the mesh file it is read from);
:class:`ModelSpec`
    the vertex model of the spec's ``params`` (one term per enabled effect);
:class:`~intercalate.presets.Accuracy`
    the one carrier of K, the tolerance, the minimiser and the path options (its presets and
    :func:`resolve_accuracy` live in :mod:`intercalate.presets` and are re-exported here);
:func:`relax`
    the relaxed tissue of a spec at an accuracy (cached per process);
:class:`~intercalate.task.SurveySettings`
    an accuracy plus what a barrier computation adds (passive T1s, their threshold, the
    iteration cap, whether rows keep the energy trace);
:func:`~intercalate.task.barrier_task`
    the survey task: one row per edge (``task_name`` ``"barrier/v3"``).

The last two live in :mod:`intercalate.task` and are importable from here as well
(``from intercalate.recipe import SurveySettings, barrier_task``).

>>> spec = TissueSpec(16, seed=2)
>>> r = relax(spec)
>>> r.tissue.n_cells, r.converged
(16, True)
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from functools import cached_property, lru_cache
from typing import Any

import numpy as np

from .energy import AreaElasticity, LineTension, PerimeterElasticity, VertexModel
from .keys import canonical_json, check_keys, plain, stable_key
from .minimize import in_two_stages
from .presets import (
    DEFAULT_PRESET,
    FALLBACK_METHODS,
    PRESETS,
    Accuracy,
    resolve_accuracy,
)
from .tissue import Tissue

__all__ = [
    "ACCURACY_KEYS",
    "DEFAULT_PRESET",
    "METHODS",
    "PRESETS",
    "Accuracy",
    "ModelSpec",
    "RelaxedTissue",
    "TissueSpec",
    "file_sha256",
    "initial_tissue",
    "model_for",
    "relax",
    "resolve_accuracy",
    "select_edges",
    "tissue_moduli",
    "with_accuracy_options",
]

#: Generation methods a :class:`TissueSpec` accepts.
METHODS = ("rsa", "poisson", "honeycomb")

#: The fields of :class:`Accuracy` that change results (``minimizer`` is accepted for
#: ``method`` wherever settings are read).
ACCURACY_KEYS = ("K", "tolerance", "method", "warm_start", "path_ftol", "refine_saddle",
                 "match_by_cells")  # fmt: skip


def with_accuracy_options(accuracy: Accuracy, options: Mapping[str, Any]) -> Accuracy:
    """``accuracy`` with some of its fields replaced (validated; an unknown name is an error).

    Parameters
    ----------
    accuracy : Accuracy
    options : mapping
        Any of :data:`ACCURACY_KEYS` (``minimizer`` is taken for ``method``).

    Returns
    -------
    Accuracy
        Named ``"<preset>+custom"`` when something changed.

    Examples
    --------
    >>> a = with_accuracy_options(PRESETS["default"], {"K": 20})
    >>> a.K, a.name, a.refine_saddle
    (20, 'default+custom', 8)
    """
    opts = dict(options)
    if "minimizer" in opts:
        opts["method"] = opts.pop("minimizer")
    check_keys(opts, ACCURACY_KEYS, "accuracy")
    if all(
        getattr(accuracy, k) == v and type(getattr(accuracy, k)) is type(v) for k, v in opts.items()
    ):
        return accuracy
    name = accuracy.name if accuracy.name.endswith("custom") else f"{accuracy.name}+custom"
    new = replace(accuracy, name=name, **opts)
    return accuracy if new.to_dict() == accuracy.to_dict() else new


# ------------------------------------------------------------------------------------------
# the model
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ModelSpec:
    """The vertex model of a tissue spec: one energy term per enabled effect.

    ``u_i = area_k (a_i - a0_i)**2 + kappa (p_i - p0)**2 + gamma p_i``; a term whose
    coefficient is ``None`` is left out (not set to zero).

    Parameters
    ----------
    kappa : float or None
        Perimeter stiffness (``None``: no perimeter term).
    p0 : float
        Preferred shape index.
    area_k : float or None
        Area stiffness (``None``: no area term).
    a0 : float
        Preferred area (mean cell area is 1).
    gamma : float or None
        Line tension (``None``: no line-tension term).
    a0_spread : float
        Standard deviation of the preferred areas ``A0_i / a0``: normal of mean 1, seeded by
        the tissue's seed, clipped to [0.2, 1.8] and rescaled to mean 1 (0: all equal).

    Examples
    --------
    >>> m = ModelSpec.from_params({"p0": 3.8}).model(16, 1)
    >>> [type(t).__name__ for t in m.terms]
    ['AreaElasticity', 'PerimeterElasticity']
    >>> ModelSpec.from_params({"kapa": 1})
    Traceback (most recent call last):
    ...
    ValueError: unknown model parameter key 'kapa' (did you mean 'kappa'?); known: a0, \
a0_spread, area_k, gamma, kappa, p0
    """

    kappa: float | None = 1.0
    p0: float = 3.722
    area_k: float | None = 1.0
    a0: float = 1.0
    gamma: float | None = None
    a0_spread: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None and f.name in ("kappa", "area_k", "gamma"):
                continue
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"model parameter {f.name} must be a number, got {v!r}") from None
            if not np.isfinite(v):
                raise ValueError(f"model parameter {f.name} must be finite, got {v!r}")
            object.__setattr__(self, f.name, v)
        if self.a0_spread < 0:
            raise ValueError(f"a0_spread must be >= 0, got {self.a0_spread}")
        if self.a0_spread > 0 and self.area_k is None:
            raise ValueError("a0_spread needs the area term")
        if self.kappa is None and self.area_k is None and self.gamma is None:
            raise ValueError("the model has no energy term")

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> ModelSpec:
        """The model spec of a :attr:`TissueSpec.params` mapping (unknown names are errors).

        Parameters
        ----------
        params : mapping
            Any of the fields; missing ones take their defaults.

        Returns
        -------
        ModelSpec
        """
        check_keys(params, [f.name for f in fields(cls)], "model parameter")
        return cls(**dict(params))

    def preferred_areas(self, n_cells: int, seed: int) -> float | np.ndarray:
        """``A0_i``: ``a0`` times the seeded spread (a scalar when the spread is 0).

        Parameters
        ----------
        n_cells, seed : int

        Returns
        -------
        float or ndarray of shape (n_cells,)
        """
        if self.a0_spread <= 0:
            return self.a0
        rng = np.random.default_rng([int(seed), 7919])
        a = np.clip(rng.normal(1.0, self.a0_spread, int(n_cells)), 0.2, 1.8)
        return self.a0 * (a / a.mean())

    def model(self, n_cells: int, seed: int) -> VertexModel:
        """The :class:`~intercalate.energy.VertexModel` of a tissue of this spec.

        Parameters
        ----------
        n_cells, seed : int
            The tissue's size and seed (they fix the preferred areas of ``a0_spread``).

        Returns
        -------
        VertexModel
        """
        terms = []
        if self.area_k is not None:
            terms.append(AreaElasticity(self.area_k, self.preferred_areas(n_cells, seed)))
        if self.kappa is not None:
            terms.append(PerimeterElasticity(self.kappa, self.p0))
        if self.gamma is not None:
            terms.append(LineTension(self.gamma))
        return VertexModel(terms=terms)


# ------------------------------------------------------------------------------------------
# the tissue
# ------------------------------------------------------------------------------------------


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes (hex), e.g. of a mesh a :class:`TissueSpec` reads.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    str
    """
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass(frozen=True, eq=True)
class TissueSpec:
    """Everything that determines one tissue.

    Parameters
    ----------
    n_cells : int
        Number of cells.
    seed : int
        Seed of the point process (and of anything random the task does for this tissue).
    method : {"rsa", "poisson", "honeycomb"}
        How the seed points are generated.
    packing_fraction : float, optional
        RSA packing fraction; ``None`` lets the generator use its default.
    params : dict
        Model parameters (:class:`ModelSpec` fields), e.g. ``{"p0": 3.8, "kappa": 1.0}``;
        checked when the model is built (custom tasks may use their own).
    relax : {"passive", "fixed"}
        How the tissue is relaxed: with passive T1s (a fresh Voronoi tissue is far from a
        minimum and some of its edges close) or at fixed topology.
    mesh : str, optional
        Read the tissue from this mesh file instead of generating it (``method`` and ``seed``
        are then placeholders); ``mesh_sha256`` (its content hash) and ``box`` go with it.
    mesh_sha256 : str, optional
    box : list of float, optional
    extra : dict
        Free-form further settings of custom tasks (JSON-able), hashed into the key too.

    Notes
    -----
    The spec is hashable and its hash and equality follow :attr:`key`, so a task can cache
    the relaxed tissue of a spec per worker process with ``functools.lru_cache``. Do not
    mutate ``params`` or ``extra`` after construction (they are copied in, and the key is
    computed once).

    Examples
    --------
    >>> s = TissueSpec(64, seed=1, params={"p0": 3.8})
    >>> s.key == TissueSpec(64, seed=1, params={"p0": 3.8}).key
    True
    >>> s.key == TissueSpec(64, seed=2, params={"p0": 3.8}).key
    False
    """

    n_cells: int
    seed: int = 0
    method: str = "rsa"
    packing_fraction: float | None = None
    params: dict = field(default_factory=dict)
    relax: str = "passive"
    mesh: str | None = None
    mesh_sha256: str | None = None
    box: list | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if isinstance(self.n_cells, bool) or not isinstance(self.n_cells, (int, np.integer)):
            raise TypeError(f"n_cells must be an int, got {self.n_cells!r}")
        if self.n_cells < 1:
            raise ValueError(f"n_cells must be positive, got {self.n_cells}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise TypeError(f"seed must be an int, got {self.seed!r}")
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")
        if self.packing_fraction is not None and not 0.0 < float(self.packing_fraction) < 1.0:
            raise ValueError(f"packing_fraction must lie in (0, 1), got {self.packing_fraction}")
        if self.relax not in ("passive", "fixed"):
            raise ValueError(f"relax must be 'passive' or 'fixed', got {self.relax!r}")
        object.__setattr__(self, "n_cells", int(self.n_cells))
        object.__setattr__(self, "seed", int(self.seed))
        if self.packing_fraction is not None:
            object.__setattr__(self, "packing_fraction", float(self.packing_fraction))
        if self.mesh is not None:
            object.__setattr__(self, "mesh", os.fspath(self.mesh))
        if self.box is not None:
            object.__setattr__(self, "box", [float(b) for b in self.box])
        object.__setattr__(self, "params", plain(dict(self.params)))
        object.__setattr__(self, "extra", plain(dict(self.extra)))
        canonical_json(self.to_dict())  # fail now, not in the middle of a survey

    def to_dict(self) -> dict:
        """The spec as plain JSON-able data (the inverse of :meth:`from_dict`)."""
        return {
            "n_cells": self.n_cells,
            "seed": self.seed,
            "method": self.method,
            "packing_fraction": self.packing_fraction,
            "params": dict(self.params),
            "relax": self.relax,
            "mesh": self.mesh,
            "mesh_sha256": self.mesh_sha256,
            "box": None if self.box is None else list(self.box),
            "extra": dict(self.extra),
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> TissueSpec:
        """Build a spec from :meth:`to_dict` output (an unknown key is an error naming it).

        Parameters
        ----------
        d : mapping

        Returns
        -------
        TissueSpec
        """
        check_keys(d, [f.name for f in fields(cls)], "tissue spec")
        return cls(**dict(d))

    @property
    def model_spec(self) -> ModelSpec:
        """The :class:`ModelSpec` of :attr:`params`."""
        return ModelSpec.from_params(self.params)

    @cached_property
    def key(self) -> str:
        """The tissue id: a stable hash of the spec's canonical JSON."""
        return stable_key({"tissue": self.to_dict()})

    @property
    def label(self) -> str:
        """A short human-readable name, e.g. ``N64-rsa-s1``."""
        if self.mesh is not None:
            return f"mesh-{os.path.basename(self.mesh)}"
        return f"N{self.n_cells}-{self.method}-s{self.seed}"

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other):
        if not isinstance(other, TissueSpec):
            return NotImplemented
        return self.key == other.key


def model_for(spec: TissueSpec) -> VertexModel:
    """The vertex model of a spec (:class:`ModelSpec` of its ``params``).

    Parameters
    ----------
    spec : TissueSpec

    Returns
    -------
    VertexModel

    Raises
    ------
    ValueError
        For an unknown or bad model parameter.

    Examples
    --------
    >>> model_for(TissueSpec(16, params={"p0": 3.7})).params()["p0"]
    3.7
    """
    return spec.model_spec.model(spec.n_cells, spec.seed)


def tissue_moduli(spec: TissueSpec, tissue: Tissue, *, floppy: bool = False) -> dict:
    """The pure-shear modulus of a spec's relaxed tissue, as plain values for a survey row.

    :func:`intercalate.elasticity.shear_response` with the spec's model (sparse linear
    response above 500 vertices, dense ``eigh`` below or where floppy modes appear).

    Parameters
    ----------
    spec : TissueSpec
    tissue : Tissue
        Its relaxed tissue (:func:`relax`).
    floppy : bool, default False
        Zero energy: ``G = 0`` without computing.

    Returns
    -------
    dict
    """
    from .elasticity import shear_response

    return shear_response(tissue, model_for(spec), floppy=floppy)


def initial_tissue(spec: TissueSpec) -> Tissue:
    """The unrelaxed tissue of a spec: generated, or read from its mesh.

    Parameters
    ----------
    spec : TissueSpec

    Returns
    -------
    Tissue
    """
    from .generate import honeycomb, honeycomb_shape, voronoi_tissue

    if spec.mesh is not None:
        from . import io as tio

        return tio.read(spec.mesh, **({"box": tuple(spec.box)} if spec.box else {}))
    if spec.method == "honeycomb":
        return honeycomb(*honeycomb_shape(spec.n_cells))  # exactly n_cells, or a clear error
    kw = {}
    if spec.packing_fraction is not None:
        kw["packing_fraction"] = spec.packing_fraction
    return voronoi_tissue(spec.n_cells, seed=spec.seed, method=spec.method, **kw)


@dataclass(frozen=True)
class RelaxedTissue:
    """A relaxed tissue and how its relaxation went (see :func:`relax`).

    Attributes
    ----------
    tissue : Tissue
    energy : float
        Relaxed energy (model units).
    passive_t1 : int
        Passive T1s during the relaxation.
    iterations : int
        Iterations of the relaxation that converged.
    converged : bool
    method : str
        The minimiser that converged: the accuracy's own, ``"lbfgs+plbfgs"`` for the two
        stages of a tissue of more than :data:`~intercalate.presets.TWO_STAGE_CELLS` cells,
        or one of :data:`~intercalate.presets.FALLBACK_METHODS` where those did not.
    """

    tissue: Tissue
    energy: float
    passive_t1: int
    iterations: int
    converged: bool = True
    method: str = "lbfgs"

    def info(self) -> dict:
        """JSON-able summary: energy, passive T1s, iterations, minimiser, cells, edges."""
        return {
            "energy": float(self.energy),
            "passive_t1": int(self.passive_t1),
            "iterations": int(self.iterations),
            "method": self.method,
            "n_cells": self.tissue.n_cells,
            "n_edges": self.tissue.n_edges,
        }


@lru_cache(maxsize=16)
def _relax(spec: TissueSpec, method: str, tolerance: float) -> RelaxedTissue:
    acc = replace(PRESETS[DEFAULT_PRESET], method=method, tolerance=tolerance)
    start = initial_tissue(spec)
    mini = acc.minimizer(model_for(spec), topology=spec.relax)
    # L-BFGS, then the preconditioned L-BFGS, above presets.TWO_STAGE_CELLS
    res = mini.relax(start, two_stage=True)
    if res.converged and in_two_stages(mini, start.n_cells):
        method = "lbfgs+plbfgs"
    for fallback in FALLBACK_METHODS:
        # flat landscapes near the rigidity transition, where L-BFGS crawls: the same
        # relaxation from the same start by the second-order minimisers, in turn
        if res.converged:
            break
        if fallback == method:
            continue
        mini = replace(acc, method=fallback).minimizer(model_for(spec), topology=spec.relax)
        res = mini.relax(initial_tissue(spec))
        method = fallback
    if not res.converged:
        raise RuntimeError(f"relaxing tissue {spec.label} failed: {res.reason}")
    return RelaxedTissue(
        res.tissue, float(res.energy), int(res.passive_t1), int(res.iterations), True, method
    )


def relax(spec: TissueSpec, accuracy: Accuracy | str | Mapping | None = None) -> RelaxedTissue:
    """Generate (or read) and relax the tissue of a spec, at an accuracy; cached per process.

    The minimiser is the accuracy's ``method`` at its ``tolerance``, with passive T1s unless
    ``spec.relax == "fixed"``; where it does not converge, the same relaxation is run by
    :data:`~intercalate.presets.FALLBACK_METHODS` in turn (``RelaxedTissue.method`` says which
    converged). The same function builds the tissue in a scene's own process
    and in every survey worker, so both see the same tissue, edge for edge.

    Parameters
    ----------
    spec : TissueSpec
    accuracy : Accuracy, preset name, mapping or None
        ``None``: the default preset.

    Returns
    -------
    RelaxedTissue

    Raises
    ------
    RuntimeError
        If the relaxation does not converge.
    """
    acc = resolve_accuracy(accuracy)
    return _relax(spec, acc.method, acc.tolerance)


def select_edges(tissue: Tissue, edges: Any, *, single: bool = False) -> list[int]:
    """Edge ids named by ``edges`` (the one edge picker of scenes and the command line).

    Parameters
    ----------
    tissue : Tissue
    edges : str, int or list
        ``"all"``; ``"shortest"``, ``"longest"``, ``"median"`` (by length); an index; a
        string ``"i,j"`` (the cells that share the edge) or an index as text; a list of
        indices and cell pairs ``[i, j]``; with ``single``, a list is one pair ``[i, j]``.
    single : bool
        One edge is wanted.

    Returns
    -------
    list of int

    Raises
    ------
    ValueError
        For an index that is not in the tissue, cells that share no edge, or an unknown rule.
    """
    ne = tissue.n_edges
    if isinstance(edges, str):
        text = edges.strip()
        if text == "all":
            return list(range(ne))
        if text in ("shortest", "longest", "median"):
            order = np.argsort(tissue.edge_lengths(), kind="stable")
            pick = {"shortest": order[0], "longest": order[-1], "median": order[len(order) // 2]}
            return [int(pick[text])]
        try:
            parts = [int(s) for s in text.split(",")]
        except ValueError:
            raise ValueError(
                f"unknown edge {edges!r}: use an index, 'i,j' (two cells), all, "
                "shortest, longest or median"
            ) from None
        if len(parts) == 2:
            edges = [parts] if not single else parts
        elif len(parts) == 1:
            edges = parts[0]
        else:
            raise ValueError(f"edge {edges!r}: give one index or two cells 'i,j'")
    items = [edges] if single or not isinstance(edges, list) else edges
    out = []
    for it in items:
        if isinstance(it, (list, tuple)):
            if len(it) != 2:
                raise ValueError(f"an edge by cells needs two cells, got {list(it)}")
            out.append(int(tissue.edge(int(it[0]), int(it[1]))))
        else:
            e = int(it)
            if not 0 <= e < ne:
                raise ValueError(f"edge {e} is not in the tissue (edges 0..{ne - 1})")
            out.append(e)
    return out


#: Names of :mod:`intercalate.task` that the recipe also offers (the survey's task is named
#: ``"intercalate.recipe:barrier_task"``); imported on first use, since that module imports
#: this one.
TASK_NAMES = ("SurveySettings", "barrier_row", "barrier_task", "check_spec",
              "enumerate_edges", "failed_row")  # fmt: skip


def __getattr__(name: str) -> Any:
    if name in TASK_NAMES:
        from . import task

        return getattr(task, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

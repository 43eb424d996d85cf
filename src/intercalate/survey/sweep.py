"""Parameter sweeps: T1 barriers of many tissues at each point of a parameter grid.

A :class:`Sweep` turns parameter names and values into tissue specs (and survey settings) and
runs them through :func:`intercalate.survey.survey`, into one resumable SQLite store, in
parallel on local processes or Dask. Each point of the grid gets a summary
(:class:`~intercalate.survey.sweep_results.PointSummary`): the mean barrier ``<du>`` with its
standard error over tissues, the fraction of vanishing barriers, the relaxed energy per cell
and mean shape index, and the number of floppy tissues. A scene's ``[sweep]`` is one
:class:`Sweep` (:mod:`intercalate.scene.sweeps`), so the two share their rows.

>>> from intercalate.survey.sweep import Sweep
>>> sw = Sweep({"p0": [3.70, 3.80]}, n_cells=16, seeds=3, edges_per_tissue=4)
>>> [p.label for p in sw.points]
['p0=3.7', 'p0=3.8']
>>> res = sw.run("sweep.sqlite")                                       # doctest: +SKIP
>>> print(res.text())                                                  # doctest: +SKIP

Where the parameters go
-----------------------
=============================================  ==========================================
name                                           goes to
=============================================  ==========================================
``kappa``, ``p0``, ``a0_spread``, ``area_k``,  ``TissueSpec.params`` (the model)
``a0``, ``gamma``
``n_cells``, ``method``, ``packing_fraction``  the ``TissueSpec`` fields (generation)
``K``, ``tolerance``, ``minimizer``, the       the ``SurveySettings`` (its accuracy
other ``Accuracy`` fields, ``passive_t1``,     and the path options of the barrier
``threshold``, ``max_iterations``, ``trace``,  computation; ``local_rtol``: barriers on
``local_rtol``                                 local patches, :mod:`intercalate.patch`)
``relax``                                      ``TissueSpec.relax`` (``passive``/``fixed``)
``extra.NAME``                                 ``TissueSpec.extra`` (custom tasks)
``settings.NAME``                              ``SurveySettings.extra``
``params.NAME``                                ``TissueSpec.params`` (custom tasks)
=============================================  ==========================================

Floppy tissues, vanishing barriers and the fits of the transition:
:mod:`intercalate.analysis.rigidity_barriers`; the predefined studies:
:mod:`intercalate.survey.studies`.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..analysis.rigidity_barriers import (
    FLOPPY_ENERGY_TOL,
    is_floppy,
    regular_polygon_shape_index,
)
from ..keys import plain
from ..recipe import (
    ACCURACY_KEYS,
    DEFAULT_PRESET,
    PRESETS,
    TissueSpec,
    with_accuracy_options,
)
from ..task import SurveySettings, failed_row
from .executors import Executor, make_executor, raise_if_interrupted
from .runner import check_inputs, resolve_task, survey
from .store import SurveyStore
from .sweep_results import (
    ROW_KINDS,
    PointSummary,
    TissueResult,
    summarise_point,
    tissue_result,
)

__all__ = [
    "FLOPPY_ENERGY_TOL",
    "ROW_KINDS",
    "PointSummary",
    "Sweep",
    "SweepPoint",
    "SweepResult",
    "TissueResult",
    "is_floppy",
    "parse_values",
    "regular_polygon_shape_index",
    "sweep",
    "tissue_task",
    "zero_tolerance",
]

SPEC_FIELDS = ("n_cells", "method", "packing_fraction", "relax")
SETTINGS_FIELDS = (
    *ACCURACY_KEYS, "minimizer", "passive_t1", "threshold", "max_iterations", "trace",
    "local_rtol",
)  # fmt: skip
MODEL_PARAMS = ("kappa", "p0", "a0_spread", "area_k", "a0", "gamma")

BARRIER_TASK = "intercalate.recipe:barrier_task"

#: The keys of :meth:`Sweep.to_dict`.
SWEEP_KEYS = (
    "axes", "n_cells", "seeds", "method", "packing_fraction", "relax", "params", "extra",
    "settings", "edges_per_tissue", "edges", "edge_seed", "zip_axes", "task_fn", "name",
)  # fmt: skip


def tissue_settings(settings: SurveySettings) -> SurveySettings:
    """The settings the tissue task's rows are keyed by: what the relaxation depends on.

    The default preset with the minimiser and tolerance of ``settings`` (the relaxed tissue
    is :func:`intercalate.recipe.relax` at that accuracy, as in the barrier task).

    Parameters
    ----------
    settings : SurveySettings

    Returns
    -------
    SurveySettings
    """
    a = settings.accuracy
    return SurveySettings(
        with_accuracy_options(
            PRESETS[DEFAULT_PRESET], {"tolerance": a.tolerance, "method": a.method}
        )
    )


#: Rows of the tissue task of a sweep at the default settings.
TISSUE_SETTINGS = tissue_settings(SurveySettings())


def zero_tolerance(settings: SurveySettings | None = None) -> float:
    """The vanishing-barrier tolerance of a survey: ``10 * settings.tolerance``.

    With the default force tolerance ``ftol = 1e-9`` this is ``1e-8``, the ``ZERO_TOL`` of
    :mod:`intercalate.analysis.barriers`. Observed noise of zero barriers in floppy tissues
    is ``1e-17 .. 1e-12`` for converged paths.
    """
    s = settings or SurveySettings()
    return 10.0 * float(s.tolerance)


# --------------------------------------------------------------------------------------------
# the tissue task: relaxed energy and shape of each tissue, through the survey machinery
# --------------------------------------------------------------------------------------------


def tissue_task(
    spec: TissueSpec, edge_ids: Iterable[int] | None, settings: SurveySettings
) -> Iterator[dict]:
    """Survey task: one row (``edge_id`` 0) with the relaxed tissue's energy and shape.

    The tissue is the barrier task's (:func:`intercalate.recipe.relax` at the settings'
    accuracy, cached per process). ``U_A`` holds the total energy; ``extra`` holds
    ``energy_per_cell``,
    ``shape_index_mean`` (``<p/sqrt(a)>``), ``shape_index_std``, ``perimeter_mean``,
    ``area_std``, ``n_edges``, ``n_multifold`` (vertices of degree > 3), ``min_sides``,
    ``n_few_sided`` (cells of fewer than 5 sides), and the pure-shear modulus with what it
    rests on (:func:`intercalate.recipe.tissue_moduli`: ``G``, ``G_certified``,
    ``G_message``, ``G_zero_modes``, ``G_solver``, ``tension``; ``G = 0`` for a floppy
    tissue, energy per cell at most :data:`FLOPPY_ENERGY_TOL`).
    """
    from ..recipe import model_for, relax, tissue_moduli

    try:
        t = relax(spec, settings.accuracy).tissue
    except Exception as exc:  # noqa: BLE001 - a failed relaxation is a result
        raise_if_interrupted(exc)  # an interrupted relaxation is not a failed one
        yield failed_row(0, f"relaxation failed: {type(exc).__name__}: {exc}")
        return
    model = model_for(spec)
    energy = float(model.energy(t))
    q = t.shape_indices()
    sides = np.array([len(c) for c in t.cells])
    deg = t.vertex_degrees()
    yield {
        "edge_id": 0,
        "U_A": energy,
        "converged": True,
        "energy_per_cell": energy / t.n_cells,
        "shape_index_mean": float(q.mean()),
        "shape_index_std": float(q.std()),
        "perimeter_mean": float(t.perimeters().mean()),
        "area_std": float(t.areas().std()),
        "n_edges": int(t.n_edges),
        "n_multifold": int(np.count_nonzero(deg > 3)),
        "min_sides": int(sides.min()),
        "n_few_sided": int(np.count_nonzero(sides < 5)),
        **tissue_moduli(spec, t, floppy=is_floppy(energy / t.n_cells, FLOPPY_ENERGY_TOL)),
    }


def _tissue_edges(spec: TissueSpec, settings: SurveySettings) -> list[int]:
    return [0]


tissue_task.enumerate_edges = _tissue_edges
tissue_task.task_name = "sweep-tissue/v2"  # v2: the shear modulus


# --------------------------------------------------------------------------------------------
# values
# --------------------------------------------------------------------------------------------


def _clean_number(v: Any) -> Any:
    if isinstance(v, (bool, str)) or v is None:
        return v
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return round(float(v), 10)
    return v


def parse_values(text: str) -> list:
    """Values from text: ``3.6:3.9:0.02`` (a range, both ends included), lists with commas.

    >>> parse_values("3.60:3.70:0.05,3.79")
    [3.6, 3.65, 3.7, 3.79]
    >>> parse_values("rsa,poisson"), parse_values("true,false")
    (['rsa', 'poisson'], [True, False])
    """
    out: list = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        if part.count(":") == 2:
            a, b, s = (float(x) for x in part.split(":"))
            if s <= 0:
                raise ValueError(f"a range step must be positive, got {part!r}")
            n = int(math.floor((b - a) / s + 1e-9))
            out.extend(round(a + k * s, 10) for k in range(n + 1))
            continue
        low = part.lower()
        if low in ("true", "false"):
            out.append(low == "true")
            continue
        try:
            out.append(int(part))
        except ValueError:
            try:
                out.append(float(part))
            except ValueError:
                out.append(part)
    return out


def _edge_lists(edges: Mapping[str, Sequence[int]]) -> dict[str, list[int]]:
    """Sorted distinct edge ids per tissue key."""
    return {str(k): sorted({int(e) for e in v}) for k, v in edges.items()}


def _seed_list(seeds: int | Iterable[int]) -> list[int]:
    if isinstance(seeds, (int, np.integer)):
        if seeds < 1:
            raise ValueError(f"the number of seeds must be positive, got {seeds}")
        return list(range(1, int(seeds) + 1))
    out = [int(s) for s in seeds]
    if not out:
        raise ValueError("no seeds")
    return out


def _route(name: str) -> tuple[str, str]:
    """Where a swept name goes: (``spec``|``params``|``extra``|``settings``|``sextra``, key)."""
    if name in SPEC_FIELDS:
        return "spec", name
    if name in SETTINGS_FIELDS:
        return "settings", name
    if name in MODEL_PARAMS:
        return "params", name
    head, dot, tail = name.partition(".")
    if dot and tail:
        where = {"extra": "extra", "settings": "sextra", "params": "params"}.get(head)
        if where:
            return where, tail
    import difflib

    hint = difflib.get_close_matches(name, [*MODEL_PARAMS, *SPEC_FIELDS, *SETTINGS_FIELDS], n=1)
    did = f" (did you mean {hint[0]!r}?)" if hint else ""
    raise ValueError(
        f"unknown sweep parameter {name!r}{did}: use a model parameter {MODEL_PARAMS}, a "
        f"generation option {SPEC_FIELDS}, a survey setting {SETTINGS_FIELDS}, or "
        "extra.NAME / settings.NAME / params.NAME"
    )


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


# --------------------------------------------------------------------------------------------
# the sweep
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep: its swept values, its tissues and its survey settings."""

    values: dict
    specs: tuple
    settings: SurveySettings

    @property
    def label(self) -> str:
        """``name=value, ...`` of the swept values (``base`` without any)."""
        return ", ".join(f"{k}={_fmt(v)}" for k, v in self.values.items()) or "base"


class Sweep:
    """A parameter sweep of T1 barriers, run on the survey machinery.

    Parameters
    ----------
    axes : mapping of str to sequence
        Parameter name -> values; the points are the product of the axes in order (or, with
        ``zip_axes``, the axes zipped). See the module docstring for the names.
    n_cells : int, default 64
        Number of cells of every tissue (unless swept).
    seeds : int or sequence of int, default 20
        The tissues of each point: ``n`` means seeds ``1..n``. The same seeds at every point,
        so the point pattern is the same at every point (a fixed tissue set).
    method : str, default "rsa"
        Point process (unless swept): ``"rsa"``, ``"poisson"`` or ``"honeycomb"``.
    packing_fraction : float, optional
    params : dict, optional
        Base model parameters, e.g. ``{"kappa": 1.0, "p0": 3.722}``.
    extra : dict, optional
        Base ``TissueSpec.extra``.
    settings : SurveySettings or dict, optional
        Base survey settings.
    edges_per_tissue : int, optional
        Compute only this many edges per tissue: the first ``k`` of a permutation of
        ``0 .. 3N - 1`` (a trivalent periodic tiling has ``3N`` edges) drawn by a generator
        seeded with ``(edge_seed, seed, n_cells)``. So the same edge ids are used at every
        point, and a larger ``k`` extends a smaller one (its rows are reused from the
        store). An id beyond a tissue with fewer edges (a four-fold vertex) gives an
        ``absent`` row, excluded from the statistics. ``None``: every edge; ``0``: no
        barriers, only the relaxed tissues (energy, shape index, floppiness).
    edges : str, int or list, optional
        Instead of ``edges_per_tissue``: the same edges of every tissue, named as
        :func:`intercalate.recipe.select_edges` names them (``"all"``, a list of ids, or a
        rule such as ``"shortest"``, read on the tissue relaxed at the settings' accuracy).
        A scene's ``[transitions] edges`` compiles to this.
    relax : {"passive", "fixed"}, default "passive"
        How the tissues are relaxed (unless swept), as ``TissueSpec.relax``.
    edge_seed : int, default 0
    zip_axes : bool, default False
    task_fn : callable or str, optional
        Barrier task (default :func:`intercalate.task.barrier_task`).
    name : str, optional
        A name for reports.
    extra_edges : mapping of str to sequence of int, optional
        Edge ids computed in addition to the selection, per tissue (by ``TissueSpec.key``):
        e.g. the edges of the same cells as a neighbouring point's
        (:func:`intercalate.survey.pairing.completion_edges`). They are computed by
        :meth:`run` but not counted by :meth:`collect` unless ``every_row=True``, so the
        sweep's statistics stay those of its own selection. Not part of :meth:`to_dict`.

    Examples
    --------
    >>> sw = Sweep({"p0": [3.7, 3.8], "passive_t1": [False, True]}, n_cells=16, seeds=2)
    >>> len(sw.points), len(sw.specs), sorted({p.settings.passive_t1 for p in sw.points})
    (4, 4, [False, True])
    """

    def __init__(
        self,
        axes: Mapping[str, Sequence],
        *,
        n_cells: int = 64,
        seeds: int | Iterable[int] = 20,
        method: str = "rsa",
        packing_fraction: float | None = None,
        params: Mapping | None = None,
        extra: Mapping | None = None,
        settings: SurveySettings | Mapping | None = None,
        edges_per_tissue: int | None = None,
        edges: str | int | Sequence | None = None,
        relax: str = "passive",
        edge_seed: int = 0,
        zip_axes: bool = False,
        task_fn: Callable | str | None = None,
        name: str = "sweep",
        extra_edges: Mapping[str, Sequence[int]] | None = None,
    ):
        self.axes = {str(k): [_clean_number(v) for v in vs] for k, vs in dict(axes).items()}
        for k, vs in self.axes.items():
            _route(k)
            if not vs:
                raise ValueError(f"axis {k!r} has no values")
        if zip_axes and len({len(v) for v in self.axes.values()}) > 1:
            raise ValueError("zipped axes must have equal lengths")
        self.n_cells = int(n_cells)
        self.seeds = _seed_list(seeds)
        self.method = method
        self.packing_fraction = packing_fraction
        self.params = dict(params or {})
        self.extra = dict(extra or {})
        if settings is None:
            settings = SurveySettings()
        elif isinstance(settings, Mapping):
            settings = SurveySettings.from_dict(settings)
        self.settings = settings
        if edges_per_tissue is not None and int(edges_per_tissue) < 0:
            raise ValueError(f"edges_per_tissue must be >= 0, got {edges_per_tissue}")
        self.edges_per_tissue = None if edges_per_tissue is None else int(edges_per_tissue)
        if edges is not None and edges_per_tissue is not None:
            raise ValueError("give edges or edges_per_tissue, not both")
        if isinstance(edges, int) and not isinstance(edges, bool):
            edges = [edges]
        self.edges = None if edges in (None, "all") else plain(edges)
        self.relax = relax
        self.edge_seed = int(edge_seed)
        self.zip_axes = bool(zip_axes)
        self.task_fn = task_fn
        self.name = name
        self.extra_edges = _edge_lists(extra_edges or {})
        if self.extra_edges and not self.selects_edges:
            raise ValueError("extra_edges needs an edge selection (edges or edges_per_tissue)")
        self.points = self._make_points()

    # ------------------------------------------------------------------ building
    def _make_points(self) -> list[SweepPoint]:
        names = list(self.axes)
        combos = (
            zip(*(self.axes[k] for k in names), strict=True)
            if self.zip_axes
            else itertools.product(*(self.axes[k] for k in names))
        )
        points = []
        for combo in combos:
            values = dict(zip(names, combo, strict=True))
            spec_kw = {"n_cells": self.n_cells, "method": self.method, "relax": self.relax}
            if self.packing_fraction is not None:
                spec_kw["packing_fraction"] = self.packing_fraction
            params, extra = dict(self.params), dict(self.extra)
            set_kw: dict = {}
            sextra = dict(self.settings.extra)
            for k, v in values.items():
                where, key = _route(k)
                if where == "spec":
                    spec_kw[key] = v
                elif where == "params":
                    params[key] = v
                elif where == "extra":
                    extra[key] = v
                elif where == "settings":
                    set_kw[key] = v
                else:
                    sextra[key] = v
            settings = replace(self.settings, **set_kw, extra=sextra)
            specs = tuple(
                TissueSpec(seed=s, params=params, extra=extra, **spec_kw) for s in self.seeds
            )
            points.append(SweepPoint(values, specs, settings))
        return points

    @property
    def specs(self) -> list[TissueSpec]:
        """Every tissue of the sweep (without duplicates), in point order."""
        return list(dict.fromkeys(s for p in self.points for s in p.specs))

    def edges_for(self, spec: TissueSpec) -> list[int] | None:
        """The edge ids computed for a tissue (``None``: all of them).

        Parameters
        ----------
        spec : TissueSpec

        Returns
        -------
        list of int or None
        """
        own = self.selected_edges(spec)
        extra = self.extra_edges.get(spec.key)
        if own is None or not extra:
            return own
        return sorted(set(own) | set(extra))

    def selected_edges(self, spec: TissueSpec) -> list[int] | None:
        """The edge ids of the sweep's own selection (:meth:`edges_for` without ``extra_edges``).

        Parameters
        ----------
        spec : TissueSpec

        Returns
        -------
        list of int or None
        """
        if self.edges is not None:
            if isinstance(self.edges, list) and all(isinstance(e, int) for e in self.edges):
                return list(self.edges)  # ids beyond the tissue give failed rows
            from ..recipe import relax, select_edges

            return select_edges(relax(spec, self.settings.accuracy).tissue, self.edges)
        if self.edges_per_tissue is None:
            return None
        n_e = 3 * spec.n_cells
        k = min(self.edges_per_tissue, n_e)
        rng = np.random.default_rng([self.edge_seed, spec.seed, spec.n_cells])
        return sorted(int(e) for e in rng.permutation(n_e)[:k])

    def with_extra_edges(self, extra_edges: Mapping[str, Sequence[int]]) -> Sweep:
        """The same sweep with edges computed in addition to its selection, per tissue key.

        Parameters
        ----------
        extra_edges : mapping of str to sequence of int

        Returns
        -------
        Sweep
        """
        if not self.selects_edges:
            raise ValueError("extra_edges needs an edge selection (edges or edges_per_tissue)")
        out = copy.copy(self)
        out.extra_edges = _edge_lists(extra_edges)
        return out

    def n_transitions(self) -> int | None:
        """Number of barriers the sweep asks for (``None`` when all edges are asked)."""
        if self.edges_per_tissue is None and self.edges is None:
            return None
        per = {s.key: len(self.edges_for(s)) for s in self.specs}
        return sum(per[s.key] for p in self.points for s in p.specs)

    @property
    def selects_edges(self) -> bool:
        """Whether only some edges are computed (``edges`` or ``edges_per_tissue``)."""
        return self.edges is not None or self.edges_per_tissue is not None

    def to_dict(self) -> dict:
        """The sweep as plain JSON-able data (the inverse of :meth:`from_dict`).

        A scene's sweep stage hashes it into its cache key.

        Raises
        ------
        TypeError
            When the task is a function object (give it as ``"module:function"``).
        """
        if self.task_fn is not None and not isinstance(self.task_fn, str):
            raise TypeError("a sweep with a task function object has no plain form")
        return {
            "axes": {k: list(v) for k, v in self.axes.items()},
            "n_cells": self.n_cells,
            "seeds": list(self.seeds),
            "method": self.method,
            "packing_fraction": self.packing_fraction,
            "relax": self.relax,
            "params": dict(self.params),
            "extra": dict(self.extra),
            "settings": self.settings.to_dict(),
            "edges_per_tissue": self.edges_per_tissue,
            "edges": self.edges,
            "edge_seed": self.edge_seed,
            "zip_axes": self.zip_axes,
            "task_fn": self.task_fn,
            "name": self.name,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Sweep:
        """A sweep from :meth:`to_dict` output (an unknown key is an error naming it).

        Parameters
        ----------
        d : mapping

        Returns
        -------
        Sweep
        """
        from ..keys import check_keys

        d = dict(d)
        check_keys(d, SWEEP_KEYS, "sweep")
        axes = d.pop("axes")
        d["settings"] = SurveySettings.from_dict(d["settings"])
        return cls(axes, **d)

    def describe(self) -> str:
        """One line: the points, tissues, edges, base parameters and settings."""
        axes = "; ".join(f"{k} = {', '.join(_fmt(v) for v in vs)}" for k, vs in self.axes.items())
        if self.edges is not None:
            edges = f"edges {self.edges}"
        elif self.edges_per_tissue is None:
            edges = "all edges"
        else:
            edges = f"{self.edges_per_tissue} edges"
        return (
            f"{self.name}: {len(self.points)} points ({axes}); {len(self.seeds)} tissues of "
            f"{self.n_cells} cells ({self.method}) x {edges} per point; base params "
            f"{self.params}; settings K={self.settings.K}, ftol={self.settings.tolerance}, "
            f"passive_t1={self.settings.passive_t1}"
            + (
                ""
                if self.settings.local_rtol is None
                else f", local_rtol={self.settings.local_rtol:g} (barriers on local patches)"
            )
        )

    # ------------------------------------------------------------------ running
    def run(
        self,
        store: SurveyStore | str | os.PathLike | None = None,
        *,
        executor: Executor | str | int | None = None,
        n_jobs: int | None = None,
        chunk_size: int = 8,
        retry_failed: bool = False,
        progress: bool = True,
        compute: bool = True,
        zero_tol: float | None = None,
        floppy_tol: float = FLOPPY_ENERGY_TOL,
    ) -> SweepResult:
        """Run (or resume) the sweep and summarise every point.

        Parameters
        ----------
        store : SurveyStore, path or None
            One store for the whole sweep (tissue rows and barrier rows); re-running with the
            same store computes only what is missing. ``None``: in memory.
        executor, n_jobs, chunk_size, retry_failed, progress
            As for :func:`intercalate.survey.survey`; one executor serves every survey of the
            sweep.
        compute : bool, default True
            ``False``: only read what the store holds (missing rows are left out of the
            summaries and counted as ``n_missing``).
        zero_tol : float, optional
            Vanishing-barrier tolerance (default :func:`zero_tolerance` of the settings).
        floppy_tol : float
            Energy per cell at or below which a relaxed tissue is floppy.
        """
        if compute:  # bad parameters or settings fail here, before the store is touched
            task = resolve_task(self.task_fn or BARRIER_TASK)[0]
            for settings, specs in self._groups().items():
                check_inputs(task, specs, settings)
        own_store = not isinstance(store, SurveyStore)
        st = SurveyStore(":memory:" if store is None else store) if own_store else store
        ex, own_ex = (None, False)
        summaries = []
        try:
            if compute:
                ex, own_ex = make_executor(executor, n_jobs=n_jobs)
                common = dict(
                    store=st,
                    executor=ex,
                    chunk_size=chunk_size,
                    retry_failed=retry_failed,
                    progress=progress,
                )
                for ts, specs in self._tissue_groups().items():
                    t = survey(specs, None, ts, task_fn=tissue_task, **common)
                    summaries.append(t.summary)
                for settings, specs in self._groups().items():
                    if self.edges_per_tissue == 0:
                        break
                    t = survey(
                        specs,
                        self.edges_for if self.selects_edges else None,
                        settings,
                        task_fn=self.task_fn,
                        **common,
                    )
                    summaries.append(t.summary)
            result = self.collect(st, zero_tol=zero_tol, floppy_tol=floppy_tol)
            result.surveys = summaries
            return result
        finally:
            if own_ex and ex is not None:
                ex.close()
            if own_store:
                st.close()

    def _tissue_groups(self) -> dict[SurveySettings, list[TissueSpec]]:
        out: dict[SurveySettings, list[TissueSpec]] = {}
        for p in self.points:
            lst = out.setdefault(tissue_settings(p.settings), [])
            lst.extend(s for s in p.specs if s not in lst)
        return out

    def _groups(self) -> dict[SurveySettings, list[TissueSpec]]:
        out: dict[SurveySettings, list[TissueSpec]] = {}
        for p in self.points:
            lst = out.setdefault(p.settings, [])
            lst.extend(s for s in p.specs if s not in lst)
        return out

    def collect(
        self,
        store: SurveyStore | str | os.PathLike,
        *,
        zero_tol: float | None = None,
        floppy_tol: float = FLOPPY_ENERGY_TOL,
        every_row: bool = False,
    ) -> SweepResult:
        """Summarise what the store holds for this sweep (nothing is computed).

        ``every_row=True`` counts every stored barrier row of the sweep's tissues at each
        point, not only the rows of :meth:`selected_edges` (e.g. for paired differences,
        :func:`intercalate.analysis.rigidity_barriers.paired_neighbours`).
        """
        own = not isinstance(store, SurveyStore)
        st = SurveyStore(store) if own else store
        try:
            _, task = resolve_task(self.task_fn or BARRIER_TASK)
            _, ttask = resolve_task(tissue_task)
            trows_by: dict = {}
            for ts, specs in self._tissue_groups().items():
                trows_by[ts] = {
                    r["tissue_key"]: r
                    for r in st.rows(task=ttask, tissue_keys=specs, settings_key=ts)
                }
            points = []
            for p in self.points:
                trows = trows_by[tissue_settings(p.settings)]
                ztol = zero_tolerance(p.settings) if zero_tol is None else float(zero_tol)
                rows = st.rows(task=task, tissue_keys=p.specs, settings_key=p.settings)
                by_tissue: dict[str, list[dict]] = {}
                for r in rows:
                    by_tissue.setdefault(r["tissue_key"], []).append(r)
                tissues = []
                for spec in p.specs:
                    wanted = None if every_row else self.selected_edges(spec)
                    mine = by_tissue.get(spec.key, [])
                    if wanted is not None:
                        w = set(wanted)
                        mine = [r for r in mine if r["edge_id"] in w]
                        n_missing = len(w) - len(mine)
                    else:
                        n_missing = 0 if mine else -1
                    tissues.append(
                        tissue_result(spec, trows.get(spec.key), mine, n_missing, ztol, floppy_tol)
                    )
                points.append(summarise_point(p, tissues, ztol, floppy_tol))
            return SweepResult(self, points)
        finally:
            if own:
                st.close()


def sweep(
    parameter: str | Mapping[str, Sequence],
    values: Sequence | None = None,
    *,
    store: SurveyStore | str | os.PathLike | None = None,
    executor: Executor | str | int | None = None,
    n_jobs: int | None = None,
    progress: bool = True,
    **kwargs: Any,
) -> SweepResult:
    """Run a sweep in one call: ``sweep("p0", [3.7, 3.8], n_cells=64, seeds=20, store=...)``.

    ``parameter`` is a name (with ``values``) or a mapping of axes; other keywords go to
    :class:`Sweep`.
    """
    axes = {parameter: values} if isinstance(parameter, str) else dict(parameter)
    if isinstance(parameter, str) and values is None:
        raise ValueError("give the values of the swept parameter")
    return Sweep(axes, **kwargs).run(store, executor=executor, n_jobs=n_jobs, progress=progress)


class SweepResult:
    """The summaries of a sweep's points, in point order.

    One :class:`~intercalate.survey.sweep_results.PointSummary` per point.

    ``surveys`` holds the :class:`~intercalate.survey.SurveySummary` of each survey the run
    made (the tissue survey first, then one per distinct settings): how many rows were
    computed and how many reused from the store.
    """

    def __init__(self, sweep: Sweep, points: list[PointSummary]):
        self.sweep = sweep
        self.points = points
        self.surveys: list = []

    def __len__(self) -> int:
        return len(self.points)

    def __iter__(self):
        return iter(self.points)

    def __getitem__(self, i: int) -> PointSummary:
        return self.points[i]

    def column(self, name: str) -> np.ndarray:
        """One summary field (or swept value) across points, e.g. ``column("mean_du")``."""
        out = []
        for p in self.points:
            if name in p.values:
                out.append(p.values[name])
            elif name in p.counts:
                out.append(p.counts[name])
            else:
                out.append(getattr(p, name))
        return np.array(out)

    def records(self) -> list[dict]:
        """One :meth:`~intercalate.survey.sweep_results.PointSummary.as_dict` per point."""
        return [p.as_dict() for p in self.points]

    def to_json(self, path: str | os.PathLike) -> None:
        """Write the summaries (not the per-tissue data) as JSON."""

        def plain(v):
            if isinstance(v, (np.floating, float)):
                return None if not np.isfinite(v) else float(v)
            if isinstance(v, np.integer):
                return int(v)
            if isinstance(v, dict):
                return {k: plain(x) for k, x in v.items()}
            return v

        with open(path, "w") as fh:
            json.dump(
                {"sweep": self.sweep.describe(), "points": [plain(r) for r in self.records()]},
                fh,
                indent=1,
            )

    def text(self) -> str:
        """A plain-text table of the points."""
        head = (
            f"{'point':<28} {'N':>4} {'tis':>4} {'n':>5} {'<du>':>10} {'s.e.':>9} "
            f"{'f_zero':>7} {'E/cell':>10} {'q':>7} {'floppy':>6} {'frust':>5} {'fail':>5} "
            f"{'refus':>5}"
        )
        lines = [head]
        for p in self.points:
            lines.append(
                f"{p.label:<28} {p.n_cells:>4} {p.n_tissues:>4} {p.n_valid:>5} "
                f"{p.mean_du:>10.4g} {p.se_du:>9.2g} {p.frac_zero:>7.3f} "
                f"{p.energy_per_cell:>10.3g} {p.shape_index:>7.4f} {p.n_floppy:>6d} "
                f"{p.n_frustrated:>5d} {p.counts['failed']:>5d} {p.counts['refused']:>5d}"
            )
        # barriers from local patches: how many, as the survey summary says it
        lines += [s.local for s in self.surveys if getattr(s, "local", "")]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"SweepResult({self.sweep.name!r}, {len(self.points)} points)"

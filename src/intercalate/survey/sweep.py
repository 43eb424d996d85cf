"""Parameter sweeps: T1 barriers of many tissues at each point of a parameter grid.

A :class:`Sweep` turns parameter names and values into tissue specs (and survey settings) and
runs them through :func:`intercalate.survey.survey`, into one resumable SQLite store, in
parallel on local processes or Dask. Each point of the grid gets a summary
(:class:`PointSummary`): the mean barrier ``<du>`` with its standard error over tissues, the
fraction of vanishing barriers, the relaxed energy per cell and mean shape index, and the
number of floppy tissues.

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
``threshold``, ``max_iterations``, ``trace``   computation)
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

import itertools
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..analysis.rigidity_barriers import (
    FLOPPY_ENERGY_TOL,
    RIGID_G_TOL,
    cluster_mean,
    is_floppy,
    mean_se,
    regular_polygon_shape_index,
)
from ..recipe import (
    ACCURACY_KEYS,
    DEFAULT_PRESET,
    PRESETS,
    SurveySettings,
    TissueSpec,
    failed_row,
    with_accuracy_options,
)
from .executors import Executor, make_executor
from .runner import check_inputs, resolve_task, survey
from .store import SurveyStore

__all__ = [
    "FLOPPY_ENERGY_TOL",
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
    *ACCURACY_KEYS, "minimizer", "passive_t1", "threshold", "max_iterations", "trace"
)  # fmt: skip
MODEL_PARAMS = ("kappa", "p0", "a0_spread", "area_k", "a0", "gamma")

BARRIER_TASK = "intercalate.recipe:barrier_task"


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


def tissue_task(spec: TissueSpec, edge_ids, settings: SurveySettings):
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
    edge_seed : int, default 0
    zip_axes : bool, default False
    task_fn : callable or str, optional
        Barrier task (default :func:`intercalate.recipe.barrier_task`).
    name : str, optional
        A name for reports.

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
        edge_seed: int = 0,
        zip_axes: bool = False,
        task_fn: Callable | str | None = None,
        name: str = "sweep",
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
        self.edge_seed = int(edge_seed)
        self.zip_axes = bool(zip_axes)
        self.task_fn = task_fn
        self.name = name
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
            spec_kw = {"n_cells": self.n_cells, "method": self.method}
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
        """The edge ids computed for a tissue (``None``: all of them)."""
        if self.edges_per_tissue is None:
            return None
        n_e = 3 * spec.n_cells
        k = min(self.edges_per_tissue, n_e)
        rng = np.random.default_rng([self.edge_seed, spec.seed, spec.n_cells])
        return sorted(int(e) for e in rng.permutation(n_e)[:k])

    def n_transitions(self) -> int | None:
        """Number of barriers the sweep asks for (``None`` when all edges are asked)."""
        if self.edges_per_tissue is None:
            return None
        per = {s.key: len(self.edges_for(s)) for s in self.specs}
        return sum(per[s.key] for p in self.points for s in p.specs)

    def describe(self) -> str:
        axes = "; ".join(f"{k} = {', '.join(_fmt(v) for v in vs)}" for k, vs in self.axes.items())
        edges = "all edges" if self.edges_per_tissue is None else f"{self.edges_per_tissue} edges"
        return (
            f"{self.name}: {len(self.points)} points ({axes}); {len(self.seeds)} tissues of "
            f"{self.n_cells} cells ({self.method}) x {edges} per point; base params "
            f"{self.params}; settings K={self.settings.K}, ftol={self.settings.tolerance}, "
            f"passive_t1={self.settings.passive_t1}"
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
                        self.edges_for if self.edges_per_tissue is not None else None,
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
    ) -> SweepResult:
        """Summarise what the store holds for this sweep (nothing is computed)."""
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
                    wanted = self.edges_for(spec)
                    mine = by_tissue.get(spec.key, [])
                    if wanted is not None:
                        w = set(wanted)
                        mine = [r for r in mine if r["edge_id"] in w]
                        n_missing = len(w) - len(mine)
                    else:
                        n_missing = 0 if mine else -1
                    tissues.append(
                        _tissue_result(spec, trows.get(spec.key), mine, n_missing, ztol, floppy_tol)
                    )
                points.append(_summarise(p, tissues, ztol, floppy_tol))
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
    **kwargs,
) -> SweepResult:
    """Run a sweep in one call: ``sweep("p0", [3.7, 3.8], n_cells=64, seeds=20, store=...)``.

    ``parameter`` is a name (with ``values``) or a mapping of axes; other keywords go to
    :class:`Sweep`.
    """
    axes = {parameter: values} if isinstance(parameter, str) else dict(parameter)
    if isinstance(parameter, str) and values is None:
        raise ValueError("give the values of the swept parameter")
    return Sweep(axes, **kwargs).run(store, executor=executor, n_jobs=n_jobs, progress=progress)


# --------------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------------

#: Row classes of a sweep (``TissueResult.kinds``).
ROW_KINDS = ("ok", "zero", "floppy_zero", "failed", "refused", "absent")


@dataclass
class TissueResult:
    """One tissue at one point: its relaxed state and its classified barriers.

    Attributes
    ----------
    spec : TissueSpec
    energy_per_cell, shape_index : float
        Of the relaxed tissue (NaN when its tissue row is missing or failed).
    floppy : bool
        ``energy_per_cell <= floppy_tol``.
    edge_ids : ndarray of int
    du : ndarray of float
        Barrier per row after classification: 0 for vanishing ones, NaN for failed, refused
        and absent rows.
    kinds : ndarray of str
        One of :data:`ROW_KINDS` per row.
    raw : ndarray of float
        The stored barrier of each row.
    protocol_raw : ndarray of float
        The stored ``protocol_barrier`` of each row (the highest energy of the whole forced
        path, not only up to the saddle, minus ``U_A``; NaN where absent).
    n_missing : int
        Requested rows not yet in the store (-1: all edges were asked and none is stored).
    info : dict
        The tissue row's ``extra`` (``n_few_sided``, ``min_sides``, ...).
    """

    spec: TissueSpec
    energy_per_cell: float
    shape_index: float
    floppy: bool
    edge_ids: np.ndarray
    du: np.ndarray
    kinds: np.ndarray
    raw: np.ndarray
    n_missing: int = 0
    info: dict = field(default_factory=dict)
    protocol_raw: np.ndarray | None = None

    @property
    def valid(self) -> np.ndarray:
        """Rows that count in the statistics (measured barriers, zeros included)."""
        return np.isin(self.kinds, ("ok", "zero", "floppy_zero"))

    @property
    def shear_modulus(self) -> float:
        """The relaxed tissue's pure-shear modulus ``G`` (NaN if missing or uncertified)."""
        g = self.info.get("G")
        if g is None or not self.info.get("G_certified", False):
            return np.nan
        return float(g)


def _classify(row: Mapping, floppy: bool, zero_tol: float) -> tuple[float, str]:
    status = row.get("status") or "ok"
    reason = row.get("reason") or ""
    b = row.get("barrier")
    b = np.nan if b is None else float(b)
    if row.get("edge_id", 0) < 0:
        return np.nan, "failed"
    if status == "failed":
        if reason.startswith("refused") or "not allowed" in reason:
            return np.nan, "refused"
        if "is not in the tissue" in reason:
            return np.nan, "absent"
        extra = row.get("extra") or {}
        pb = extra.get("protocol_barrier", row.get("protocol_barrier"))
        pb = np.nan if pb is None else float(pb)
        if floppy and np.isfinite(pb) and pb <= zero_tol:
            return 0.0, "floppy_zero"
        return np.nan, "failed"
    if not np.isfinite(b):
        return np.nan, "failed"
    if b <= zero_tol:
        return 0.0, "floppy_zero" if floppy else "zero"
    return b, "ok"


def _tissue_result(spec, trow, rows, n_missing, zero_tol, floppy_tol) -> TissueResult:
    info: dict = {}
    e_cell = q = np.nan
    if trow is not None and trow.get("status") != "failed":
        info = dict(trow.get("extra") or {})
        e_cell = float(info.get("energy_per_cell", np.nan))
        q = float(info.get("shape_index_mean", np.nan))
    floppy = is_floppy(e_cell, floppy_tol)
    rows = sorted(rows, key=lambda r: r["edge_id"])
    du, kinds, raw = [], [], []
    for r in rows:
        d, k = _classify(r, floppy, zero_tol)
        du.append(d)
        kinds.append(k)
        b = r.get("barrier")
        raw.append(np.nan if b is None else float(b))
    return TissueResult(
        spec=spec,
        energy_per_cell=e_cell,
        shape_index=q,
        floppy=floppy,
        edge_ids=np.array([r["edge_id"] for r in rows], dtype=np.int64),
        du=np.array(du, dtype=float),
        kinds=np.array(kinds, dtype=str),
        raw=np.array(raw, dtype=float),
        n_missing=int(n_missing),
        info=info,
        protocol_raw=np.array(
            [np.nan if r.get("protocol_barrier") is None else r["protocol_barrier"] for r in rows],
            dtype=float,
        ),
    )


@dataclass
class PointSummary:
    """The statistics of one sweep point.

    Attributes
    ----------
    values : dict
        The swept values.
    mean_du, se_du : float
        Mean of all valid barriers (zeros included) and its standard error over tissues
        (cluster-robust: tissues are the independent units).
    frac_zero, se_frac_zero : float
        Fraction of valid barriers that vanish (``du <= zero_tol``), and its s.e. over tissues.
    energy_per_cell, se_energy_per_cell, shape_index, se_shape_index : float
        Mean over tissues of the relaxed tissue's energy per cell and mean shape index.
    n_floppy : int
        Floppy tissues (relaxed energy per cell <= ``floppy_tol``).
    n_floppy_zero : int
        Rows reported as 0 because their tissue is floppy.
    n_frustrated : int
        For ``p0 >= 3.812`` (the regular pentagon's shape index, so that every cell of five
        or more sides can have ``p = p0``): tissues that are not floppy and hold a cell of
        fewer sides that cannot (a square when ``p0 < 4``). Their residual energy may be
        local frustration around that cell rather than rigidity of the whole tissue. Zero
        below 3.812.
    n_unrelaxed : int
        Tissues whose relaxation failed (or whose tissue row is missing): no energy, no
        shape index, and their barrier rows are failed rows.
    mean_G, se_G : float
        Mean pure-shear modulus of the tissues with a certified ``G``, and its s.e.
    n_rigid, n_G : int
        Tissues with ``G > RIGID_G_TOL`` among the ``n_G`` with a certified ``G``.
    counts : dict
        Rows of each kind (:data:`ROW_KINDS`) and ``missing``.
    """

    values: dict
    label: str
    n_cells: int
    kappa: float
    p0: float
    n_tissues: int
    n_valid: int
    mean_du: float
    se_du: float
    frac_zero: float
    se_frac_zero: float
    energy_per_cell: float
    se_energy_per_cell: float
    shape_index: float
    se_shape_index: float
    n_floppy: int
    n_floppy_zero: int
    counts: dict
    zero_tol: float
    floppy_tol: float
    tissues: list = field(default_factory=list, repr=False)
    n_frustrated: int = 0
    n_unrelaxed: int = 0
    mean_G: float = np.nan
    se_G: float = np.nan
    n_rigid: int = 0
    n_G: int = 0

    @property
    def frac_floppy(self) -> float:
        return self.n_floppy / self.n_tissues if self.n_tissues else np.nan

    @property
    def mean_du_over_kappa(self) -> float:
        return self.mean_du / self.kappa if self.kappa else np.nan

    def barriers(self) -> np.ndarray:
        """All valid barriers of the point (zeros included), tissue after tissue."""
        parts = [t.du[t.valid] for t in self.tissues]
        return np.concatenate(parts) if parts else np.zeros(0)

    def as_dict(self) -> dict:
        d = {k: v for k, v in self.__dict__.items() if k != "tissues"}
        d["frac_floppy"] = self.frac_floppy
        d["mean_du_over_kappa"] = self.mean_du_over_kappa
        return d


def _summarise(point: SweepPoint, tissues: list[TissueResult], zero_tol, floppy_tol):
    parts = [t.du[t.valid] for t in tissues]
    mean_du, se_du = cluster_mean(parts)
    fz, se_fz = cluster_mean([(p <= 0).astype(float) for p in parts])
    e, se_e = mean_se([t.energy_per_cell for t in tissues])
    q, se_q = mean_se([t.shape_index for t in tissues])
    counts = {k: int(sum(np.count_nonzero(t.kinds == k) for t in tissues)) for k in ROW_KINDS}
    counts["missing"] = int(sum(max(t.n_missing, 0) for t in tissues))
    spec0 = point.specs[0]
    p0 = float(spec0.params.get("p0", 3.722))
    frustrated = 0
    if p0 >= regular_polygon_shape_index(5):  # every cell of 5 or more sides can reach p0
        for t in tissues:
            ms = t.info.get("min_sides")
            if not t.floppy and ms is not None and regular_polygon_shape_index(int(ms)) > p0:
                frustrated += 1
    g = np.array([t.shear_modulus for t in tissues], dtype=float)
    g = g[np.isfinite(g)]
    mean_g, se_g = mean_se(g) if g.size else (np.nan, np.nan)
    return PointSummary(
        values=dict(point.values),
        label=point.label,
        n_cells=spec0.n_cells,
        kappa=float(spec0.params.get("kappa", 1.0)),
        p0=p0,
        n_tissues=len(tissues),
        n_valid=int(sum(p.size for p in parts)),
        mean_du=mean_du,
        se_du=se_du,
        frac_zero=fz,
        se_frac_zero=se_fz,
        energy_per_cell=e,
        se_energy_per_cell=se_e,
        shape_index=q,
        se_shape_index=se_q,
        n_floppy=int(sum(t.floppy for t in tissues)),
        n_floppy_zero=counts["floppy_zero"],
        counts=counts,
        zero_tol=float(zero_tol),
        floppy_tol=float(floppy_tol),
        tissues=tissues,
        n_frustrated=frustrated,
        n_unrelaxed=int(sum(not np.isfinite(t.energy_per_cell) for t in tissues)),
        mean_G=mean_g,
        se_G=se_g,
        n_rigid=int(np.count_nonzero(g > RIGID_G_TOL)),
        n_G=int(g.size),
    )


class SweepResult:
    """The summaries of a sweep's points (:class:`PointSummary`), in point order.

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
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"SweepResult({self.sweep.name!r}, {len(self.points)} points)"

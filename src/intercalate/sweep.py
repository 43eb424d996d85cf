"""Parameter sweeps: T1 barriers of many tissues at each point of a parameter grid.

A :class:`Sweep` turns parameter names and values into tissue specs (and survey settings) and
runs them through :func:`intercalate.survey.survey`, into one resumable SQLite store, in
parallel on local processes or Dask. Each point of the grid gets a summary
(:class:`PointSummary`): the mean barrier ``<du>`` with its standard error over tissues, the
fraction of vanishing barriers, the relaxed energy per cell and mean shape index, and the
number of floppy tissues.

>>> from intercalate.sweep import Sweep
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
``n_cells``, ``method``, ``packing_fraction``  the :class:`TissueSpec` fields (generation)
``K``, ``tolerance``, ``minimizer``, the       the :class:`SurveySettings` (its accuracy
other :class:`~intercalate.presets.Accuracy`   and the path options of the barrier
fields, ``passive_t1``, ``threshold``,         computation)
``max_iterations``, ``trace``
``relax``                                      ``TissueSpec.relax`` (``passive``/``fixed``)
``extra.NAME``                                 ``TissueSpec.extra`` (custom tasks)
``settings.NAME``                              ``SurveySettings.extra``
``params.NAME``                                ``TissueSpec.params`` (custom tasks)
=============================================  ==========================================

Floppy tissues and vanishing barriers
-------------------------------------
The energy ``sum_i kappa (p_i - p0)**2 + (a_i - a0_i)**2`` is never negative. A relaxed tissue
whose energy per cell is zero to tolerance (:data:`FLOPPY_ENERGY_TOL`, ``1e-10``) has every
cell at ``a_i = a0_i`` and ``p_i = p0``: it sits on a manifold of zero-energy states, carries
no tension and no pressure, and has no linear shear modulus (Merkel et al., PNAS 116, 6560,
2019; Bi et al., Nat. Phys. 11, 1074, 2015, whose rigidity transition is where the barriers
vanish). Such a tissue is **floppy**. In it

* a barrier below the vanishing tolerance (``zero_tol``, default ``10 * ftol``) is reported
  as exactly 0 and counted as a *floppy zero*, not as a converged value with noise. This
  includes paths whose minimisations did not converge (slow convergence on a flat manifold):
  every recorded energy is the energy of a real configuration under the path's constraint,
  so it bounds the constrained minimum from above, and the energy is never negative; a path
  whose highest recorded energy is within ``zero_tol`` of ``U_A ~ 0`` therefore has a barrier
  in ``[0, zero_tol + U_A]``. For these rows the test uses the maximum over the whole forced
  path (``protocol_barrier``), not only up to the saddle;
* a barrier above ``zero_tol`` is kept as measured. Floppy tissues do have real barriers: a
  T1 takes a side from each of the two cells that share the edge, and a cell that would be
  left with ``n`` sides cannot have zero energy at the four-fold point when ``p0`` is below
  the regular ``n``-gon's shape index ``sqrt(4 n tan(pi/n))`` (4.0 for a square, 4.559 for a
  triangle). At ``p0 = 4`` the barriers of pentagons' edges stay finite.

A rigid tissue (positive relaxed energy) can have barriers below ``zero_tol`` too; they are
reported as 0 and counted as vanishing, without the floppy flag.

Zero energy is sufficient for floppiness, not necessary. Between ``p0 = 3.812`` (the regular
pentagon) and 4 (the square), a tissue that holds a square cannot reach zero energy, because
that cell cannot have ``p = p0``; its residual energy may be confined around the square
while the rest of the tissue is floppy. Such tissues are counted apart
(``PointSummary.n_frustrated``), and the fraction of vanishing barriers, which does not care
about a stressed cell far away, is the better order parameter there. In relaxed 256-cell RSA
tissues nearly every tissue holds a square, so the fraction of floppy tissues falls with
``N`` at every ``p0 < 4``: it does not cross between sizes and does not locate ``p0*``.

Estimating the transition
-------------------------
:func:`estimate_p0_star` fits ``<du> = A (p0* - p0)**beta`` (zero above ``p0*``) to the points
of a ``p0`` sweep near the transition, with a bootstrap over tissues (whole tissues are
resampled, the same draw at every point, because the same seeds are used at every point), and,
given a second system size, locates where the two sizes' curves cross.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .recipe import (
    ACCURACY_KEYS,
    DEFAULT_PRESET,
    PRESETS,
    SurveySettings,
    TissueSpec,
    failed_row,
    with_accuracy_options,
)
from .survey import SurveyStore, survey
from .survey.executors import Executor, make_executor
from .survey.runner import check_inputs, resolve_task
from .transition import FLOPPY_ENERGY_TOL

__all__ = [
    "FLOPPY_ENERGY_TOL",
    "PointSummary",
    "Sweep",
    "SweepPoint",
    "SweepResult",
    "TissueResult",
    "TransitionEstimate",
    "add_arguments",
    "estimate_p0_star",
    "fit_vanishing_power",
    "is_floppy",
    "p0_report",
    "p0_study",
    "parse_values",
    "regular_polygon_shape_index",
    "robustness_study",
    "run_from_args",
    "sweep",
    "tail_by_point",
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


def regular_polygon_shape_index(n: int | np.ndarray) -> float | np.ndarray:
    """Shape index ``p/sqrt(a) = sqrt(4 n tan(pi/n))`` of the regular ``n``-gon.

    The least shape index an ``n``-sided cell can have: 4.559 (triangle), 4.0 (square),
    3.812 (pentagon), 3.722 (hexagon).
    """
    n = np.asarray(n, dtype=float)
    out = np.sqrt(4.0 * n * np.tan(np.pi / n))
    return float(out) if out.ndim == 0 else out


def zero_tolerance(settings: SurveySettings | None = None) -> float:
    """The vanishing-barrier tolerance of a survey: ``10 * settings.tolerance``.

    With the default force tolerance ``ftol = 1e-9`` this is ``1e-8``, the ``ZERO_TOL`` of
    :mod:`intercalate.analysis.barriers`. Observed noise of zero barriers in floppy tissues
    is ``1e-17 .. 1e-12`` for converged paths.
    """
    s = settings or SurveySettings()
    return 10.0 * float(s.tolerance)


def is_floppy(energy_per_cell: float, tol: float = FLOPPY_ENERGY_TOL) -> bool:
    """Whether a relaxed tissue of this energy per cell is floppy (see the module notes)."""
    return bool(np.isfinite(energy_per_cell) and energy_per_cell <= tol)


# --------------------------------------------------------------------------------------------
# the tissue task: relaxed energy and shape of each tissue, through the survey machinery
# --------------------------------------------------------------------------------------------


def tissue_task(spec: TissueSpec, edge_ids, settings: SurveySettings):
    """Survey task: one row (``edge_id`` 0) with the relaxed tissue's energy and shape.

    The tissue is the barrier task's (:func:`intercalate.recipe.relax` at the settings'
    accuracy, cached per process). ``U_A`` holds the total energy; ``extra`` holds
    ``energy_per_cell``,
    ``shape_index_mean`` (``<p/sqrt(a)>``), ``shape_index_std``, ``perimeter_mean``,
    ``area_std``, ``n_edges``, ``n_multifold`` (vertices of degree > 3), ``min_sides`` and
    ``n_few_sided`` (cells of fewer than 5 sides).
    """
    from .recipe import model_for, relax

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
    }


def _tissue_edges(spec: TissueSpec, settings: SurveySettings) -> list[int]:
    return [0]


tissue_task.enumerate_edges = _tissue_edges
tissue_task.task_name = "sweep-tissue/v1"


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
            task = resolve_task(self.task_fn)[0]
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

    @property
    def valid(self) -> np.ndarray:
        """Rows that count in the statistics (measured barriers, zeros included)."""
        return np.isin(self.kinds, ("ok", "zero", "floppy_zero"))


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


def _cluster_mean(parts: list[np.ndarray]) -> tuple[float, float]:
    """Pooled mean of clustered samples and its cluster-robust standard error."""
    parts = [p for p in parts if p.size]
    n = np.array([p.size for p in parts], dtype=float)
    if not parts:
        return np.nan, np.nan
    s = np.array([p.sum() for p in parts])
    m = float(s.sum() / n.sum())
    t = len(parts)
    if t < 2:
        return m, np.nan
    se = math.sqrt(t / (t - 1) * float(np.sum((s - n * m) ** 2))) / float(n.sum())
    return m, se


def _mean_se(x: np.ndarray) -> tuple[float, float]:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return np.nan, np.nan
    if x.size == 1:
        return float(x[0]), np.nan
    return float(x.mean()), float(x.std(ddof=1) / math.sqrt(x.size))


def _summarise(point: SweepPoint, tissues: list[TissueResult], zero_tol, floppy_tol):
    parts = [t.du[t.valid] for t in tissues]
    mean_du, se_du = _cluster_mean(parts)
    fz, se_fz = _cluster_mean([(p <= 0).astype(float) for p in parts])
    e, se_e = _mean_se([t.energy_per_cell for t in tissues])
    q, se_q = _mean_se([t.shape_index for t in tissues])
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


# --------------------------------------------------------------------------------------------
# the transition
# --------------------------------------------------------------------------------------------


def _vanishing(x, a, p_star, beta):
    return a * np.clip(p_star - x, 0.0, None) ** beta


def fit_vanishing_power(
    x: np.ndarray,
    y: np.ndarray,
    sigma: np.ndarray | None = None,
    *,
    beta: float | None = None,
) -> dict:
    """Least-squares fit of ``y = A max(p* - x, 0)**beta``.

    Parameters
    ----------
    x, y : array_like
        The points (e.g. ``p0`` and ``<du>``); points above ``p*`` count as zero.
    sigma : array_like, optional
        Standard errors of ``y`` (weights ``1/sigma``); ``None``: unweighted.
    beta : float, optional
        Fix the exponent.

    Returns
    -------
    dict
        ``A``, ``p_star``, ``beta``, ``cost`` (weighted sum of squares / 2), ``success``.

    Examples
    --------
    >>> x = np.linspace(3.6, 3.9, 16)
    >>> f = fit_vanishing_power(x, 2.0 * np.clip(3.81 - x, 0, None) ** 1.5)
    >>> round(f["p_star"], 4), round(f["beta"], 3)
    (3.81, 1.5)
    """
    from scipy.optimize import least_squares

    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    w = np.ones_like(y)
    if sigma is not None:
        s = np.asarray(sigma, dtype=float)
        ok &= np.isfinite(s)
        w = 1.0 / np.where(s > 0, s, np.nan)
        w = np.where(np.isfinite(w), w, np.nanmax(w[ok]) if np.any(np.isfinite(w[ok])) else 1.0)
    x, y, w = x[ok], y[ok], w[ok]
    if x.size < (2 if beta is not None else 3):
        raise ValueError(f"too few points ({x.size}) to fit a vanishing power law")
    pos = y > 0
    if not np.any(pos):
        raise ValueError("no positive values to fit")
    span = max(float(x.max() - x.min()), 0.01)
    lo, hi = float(x[pos].min()), float(x.max() + span)
    best = None
    starts_p = float(x[pos].max()) + np.array([-0.3, -0.1, 0.0, 0.01, 0.05, 0.2]) * span
    starts_b = [beta] if beta is not None else [0.7, 1.5, 3.0]
    for p_start in starts_p:
        for b_start in starts_b:
            a_start = max(y[pos].max() / max(p_start - x[pos].min(), 1e-3) ** b_start, 1e-12)

            def resid(theta):
                a = math.exp(theta[0])
                b = beta if beta is not None else math.exp(theta[2])
                return w * (_vanishing(x, a, theta[1], b) - y)

            theta0 = [math.log(a_start), min(max(p_start, lo + 1e-6), hi - 1e-6)]
            lb, ub = [-50.0, lo], [50.0, hi]
            if beta is None:
                theta0.append(math.log(b_start))
                lb.append(math.log(0.05))
                ub.append(math.log(10.0))
            try:
                r = least_squares(resid, theta0, bounds=(lb, ub), x_scale="jac")
            except ValueError:
                continue
            if best is None or r.cost < best.cost:
                best = r
    if best is None:
        raise ValueError("the vanishing power-law fit failed")
    th = best.x
    return {
        "A": float(math.exp(th[0])),
        "p_star": float(th[1]),
        "beta": float(beta if beta is not None else math.exp(th[2])),
        "cost": float(best.cost),
        "success": bool(best.success),
        "n_points": int(x.size),
    }


@dataclass
class TransitionEstimate:
    """An estimate of the transition point with its bootstrap interval."""

    method: str
    value: float
    ci: tuple[float, float]
    se: float
    n_boot: int
    details: dict = field(default_factory=dict)

    def __str__(self) -> str:
        return (
            f"{self.method}: p0* = {self.value:.4f} (95% interval {self.ci[0]:.4f} .. "
            f"{self.ci[1]:.4f}, s.e. {self.se:.4f}, {self.n_boot} bootstrap replicates)"
        )


def _point_arrays(result: SweepResult, param: str = "p0"):
    """Sorted x, and per point a dict seed -> (du array, floppy, energy per cell)."""
    pts = sorted(result.points, key=lambda p: p.values.get(param, p.p0))
    x = np.array([p.values.get(param, p.p0) for p in pts], dtype=float)
    per = [
        {t.spec.seed: (t.du[t.valid], t.floppy, t.energy_per_cell) for t in p.tissues} for p in pts
    ]
    return x, per


def _observable(per_point, draw, name: str) -> tuple[np.ndarray, np.ndarray]:
    """An observable (and its s.e.) at every point from the tissues ``draw`` (seeds)."""
    y, se = [], []
    for tis in per_point:
        parts = [tis[s] for s in draw if s in tis]
        if name == "mean_du":
            m, e = _cluster_mean([d for d, _, _ in parts])
        elif name == "frac_zero":
            m, e = _cluster_mean([(d <= 0).astype(float) for d, _, _ in parts])
        elif name == "frac_floppy":
            m, e = _mean_se(np.array([float(f) for _, f, _ in parts]))
        elif name == "energy_per_cell":
            m, e = _mean_se(np.array([en for _, _, en in parts]))
        else:
            raise ValueError(f"unknown observable {name!r}")
        y.append(m)
        se.append(e)
    return np.array(y), np.array(se)


def _crossing(x1, y1, x2, y2) -> float:
    """Where two piecewise-linear curves first cross on their common range (NaN if never).

    A crossing is a change of sign of ``y1 - y2``; stretches where the curves coincide (both
    zero, say) are skipped, so that two curves that merely touch do not count.
    """
    lo, hi = max(x1.min(), x2.min()), min(x1.max(), x2.max())
    grid = np.unique(np.concatenate([x1, x2]))
    grid = grid[(grid >= lo) & (grid <= hi)]
    if grid.size < 2:
        return np.nan
    d = np.interp(grid, x1, y1) - np.interp(grid, x2, y2)
    keep = np.isfinite(d) & (np.abs(d) > 1e-12 * max(np.nanmax(np.abs(d)), 1e-300))
    g, d = grid[keep], d[keep]
    for i in range(g.size - 1):
        if d[i] * d[i + 1] < 0:
            return float(g[i] - d[i] * (g[i + 1] - g[i]) / (d[i + 1] - d[i]))
    return np.nan


def estimate_p0_star(
    result: SweepResult,
    other: SweepResult | None = None,
    *,
    window: tuple[float | None, float | None] = (3.70, None),
    observable: str = "mean_du",
    weighted: bool = True,
    beta: float | None = None,
    crossing_observables: Sequence[str] = ("frac_zero", "mean_du", "frac_floppy"),
    zero_level: float | None = 0.5,
    n_boot: int = 500,
    level: float = 0.95,
    seed: int = 0,
) -> dict[str, TransitionEstimate | None]:
    """Estimate the rigidity transition ``p0*`` of a ``p0`` sweep, with bootstrap intervals.

    Parameters
    ----------
    result : SweepResult
        A sweep over ``p0`` (other parameters fixed).
    other : SweepResult, optional
        The same sweep at another system size, for the crossing estimates.
    window : (float or None, float or None)
        ``p0`` range of the points used in the fit.
    observable : str
        What vanishes: ``"mean_du"`` (default) or ``"energy_per_cell"``.
    weighted : bool
        Weight the fit by the points' standard errors (a floor of 1% of the largest value
        keeps exact zeros from dominating).
    beta : float, optional
        Fix the exponent of the fit.
    crossing_observables : sequence of str
        Observables whose curves for the two sizes are intersected.
    zero_level : float or None, default 0.5
        Also report where the fraction of vanishing barriers first reaches this level
        (linear interpolation between points; all points are used).
    n_boot : int
        Bootstrap replicates: tissues (seeds) are resampled with replacement, the same draw
        at every point; for a crossing, each size is resampled independently.

    Returns
    -------
    dict
        ``"fit"``: a :class:`TransitionEstimate` (details: ``A``, ``beta`` and their
        intervals); ``"crossing_<observable>"`` for each crossing observable when ``other``
        is given (``None`` when the curves do not cross; ``details["fraction"]`` is the
        fraction of replicates that cross); ``"zero_level"`` (``None`` if never reached).
    """
    rng = np.random.default_rng(seed)
    x, per = _point_arrays(result)
    lo = -np.inf if window[0] is None else window[0]
    hi = np.inf if window[1] is None else window[1]
    sel = (x >= lo - 1e-12) & (x <= hi + 1e-12)
    xs, pers = x[sel], [per[i] for i in np.flatnonzero(sel)]
    seeds = sorted({s for tis in pers for s in tis})

    def fit(draw):
        y, se = _observable(pers, draw, observable)
        sigma = None
        if weighted:
            floor = 0.01 * np.nanmax(np.abs(y)) if np.any(np.isfinite(y)) else 1.0
            sigma = np.sqrt(np.nan_to_num(se, nan=0.0) ** 2 + floor**2)
        return fit_vanishing_power(xs, y, sigma, beta=beta)

    out: dict[str, TransitionEstimate | None] = {}
    qlo, qhi = (1 - level) / 2, (1 + level) / 2

    def interval(vals):
        vals = np.asarray(vals, dtype=float)
        vals = vals[np.isfinite(vals)]
        if vals.size < 2:
            return (np.nan, np.nan), np.nan
        a, b = np.quantile(vals, [qlo, qhi])
        return (float(a), float(b)), float(vals.std(ddof=1))

    try:
        f0 = fit(seeds)
    except ValueError:
        f0 = None
        out["fit"] = None
    boots = []
    for _ in range(int(n_boot) if f0 is not None else 0):
        draw = list(rng.choice(seeds, size=len(seeds), replace=True))
        try:
            boots.append(fit(draw))
        except ValueError:
            continue
    if f0 is not None:
        ci, se = interval([b["p_star"] for b in boots])
        beta_ci, _ = interval([b["beta"] for b in boots])
        a_ci, _ = interval([b["A"] for b in boots])
        out["fit"] = TransitionEstimate(
            method=(
                f"fit of {observable} = A (p0* - p0)^beta, p0 in "
                f"[{xs.min():.3g}, {xs.max():.3g}], N = {result.points[0].n_cells}"
            ),
            value=f0["p_star"],
            ci=ci,
            se=se,
            n_boot=len(boots),
            details={**f0, "beta_ci": beta_ci, "A_ci": a_ci, "n_cells": result.points[0].n_cells},
        )
    if zero_level is not None:
        # where the fraction of vanishing barriers reaches zero_level (all points, any window)
        seeds_all = sorted({s for tis in per for s in tis})
        flat = np.full_like(x, float(zero_level))

        def half(draw):
            y, _ = _observable(per, draw, "frac_zero")
            ok = np.isfinite(y)
            return _crossing(x[ok], y[ok], x[ok], flat[ok]) if ok.sum() >= 2 else np.nan

        h0 = half(seeds_all)
        hs = np.array(
            [
                half(list(rng.choice(seeds_all, size=len(seeds_all), replace=True)))
                for _ in range(int(n_boot))
            ]
        )
        if np.isfinite(h0):
            hci, hse = interval(hs)
            out["zero_level"] = TransitionEstimate(
                method=(
                    f"p0 at which the fraction of vanishing barriers reaches {zero_level:g}, "
                    f"N = {result.points[0].n_cells}"
                ),
                value=float(h0),
                ci=hci,
                se=hse,
                n_boot=int(np.isfinite(hs).sum()),
                details={"fraction": float(np.mean(np.isfinite(hs)))},
            )
        else:
            out["zero_level"] = None
    if other is not None:
        x2, per2 = _point_arrays(other)
        seeds2 = sorted({s for tis in per2 for s in tis})
        seeds1 = sorted({s for tis in per for s in tis})
        for name in crossing_observables:
            y1, _ = _observable(per, seeds1, name)
            y2, _ = _observable(per2, seeds2, name)
            c0 = _crossing(x, y1, x2, y2)
            cs = []
            for _ in range(int(n_boot)):
                d1 = list(rng.choice(seeds1, size=len(seeds1), replace=True))
                d2 = list(rng.choice(seeds2, size=len(seeds2), replace=True))
                cs.append(
                    _crossing(x, _observable(per, d1, name)[0], x2, _observable(per2, d2, name)[0])
                )
            cs = np.array(cs)
            frac = float(np.mean(np.isfinite(cs))) if cs.size else 0.0
            if not np.isfinite(c0):
                out[f"crossing_{name}"] = None
                continue
            cci, cse = interval(cs)
            out[f"crossing_{name}"] = TransitionEstimate(
                method=(
                    f"crossing of {name}(p0) for N = {result.points[0].n_cells} and "
                    f"N = {other.points[0].n_cells}"
                ),
                value=c0,
                ci=cci,
                se=cse,
                n_boot=int(np.isfinite(cs).sum()),
                details={"fraction": frac},
            )
    return out


# --------------------------------------------------------------------------------------------
# robustness: the exponential tail at every point
# --------------------------------------------------------------------------------------------


def tail_by_point(
    result: SweepResult,
    *,
    n_boot: int = 1000,
    n_sim: int = 200,
    seed: int = 0,
    min_tail: int | None = None,
) -> list[dict]:
    """The exponential-tail constant ``c`` (with its bootstrap interval) at every point.

    Uses :func:`intercalate.analysis.barriers.bootstrap_tail` (threshold chosen by the KS
    rule in every replicate) and :func:`~intercalate.analysis.barriers.tail_goodness_of_fit`
    for the p-value of the exponential tail. ``min_tail`` defaults to the library's 50, or a
    third of the positive barriers when there are fewer than 150.

    Returns
    -------
    list of dict
        Per point: ``label``, ``values``, ``n``, ``n_zero``, ``mean_du``, ``c``, ``c_ci``,
        ``c_se``, ``u_min``, ``n_tail``, ``ks_p`` (goodness-of-fit p-value), or ``error``.
    """
    import warnings

    from .analysis.barriers import MIN_TAIL, bootstrap_tail, tail_goodness_of_fit

    out = []
    for i, p in enumerate(result.points):
        du = p.barriers()
        rec: dict = {"label": p.label, "values": dict(p.values), "n": int(du.size)}
        rec["n_zero"] = int(np.count_nonzero(du <= 0))
        rec["mean_du"] = float(du.mean()) if du.size else np.nan
        n_pos = int(np.count_nonzero(du > 0))
        mt = (
            min_tail if min_tail is not None else (MIN_TAIL if n_pos >= 150 else max(n_pos // 3, 5))
        )
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                b = bootstrap_tail(du, n_boot=n_boot, seed=seed + i, min_tail=mt, zero_tol=0.0)
                g = tail_goodness_of_fit(du, n_sim=n_sim, seed=seed + i, min_tail=mt, zero_tol=0.0)
        except ValueError as exc:
            rec["error"] = str(exc)
            out.append(rec)
            continue
        rec.update(
            c=b.fit.c,
            c_ci=b.c_ci,
            c_se=b.c_se,
            eps0=b.fit.eps0,
            u_min=b.fit.u_min,
            n_tail=b.fit.n_tail,
            min_tail=mt,
            ks=g.ks,
            ks_p=g.ks_pvalue,
            ad_p=g.ad_pvalue,
        )
        out.append(rec)
    return out


# --------------------------------------------------------------------------------------------
# the studies of issue 9
# --------------------------------------------------------------------------------------------

#: p0 values of the 64-cell sweep: 3.60 .. 3.90 in steps of 0.02, plus 3.79, 3.81, 3.83.
P0_VALUES_64 = sorted(set(parse_values("3.60:3.90:0.02")) | {3.79, 3.81, 3.83})
#: p0 values of the 256-cell sweep (the run in docs/guide/rigidity.md; ``full`` uses
#: :data:`P0_VALUES_64`).
P0_VALUES_256 = [3.70, 3.78, 3.82]


def p0_study(
    full: bool = False,
    *,
    edges_per_tissue: int | None = 6,
    seeds: tuple[int, int] = (20, 4),
    tissue_seeds: int = 20,
) -> dict[str, Sweep]:
    """The ``p0`` sweeps of the rigidity study (``kappa = 1``), by name.

    ``"N64"`` and ``"N256"``: barriers of ``seeds[0]`` tissues of 64 cells on
    :data:`P0_VALUES_64` and of ``seeds[1]`` tissues of 256 cells on :data:`P0_VALUES_256`,
    ``edges_per_tissue`` edges each; ``"N64-tissues"`` and ``"N256-tissues"``: only the
    relaxed tissues (energy, shape index, floppiness; cheap) of ``tissue_seeds`` tissues of
    each size on the 64-cell grid. The defaults are the run reported in
    docs/guide/rigidity.md; edge subsets are prefixes of one permutation, so a larger
    ``edges_per_tissue`` extends a store made with a smaller one. ``full=True``: the issue's
    full size, every edge of 20 tissues at both sizes on the 64-cell grid.
    """
    base = {"kappa": 1.0}
    if full:
        edges_per_tissue, seeds, grid256 = None, (20, 20), P0_VALUES_64
    else:
        grid256 = P0_VALUES_256
    return {
        "N64": Sweep(
            {"p0": P0_VALUES_64},
            n_cells=64,
            seeds=seeds[0],
            params=base,
            edges_per_tissue=edges_per_tissue,
            name="p0-N64",
        ),
        "N256": Sweep(
            {"p0": grid256},
            n_cells=256,
            seeds=seeds[1],
            params=base,
            edges_per_tissue=edges_per_tissue,
            name="p0-N256",
        ),
        "N64-tissues": Sweep(
            {"p0": P0_VALUES_64},
            n_cells=64,
            seeds=tissue_seeds,
            params=base,
            edges_per_tissue=0,
            name="p0-N64-tissues",
        ),
        "N256-tissues": Sweep(
            {"p0": P0_VALUES_64},
            n_cells=256,
            seeds=tissue_seeds,
            params=base,
            edges_per_tissue=0,
            name="p0-N256-tissues",
        ),
    }


#: The default fit window of :func:`p0_report`: the rigid side, where fewer than half of the
#: barriers vanish (above it <du> is the small residue of floppy and frustrated tissues).
P0_FIT_WINDOW = (3.70, 3.84)


def p0_report(
    results: Mapping[str, SweepResult],
    n_boot: int = 500,
    seed: int = 0,
    window: tuple[float | None, float | None] = P0_FIT_WINDOW,
) -> dict:
    """Every ``p0*`` estimate of :func:`p0_study` results (keys as there)."""
    out: dict = {}
    r64, r256 = results.get("N64"), results.get("N256")
    t64, t256 = results.get("N64-tissues"), results.get("N256-tissues")
    if r64 is not None:
        e = estimate_p0_star(
            r64,
            r256,
            window=window,
            n_boot=n_boot,
            seed=seed,
            crossing_observables=("mean_du", "frac_zero"),
        )
        out["du_fit_N64"] = e.get("fit")
        out["zero_half_N64"] = e.get("zero_level")
        out["du_crossing"] = e.get("crossing_mean_du")
        out["zero_crossing"] = e.get("crossing_frac_zero")
    if r256 is not None and sum(p.n_valid > 0 for p in r256) >= 4:
        out["du_fit_N256"] = estimate_p0_star(r256, window=window, n_boot=n_boot, seed=seed).get(
            "fit"
        )
    if t64 is not None:
        e = estimate_p0_star(
            t64,
            t256,
            observable="energy_per_cell",
            n_boot=n_boot,
            seed=seed,
            crossing_observables=("frac_floppy",),
        )
        out["energy_fit_N64"] = e.get("fit")
        out["floppy_crossing"] = e.get("crossing_frac_floppy")
    if t256 is not None:
        out["energy_fit_N256"] = estimate_p0_star(
            t256, observable="energy_per_cell", n_boot=n_boot, seed=seed
        ).get("fit")
    return out


def robustness_study(n_tissues: int = 6, edges_per_tissue: int | None = 24) -> dict[str, Sweep]:
    """One sweep per varied quantity around the paper's point (64 cells, kappa 1, p0 3.722).

    ``p0`` is also covered by :func:`p0_study` (more tissues per point); here it is varied
    below the transition with the robustness sampling.
    """
    base = {"kappa": 1.0, "p0": 3.722}
    kw = dict(n_cells=64, seeds=n_tissues, edges_per_tissue=edges_per_tissue)
    return {
        "kappa": Sweep({"kappa": [0.25, 0.5, 1.0, 2.0, 4.0]}, params=base, name="kappa", **kw),
        "p0": Sweep({"p0": [3.55, 3.60, 3.65, 3.70, 3.722, 3.75]}, params=base, name="p0", **kw),
        "a0_spread": Sweep(
            {"a0_spread": [0.0, 0.1, 0.2, 0.3]}, params=base, name="a0_spread", **kw
        ),
        "method": Sweep({"method": ["rsa", "poisson"]}, params=base, name="method", **kw),
        "passive_t1": Sweep({"passive_t1": [False, True]}, params=base, name="passive_t1", **kw),
    }


def _print_p0_report(results: Mapping[str, SweepResult], n_boot: int, file=sys.stdout):
    for r in results.values():
        print(r.sweep.describe(), file=file)
        print(r.text(), file=file)
    est = p0_report(results, n_boot=n_boot)
    for name, e in est.items():
        print(f"{name}: {e if e is not None else 'no estimate (no crossing or no fit)'}", file=file)
    return est


def _print_tail_report(name: str, result: SweepResult, n_boot: int, file=sys.stdout) -> list:
    rows = tail_by_point(result, n_boot=n_boot)
    print(f"{name}: the exponential tail at each point", file=file)
    for r in rows:
        if "error" in r:
            print(f"  {r['label']:<22} n={r['n']:>4}  {r['error']}", file=file)
            continue
        print(
            f"  {r['label']:<22} n={r['n']:>4} zeros={r['n_zero']:>3} <du>={r['mean_du']:.4f} "
            f"c={r['c']:.3f} [{r['c_ci'][0]:.3f}, {r['c_ci'][1]:.3f}] n_tail={r['n_tail']} "
            f"KS p={r['ks_p']:.2f}",
            file=file,
        )
    return rows


# --------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand's options to ``parser``."""
    p = parser
    p.add_argument(
        "--study",
        choices=["p0", "robustness"],
        default=None,
        help="run a predefined study: the p0 sweep at 64 and 256 cells with the p0* estimate, "
        "or the robustness of c (kappa, p0, A0 spread, generation method, passive T1s)",
    )
    p.add_argument("--full", action="store_true", help="the issue-size p0 study (all edges)")
    p.add_argument(
        "--only",
        default=None,
        help="with --study: run only these of its sweeps (comma-separated names)",
    )
    p.add_argument(
        "--param",
        action="append",
        metavar="NAME=VALUES",
        help="swept parameter, e.g. p0=3.60:3.90:0.02,3.79 (repeatable: a grid)",
    )
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="fixed model parameter")
    p.add_argument("--cells", type=int, default=64, help="cells per tissue (default 64)")
    p.add_argument("--seeds", type=int, default=20, help="tissues per point (default 20)")
    p.add_argument("--method", default="rsa", help="rsa (default), poisson or honeycomb")
    p.add_argument(
        "--edges-per-tissue", type=int, default=None, help="edges per tissue (default all)"
    )
    p.add_argument("--setting", action="append", metavar="NAME=VALUE", help="survey setting")
    p.add_argument("--store", default="sweep.sqlite", help="SQLite store (default sweep.sqlite)")
    p.add_argument("-j", "--jobs", type=int, default=None, help="local processes")
    p.add_argument("--executor", default=None, help="processes, serial, dask or tcp://host:port")
    p.add_argument("--chunk-size", type=int, default=8)
    p.add_argument("--no-compute", action="store_true", help="only summarise the store")
    p.add_argument("--n-boot", type=int, default=500, help="bootstrap replicates (default 500)")
    p.add_argument("--json", default=None, help="write the point summaries to this JSON file")
    p.add_argument("-q", "--quiet", action="store_true")
    return p


def _kv(items: Sequence[str] | None) -> dict[str, list]:
    out: dict[str, list] = {}
    for it in items or []:
        k, eq, v = it.partition("=")
        if not eq:
            raise SystemExit(f"expected NAME=VALUE, got {it!r}")
        out[k.strip()] = parse_values(v)
    return out


def select_sweeps(study: Mapping[str, Sweep], only: str | None) -> dict[str, Sweep]:
    """The sweeps of a study named in ``only`` (comma-separated; ``None``: all of them).

    Raises
    ------
    ValueError
        For a name the study does not have (the known names are listed).
    """
    if not only:
        return dict(study)
    names = [n.strip() for n in only.split(",") if n.strip()]
    unknown = [n for n in names if n not in study]
    if unknown or not names:
        raise ValueError(
            f"--only {only!r}: the study has no sweep {', '.join(unknown) or '(none given)'}; "
            f"its sweeps are {', '.join(study)}"
        )
    return {k: v for k, v in study.items() if k in names}


def run_from_args(args: argparse.Namespace) -> int:
    """Run the sweep (or study) described by :func:`add_arguments` options; the exit code."""
    executor = args.executor if args.executor is not None else args.jobs
    kw = dict(
        executor=executor,
        chunk_size=args.chunk_size,
        progress=not args.quiet,
        compute=not args.no_compute,
    )
    try:
        if args.study == "p0":
            study = p0_study(
                full=args.full,
                **(
                    {}
                    if args.edges_per_tissue is None
                    else {"edges_per_tissue": args.edges_per_tissue}
                ),
            )
            study = select_sweeps(study, args.only)
            done = {k: s.run(args.store, **kw) for k, s in study.items()}
            results = list(done.values())
            _print_p0_report(done, args.n_boot)
        elif args.study == "robustness":
            results = []
            study = robustness_study(
                **(
                    {}
                    if args.edges_per_tissue is None
                    else {"edges_per_tissue": args.edges_per_tissue}
                )
            )
            study = select_sweeps(study, args.only)
            for name, s in study.items():
                r = s.run(args.store, **kw)
                results.append(r)
                _print_tail_report(name, r, args.n_boot)
        else:
            axes = _kv(args.param)
            if not axes:
                raise SystemExit("give --param NAME=VALUES or --study (see --help)")
            params = {k: v[0] for k, v in _kv(args.set).items()}
            settings = {k: v[0] for k, v in _kv(args.setting).items()}
            s = Sweep(
                axes,
                n_cells=args.cells,
                seeds=args.seeds,
                method=args.method,
                params=params,
                settings=settings or None,
                edges_per_tissue=args.edges_per_tissue,
            )
            results = [s.run(args.store, **kw)]
            print(s.describe())
            print(results[0].text())
            if "p0" in axes and len(axes) == 1 and len(axes["p0"]) >= 4:
                try:
                    for e in estimate_p0_star(results[0], n_boot=args.n_boot).values():
                        if e is not None:
                            print(e)
                except ValueError as exc:
                    print(f"no p0* estimate: {exc}")
    except KeyboardInterrupt:
        print(
            "interrupted: finished rows are stored; run the same command to resume", file=sys.stderr
        )
        return 130
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(
                [json.loads(json.dumps(r.records(), default=_jsonable)) for r in results],
                fh,
                indent=1,
            )
    return 0


def _jsonable(v):
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m intercalate.sweep ...``: run a sweep or a study; returns the exit code."""
    parser = argparse.ArgumentParser(
        prog="intercalate sweep",
        description="Parameter sweeps of T1 barriers (resumable: re-run the same command).",
    )
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

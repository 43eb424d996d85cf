"""The barrier task of every survey, and what it needs beyond the tissue.

:class:`SurveySettings`
    an accuracy plus what a barrier computation adds (passive T1s, their threshold, the
    iteration cap, whether rows keep the energy trace);
:func:`barrier_task`
    the survey task: one row per edge (``task_name`` ``"barrier/v3"``) of the spec's tissue
    relaxed by :func:`intercalate.recipe.relax`, each through ``settings.path(model)``.

Both are part of the recipe and importable from :mod:`intercalate.recipe` too (the survey
names the task ``"intercalate.recipe:barrier_task"``).

>>> from intercalate.recipe import TissueSpec
>>> row = next(barrier_task(TissueSpec(16, seed=2), [0], SurveySettings()))
>>> row["status"], row["barrier"] > 0
('ok', True)
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any

import numpy as np

from .energy import VertexModel
from .keys import canonical_json, plain, stable_key
from .presets import PRESETS, Accuracy, resolve_accuracy
from .recipe import ACCURACY_KEYS, TissueSpec, model_for, relax, with_accuracy_options
from .tissue import Tissue
from .topology import TopologyError
from .transition import T1Path

__all__ = [
    "SurveySettings",
    "barrier_row",
    "barrier_task",
    "local_barrier_row",
    "local_summary",
    "check_spec",
    "enumerate_edges",
    "failed_row",
]


# ------------------------------------------------------------------------------------------
# settings of a barrier computation
# ------------------------------------------------------------------------------------------

_OWN_SETTINGS = ("passive_t1", "threshold", "max_iterations", "trace", "extra", "local_rtol")


@dataclass(frozen=True, init=False, eq=False)
class SurveySettings:
    """What a barrier computation needs beyond the tissue: an accuracy and the path's options.

    Every field goes into :attr:`key`, so rows computed with other settings are never taken
    for these.

    Parameters
    ----------
    accuracy : Accuracy, preset name, mapping or None
        K, tolerance, minimiser and path options (``None``: the default preset).
    passive_t1 : bool
        Whether other edges that close along the path may reopen the other way.
    threshold : float
        Length below which another edge closes (the minimiser's ``merge_length``).
    max_iterations : int
        Iteration cap of one minimisation stretch.
    trace : bool
        Whether rows keep the path's signed lengths and energies.
    extra : dict
        Anything else a custom task reads (JSON-able; the barrier task reads nothing there).
    local_rtol : float, optional
        Compute each barrier on a local patch of the tissue, grown until its far-field error
        is within this relative tolerance (:func:`intercalate.patch.local_barrier`: the cost
        of a barrier no longer grows with the tissue); ``None`` (default): on the whole
        tissue. Rows say how (``local_*`` fields in ``extra``).
    **options
        Fields of the accuracy to change (``K``, ``tolerance``, ``method`` or ``minimizer``,
        ``warm_start``, ``path_ftol``, ``refine_saddle``, ``match_by_cells``).

    Raises
    ------
    ValueError
        For an unknown option (naming it and the nearest known one) or a bad value
        (``K = 2.5``).

    Examples
    --------
    >>> s = SurveySettings()
    >>> s.K, s.accuracy.name, s.accuracy.refine_saddle
    (10, 'default', 8)
    >>> SurveySettings(K=20).accuracy.name
    'default+custom'
    >>> SurveySettings(K=2.5)
    Traceback (most recent call last):
    ...
    ValueError: K must be a positive integer, got 2.5
    """

    accuracy: Accuracy
    passive_t1: bool
    threshold: float
    max_iterations: int
    trace: bool
    extra: dict
    local_rtol: float | None

    def __init__(
        self,
        accuracy: Accuracy | str | Mapping | None = None,
        *,
        passive_t1: bool = False,
        threshold: float = 1e-6,
        max_iterations: int = 20_000,
        trace: bool = True,
        extra: Mapping | None = None,
        local_rtol: float | None = None,
        **options: Any,
    ):
        for k in options:
            if k not in ACCURACY_KEYS and k != "minimizer":
                raise ValueError(_settings_message(k))
        acc = with_accuracy_options(resolve_accuracy(accuracy), options)
        mi = max_iterations
        if isinstance(mi, bool) or int(mi) != mi or mi < 1:
            raise ValueError(f"max_iterations must be a positive integer, got {mi!r}")
        if not (np.isfinite(float(threshold)) and float(threshold) > 0):
            raise ValueError(f"threshold must be a positive number, got {threshold!r}")
        if local_rtol is not None and not (
            not isinstance(local_rtol, bool) and 0 < float(local_rtol) < 1
        ):
            raise ValueError(f"local_rtol must be a number in (0, 1), got {local_rtol!r}")
        object.__setattr__(self, "accuracy", acc)
        object.__setattr__(self, "passive_t1", bool(passive_t1))
        object.__setattr__(self, "threshold", float(threshold))
        object.__setattr__(self, "max_iterations", int(mi))
        object.__setattr__(self, "trace", bool(trace))
        object.__setattr__(self, "extra", plain(dict(extra or {})))
        object.__setattr__(self, "local_rtol", None if local_rtol is None else float(local_rtol))
        canonical_json(self.to_dict())

    # the accuracy's numbers, for readers
    @property
    def K(self) -> int:
        """Path steps from ``L`` to 0 (the accuracy's)."""
        return self.accuracy.K

    @property
    def tolerance(self) -> float:
        """Force tolerance of the minimiser (the accuracy's)."""
        return self.accuracy.tolerance

    @property
    def minimizer(self) -> str:
        """The minimiser (the accuracy's ``method``)."""
        return self.accuracy.method

    def to_dict(self) -> dict:
        """Plain JSON-able data (the inverse of :meth:`from_dict`)."""
        return {
            "accuracy": self.accuracy.to_dict(),
            "passive_t1": self.passive_t1,
            "threshold": self.threshold,
            "max_iterations": self.max_iterations,
            "trace": self.trace,
            "extra": dict(self.extra),
            # only when set, so the keys of whole-tissue settings are those they always were
            **({} if self.local_rtol is None else {"local_rtol": self.local_rtol}),
        }

    @classmethod
    def from_dict(cls, d: Mapping | None) -> SurveySettings:
        """Settings from :meth:`to_dict` output or a flat mapping (``{"K": 20, ...}``).

        An ``accuracy`` may be a preset name or a table; the flat accuracy keys change it.

        Raises
        ------
        ValueError
            For an unknown key (naming it and the nearest known one).
        """
        d = dict(d or {})
        known = ("accuracy", *_OWN_SETTINGS, *ACCURACY_KEYS, "minimizer")
        for k in d:
            if k not in known:
                raise ValueError(_settings_message(k))
        acc = d.pop("accuracy", None)
        if isinstance(acc, Mapping) and "preset" not in acc:
            acc = _as_preset(acc)
        return cls(acc, **d)

    def path(self, model: VertexModel, **kwargs: Any) -> T1Path:
        """The :class:`~intercalate.transition.T1Path` of these settings for ``model``."""
        return T1Path.from_accuracy(
            model,
            self.accuracy,
            passive_t1=self.passive_t1,
            threshold=self.threshold,
            max_iterations=self.max_iterations,
            **kwargs,
        )

    @cached_property
    def key(self) -> str:
        """A stable hash of the settings' canonical JSON."""
        return stable_key({"settings": self.to_dict()})

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other):
        if not isinstance(other, SurveySettings):
            return NotImplemented
        return self.key == other.key

    def __repr__(self) -> str:
        a = self.accuracy
        return (
            f"SurveySettings(accuracy={a.name!r} K={a.K} tolerance={a.tolerance:g}, "
            f"passive_t1={self.passive_t1}, threshold={self.threshold:g}, "
            f"max_iterations={self.max_iterations}, trace={self.trace}, extra={self.extra}"
            + ("" if self.local_rtol is None else f", local_rtol={self.local_rtol:g}")
            + ")"
        )


def _settings_message(key: str) -> str:
    from .keys import unknown_key_message

    return unknown_key_message(
        key, ("accuracy", *_OWN_SETTINGS, *ACCURACY_KEYS, "minimizer"), "survey setting"
    )


def _as_preset(d: Mapping) -> Accuracy:
    """An accuracy table; the preset itself when it equals one (so its name survives)."""
    acc = resolve_accuracy(dict(d))
    for p in PRESETS.values():
        if p.to_dict() == acc.to_dict():
            return p
    return acc


# ------------------------------------------------------------------------------------------
# the barrier task
# ------------------------------------------------------------------------------------------


def failed_row(edge_id: int, reason: str, **fields: Any) -> dict:
    """A row for a transition that failed, with its reason (for task authors).

    Examples
    --------
    >>> failed_row(3, "refused")
    {'edge_id': 3, 'status': 'failed', 'reason': 'refused'}
    """
    return {"edge_id": int(edge_id), "status": "failed", "reason": str(reason), **fields}


_SUMMARY_FIELDS = (
    "E1", "E2", "S1", "S2", "Z_E1", "Z_E2", "Z_S1", "Z_S2", "Q_S", "L", "barrier", "U_A",
    "U_C", "converged", "iterations", "protocol_barrier", "protocol_length", "c_stable",
    "flagged", "floppy", "n_collapsed", "passive_t1", "evaluations",
)  # fmt: skip


def barrier_row(tissue: Tissue, path: T1Path, e: int, trace: bool = True) -> dict:
    """One survey row for edge ``e`` (a failed row with the reason if the T1 is refused).

    Parameters
    ----------
    tissue : Tissue
        The relaxed tissue.
    path : T1Path
    e : int
        Edge id.
    trace : bool
        Keep the signed lengths and energies along the path.

    Returns
    -------
    dict
    """
    try:
        r = path.run(tissue, e)
    except TopologyError as exc:
        return failed_row(e, f"refused: {exc}", L=float(tissue.edge_lengths()[e]))
    row = _path_row(e, r)
    if trace:
        _add_trace(row, r)
    return row


def _path_row(e: int, r, cell=int) -> dict:
    """The row fields of a path's result ``r``; ``cell`` maps its cell ids to the tissue's."""
    s = r.summary()
    row = {
        "edge_id": int(e),
        **{k: s[k] for k in _SUMMARY_FIELDS},
        "L_peak": s["barrier_length"],
        "status": "ok" if r.converged else "failed",
        "reason": "" if r.converged else r.reason,
        "saddle_step": -1 if r.saddle_step is None else int(r.saddle_step),
        "flip_index": int(r.flip_index),
        "collapsed": [[cell(c[0]), cell(c[1]), float(length)] for c, length in r.collapsed],
    }
    for k in ("E1", "E2", "S1", "S2"):
        row[k] = cell(row[k])
    return row


def _add_trace(row: dict, r, shift: float = 0.0) -> None:
    """The path's signed lengths and energies (shifted by ``shift``) into ``row``."""
    row["signed_length"] = [float(v) for v in r.lengths]
    row["energy"] = [float(v) + shift for v in r.energies]


def barrier_task(
    spec: TissueSpec, edge_ids: Iterable[int] | None, settings: SurveySettings
) -> Iterator[dict]:
    """The survey task: one row per requested edge of the spec's relaxed tissue.

    The tissue is :func:`intercalate.recipe.relax` of the spec at the settings' accuracy;
    every edge runs through
    ``settings.path(model_for(spec))``.

    Parameters
    ----------
    spec : TissueSpec
    edge_ids : iterable of int or None
        ``None``: every edge.
    settings : SurveySettings

    Yields
    ------
    dict
        One row per edge (see :func:`barrier_row`).
    """
    tissue = relax(spec, settings.accuracy).tissue
    path = settings.path(model_for(spec))
    ids = range(tissue.n_edges) if edge_ids is None else edge_ids
    tables = None
    for e in ids:
        e = int(e)
        if not 0 <= e < tissue.n_edges:
            yield failed_row(e, f"edge {e} is not in the tissue (0..{tissue.n_edges - 1})")
            continue
        if settings.local_rtol is None:
            yield barrier_row(tissue, path, e, settings.trace)
            continue
        if tables is None:  # once per tissue and process: its cell graph and far field
            tables = _patch_tables(spec, settings.accuracy)
        yield local_barrier_row(tissue, path, e, settings.local_rtol, tables, settings.trace)


@lru_cache(maxsize=4)
def _patch_tables(spec: TissueSpec, accuracy: Accuracy):
    """The :class:`~intercalate.patch.TissueTables` of a spec's relaxed tissue, per process
    (like the relaxation itself, :func:`~intercalate.recipe.relax`): a survey's chunks of one
    tissue share its far-field factorisation (1 s at 4096 cells)."""
    from .patch import TissueTables

    return TissueTables(relax(spec, accuracy).tissue, model_for(spec))


def local_barrier_row(
    tissue: Tissue,
    path: T1Path,
    e: int,
    rtol: float,
    tables: Any = None,
    trace: bool = True,
) -> dict:
    """One survey row for edge ``e``, its barrier from local patches
    (:func:`intercalate.patch.local_barrier`).

    The row has the fields of :func:`barrier_row`, in the tissue's cell ids and energies
    (``U_A`` the tissue's, ``U_C`` that plus the patch's ``U_C - U_A``), with ``barrier`` the
    local barrier, and in ``extra``: ``local_error`` (its estimated error), ``local_raw``
    (the patch barrier, the rim held at A), ``local_rings``, ``local_cells``, ``local_whole``
    (the whole tissue was used), ``local_attempts`` and ``local_reason``. A barrier that is
    not trusted (not converged) is a failed row.

    Parameters
    ----------
    tissue : Tissue
        The relaxed tissue.
    path : T1Path
    e : int
        Edge id.
    rtol : float
        Relative tolerance of the far-field error.
    tables : intercalate.patch.TissueTables, optional
        Built once per tissue, of this tissue and ``path``'s model (their far field and
        energy are used).
    trace : bool
        Keep the signed lengths and energies of the path that gave the barrier.

    Returns
    -------
    dict
    """
    from .patch import local_barrier

    try:
        lb = local_barrier(tissue, path.model, e, rtol=rtol, tables=tables, path=path)
    except TopologyError as exc:
        return failed_row(e, f"refused: {exc}", L=float(tissue.edge_lengths()[e]))
    r = lb.result
    cmap = lb.cell_map

    def cell(c):
        return int(c) if cmap is None or c is None or c < 0 else int(cmap[int(c)])

    row = _path_row(e, r, cell)
    if cmap is None:
        u_a = row["U_A"]
    elif tables is not None and tables.model is not None:
        u_a = tables.energy()  # once per tissue (the tables are of this tissue and model)
    else:
        u_a = float(path.model.energy(tissue))
    shift = u_a - row["U_A"]  # patch energies are the tissue's less a constant
    row.update(
        barrier=float(lb.barrier),
        U_A=u_a,
        U_C=u_a + (row["U_C"] - row["U_A"]),
        converged=bool(lb.converged),
        evaluations=int(lb.evaluations),
        status="ok" if lb.trusted else "failed",
        reason="" if lb.trusted else lb.reason,
        local_error=float(lb.error),
        local_raw=float(lb.raw),
        local_rings=int(lb.rings),
        local_cells=int(lb.n_cells),
        local_whole=bool(lb.whole),
        local_attempts=int(lb.attempts),
        local_reason=lb.reason,
    )
    if trace:
        _add_trace(row, r, shift)
    return row


def local_summary(extras: Iterable[Any], rtol: float) -> str:
    """How a survey's barriers were computed, when it asked for local patches (one line).

    The survey summary (:class:`intercalate.survey.SurveySummary`), a scene's survey stages
    and its report all state it in these words: the ``rtol``, how many barriers came from
    patches (at once, or after fragile patch paths grew the patch), how many went to the
    whole tissue, and the largest estimated error of a patch barrier in units of ``rtol``.

    Parameters
    ----------
    extras : iterable of dict or str
        The rows' ``extra`` fields (dicts, or their JSON text as a survey table holds them);
        rows without ``local_*`` fields (a refused flip, a row of another task) are not
        counted.
    rtol : float
        The ``local_rtol`` of the survey.

    Returns
    -------
    str

    Examples
    --------
    >>> line = local_summary(
    ...     [{"local_whole": False, "local_reason": "ok", "local_error": 0.002},
    ...      {"local_whole": True, "local_reason": "a rim event (4 rings): whole tissue"}],
    ...     0.01,
    ... )
    >>> print(*line.split("; "), sep=";\\n")
    barriers from local patches at rtol 0.01: 1 of 2 (1 at once, 0 after fragile patch paths;
    largest estimated error 0.2 of rtol), 1 on the whole tissue
    """
    import json

    n = at_once = after = whole = 0
    worst = 0.0
    for x in extras:
        if isinstance(x, str):
            x = json.loads(x) if x else {}
        if not isinstance(x, Mapping) or "local_whole" not in x:
            continue
        n += 1
        if x["local_whole"]:
            whole += 1
            continue
        if str(x.get("local_reason", "")).startswith("ok after"):
            after += 1
        else:
            at_once += 1
        err = x.get("local_error")
        if err is not None and np.isfinite(err):
            worst = max(worst, abs(float(err)) / float(rtol))
    patches = at_once + after
    err_text = f"; largest estimated error {worst:.2g} of rtol" if patches else ""
    return (
        f"barriers from local patches at rtol {float(rtol):g}: {patches} of {n} "
        f"({at_once} at once, {after} after fragile patch paths{err_text}), "
        f"{whole} on the whole tissue"
    )


def check_spec(spec: TissueSpec, settings: SurveySettings | None = None) -> None:
    """Refuse a spec the barrier task cannot build, cheaply (nothing is generated).

    Raises
    ------
    ValueError
        Invalid model parameters, a cell count out of range, a honeycomb that does not
        exist, or an RSA packing fraction at or above jamming.
    """
    from .generate import RSA_JAMMING, check_cell_count, honeycomb_shape

    model = spec.model_spec.model(spec.n_cells, spec.seed)  # the terms check their values
    if settings is not None:
        try:
            settings.path(model)  # the minimiser checks its method and tolerances
        except ValueError as exc:
            raise ValueError(f"survey settings: {exc}") from None
    if spec.mesh is not None:
        return
    if spec.method == "honeycomb":
        honeycomb_shape(spec.n_cells)
        return
    check_cell_count(spec.n_cells, minimum=2)
    pf = spec.packing_fraction
    if spec.method == "rsa" and pf is not None and not 0 <= pf < RSA_JAMMING:
        raise ValueError(
            f"packing fraction {pf} is out of range: random sequential addition jams at "
            f"{RSA_JAMMING}"
        )


def enumerate_edges(spec: TissueSpec, settings: SurveySettings) -> range:
    """The edge ids of the spec's relaxed tissue (the survey splits them into chunks)."""
    return range(relax(spec, settings.accuracy).tissue.n_edges)


barrier_task.enumerate_edges = enumerate_edges
barrier_task.check_spec = check_spec  # the survey refuses a bad spec before storing anything
# The one versioned name of the barrier task, in stores and (through the stage keys) caches.
# v3: one recipe for surveys and scenes (the default preset; relaxation at the accuracy's
# tolerance; every path option reaches the path). v2: the saddle test recognises C when
# merges renumbered its vertices; v1 rows overestimated some barriers.
barrier_task.task_name = "barrier/v3"

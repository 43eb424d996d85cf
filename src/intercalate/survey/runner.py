"""The resumable survey runner: plan what is missing, run it on an executor, store each chunk.

The task protocol
-----------------
A task function computes the transitions of some edges of one tissue::

    def task_fn(spec: TissueSpec, edge_ids: list[int] | None, settings: SurveySettings):
        ...build and relax the tissue of ``spec`` (or fetch it from a per-process cache)...
        for e in edge_ids:
            yield {"edge_id": e, "E1": ..., "barrier": ..., "converged": True, ...}

It returns (or yields) one dict per edge, keyed by the names of
:data:`~intercalate.survey.store.RESULT_FIELDS`, plus optionally ``status`` (``"ok"`` or
``"failed"``), ``reason``, ``seconds``, ``cpu_seconds``, and anything else (kept in the row's
JSON ``extra``).
A result that is usable but suspect sets ``flagged=True`` (the barrier task flags a path on
which another edge closed); the survey summary counts those rows as ``flagged``, whatever
their status. (A legacy ``status="flagged"`` is stored as ``"ok"`` with ``flagged=True``.)
A transition that does not converge or whose flip is refused is a row with ``status="failed"``
and its ``reason`` (see :func:`failed_row`), not an exception. An exception anyway becomes a
failed row with reason ``"ExcType: message"``: when a chunk raises, its edges that have no row
yet are retried one by one, so that only the edge that raises fails.

It may have an attribute ``enumerate_edges(spec, settings) -> list[int]`` listing the edge
ids of the relaxed tissue; with it, a survey of all edges is split into chunks of
``chunk_size`` edges from the start. Without it, "all edges" runs as one task per tissue
(``edge_ids=None``, the task picks the edges), resumable per tissue only. An attribute
``task_name`` (a string) names the task in the store instead of ``module:qualname``; bump it
(``"barrier/v2"``) when the task's results change meaning.

The task must be deterministic given ``(spec, edge_ids, settings)`` (seed any randomness from
``spec.seed`` and the edge id), and its rows must not depend on which other edges share its
chunk. It runs in worker processes, so it must be a module-level function importable by name.

Each task builds (generates + relaxes) its tissue once; a task with ``k`` chunks builds it
``k`` times unless the task caches it per process (``functools.lru_cache`` on a function of the
spec works: specs are hashable). Chunks of one tissue are queued one after another, so a worker
mostly finds its tissue in such a cache.

Persistence
-----------
Only this (parent) process writes the store, one transaction per finished chunk, so rows reach
disk as chunks finish wherever the workers run (no shared filesystem needed on Dask). A kill
loses only the chunks in flight (at most ``n_workers + 2`` chunks of ``chunk_size`` edges);
re-running the same survey computes only the rows that are missing.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import os
import signal
import socket
import sqlite3
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

from ..recipe import TissueSpec
from ..task import SurveySettings, failed_row, local_summary
from .executors import Executor, WorkerCrashed, make_executor, raise_if_interrupted
from .progress import Progress, format_duration
from .store import STATUSES, StoreError, SurveyStore, Table

__all__ = [
    "DEFAULT_TASK",
    "SurveySummary",
    "check_inputs",
    "count_flagged",
    "failed_row",
    "resolve_task",
    "survey",
]

#: The task a survey runs unless told otherwise (imported by name when first needed).
DEFAULT_TASK = "intercalate.recipe:barrier_task"


def resolve_task(task_fn: Callable | str | None = None) -> tuple[Callable, str]:
    """The task callable and its name in the store, from a callable or ``"module:attr"``."""
    if task_fn is None:
        task_fn = DEFAULT_TASK
    if isinstance(task_fn, str):
        module, _, attr = task_fn.partition(":")
        if not attr:
            module, _, attr = task_fn.rpartition(".")
        try:
            fn = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            if task_fn == DEFAULT_TASK:
                raise RuntimeError(
                    f"the default survey task {DEFAULT_TASK} cannot be imported ({exc}); "
                    "the barrier engine may not be installed yet: pass task_fn= a function "
                    "(spec, edge_ids, settings) -> rows"
                ) from exc
            raise RuntimeError(f"cannot import the survey task {task_fn!r}: {exc}") from exc
        task_fn = fn
    if not callable(task_fn):
        raise TypeError(f"task_fn must be callable, got {task_fn!r}")
    name = getattr(task_fn, "task_name", None)
    if not isinstance(name, str) or not name:
        name = f"{task_fn.__module__}:{getattr(task_fn, '__qualname__', repr(task_fn))}"
    return task_fn, name


def _default_task() -> Callable:
    from ..task import barrier_task

    return barrier_task


def check_inputs(task_fn: Callable, specs: Sequence[TissueSpec], settings: SurveySettings) -> None:
    """Refuse specs and settings the task cannot use, before anything is stored.

    A task may have ``task_fn.check_settings(settings)`` and
    ``task_fn.check_spec(spec, settings)``, each raising a ValueError naming what is wrong
    (a tissue that cannot be generated, say). Unknown settings are refused by
    :class:`~intercalate.task.SurveySettings` itself.

    Raises
    ------
    ValueError
        Naming the first problem.
    """
    check_settings = getattr(task_fn, "check_settings", None)
    if check_settings is not None:
        check_settings(settings)
    check_spec = getattr(task_fn, "check_spec", None)
    if check_spec is not None:
        for spec in specs:
            try:
                check_spec(spec, settings)
            except ValueError as exc:
                raise ValueError(f"tissue {spec.label}: {exc}") from exc


# --------------------------------------------------------------------------------------------
# worker side
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class WorkItem:
    """One unit of work: list a tissue's edges (``kind="list"``) or compute some of them."""

    kind: str  # "list" | "edges"
    task_fn: Callable
    spec: TissueSpec
    settings: SurveySettings
    edge_ids: tuple[int, ...] | None = None


_HOST = socket.gethostname()


def _reason(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {msg[0] if msg else ''}".rstrip(": ")


def _call(task_fn, spec, edge_ids, settings) -> tuple[dict[int, dict], BaseException | None]:
    """Run the task, collecting rows as they come; returns (rows by edge id, exception)."""
    rows: dict[int, dict] = {}
    t0 = t = time.perf_counter()
    c0 = c = time.process_time()
    try:
        result = task_fn(spec, None if edge_ids is None else list(edge_ids), settings)
        if result is None:
            raise TypeError("the task returned None instead of rows")
        if isinstance(result, Mapping):
            result = [result]
        eager = isinstance(result, (list, tuple))
        for row in result:
            now, cpu = time.perf_counter(), time.process_time()
            row = dict(row)
            if "edge_id" not in row:
                if edge_ids is not None and len(edge_ids) == 1:
                    row["edge_id"] = edge_ids[0]
                else:
                    raise ValueError(f"the task returned a row without edge_id: {row!r}")
            if not eager:
                row.setdefault("seconds", now - t)
                row.setdefault("cpu_seconds", cpu - c)
            row.setdefault("host", _HOST)
            t, c = now, cpu
            row["edge_id"] = int(row["edge_id"])
            status = row.get("status", "ok")
            if status == "flagged":  # one meaning of flagged: the row's flag, not a status
                row["status"], row["flagged"] = "ok", True
            elif status not in STATUSES:
                row = failed_row(row["edge_id"], f"the task returned status {status!r}")
            rows[row["edge_id"]] = row
        if eager and rows:
            share = (time.perf_counter() - t0) / len(rows)
            cpu_share = (time.process_time() - c0) / len(rows)
            for row in rows.values():
                row.setdefault("seconds", share)
                row.setdefault("cpu_seconds", cpu_share)
    except Exception as exc:
        # a SIGTERM or Ctrl-C inside compiled code arrives as a SystemError: an interruption,
        # not a failure of this edge (in a serial survey nothing else would stop the run)
        raise_if_interrupted(exc)
        return rows, exc
    return rows, None


def run_chunk(
    task_fn: Callable,
    spec: TissueSpec,
    edge_ids: Sequence[int] | None,
    settings: SurveySettings,
) -> list[dict]:
    """The rows of one chunk, never raising for a failure of the task."""
    rows, exc = _call(task_fn, spec, edge_ids, settings)
    if edge_ids is None:  # whole tissue: the task chose the edges
        if exc is not None:
            rows[-1] = failed_row(-1, f"tissue failed: {_reason(exc)}")
        return [rows[e] for e in sorted(rows)]
    wanted = list(edge_ids)
    if exc is not None:
        remaining = [e for e in wanted if e not in rows]
        if len(remaining) == 1:
            rows[remaining[0]] = failed_row(remaining[0], _reason(exc))
        else:
            for e in remaining:  # isolate the edge(s) that raise
                one, exc1 = _call(task_fn, spec, [e], settings)
                if e in one:
                    rows[e] = one[e]
                else:
                    rows[e] = failed_row(e, _reason(exc1 or exc))
    out = []
    for e in wanted:
        out.append(rows.get(e) or failed_row(e, "the task returned no row for this edge"))
    return out


def execute(item: WorkItem) -> dict:
    """What a worker runs for one :class:`WorkItem` (module-level, so it pickles by name)."""
    if item.kind == "list":
        try:
            ids = item.task_fn.enumerate_edges(item.spec, item.settings)
            return {"edges": sorted({int(e) for e in ids})}
        except Exception as exc:
            raise_if_interrupted(exc)
            return {"error": f"tissue failed: {_reason(exc)}"}
    return {"rows": run_chunk(item.task_fn, item.spec, item.edge_ids, item.settings)}


# --------------------------------------------------------------------------------------------
# parent side
# --------------------------------------------------------------------------------------------


def count_flagged(table: Mapping) -> int:
    """Rows whose ``flagged`` column is set (another edge closed on the path), any status."""
    col = table.get("flagged") if isinstance(table, Mapping) else None
    if col is None or len(col) == 0:
        return 0
    import numpy as np

    vals = np.asarray(col, dtype=object)
    return int(sum(bool(v) and v == v for v in vals))  # None and NaN are not set


@dataclass
class SurveySummary:
    """What a survey did."""

    rows: int = 0  #: rows in the returned table
    computed: int = 0  #: rows computed by this run
    reused: int = 0  #: rows found in the store
    ok: int = 0  #: status counts of the returned table
    failed: int = 0
    #: rows with the ``flagged`` column set (another edge closed on the path), of any status
    flagged: int = 0
    tissues: int = 0
    seconds: float = 0.0
    #: CPU time of the computed rows in their workers (the sum of their ``cpu_seconds``)
    cpu_seconds: float = 0.0
    executor: str = ""
    store: str = ""
    interrupted: bool = False
    #: how the barriers were computed when the settings ask for local patches
    #: (:func:`intercalate.task.local_summary`); "" on the whole tissue
    local: str = ""

    def __str__(self) -> str:
        head = "survey interrupted" if self.interrupted else "survey done"
        rate = f", {self.computed / self.seconds:.2f}/s" if self.computed and self.seconds else ""
        return (
            f"{head}: {self.rows} transitions of {self.tissues} tissues "
            f"(ok {self.ok}, failed {self.failed}, flagged {self.flagged}); "
            f"computed {self.computed}, reused {self.reused} from the store; "
            f"{format_duration(self.seconds)}{rate} on {self.executor}"
            + (f" ({format_duration(self.cpu_seconds)} CPU)" if self.computed else "")
            + f"; store {self.store}"
            + (f"\n{self.local}" if self.local else "")
        )


def _as_spec(s) -> TissueSpec:
    if isinstance(s, TissueSpec):
        return s
    if isinstance(s, Mapping):
        return TissueSpec.from_dict(s)
    raise TypeError(f"a tissue spec must be a TissueSpec or a dict, got {s!r}")


def _as_settings(s) -> SurveySettings:
    if s is None:
        return SurveySettings()
    if isinstance(s, SurveySettings):
        return s
    if isinstance(s, Mapping):
        return SurveySettings.from_dict(s)
    raise TypeError(f"settings must be SurveySettings or a dict, got {s!r}")


def _edge_list(ids) -> list[int] | None:
    if ids is None:
        return None
    out = sorted({int(e) for e in ids})
    if any(e < 0 for e in out):
        raise ValueError(f"edge ids must be non-negative, got {out}")
    return out


def _requested(edges, spec: TissueSpec) -> list[int] | None:
    if edges is None:
        return None
    if callable(edges):
        return _edge_list(edges(spec))
    if isinstance(edges, Mapping):
        for k in (spec, spec.key):
            if k in edges:
                return _edge_list(edges[k])
        return None
    return _edge_list(edges)


@contextlib.contextmanager
def _terminate_as_interrupt():
    """Inside, SIGTERM raises KeyboardInterrupt (where the handler is still the default)."""
    installed = False
    if threading.current_thread() is threading.main_thread():
        try:
            if signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:

                def handler(signum, frame):
                    raise KeyboardInterrupt(f"signal {signum}")

                signal.signal(signal.SIGTERM, handler)
                installed = True
        except (ValueError, OSError):
            pass
    try:
        yield
    finally:
        if installed:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


def survey(
    specs: Iterable[TissueSpec | Mapping],
    edges: Sequence[int] | Mapping | Callable | None = None,
    settings: SurveySettings | Mapping | None = None,
    *,
    store: SurveyStore | str | os.PathLike | None = None,
    executor: Executor | str | int | None = None,
    n_jobs: int | None = None,
    task_fn: Callable | str | None = None,
    chunk_size: int = 8,
    retry_failed: bool = False,
    progress: bool | Progress = True,
) -> Table:
    """Compute every T1 barrier of some tissues; resumable, parallel, one row per transition.

    Parameters
    ----------
    specs : iterable of TissueSpec (or dicts of its fields)
        The tissues; duplicates are dropped.
    edges : None, list of int, mapping or callable
        ``None`` for all edges of every tissue; a list for the same edge ids in every tissue;
        a mapping from spec (or its key) to a list (or ``None`` for all); or a function of the
        spec returning either.
    settings : SurveySettings or dict
        Settings of the barrier computation (default: the default accuracy preset); a dict
        as :meth:`intercalate.task.SurveySettings.from_dict` (an unknown key is an error
        naming it).
    store : SurveyStore, path or None
        Where rows go as they finish; a path opens (or creates) that SQLite file, ``None`` an
        in-memory store (nothing survives the process). Re-running with the same store
        computes only what it lacks.
    executor : Executor, str, int or None
        ``None``: local processes on all cores (or ``n_jobs``); ``"serial"``; ``"dask"``
        (a LocalCluster); a scheduler address ``"tcp://host:8786"``; an int number of
        processes; or any :class:`~intercalate.survey.executors.Executor`, Dask ``Client``
        or cluster. One the survey makes is closed at the end; one passed in is not.
    n_jobs : int, optional
        Number of local processes (``executor=None`` only).
    task_fn : callable or "module:function"
        The task (see the module docstring); default :data:`DEFAULT_TASK`.
    chunk_size : int
        Edges per task: smaller loses less to a kill and balances better, larger builds each
        tissue fewer times.
    retry_failed : bool
        Compute failed rows again (e.g. after a fix, or after a worker ran out of memory).
    progress : bool or Progress
        Show a progress bar and a summary on stderr.

    Returns
    -------
    Table
        All requested rows (reused and new), ordered as the specs, then by edge id; its
        ``summary`` attribute is a :class:`SurveySummary`.

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C or SIGTERM, after pending work is cancelled; what was stored stays.
    """
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be at least 1, got {chunk_size}")
    t_start = time.monotonic()
    task_fn, task = resolve_task(task_fn)
    specs = list(dict.fromkeys(_as_spec(s) for s in specs))
    settings = _as_settings(settings)
    if task_fn is _default_task():
        for s in specs:  # the model's parameters fail here, not in every worker
            s.model_spec  # noqa: B018
    check_inputs(task_fn, specs, settings)  # bad input fails here, before the store
    if isinstance(store, SurveyStore):
        st, own_store = store, False
    else:
        st, own_store = SurveyStore(":memory:" if store is None else store), True
    ex = None
    own_ex = False
    bar: Progress | None = progress if isinstance(progress, Progress) else None
    summary = SurveySummary(tissues=len(specs), store=st.path)
    interrupted = False
    try:
        ex, own_ex = make_executor(executor, n_jobs=n_jobs)
        ex.check(task_fn)
        summary.executor = ex.describe()
        st.register(specs, settings)

        queue: deque = deque()
        n_open = 0
        total = 0

        def queue_edges(spec: TissueSpec, todo: list[int]) -> None:
            for i in range(0, len(todo), chunk_size):
                chunk = tuple(todo[i : i + chunk_size])
                queue.append(WorkItem("edges", task_fn, spec, settings, chunk))

        def todo_of(spec: TissueSpec, wanted: list[int]) -> list[int]:
            done = st.done_edges(task, spec, settings, include_failed=not retry_failed)
            todo = [e for e in wanted if e not in done]
            summary.reused += len(wanted) - len(todo)
            return todo

        for spec in specs:
            wanted = _requested(edges, spec)
            if wanted is None:
                wanted = st.edge_set(task, spec, settings)
            if wanted is None:
                if -1 in st.done_edges(task, spec, settings, include_failed=not retry_failed):
                    summary.reused += 1  # the tissue failed before; its failure row stands
                    continue
                n_open += 1
                if hasattr(task_fn, "enumerate_edges"):
                    queue.append(WorkItem("list", task_fn, spec, settings))
                else:
                    queue.append(WorkItem("edges", task_fn, spec, settings, None))
                continue
            todo = todo_of(spec, wanted)
            total += len(todo)
            queue_edges(spec, todo)

        if bar is None:
            bar = Progress(total, enabled=bool(progress))
        else:
            bar.add_total(total)
        bar.open_total = n_open > 0
        if summary.reused and bar.enabled:
            bar.message(
                f"resuming from {st.path}: {summary.reused} of the requested rows are stored"
            )

        def store_rows(spec: TissueSpec, rows: list[dict]) -> None:
            try:
                st.put_rows(task, spec, settings, rows)
            except (ValueError, TypeError, OverflowError):
                fixed = []
                for r in rows:  # find the row(s) the store refuses; keep the others
                    try:
                        st.put_rows(task, spec, settings, [r])
                    except (ValueError, TypeError, OverflowError) as exc:
                        fixed.append(failed_row(r["edge_id"], f"unstorable row: {_reason(exc)}"))
                st.put_rows(task, spec, settings, fixed)
                rows = [r for r in rows if r["edge_id"] not in {f["edge_id"] for f in fixed}]
                rows += fixed
            summary.computed += len(rows)
            summary.cpu_seconds += sum(float(r.get("cpu_seconds") or 0.0) for r in rows)
            bar.update(
                len(rows),
                failed=sum(r.get("status") == "failed" for r in rows),
                flagged=sum(bool(r.get("flagged")) for r in rows),
            )

        outcomes = ex.run(execute, queue)
        with _terminate_as_interrupt():
            try:
                for out in outcomes:
                    item: WorkItem = out.item
                    spec = item.spec
                    if out.error is not None:
                        # infrastructure, not the task: a worker died or a result was lost
                        if item.edge_ids is not None and len(item.edge_ids) > 1:
                            bar.message(
                                f"{spec.label}: lost a chunk ({_reason(out.error)}); "
                                "retrying its edges one by one"
                            )
                            for e in item.edge_ids:
                                queue.append(dataclasses.replace(item, edge_ids=(e,)))
                            continue
                        what = "worker died" if isinstance(out.error, WorkerCrashed) else "lost"
                        edge = -1 if item.edge_ids is None else item.edge_ids[0]
                        if edge == -1:
                            n_open -= 1
                            bar.add_total(1)
                        store_rows(spec, [failed_row(edge, f"{what}: {_reason(out.error)}")])
                    elif item.kind == "list":
                        n_open -= 1
                        if "error" in out.value:
                            bar.add_total(1)
                            store_rows(spec, [failed_row(-1, out.value["error"])])
                        else:
                            st.put_edge_set(task, spec, settings, out.value["edges"])
                            todo = todo_of(spec, out.value["edges"])
                            bar.add_total(len(todo))
                            queue_edges(spec, todo)
                    else:
                        rows = out.value["rows"]
                        if item.edge_ids is None:
                            n_open -= 1
                            bar.add_total(len(rows))
                            if all(r["edge_id"] >= 0 for r in rows):
                                st.put_edge_set(task, spec, settings, [r["edge_id"] for r in rows])
                        store_rows(spec, rows)
                    bar.open_total = n_open > 0
            except KeyboardInterrupt:
                interrupted = True
            finally:
                outcomes.close()  # cancels what is pending, stops the workers if unfinished
    except sqlite3.DatabaseError as exc:
        raise StoreError(f"{st.path}: the survey store is damaged or unreadable ({exc})") from exc
    finally:
        if bar is not None:
            bar.close()
        if own_ex and ex is not None:
            ex.close()

    try:
        table = _collect(st, task, specs, settings, edges)
    except sqlite3.DatabaseError as exc:
        raise StoreError(f"{st.path}: the survey store is damaged or unreadable ({exc})") from exc
    finally:
        if own_store:
            st.close()
    summary.rows = table.n_rows
    for s in STATUSES:
        setattr(summary, s, int((table["status"] == s).sum()) if table.n_rows else 0)
    summary.flagged = count_flagged(table)
    if settings.local_rtol is not None and table.n_rows and "extra" in table:
        summary.local = local_summary(table["extra"], settings.local_rtol)
    summary.seconds = time.monotonic() - t_start
    summary.interrupted = interrupted
    table.summary = summary
    if bar is not None and bar.enabled:
        bar.message(str(summary))
    if interrupted:
        raise KeyboardInterrupt(str(summary))
    return table


def _collect(st: SurveyStore, task, specs, settings, edges) -> Table:
    rows = st.rows(task=task, settings_key=settings, tissue_keys=[s.key for s in specs])
    by_tissue: dict[str, list[dict]] = {}
    for r in rows:
        by_tissue.setdefault(r["tissue_key"], []).append(r)
    out = []
    for spec in specs:
        mine = by_tissue.get(spec.key, [])
        wanted = _requested(edges, spec)
        if wanted is not None:
            w = set(wanted)
            mine = [r for r in mine if r["edge_id"] in w]
        out.extend(sorted(mine, key=lambda r: r["edge_id"]))
    return Table.from_rows(out)

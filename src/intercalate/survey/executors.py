"""Where survey tasks run: in this process, in local worker processes, or on a Dask cluster.

Every executor has one method that matters, :meth:`Executor.run`: it takes a function and a
:class:`collections.deque` of items, runs ``fn(item)`` for each, and yields an
:class:`Outcome` as each one finishes (in completion order, not submission order). The caller
may append items to the deque while iterating (the survey does, when a tissue's edges become
known); the run ends when the deque is empty and nothing is in flight. At most
``max_in_flight`` items are submitted ahead, so pending work stays small, memory stays
bounded and an interrupt cancels little.

``fn`` should catch its own exceptions (the survey's does, turning them into failed rows);
an :class:`Outcome` carries an ``error`` only for what went wrong around it: a worker process
that died, a Dask worker lost, a result that could not be sent back.

Closing the iterator early (``break``, an exception or Ctrl-C in the loop) cancels what is
pending and, for local processes, stops the workers at once; everything already yielded is
the caller's to keep.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

__all__ = [
    "DaskCancelNoise",
    "DaskExecutor",
    "Executor",
    "Outcome",
    "ProcessExecutor",
    "SerialExecutor",
    "WorkerCrashed",
    "available_cores",
    "make_executor",
    "raise_if_interrupted",
]


@dataclass
class Outcome:
    """What came back for one item: its ``value``, or the ``error`` that prevented one."""

    item: Any
    value: Any = None
    error: BaseException | None = None

    @property
    def ok(self) -> bool:
        """Whether the item ran (its ``value`` is what the function returned)."""
        return self.error is None


class WorkerCrashed(RuntimeError):
    """The worker process running an item died (segfault, out of memory, ``os._exit``)."""


def available_cores() -> int:
    """Cores this process may use (affinity-aware where the OS tells)."""
    if hasattr(os, "process_cpu_count"):  # Python 3.13
        n = os.process_cpu_count()
    elif hasattr(os, "sched_getaffinity"):
        n = len(os.sched_getaffinity(0))
    else:
        n = os.cpu_count()
    return max(1, n or 1)


class Executor:
    """Common interface of the executors (see the module docstring)."""

    #: Number of tasks that can run at once.
    n_workers: int = 1

    def run(self, fn: Callable[[Any], Any], queue: deque) -> Iterator[Outcome]:
        """Run ``fn`` on every item of ``queue`` (which may grow while it runs).

        Parameters
        ----------
        fn : callable
            A module-level function (it is pickled by name for the workers).
        queue : collections.deque
            Items; the caller may append more as outcomes arrive.

        Yields
        ------
        Outcome
            One per item, in completion order; closing the generator cancels what is left.
        """
        raise NotImplementedError

    def check(self, obj: Any) -> None:
        """Raise a clear error now if ``obj`` cannot be shipped to the workers."""

    def describe(self) -> str:
        """A short human-readable description (for the survey's summary)."""
        return f"{type(self).__name__}({self.n_workers} workers)"

    def close(self) -> None:
        """Release workers and connections (idempotent)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def raise_if_interrupted(exc: BaseException) -> None:
    """Re-raise the interruption behind an error, if there is one.

    A SIGTERM or Ctrl-C that arrives while compiled (numba) code runs surfaces as a
    ``SystemError`` ("returned a result with an exception set") whose context is the
    ``KeyboardInterrupt``: that item was interrupted, not failed, and must not be stored as
    a failure.

    Parameters
    ----------
    exc : BaseException
        The error caught.

    Raises
    ------
    KeyboardInterrupt or SystemExit
        The first one in ``exc``'s chain of causes and contexts.
    """
    seen = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, (KeyboardInterrupt, SystemExit)):
            raise e
        e = e.__cause__ or e.__context__


class SerialExecutor(Executor):
    """Runs every item in this process, one after the other (debugging, tiny surveys)."""

    n_workers = 1

    def run(self, fn: Callable[[Any], Any], queue: deque) -> Iterator[Outcome]:
        """See :meth:`Executor.run`."""
        while queue:
            item = queue.popleft()
            try:
                value = fn(item)
            except Exception as exc:
                raise_if_interrupted(exc)
                yield Outcome(item, error=exc)
            else:
                yield Outcome(item, value=value)

    def describe(self) -> str:
        """See :meth:`Executor.describe`."""
        return "serial"


# --------------------------------------------------------------------------------------------
# local processes
# --------------------------------------------------------------------------------------------

_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


def _watch_parent(pid: int, interval: float) -> None:
    while True:
        time.sleep(interval)
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            os._exit(1)  # the survey died (SIGKILL): nobody will read our results
        except OSError:
            pass


def _worker_init(threads: int | None, parent_pid: int | None = None) -> None:
    # Ctrl-C goes to the whole foreground process group: the parent handles it and stops
    # the workers; they must not die first with a traceback each.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A parent killed with SIGKILL cannot stop its workers, and they would wait forever for
    # more work (each holds both ends of the task queue's pipe): they watch it instead.
    if parent_pid is not None and os.name == "posix":
        threading.Thread(target=_watch_parent, args=(parent_pid, 0.5), daemon=True).start()
    if threads is not None:
        for var in _THREAD_VARS:
            os.environ.setdefault(var, str(threads))
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:
            pass
        else:
            threadpool_limits(threads)


def _default_start_method() -> str:
    methods = multiprocessing.get_all_start_methods()
    return "forkserver" if "forkserver" in methods else "spawn"


class ProcessExecutor(Executor):
    """Runs items in a pool of local worker processes.

    Parameters
    ----------
    n_jobs : int, optional
        Number of worker processes; ``None`` uses all cores this process may use.
    start_method : {"forkserver", "spawn"}, optional
        How workers start; default forkserver where the OS has it, else spawn. Not fork: the
        parent may hold threads and an open database. As with any non-fork start, the task
        function must be importable by name (a module-level function), and a script that
        runs a survey needs the ``if __name__ == "__main__":`` guard.
    threads_per_worker : int or None
        BLAS/OpenMP threads in each worker (default 1, so ``n_jobs`` workers use ``n_jobs``
        cores); ``None`` leaves the libraries' own default.
    max_in_flight : int, optional
        Items submitted ahead (default ``n_jobs + 2``).
    max_crashes : int
        A survey stops with an error after this many worker deaths (default 50): something
        is wrong with the machine, not with one transition.

    Notes
    -----
    When a worker dies, the pool breaks and every item in flight comes back without a
    result. Those items are then run again one at a time, so that a second death can be
    blamed on exactly one item, which comes back with a :class:`WorkerCrashed` error; the
    others resume their normal pace. The pool is rebuilt after each death.
    """

    def __init__(
        self,
        n_jobs: int | None = None,
        *,
        start_method: str | None = None,
        threads_per_worker: int | None = 1,
        max_in_flight: int | None = None,
        max_crashes: int = 50,
    ):
        if n_jobs is not None and n_jobs < 1:
            raise ValueError(f"n_jobs must be at least 1, got {n_jobs}")
        self.n_workers = int(n_jobs) if n_jobs is not None else available_cores()
        self.start_method = start_method or _default_start_method()
        if self.start_method == "fork":
            raise ValueError("fork is not safe here (threads, open database): use forkserver")
        self.threads_per_worker = threads_per_worker
        self.max_in_flight = max_in_flight or self.n_workers + 2
        self.max_crashes = max_crashes
        self.crashes = 0
        self._pool: ProcessPoolExecutor | None = None

    def describe(self) -> str:
        """See :meth:`Executor.describe`."""
        return f"{self.n_workers} local processes ({self.start_method})"

    def check(self, obj: Any) -> None:
        """See :meth:`Executor.check`."""
        import pickle

        try:
            pickle.dumps(obj)
        except Exception as exc:
            raise TypeError(
                f"{obj!r} cannot be sent to worker processes ({type(exc).__name__}: {exc}); "
                "the task function must be a module-level function importable by name "
                "(not a lambda, closure or a function defined in an interactive session), "
                "or run with executor='serial'"
            ) from exc

    def _ensure_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                max_workers=self.n_workers,
                mp_context=multiprocessing.get_context(self.start_method),
                initializer=_worker_init,
                initargs=(self.threads_per_worker, os.getpid()),
            )
        return self._pool

    def _discard_pool(self, terminate: bool) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if terminate:
            if hasattr(pool, "terminate_workers"):  # Python 3.14
                try:
                    pool.terminate_workers()
                except Exception:
                    pass
            else:
                for p in list((getattr(pool, "_processes", None) or {}).values()):
                    try:
                        p.terminate()
                    except Exception:
                        pass
        try:
            pool.shutdown(wait=True, cancel_futures=True)
        except Exception:
            pass

    def run(self, fn: Callable[[Any], Any], queue: deque) -> Iterator[Outcome]:
        """See :meth:`Executor.run`."""
        inflight: dict = {}  # future -> item
        quarantine: deque = deque()  # items of a broken pool, to rerun one at a time
        isolated = False  # the single item in flight comes from the quarantine
        finished = False
        try:
            while True:
                pool = self._ensure_pool()
                try:
                    if quarantine:
                        if not inflight:
                            item = quarantine.popleft()
                            inflight[pool.submit(fn, item)] = item
                            isolated = True
                    else:
                        isolated = False
                        while queue and len(inflight) < self.max_in_flight:
                            item = queue.popleft()
                            try:
                                inflight[pool.submit(fn, item)] = item
                            except BaseException:
                                queue.appendleft(item)
                                raise
                except BrokenProcessPool:
                    if not inflight:  # broke between two runs: start afresh
                        self._discard_pool(terminate=True)
                        continue
                if not inflight:
                    break
                done, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
                if any(
                    not f.cancelled() and isinstance(f.exception(), BrokenProcessPool) for f in done
                ):
                    # A worker died: every other future of this pool fails the same way soon.
                    wait(list(inflight), timeout=60)
                    lost = []
                    for f, item in list(inflight.items()):
                        exc = None if f.cancelled() else f.exception(timeout=0)
                        if exc is None and not f.cancelled():
                            yield Outcome(item, value=f.result())
                        elif isinstance(exc, BrokenProcessPool) or f.cancelled():
                            lost.append(item)
                        else:
                            yield Outcome(item, error=exc)
                    inflight.clear()
                    self._discard_pool(terminate=True)
                    self.crashes += 1
                    if self.crashes > self.max_crashes:
                        raise RuntimeError(
                            f"{self.crashes} worker processes died in this survey; giving up "
                            "(look at memory use and at the task's native code)"
                        )
                    if isolated and len(lost) == 1:
                        yield Outcome(
                            lost[0],
                            error=WorkerCrashed(
                                "the worker process died while computing this item "
                                "(segfault, out of memory or exit; a script that calls "
                                "survey() at module level must guard it with "
                                "'if __name__ == \"__main__\":', because worker processes "
                                "re-import the main module)"
                            ),
                        )
                    else:
                        quarantine.extend(lost)
                    continue
                for f in done:
                    item = inflight.pop(f)
                    exc = f.exception()
                    if exc is not None:
                        yield Outcome(item, error=exc)
                    else:
                        yield Outcome(item, value=f.result())
            finished = True
        finally:
            if not finished:
                # interrupted or closed early: stop the workers now rather than let them
                # finish work whose results nobody will read
                for f in inflight:
                    f.cancel()
                self._discard_pool(terminate=True)

    def close(self) -> None:
        """See :meth:`Executor.close`."""
        self._discard_pool(terminate=False)


# --------------------------------------------------------------------------------------------
# Dask
# --------------------------------------------------------------------------------------------


#: The loggers :class:`DaskCancelNoise` is installed on while a Dask executor is open.
DASK_NOISY_LOGGERS = ("tornado.application", "distributed.batched")


class DaskCancelNoise(logging.Filter):
    """Drops the tracebacks ``distributed`` logs when a survey is interrupted.

    Two records, both after the survey has ended correctly (exit 130, finished rows kept):

    * ``distributed.utils.sync`` answers a ``KeyboardInterrupt`` by scheduling a ``cancel``
      callback on the event loop. If the interrupt arrived before the awaited future
      existed, that callback raises ``NameError`` (a bug of ``distributed`` 2026.11), and
      tornado logs it with a full traceback on ``tornado.application``.
    * A SIGTERM to the whole process group (``timeout``, a batch scheduler) kills the
      cluster's processes while the client still writes to them: ``distributed.batched``
      logs "Batched Comm Closed" at level INFO *with* the ``CommClosedError``'s traceback
      (which distributed's own logging configuration prints to stderr).

    This filter drops exactly those: a ``NameError`` raised in a function named ``cancel``
    of ``distributed/utils.py``, and a record of the ``distributed.batched`` logger whose
    exception is a ``CommClosedError``. Every other record passes.
    """

    def filter(self, record: logging.LogRecord) -> bool:
        """``False`` for the two records above, ``True`` otherwise."""
        exc_info = record.exc_info
        if (
            exc_info
            and record.name == "distributed.batched"
            and type(exc_info[1]).__name__ == "CommClosedError"
        ):
            return False
        if not exc_info or not isinstance(exc_info[1], NameError):
            return True
        tb = exc_info[2]
        while tb is not None and tb.tb_next is not None:
            tb = tb.tb_next
        if tb is None:
            return True
        code = tb.tb_frame.f_code
        where = code.co_filename.replace(os.sep, "/")
        return not (code.co_name == "cancel" and where.endswith("distributed/utils.py"))


class DaskExecutor(Executor):
    """Runs items on a Dask cluster through ``dask.distributed``.

    Parameters
    ----------
    address : None, str, Client or cluster
        ``None`` starts a :class:`distributed.LocalCluster` on this machine (closed with the
        executor); a string such as ``"tcp://10.0.0.5:8786"`` connects to that scheduler; an
        existing ``Client`` is used as is; a cluster object (``LocalCluster``,
        ``SLURMCluster``, ...) gets a new client. Only what this executor started is closed.
    n_workers, threads_per_worker, processes :
        Passed to the ``LocalCluster`` that ``address=None`` starts (defaults: all cores,
        one thread each, worker processes).
    max_in_flight : int, optional
        Items submitted ahead (default twice the cluster's threads, re-read as it scales).

    Notes
    -----
    Results travel back to this process, which alone writes the store: workers need no
    shared filesystem. Dask reschedules an item whose worker was lost; after its retries
    the item comes back with the ``KilledWorker`` error.
    """

    def __init__(
        self,
        address=None,
        *,
        n_workers: int | None = None,
        threads_per_worker: int = 1,
        processes: bool = True,
        max_in_flight: int | None = None,
        **cluster_kwargs,
    ):
        try:
            import distributed
        except ImportError as exc:
            raise ImportError(
                "DaskExecutor needs dask.distributed: pip install 'intercalate[dask]'"
            ) from exc
        self._owned: list = []
        if address is None:
            cluster = distributed.LocalCluster(
                n_workers=n_workers or available_cores(),
                threads_per_worker=threads_per_worker,
                processes=processes,
                **cluster_kwargs,
            )
            self._owned.append(cluster)
            self.client = distributed.Client(cluster)
            self._owned.insert(0, self.client)
        elif isinstance(address, distributed.Client):
            self.client = address
        elif isinstance(address, str) or hasattr(address, "scheduler_address"):
            self.client = distributed.Client(address)
            self._owned.append(self.client)
        else:
            raise TypeError(f"address must be None, a string, a Client or a cluster: {address!r}")
        self._max_in_flight = max_in_flight
        self._noise = DaskCancelNoise()
        for name in DASK_NOISY_LOGGERS:
            logging.getLogger(name).addFilter(self._noise)

    @property
    def n_workers(self) -> int:
        """Threads of the cluster's workers (at least 1; 1 when the scheduler cannot be
        asked)."""
        try:
            return max(1, sum(self.client.nthreads().values()))
        except Exception:
            return 1

    def describe(self) -> str:
        """See :meth:`Executor.describe`."""
        address = getattr(getattr(self.client, "scheduler", None), "address", "?")
        return f"Dask ({self.n_workers} threads at {address})"

    def check(self, obj: Any) -> None:
        """See :meth:`Executor.check`."""
        from distributed.protocol import pickle as dpickle

        try:
            dpickle.dumps(obj)
        except Exception as exc:
            raise TypeError(f"{obj!r} cannot be sent to Dask workers: {exc}") from exc

    def run(self, fn: Callable[[Any], Any], queue: deque) -> Iterator[Outcome]:
        """See :meth:`Executor.run`."""
        from distributed import as_completed

        client = self.client
        ac = as_completed([], with_results=False)
        inflight: dict = {}  # key -> (future, item)

        def fill():
            window = self._max_in_flight or 2 * self.n_workers
            while queue and len(inflight) < window:
                item = queue.popleft()
                fut = client.submit(fn, item, pure=False)
                inflight[fut.key] = (fut, item)
                ac.add(fut)

        try:
            fill()
            while inflight:
                fut = next(ac)
                _, item = inflight.pop(fut.key)
                if fut.status == "finished":
                    try:
                        out = Outcome(item, value=fut.result())
                    except Exception as exc:  # result lost in transit
                        out = Outcome(item, error=exc)
                else:
                    try:
                        exc = fut.exception()
                    except BaseException as e:  # cancelled
                        exc = e
                    out = Outcome(item, error=exc or RuntimeError(f"dask status {fut.status}"))
                fut.release()
                yield out
                fill()
        finally:
            if inflight:
                try:
                    client.cancel([f for f, _ in inflight.values()])
                except Exception:
                    pass

    def close(self) -> None:
        """See :meth:`Executor.close`."""
        owned, self._owned = self._owned, []
        for obj in owned:
            try:
                obj.close()
            except Exception:
                pass
        for name in DASK_NOISY_LOGGERS:
            logging.getLogger(name).removeFilter(self._noise)


# --------------------------------------------------------------------------------------------


def make_executor(spec: Executor | str | int | None = None, **kwargs: Any) -> tuple[Executor, bool]:
    """An executor from a short description; returns ``(executor, owned)``.

    ``None`` or ``"processes"``: :class:`ProcessExecutor` on all cores (or ``n_jobs``);
    an int: that many processes (1 means serial); ``"serial"``; ``"dask"``: a Dask
    ``LocalCluster``; ``"tcp://host:port"`` (or any ``scheme://``): that Dask scheduler;
    an :class:`Executor`, ``distributed.Client`` or cluster object: used as is (not owned,
    so not closed by the survey, except for the client made for a cluster object).
    ``owned`` tells whether the caller should close it.
    """
    if isinstance(spec, Executor):
        return spec, False
    n_jobs = kwargs.pop("n_jobs", None)
    if isinstance(spec, bool):
        raise TypeError("executor must not be a bool")
    if isinstance(spec, int):
        n_jobs, spec = spec, None
    if spec is None or spec in ("processes", "process", "local"):
        if n_jobs == 1:
            return SerialExecutor(), True
        return ProcessExecutor(n_jobs, **kwargs), True
    if spec == "serial":
        return SerialExecutor(), True
    if spec == "dask":
        return DaskExecutor(None, n_workers=n_jobs, **kwargs), True
    if isinstance(spec, str) and "://" in spec:
        return DaskExecutor(spec, **kwargs), True
    if isinstance(spec, str):
        raise ValueError(
            f"unknown executor {spec!r}: use 'processes', 'serial', 'dask' or a scheduler "
            "address such as 'tcp://host:8786'"
        )
    return DaskExecutor(spec, **kwargs), True

"""Executors: results stream back as they finish, the queue can grow, crashes are contained."""

from __future__ import annotations

import os
import time
from collections import deque

import pytest

from intercalate.survey.executors import (
    DaskExecutor,
    ProcessExecutor,
    SerialExecutor,
    WorkerCrashed,
    available_cores,
    make_executor,
)

# Module-level functions, so that worker processes can import them by name.


def square(x):
    return x * x


def sleepy(item):
    name, seconds = item
    time.sleep(seconds)
    return name


def crash_on_13(x):
    if x == 13:
        os._exit(7)  # a worker dying without a Python exception (as a segfault would)
    time.sleep(0.01)
    return x * x


def raises(x):
    raise ValueError(f"bad {x}")


def worker_pid(_):
    time.sleep(0.05)
    return os.getpid()


def run_all(ex, fn, items):
    return {o.item: (o.value, o.error) for o in ex.run(fn, deque(items))}


@pytest.fixture(scope="module")
def pool():
    ex = ProcessExecutor(2)
    yield ex
    ex.close()


def test_serial():
    ex = SerialExecutor()
    assert run_all(ex, square, range(5)) == {i: (i * i, None) for i in range(5)}
    out = list(ex.run(raises, deque([1])))
    assert isinstance(out[0].error, ValueError) and not out[0].ok


def test_processes_run_everything_and_reuse_the_pool(pool):
    assert pool.n_workers == 2
    assert run_all(pool, square, range(20)) == {i: (i * i, None) for i in range(20)}
    # the pool survives between runs
    pids = {o.value for o in pool.run(worker_pid, deque(range(6)))}
    pids2 = {o.value for o in pool.run(worker_pid, deque(range(6)))}
    assert pids and pids2 <= pids | pids2 and len(pids | pids2) <= 2
    out = list(pool.run(raises, deque([3])))
    assert isinstance(out[0].error, ValueError)


def test_results_stream_in_completion_order(pool):
    items = [("slow", 1.0), ("fast1", 0.05), ("fast2", 0.05), ("fast3", 0.05)]
    t0 = time.monotonic()
    order, times = [], []
    for o in pool.run(sleepy, deque(items)):
        order.append(o.value)
        times.append(time.monotonic() - t0)
    assert order[-1] == "slow"
    assert times[0] < 0.9  # the first result came back long before the slow one ended


def test_queue_can_grow_while_running(pool):
    queue = deque([1, 2])
    seen = []
    for o in pool.run(square, queue):
        seen.append(o.item)
        if o.item < 50:
            queue.append(o.item * 10)  # like a tissue's chunks, once its edges are known
    assert sorted(seen) == [1, 2, 10, 20, 100, 200]


def test_a_dying_worker_is_pinned_to_its_item():
    with ProcessExecutor(2) as ex:
        got = run_all(ex, crash_on_13, range(10, 20))
    assert set(got) == set(range(10, 20))
    value, error = got[13]
    assert value is None and isinstance(error, WorkerCrashed)
    for i in set(range(10, 20)) - {13}:
        assert got[i] == (i * i, None)
    assert ex.crashes == 2  # once among others, once alone


def test_closing_early_stops_the_workers():
    ex = ProcessExecutor(2)
    t0 = time.monotonic()
    it = ex.run(sleepy, deque([("a", 0.05), ("b", 30.0), ("c", 30.0)]))
    first = next(it)
    assert first.value == "a"
    procs = list(ex._pool._processes.values())
    it.close()  # what an interrupt in the survey loop does
    assert time.monotonic() - t0 < 10
    for p in procs:
        p.join(5)
        assert not p.is_alive()
    # and the executor still works afterwards
    assert run_all(ex, square, [3]) == {3: (9, None)}
    ex.close()


def test_unpicklable_task_is_refused_up_front():
    with pytest.raises(TypeError, match="module-level"):
        ProcessExecutor(1).check(lambda x: x)
    ProcessExecutor(1).check(square)


def test_make_executor():
    ex, owned = make_executor("serial")
    assert isinstance(ex, SerialExecutor) and owned
    ex, owned = make_executor(1)
    assert isinstance(ex, SerialExecutor)
    ex, owned = make_executor(None, n_jobs=3)
    assert isinstance(ex, ProcessExecutor) and ex.n_workers == 3 and owned
    ex, owned = make_executor()
    assert ex.n_workers == available_cores()
    mine = SerialExecutor()
    assert make_executor(mine) == (mine, False)
    with pytest.raises(ValueError):
        make_executor("threads")
    with pytest.raises(ValueError):
        ProcessExecutor(0)
    with pytest.raises(ValueError):
        ProcessExecutor(2, start_method="fork")


def test_dask_local_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        with DaskExecutor(cluster) as ex:
            assert ex.n_workers == 2
            queue = deque([1, 2, 3])
            seen = {}
            for o in ex.run(square, queue):
                seen[o.item] = o.value
                if o.item == 2:
                    queue.append(7)
            assert seen == {1: 1, 2: 4, 3: 9, 7: 49}
            (o,) = ex.run(raises, deque([5]))
            assert isinstance(o.error, ValueError)
        # the executor made a client for the cluster and closed only that
        assert cluster.status.name == "running"


def _interrupted_in_compiled_code(item):
    """What a SIGTERM during a numba call looks like: a SystemError whose context is the
    KeyboardInterrupt the signal handler raised."""
    try:
        raise KeyboardInterrupt("signal 15")
    except KeyboardInterrupt:
        raise SystemError("returned a result with an exception set") from None


def _interrupted_with_context(item):
    try:
        raise KeyboardInterrupt("signal 15")
    except KeyboardInterrupt as stop:
        raise SystemError("returned a result with an exception set") from stop


def test_an_interrupted_item_is_not_reported_as_failed():
    from collections import deque

    from intercalate.survey.executors import SerialExecutor, raise_if_interrupted

    with pytest.raises(KeyboardInterrupt):
        list(SerialExecutor().run(_interrupted_with_context, deque([1, 2])))
    # a plain error stays an item's failure
    out = list(SerialExecutor().run(lambda i: 1 / 0, deque([1])))
    assert isinstance(out[0].error, ZeroDivisionError)
    raise_if_interrupted(ValueError("no interruption behind it"))  # returns
    # `from None` hides the context from tracebacks but keeps it: still an interruption
    try:
        _interrupted_in_compiled_code(0)
    except SystemError as exc:
        with pytest.raises(KeyboardInterrupt):
            raise_if_interrupted(exc)


def _log_of_an_interrupted_sync(filtered: bool) -> list[str]:
    """Ctrl-C in ``distributed.utils.sync`` before its future exists, as a SIGTERM to a survey
    can land; returns what ``tornado.application`` let through to a handler."""
    import logging
    import signal
    import threading

    from distributed.utils import LoopRunner, sync

    from intercalate.survey.executors import DaskCancelNoise

    seen: list[str] = []

    class Keep(logging.Handler):
        def emit(self, record):
            seen.append(self.format(record))

    logger = logging.getLogger("tornado.application")
    handler, noise = Keep(), DaskCancelNoise()
    logger.addHandler(handler)
    if filtered:
        logger.addFilter(noise)
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    runner = LoopRunner(asynchronous=False)
    runner.start()
    try:
        loop = runner.loop
        loop.add_callback(time.sleep, 1.0)  # keep the loop busy: sync's coroutine waits
        main = threading.main_thread().ident
        threading.Timer(0.2, signal.pthread_kill, (main, signal.SIGINT)).start()

        async def nothing():
            return None

        with pytest.raises(KeyboardInterrupt):
            sync(loop, nothing)
        time.sleep(1.5)  # the loop wakes, runs the cancel callback, logs (or not)
    finally:
        runner.stop()
        signal.signal(signal.SIGINT, old)
        logger.removeHandler(handler)
        logger.removeFilter(noise)
    return seen


def test_dask_cancel_noise_is_dropped_and_nothing_else():
    """The traceback ``distributed`` logs when an interrupt lands in one of its waits is
    dropped by the executor's filter; other records on that logger pass."""
    import logging
    import sys

    pytest.importorskip("distributed")
    from intercalate.survey.executors import DaskCancelNoise

    raw = _log_of_an_interrupted_sync(filtered=False)
    if any("NameError" in line for line in raw):  # this version of distributed has the bug
        assert not any("NameError" in line for line in _log_of_an_interrupted_sync(True))

    # The filter's rule, on records made here: a NameError raised in ``cancel`` of a file
    # named distributed/utils.py is dropped; the same error elsewhere, or another error in
    # that function, passes.
    def record_of(source: str, filename: str) -> logging.LogRecord:
        scope: dict = {}
        exec(compile(source, filename, "exec"), scope)
        try:
            scope["cancel"]()
        except Exception:
            info = sys.exc_info()
        return logging.LogRecord("tornado.application", logging.ERROR, "", 0, "x", (), info)

    unbound = "def cancel():\n    return undefined_name\n"
    other = "def cancel():\n    raise ValueError('x')\n"
    noise = DaskCancelNoise()
    assert not noise.filter(record_of(unbound, "/x/site-packages/distributed/utils.py"))
    assert noise.filter(record_of(unbound, "/x/site-packages/mypkg/utils.py"))
    assert noise.filter(record_of(other, "/x/site-packages/distributed/utils.py"))
    plain = logging.LogRecord("tornado.application", logging.ERROR, "", 0, "x", (), None)
    assert noise.filter(plain)
    # a comm closed under the client by a SIGTERM to the process group: distributed's INFO
    # record with the traceback is dropped; another error on that logger, or the same one
    # on another logger, passes
    from distributed.comm.core import CommClosedError

    def record_with(name: str, exc: BaseException) -> logging.LogRecord:
        try:
            raise exc
        except BaseException:
            info = sys.exc_info()
        return logging.LogRecord(name, logging.INFO, "", 0, "Batched Comm Closed", (), info)

    assert not noise.filter(record_with("distributed.batched", CommClosedError("gone")))
    assert noise.filter(record_with("distributed.batched", ValueError("x")))
    assert noise.filter(record_with("distributed.core", CommClosedError("gone")))

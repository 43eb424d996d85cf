"""intercalate.scene.cache: content keys, checksummed entries (damaged or malicious ones are
recomputed, never executed), one computation of an entry across threads and processes."""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

from intercalate.scene import Cache
from intercalate.scene.cache import MAGIC, stage_key


def test_keys_follow_the_inputs():
    k = stage_key("x", {"a": 1, "b": [1.0, 2]})
    assert k == stage_key("x", {"b": [1, 2.0], "a": 1.0})
    assert k != stage_key("x", {"a": 2, "b": [1, 2]})
    assert k != stage_key("y", {"a": 1, "b": [1, 2]})
    assert k != stage_key("x", {"a": 1, "b": [1, 2]}, ["0" * 32])
    assert k != stage_key("x", {"a": 1, "b": [1, 2]}, version=2)
    assert k != stage_key("x", {"a": 1, "b": [1, 2]}, package_version="9.9")


@pytest.mark.parametrize("damage", ["truncate", "flip", "magic", "empty", "unpicklable"])
def test_damaged_entry_is_detected_and_recomputed(tmp_path, damage):
    cache = Cache(tmp_path / "c")
    key = stage_key("x", {"n": 1})
    cache.store(key, {"value": np.arange(1000)})
    path = cache.path(key)
    data = path.read_bytes()
    if damage == "truncate":  # a half-written entry
        path.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        b = bytearray(data)
        b[-10] ^= 0xFF
        path.write_bytes(bytes(b))
    elif damage == "magic":
        path.write_bytes(b"garbage" + data[7:])
    elif damage == "empty":
        path.write_bytes(b"")
    else:  # a valid header and checksum over bytes that are not plain data
        import hashlib
        import json

        payload = b"not a pickle"
        head = {"sha256": hashlib.sha256(payload).hexdigest(), "size": len(payload)}
        path.write_bytes(MAGIC + json.dumps(head).encode() + b"\n" + payload)
    if damage != "unpicklable":  # has() checks the checksum, not the payload
        assert not cache.has(key)
    calls = []
    value, status = cache.get_or_compute(key, lambda: calls.append(1) or "fresh")
    assert (value, status, calls) == ("fresh", "recomputed", [1])
    assert cache.corrupt == [key]
    assert cache.load(key).value == "fresh"


def test_concurrent_computations_of_one_entry_run_once(tmp_path):
    cache_a, cache_b = Cache(tmp_path / "c"), Cache(tmp_path / "c")
    key = stage_key("slow", {})
    calls, out = [], {}

    def slow():
        calls.append(1)
        time.sleep(0.3)
        return "v"

    def worker(name, cache):
        out[name] = cache.get_or_compute(key, slow)

    ts = [threading.Thread(target=worker, args=(n, c)) for n, c in (("a", cache_a), ("b", cache_b))]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert len(calls) == 1
    assert sorted(s for _, s in out.values()) == ["cached", "computed"]
    assert {v for v, _ in out.values()} == {"v"}


def test_a_killed_run_leaves_no_lock_and_no_entry(tmp_path):
    root = tmp_path / "c"
    key = stage_key("killed", {})
    code = textwrap.dedent(f"""
        import sys, time
        from intercalate.scene.cache import Cache
        c = Cache({str(root)!r})
        def compute():
            print("computing", flush=True)
            time.sleep(60)
        c.get_or_compute({key!r}, compute)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    lock_file = root / "locks" / f"{key}.lock"

    def lock_is_free():
        with open(lock_file, "a+b") as fh:
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return False
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
            return True

    try:
        assert proc.stdout.readline().strip() == "computing"  # it holds the lock now
        assert not lock_is_free()
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    cache = Cache(root)
    assert not cache.has(key)
    # the kernel dropped the dead run's lock: taking it does not wait (the file stays)
    assert lock_file.is_file() and lock_is_free()
    value, status = cache.get_or_compute(key, lambda: 42)
    assert (value, status) == (42, "computed")
    # a temporary file left by a kill is ignored, then pruned
    stale = cache.path(key).parent / f".{key}.123.tmp"
    stale.write_bytes(b"half")
    os.utime(stale, (time.time() - 7200, time.time() - 7200))
    assert cache.load(key).value == 42
    assert cache.prune() == 1 and not stale.exists()


class _Boom:
    """Unpickling this would create the marker file (what a malicious entry would do)."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.mark.parametrize("magic", ["current", "v1"])
def test_a_malicious_pickle_entry_is_recomputed_never_executed(tmp_path, magic):
    import hashlib
    import json
    import pickle

    cache = Cache(tmp_path / "c")
    key = "ab" * 16
    marker = tmp_path / "pwned"
    payload = pickle.dumps(_Boom(str(marker)))
    head = {"sha256": hashlib.sha256(payload).hexdigest(), "size": len(payload)}
    header = MAGIC if magic == "current" else b"intercalate-cache/1\n"
    cache.path(key).parent.mkdir(parents=True, exist_ok=True)
    cache.path(key).write_bytes(header + json.dumps(head).encode() + b"\n" + payload)
    value, status = cache.get_or_compute(key, lambda: {"x": np.arange(3)})
    assert status == "recomputed" and value["x"].tolist() == [0, 1, 2]
    assert not marker.exists()  # the payload never ran
    assert cache.load(key).value["x"].tolist() == [0, 1, 2]  # replaced by a plain-data entry

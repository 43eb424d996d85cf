"""A content-addressed on-disk cache of stage results, safe under concurrent and killed runs.

Layout under the cache root (default ``$INTERCALATE_CACHE``, else
``$XDG_CACHE_HOME/intercalate``, else ``~/.cache/intercalate``)::

    objects/ab/abcdef....npz     one entry per stage result (plain data, never a pickle)
    locks/abcdef....lock         one lock file per key (fcntl.flock)
    surveys/abcdef....sqlite     the survey store of a survey stage (resumable on its own)
    surveys/sweep.sqlite         the store of scene sweeps (one, rows keyed as a survey's)

**Keys.** :func:`stage_key` hashes (SHA-256 of canonical JSON) the stage's kind and code
version, its parameters, the keys of its upstream stages, ``intercalate.__version__`` and a
fingerprint of the stage code (:func:`code_fingerprint`). The same inputs give the same key on
every machine; any changed input gives another key, so an entry is never stale, only unused.
A development install's version number does not change when its code does; the fingerprint
covers every module of ``intercalate`` (:func:`intercalate.keys.source_fingerprint`, computed
once per process): any edit recomputes what follows. ``INTERCALATE_CACHE_FINGERPRINT=version``
drops it. The survey stage's parameters also carry the barrier task's versioned name
(``barrier/v3``), the one version the survey store keys its rows by.

**Entries.** A header line, then a JSON line with the payload's SHA-256, its size and some
metadata (stage, parameters, seconds, time), then the payload: the result as plain data, an
``.npz`` archive of its arrays and its JSON structure (:mod:`intercalate.scene.codec`), read
with ``allow_pickle=False``. Reading checks all three and the payload's structure: a truncated,
half-written, corrupted or foreign entry (an old pickle entry included) is detected, counted,
removed, and the stage recomputed; reading an entry never runs code from it, so a cache on a
shared filesystem is safe to share. A result that is not plain data is not cached (computed
each time). Clear the cache by removing its folder (``intercalate plan`` prints where it is).

**Writes** go to a temporary file in the same folder, are flushed and ``fsync``-ed, and are
then renamed onto the entry's name (atomic on POSIX), and the folder is ``fsync``-ed: a reader
sees either no entry or a whole one, and a killed run leaves at most a temporary file
(removed by :meth:`Cache.prune` after an hour).

**Locks.** :meth:`Cache.get_or_compute` holds an exclusive ``flock`` on the key's lock file
while it looks for the entry and, on a miss, computes and writes it, so two runs never compute
the same entry twice: the second waits, then reads what the first wrote. The kernel drops the
lock of a process that dies, so a killed run never blocks later ones.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

from .. import __version__
from ..keys import canonical_json, source_fingerprint
from . import codec

__all__ = ["Cache", "NullCache", "CacheEntry", "default_cache_dir", "stage_key", "MAGIC"]

#: Version 2: plain-data payloads (version 1 entries were pickles and are never read).
MAGIC = b"intercalate-cache/2\n"
KEY_LENGTH = 32


def default_cache_dir() -> Path:
    """``$INTERCALATE_CACHE``, else ``$XDG_CACHE_HOME/intercalate``, else
    ``~/.cache/intercalate``."""
    env = os.environ.get("INTERCALATE_CACHE")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "intercalate"


def code_fingerprint(kind: str = "") -> str:
    """The fingerprint of the code behind a stage's results.

    ``INTERCALATE_CACHE_FINGERPRINT`` selects it:

    ``package`` (the default)
        :func:`intercalate.keys.source_fingerprint`: every ``.py`` file of ``intercalate``
        (computed once per process), so an edit anywhere (the minimiser, the energy, a stage)
        recomputes what it could change;
    ``version``
        none (returns ``"version"``): keys follow ``intercalate.__version__`` only.

    Parameters
    ----------
    kind : str
        The stage kind (every kind has the same fingerprint).

    Returns
    -------
    str
    """
    mode = os.environ.get("INTERCALATE_CACHE_FINGERPRINT", "package").lower()
    if mode == "version":
        return "version"
    return source_fingerprint()


def stage_key(
    kind: str,
    params: Mapping,
    upstream: list[str] | tuple = (),
    *,
    version: int = 1,
    package_version: str = __version__,
) -> str:
    """The cache key of a stage: hex SHA-256 (first 32 digits) of its canonical inputs.

    Parameters
    ----------
    kind : str
        The stage's kind (``"tissue"``, ``"survey"`` ...).
    params : mapping
        Its parameters (JSON-able; ``1`` and ``1.0`` hash alike).
    upstream : sequence of str
        The keys of the stages it reads, in a fixed order.
    version : int
        The stage code's version: bump it when the stage's results change meaning.
    package_version : str
        ``intercalate.__version__`` (the code fingerprint is added to it).

    >>> stage_key("x", {"a": 1}) == stage_key("x", {"a": 1.0})
    True
    >>> stage_key("x", {"a": 1}) == stage_key("x", {"a": 1}, ["0" * 32])
    False
    """
    doc = {
        "stage": kind,
        "stage_version": int(version),
        "params": dict(params),
        "upstream": list(upstream),
        "intercalate": package_version,
        "code": code_fingerprint(kind),
    }
    return hashlib.sha256(canonical_json(doc).encode()).hexdigest()[:KEY_LENGTH]


@dataclass
class CacheEntry:
    """What :meth:`Cache.load` found: the value and the metadata stored with it."""

    key: str
    value: Any
    meta: dict


class CorruptEntry(Exception):
    """An entry that fails its checks (bad header, size or checksum, or not plain data)."""


class Cache:
    """Stage results on disk, by key.

    Parameters
    ----------
    root : path, optional
        Default :func:`default_cache_dir`.

    Attributes
    ----------
    corrupt : list of str
        Keys whose entries were found damaged (and removed) by this object.
    """

    enabled = True

    def __init__(self, root: str | os.PathLike | None = None):
        self.root = Path(root) if root is not None else default_cache_dir()
        self.objects = self.root / "objects"
        self.locks = self.root / "locks"
        self.surveys = self.root / "surveys"
        for d in (self.objects, self.locks, self.surveys):
            d.mkdir(parents=True, exist_ok=True)
        self.corrupt: list[str] = []

    def __repr__(self) -> str:
        return f"Cache({str(self.root)!r})"

    # -- paths ----------------------------------------------------------------------------
    def path(self, key: str) -> Path:
        """Where the entry of ``key`` lives."""
        _check_key(key)
        return self.objects / key[:2] / f"{key}.npz"

    def sweep_store(self) -> Path:
        """The SQLite store of scene sweeps: one for the cache, rows keyed as a survey's
        (task, tissue, settings), so sweeps that share a point share its rows."""
        return self.surveys / "sweep.sqlite"

    def survey_store(self, key: str) -> Path:
        """The SQLite store of the survey stage ``key`` (lets a killed survey resume)."""
        _check_key(key)
        return self.surveys / f"{key}.sqlite"

    # -- reading --------------------------------------------------------------------------
    def has(self, key: str, *, verify: bool = True) -> bool:
        """Whether a valid entry exists (``verify``: check its checksum too)."""
        p = self.path(key)
        if not p.is_file():
            return False
        if not verify:
            return True
        try:
            _read_entry(p, decode=False)
        except CorruptEntry:
            return False
        return True

    def load(self, key: str) -> CacheEntry | None:
        """The entry of ``key``, or None when there is none or it is damaged (then it is
        removed and ``key`` added to ``corrupt``)."""
        p = self.path(key)
        if not p.is_file():
            return None
        try:
            meta, value = _read_entry(p, decode=True)
        except CorruptEntry:
            self.corrupt.append(key)
            with contextlib.suppress(FileNotFoundError):
                p.unlink()
            return None
        return CacheEntry(key, value, meta)

    # -- writing --------------------------------------------------------------------------
    def store(self, key: str, value: Any, meta: Mapping | None = None) -> Path:
        """Write an entry atomically (temporary file, fsync, rename, fsync of the folder)."""
        p = self.path(key)
        p.parent.mkdir(parents=True, exist_ok=True)
        payload = codec.dumps(value)  # CodecError for a value that is not plain data
        head = {
            "sha256": hashlib.sha256(payload).hexdigest(),
            "size": len(payload),
            "key": key,
            "written": time.time(),
            **_plain_meta(meta or {}),
        }
        fd, tmp = tempfile.mkstemp(prefix=f".{key}.", suffix=".tmp", dir=p.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(MAGIC)
                fh.write(json.dumps(head, sort_keys=True, default=str).encode() + b"\n")
                fh.write(payload)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, p)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise
        _fsync_dir(p.parent)
        return p

    def remove(self, key: str) -> None:
        """Delete the entry of ``key`` (nothing happens when there is none)."""
        with contextlib.suppress(FileNotFoundError):
            self.path(key).unlink()

    # -- locking --------------------------------------------------------------------------
    @contextlib.contextmanager
    def lock(self, key: str) -> Iterator[None]:
        """Hold the exclusive lock of ``key`` (blocks while another run holds it)."""
        _check_key(key)
        if fcntl is None:  # pragma: no cover - no advisory locks on this platform
            yield
            return
        with open(self.locks / f"{key}.lock", "a+b") as fh:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(fh.fileno(), fcntl.LOCK_UN)

    def get_or_compute(
        self, key: str, compute: Callable[[], Any], meta: Mapping | None = None
    ) -> tuple[Any, str]:
        """The value of ``key``: from the cache, or computed (under the key's lock) and stored.

        Returns
        -------
        value, status
            ``status`` is ``"cached"``, ``"computed"``, or ``"recomputed"`` (the entry was
            damaged and computed again).
        """
        n_corrupt = len(self.corrupt)
        with self.lock(key):
            entry = self.load(key)
            if entry is not None:
                return entry.value, "cached"
            t0 = time.perf_counter()
            value = compute()
            m = dict(meta or {})
            m["seconds"] = time.perf_counter() - t0
            try:
                self.store(key, value, m)
            except codec.CodecError:
                pass  # not plain data: not cached, computed again next time
        return value, ("recomputed" if len(self.corrupt) > n_corrupt else "computed")

    # -- housekeeping ---------------------------------------------------------------------
    def prune(self, max_age: float = 3600.0) -> int:
        """Remove temporary files older than ``max_age`` seconds (left by killed runs)."""
        now = time.time()
        n = 0
        for tmp in self.objects.glob("*/.*.tmp"):
            with contextlib.suppress(FileNotFoundError):
                if now - tmp.stat().st_mtime > max_age:
                    tmp.unlink()
                    n += 1
        return n

    def entries(self) -> list[Path]:
        """Every entry file."""
        return sorted(self.objects.glob("*/*.npz"))

    def size(self) -> int:
        """Bytes used by entries and survey stores."""
        files = [*self.entries(), *self.surveys.glob("*.sqlite*")]
        return sum(f.stat().st_size for f in files if f.is_file())


class NullCache(Cache):
    """No cache: every stage is computed, nothing is written (``--no-cache``).

    Surveys then use a store in a temporary folder, removed with the object.
    """

    enabled = False

    def __init__(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="intercalate-nocache-")
        self.root = Path(self._tmp.name)
        self.objects = self.root / "objects"
        self.locks = self.root / "locks"
        self.surveys = self.root / "surveys"
        for d in (self.objects, self.locks, self.surveys):
            d.mkdir(parents=True, exist_ok=True)
        self.corrupt = []

    def __repr__(self) -> str:
        return "NullCache()"

    def has(self, key: str, *, verify: bool = True) -> bool:
        """Always False: nothing is cached."""
        return False

    def load(self, key: str) -> CacheEntry | None:
        """Always None: nothing is cached."""
        return None

    def store(self, key: str, value: Any, meta: Mapping | None = None) -> Path:
        """Write nothing; returns the path the entry would have."""
        return self.path(key)

    def get_or_compute(
        self, key: str, compute: Callable[[], Any], meta: Mapping | None = None
    ) -> tuple[Any, str]:
        """``(compute(), "computed")``: computed every time, never stored."""
        return compute(), "computed"


# ------------------------------------------------------------------------------------------


def _check_key(key: str) -> None:
    if not (
        isinstance(key, str)
        and len(key) == KEY_LENGTH
        and all(c in "0123456789abcdef" for c in key)
    ):
        raise ValueError(f"not a cache key: {key!r}")


def _plain_meta(meta: Mapping) -> dict:
    try:
        json.dumps(dict(meta), default=str)
        return dict(meta)
    except (TypeError, ValueError):  # pragma: no cover - defensive
        return {k: str(v) for k, v in meta.items()}


def _read_entry(path: Path, *, decode: bool) -> tuple[dict, Any]:
    try:
        with open(path, "rb") as fh:
            magic = fh.read(len(MAGIC))
            if magic != MAGIC:
                raise CorruptEntry(f"{path}: not a cache entry (bad header)")
            line = fh.readline()
            if not line.endswith(b"\n"):
                raise CorruptEntry(f"{path}: truncated header")
            try:
                head = json.loads(line)
            except ValueError as exc:
                raise CorruptEntry(f"{path}: unreadable header ({exc})") from None
            payload = fh.read()
    except OSError as exc:
        raise CorruptEntry(f"{path}: {exc}") from None
    if not isinstance(head, dict) or len(payload) != head.get("size"):
        raise CorruptEntry(
            f"{path}: payload has {len(payload)} bytes, header says "
            f"{head.get('size') if isinstance(head, dict) else '?'}"
        )
    if hashlib.sha256(payload).hexdigest() != head.get("sha256"):
        raise CorruptEntry(f"{path}: checksum mismatch")
    if not decode:
        return head, None
    try:
        return head, codec.loads(payload)
    except codec.CodecError as exc:
        raise CorruptEntry(f"{path}: {exc}") from None


def _fsync_dir(d: Path) -> None:
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)

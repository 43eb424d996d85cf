"""Canonical JSON, stable keys and checked option names, shared by every layer that keys data.

One versioning scheme for everything that stores or caches results: a result is found again
by :func:`stable_key` of what determines it (specs, settings, the task's versioned name, for
the scene cache also :func:`source_fingerprint`), so rows or stages computed otherwise are
never taken for these.

>>> stable_key({"kappa": 1}) == stable_key({"kappa": 1.0})
True
>>> check_keys({"K": 10, "tolerence": 1e-9}, ["K", "tolerance"], "accuracy")
Traceback (most recent call last):
...
ValueError: unknown accuracy key 'tolerence' (did you mean 'tolerance'?); known: K, tolerance
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
import math
from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "canonical_json",
    "check_keys",
    "plain",
    "source_fingerprint",
    "stable_key",
    "unknown_key_message",
]


def _canon(x: Any) -> Any:
    """Plain JSON data for ``x``, with equal values mapped to equal data.

    Mappings get sorted string keys, tuples become lists, numpy scalars and arrays become
    Python numbers and lists, and a float with an integral value becomes an int, so that
    ``{"kappa": 1}`` and ``{"kappa": 1.0}`` (which compare equal) hash equal.
    """
    if x is None or isinstance(x, (bool, str)):
        return x
    if isinstance(x, np.generic):
        return _canon(x.item())
    if isinstance(x, int):
        return int(x)
    if isinstance(x, float):
        if math.isfinite(x) and x.is_integer() and abs(x) < 2.0**53:
            return int(x)
        return float(x)
    if isinstance(x, Mapping):
        out = {}
        for k, v in x.items():
            if not isinstance(k, str):
                raise TypeError(f"keys must be strings to be hashed, got {k!r}")
            out[k] = _canon(v)
        return dict(sorted(out.items()))
    if isinstance(x, np.ndarray):
        return _canon(x.tolist())
    if isinstance(x, (list, tuple)):
        return [_canon(v) for v in x]
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return _canon(x.to_dict() if hasattr(x, "to_dict") else dataclasses.asdict(x))
    raise TypeError(f"cannot put a {type(x).__name__} into a survey key: {x!r}")


def canonical_json(obj: Any) -> str:
    """The canonical JSON text of ``obj``: sorted keys, no spaces, equal values equal text.

    Parameters
    ----------
    obj : any
        JSON-able data (numpy scalars and arrays, tuples and dataclasses with ``to_dict``
        allowed).

    Returns
    -------
    str

    Examples
    --------
    >>> canonical_json({"b": (1, 2.0), "a": np.float64(0.5)})
    '{"a":0.5,"b":[1,2]}'
    """
    return json.dumps(_canon(obj), sort_keys=True, separators=(",", ":"))


def stable_key(obj: Any, length: int = 16) -> str:
    """A stable hex key of ``obj``: the first ``length`` hex digits of SHA-256 of its
    canonical JSON. The same on every machine, Python version and run (unlike ``hash``).

    Parameters
    ----------
    obj : any
        JSON-able data, see :func:`canonical_json`.
    length : int
        Hex digits kept.

    Returns
    -------
    str

    Examples
    --------
    >>> len(stable_key({"a": 1}, length=8))
    8
    """
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:length]


def plain(x: Any) -> Any:
    """A JSON-able copy of ``x`` that keeps the user's types (for storage, not keys).

    Examples
    --------
    >>> plain({"a": np.arange(2), "b": (1, 2)})
    {'a': [0, 1], 'b': [1, 2]}
    """
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Mapping):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    return x


def unknown_key_message(key: str, known: Iterable[str], what: str = "") -> str:
    """One line naming an unknown key, the nearest known one (difflib) and the known keys.

    Parameters
    ----------
    key : str
        The unknown name.
    known : iterable of str
        The accepted names.
    what : str
        What the key belongs to, e.g. ``"survey setting"``.

    Returns
    -------
    str

    Examples
    --------
    >>> unknown_key_message("kapa", ["kappa", "p0"], "model parameter")
    "unknown model parameter key 'kapa' (did you mean 'kappa'?); known: kappa, p0"
    """
    known = sorted(known)
    lower = {k.lower(): k for k in known}
    hint = [lower[str(key).lower()]] if str(key).lower() in lower else []
    hint = hint or [lower[h] for h in difflib.get_close_matches(str(key).lower(), lower, n=1)]
    did = f" (did you mean {hint[0]!r}?)" if hint else ""
    label = f"{what} key" if what else "key"
    return f"unknown {label} {key!r}{did}; known: {', '.join(known)}"


def check_keys(given: Iterable[str], known: Iterable[str], what: str = "") -> None:
    """Raise ``ValueError`` for the first key of ``given`` that is not in ``known``.

    Parameters
    ----------
    given, known : iterable of str
    what : str
        What the keys belong to (for the message).

    Raises
    ------
    ValueError
        Naming the key and suggesting the nearest known one.
    """
    known = list(known)
    for k in given:
        if k not in known:
            raise ValueError(unknown_key_message(k, known, what))


@lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """SHA-256 (16 hex digits) of every ``.py`` file of the installed ``intercalate`` package.

    Computed once per process. Part of every scene cache key, so that an edit anywhere in the
    package (the minimiser, the energy, a stage) never reuses a result computed before it.

    Returns
    -------
    str
    """
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]

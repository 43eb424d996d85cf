"""Stage results as plain data: JSON for the structure, ``.npz`` for the arrays, no pickle.

The scene cache (:mod:`intercalate.scene.cache`) may be shared by every checkout of a user
or sit on a cluster's shared filesystem, so reading an entry must never run code from it.
:func:`dumps` turns a stage result into the bytes of one ``.npz`` archive (written with
``allow_pickle=False``): an array ``__tree__`` holding the JSON structure, and one array per
numeric (or string) numpy array in it. :func:`loads` reads it back with
``allow_pickle=False``; the only objects it builds are

* Python's plain values (None, bool, int, float, str, bytes, list, tuple, dict with any
  plain keys), numpy arrays and scalars;
* :class:`~intercalate.tissue.Tissue` and :class:`~intercalate.minimize.State` from their
  arrays;
* dataclasses defined in the ``intercalate`` package (fields set one by one: no
  ``__init__``, ``__setstate__`` or ``__reduce__`` runs).

Anything else is refused when writing (:class:`CodecError`: the result is then not cached)
and anything unexpected when reading (:class:`CodecError`: the entry counts as damaged and
is recomputed).

Examples
--------
>>> import numpy as np
>>> v = {"a": np.arange(3.0), ("k", 1): [1, None, "x"], 2.5: (True, float("nan"))}
>>> w = loads(dumps(v))
>>> w["a"].tolist(), w[("k", 1)], w[2.5][0]
([0.0, 1.0, 2.0], [1, None, 'x'], True)
"""

from __future__ import annotations

import dataclasses
import importlib
import io
import json
from typing import Any

import numpy as np

__all__ = ["CodecError", "dumps", "loads"]

#: Packages whose dataclasses may be rebuilt from an entry.
ALLOWED_PACKAGE = "intercalate"


class CodecError(ValueError):
    """A value that cannot be stored as plain data, or an entry that is not such data."""


def _name(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _encode(x: Any, arrays: list, memo: dict) -> Any:
    # memo: id -> (index, array) of the arrays written so far; an array shared by several
    # states is stored once and comes back shared, as pickle would have kept it
    if x is None or isinstance(x, (bool, str)):
        return x
    if isinstance(x, int) and not isinstance(x, bool):
        return x
    if isinstance(x, float):
        return x if np.isfinite(x) else {"$float": repr(x)}
    if isinstance(x, (bytes, bytearray)):
        arrays.append(np.frombuffer(bytes(x), dtype=np.uint8))
        return {"$bytes": len(arrays) - 1}
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "biufcUS" and not x.dtype.hasobject:
            if id(x) in memo:  # the same array again (shared cells)
                return {"$array": memo[id(x)][0]}
            arrays.append(np.ascontiguousarray(x))
            memo[id(x)] = (len(arrays) - 1, x)  # keeps x alive: its id stays its own
            return {"$array": len(arrays) - 1}
        return {"$objects": list(x.shape), "items": [_encode(v, arrays, memo) for v in x.ravel()]}
    if isinstance(x, np.generic):
        return {"$scalar": x.dtype.str, "value": _encode(x.item(), arrays, memo)}
    if isinstance(x, list):
        return [_encode(v, arrays, memo) for v in x]
    if isinstance(x, tuple):
        return {"$tuple": [_encode(v, arrays, memo) for v in x]}
    if isinstance(x, dict):
        return {
            "$dict": [[_encode(k, arrays, memo), _encode(v, arrays, memo)] for k, v in x.items()]
        }
    from ..minimize import State
    from ..tissue import Tissue

    if isinstance(x, Tissue):
        return {
            "$tissue": [
                _encode(x.vertices.copy(), arrays, memo),
                [_encode(np.asarray(c), arrays, memo) for c in x.cells],
                _encode(x.box.copy(), arrays, memo),
            ]
        }
    if isinstance(x, State):
        return {
            "$state": [
                _encode(x.x, arrays, memo),
                [_encode(np.asarray(c), arrays, memo) for c in x.cells],
                _encode(x.box, arrays, memo),
            ]
        }
    cls = type(x)
    if dataclasses.is_dataclass(x) and cls.__module__.split(".")[0] == ALLOWED_PACKAGE:
        fields = {f.name: _encode(getattr(x, f.name), arrays, memo) for f in dataclasses.fields(x)}
        return {"$dataclass": _name(cls), "fields": fields}
    raise CodecError(f"cannot store a {cls.__module__}.{cls.__qualname__} as plain data")


def _dataclass(name: str) -> type:
    module, _, qual = name.partition(":")
    if module.split(".")[0] != ALLOWED_PACKAGE or not qual:
        raise CodecError(f"an entry names a class outside {ALLOWED_PACKAGE}: {name!r}")
    try:
        obj: Any = importlib.import_module(module)
        for part in qual.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise CodecError(f"an entry names an unknown class {name!r} ({exc})") from None
    if not (isinstance(obj, type) and dataclasses.is_dataclass(obj)):
        raise CodecError(f"an entry names {name!r}, which is not a dataclass")
    return obj


def _decode(x: Any, arrays) -> Any:
    if x is None or isinstance(x, (bool, int, float, str)):
        return x
    if isinstance(x, list):
        return [_decode(v, arrays) for v in x]
    if not isinstance(x, dict) or len(x) == 0:
        raise CodecError(f"unexpected item in an entry: {x!r:.80}")
    if "$array" in x:
        return arrays[f"a{int(x['$array'])}"]
    if "$bytes" in x:
        return arrays[f"a{int(x['$bytes'])}"].tobytes()
    if "$float" in x:
        return float(x["$float"])
    if "$tuple" in x:
        return tuple(_decode(v, arrays) for v in x["$tuple"])
    if "$dict" in x:
        return {_decode(k, arrays): _decode(v, arrays) for k, v in x["$dict"]}
    if "$scalar" in x:
        return np.dtype(x["$scalar"]).type(_decode(x["value"], arrays))
    if "$objects" in x:
        items = [_decode(v, arrays) for v in x["items"]]
        out = np.empty(len(items), dtype=object)
        out[:] = items
        return out.reshape(x["$objects"])
    if "$tissue" in x:
        from ..tissue import Tissue

        v, cells, box = x["$tissue"]
        return Tissue(
            _decode(v, arrays),
            [_decode(c, arrays) for c in cells],
            _decode(box, arrays),
            validate=False,
        )
    if "$state" in x:
        from ..minimize import State

        v, cells, box = x["$state"]
        return State(_decode(v, arrays), [_decode(c, arrays) for c in cells], _decode(box, arrays))
    if "$dataclass" in x:
        cls = _dataclass(x["$dataclass"])
        names = {f.name for f in dataclasses.fields(cls)}
        fields = x["fields"]
        if set(fields) - names:
            raise CodecError(f"an entry gives {cls.__qualname__} unknown fields")
        obj = object.__new__(cls)
        for k, v in fields.items():
            object.__setattr__(obj, k, _decode(v, arrays))
        return obj
    raise CodecError(f"unexpected item in an entry: {x!r:.80}")


def dumps(value: Any) -> bytes:
    """The bytes of one ``.npz`` archive holding ``value`` (see the module docstring).

    Raises
    ------
    CodecError
        For a value that is not plain data.
    """
    arrays: list = []
    tree = _encode(value, arrays, {})
    text = json.dumps(tree, separators=(",", ":")).encode()
    buf = io.BytesIO()
    np.savez(
        buf,
        __tree__=np.frombuffer(text, dtype=np.uint8),
        **{f"a{i}": a for i, a in enumerate(arrays)},
    )
    return buf.getvalue()


def loads(data: bytes) -> Any:
    """The value of :func:`dumps` bytes, read with ``allow_pickle=False``.

    Raises
    ------
    CodecError
        For bytes that are not such an archive (damaged, foreign, or holding objects).
    """
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except Exception as exc:  # noqa: BLE001 - whatever numpy raises, it is not our data
        raise CodecError(f"not a plain-data entry ({type(exc).__name__}: {exc})") from None
    if "__tree__" not in arrays:
        raise CodecError("not a plain-data entry (no __tree__)")
    try:
        tree = json.loads(arrays.pop("__tree__").tobytes())
    except ValueError as exc:
        raise CodecError(f"unreadable structure ({exc})") from None
    try:
        return _decode(tree, arrays)
    except (KeyError, TypeError, ValueError) as exc:
        raise CodecError(f"damaged structure ({type(exc).__name__}: {exc})") from None

"""scene/codec.py: stage results round-trip as plain data (values, arrays bitwise, shared
arrays kept shared, tissues, the package's dataclasses), anything else is refused when
written, and an archive naming a class outside the package, or not an archive at all, is
refused when read (never executed)."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest

from intercalate.generate import voronoi_tissue
from intercalate.presets import PRESETS
from intercalate.scene.codec import CodecError, dumps, loads


def test_plain_values_round_trip_exactly():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(3, 4))
    v = {
        "a": a,
        "ints": np.arange(5, dtype=np.int32),
        "s": np.array(["x", "yz"]),
        ("k", 1): [1, None, "x", True, b"\x00\xff"],
        2.5: (float("inf"), float("nan"), -0.0),
        "scalar": np.float32(1.5),
        "objects": np.array([{"q": 1}, [2]], dtype=object),
    }
    w = loads(dumps(v))
    assert np.array_equal(w["a"], a) and w["a"].dtype == a.dtype
    assert w["ints"].dtype == np.int32 and w["s"].tolist() == ["x", "yz"]
    assert w[("k", 1)] == [1, None, "x", True, b"\x00\xff"]
    inf, nan, z = w[2.5]
    assert inf == math.inf and math.isnan(nan) and math.copysign(1, z) == -1
    assert w["scalar"].dtype == np.float32 and w["scalar"] == 1.5
    assert w["objects"].tolist() == [{"q": 1}, [2]]


def test_an_array_stored_twice_comes_back_shared():
    a = np.arange(4.0)
    w = loads(dumps([a, a, a.copy()]))
    assert w[0] is w[1] and w[2] is not w[0] and np.array_equal(w[2], a)


def test_tissues_and_package_dataclasses_round_trip():
    t = voronoi_tissue(9, seed=2)
    back = loads(dumps({"t": t, "acc": PRESETS["fast"]}))
    assert np.array_equal(back["t"].vertices, t.vertices)
    assert [list(c) for c in back["t"].cells] == [list(c) for c in t.cells]
    assert back["acc"] == PRESETS["fast"]


class Foreign:
    pass


@pytest.mark.parametrize("value", [Foreign(), {1, 2}, np.array([Foreign()], dtype=object)])
def test_what_is_not_plain_data_is_refused_when_written(value):
    with pytest.raises(CodecError, match="cannot store"):
        dumps({"x": value})


def _archive(tree) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, __tree__=np.frombuffer(json.dumps(tree).encode(), dtype=np.uint8))
    return buf.getvalue()


@pytest.mark.parametrize(
    "tree, match",
    [
        ({"$dataclass": "os:system", "fields": {}}, "outside intercalate"),
        ({"$dataclass": "intercalate.presets:Nothing", "fields": {}}, "unknown class"),
        ({"$dataclass": "intercalate.presets:resolve_accuracy", "fields": {}}, "not a dataclass"),
        ({"$dataclass": "intercalate.presets:Accuracy", "fields": {"evil": 1}}, "unknown fields"),
        ({"$what": 1}, "unexpected item"),
    ],
)
def test_an_archive_naming_anything_else_is_refused_when_read(tree, match):
    with pytest.raises(CodecError, match=match):
        loads(_archive(tree))


def test_bytes_that_are_no_archive_are_refused():
    with pytest.raises(CodecError, match="not a plain-data entry"):
        loads(b"\x80\x04K\x01.")  # a pickle
    buf = io.BytesIO()
    np.savez(buf, other=np.zeros(2))
    with pytest.raises(CodecError):
        loads(buf.getvalue())


def test_plain_data_entries_refuse_objects_and_foreign_classes():
    import io as _io

    from intercalate.scene import codec

    buf = _io.BytesIO()  # an .npz whose array is an object array (a pickle inside)
    np.savez(buf, __tree__=np.frombuffer(b'{"$array":0}', np.uint8), a0=np.array([{}], object))
    with pytest.raises(codec.CodecError):
        codec.loads(buf.getvalue())
    tree = b'{"$dataclass":"os:system","fields":{}}'
    buf = _io.BytesIO()
    np.savez(buf, __tree__=np.frombuffer(tree, np.uint8))
    with pytest.raises(codec.CodecError, match="outside intercalate"):
        codec.loads(buf.getvalue())
    with pytest.raises(codec.CodecError, match="cannot store"):
        codec.dumps({"f": open})
    from intercalate.generate import voronoi_tissue

    t = voronoi_tissue(16, seed=2)
    back = codec.loads(codec.dumps({"t": t, "n": np.int64(3), "b": b"\x00\x01"}))
    np.testing.assert_array_equal(back["t"].vertices, t.vertices)
    assert back["n"] == 3 and back["n"].dtype == np.int64 and back["b"] == b"\x00\x01"

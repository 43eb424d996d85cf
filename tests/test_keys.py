"""keys.py: canonical JSON (equal values give equal text), stable keys (SHA-256, the same in
another process), plain copies, unknown-key messages, and the source fingerprint (it changes
with any edit of a package file)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import subprocess
import sys

import numpy as np
import pytest

from intercalate import keys


def test_equal_values_give_equal_text():
    a = {"b": (1, 2.0), "a": np.float64(0.5), "k": 1.0}
    b = {"k": 1, "a": 0.5, "b": [np.int64(1), 2]}
    assert keys.canonical_json(a) == keys.canonical_json(b) == '{"a":0.5,"b":[1,2],"k":1}'
    assert keys.canonical_json({"x": np.arange(3)}) == '{"x":[0,1,2]}'
    # non-integral and huge floats stay floats; booleans are not numbers
    assert json.loads(keys.canonical_json({"x": 0.1, "y": 2.0**60, "z": True})) == {
        "x": 0.1,
        "y": 2.0**60,
        "z": True,
    }
    assert keys.canonical_json(True) != keys.canonical_json(1)


def test_dataclasses_hash_as_their_dict():
    @dataclasses.dataclass
    class P:
        k: float
        name: str

    assert keys.canonical_json(P(2.0, "a")) == '{"k":2,"name":"a"}'


@pytest.mark.parametrize("bad", [{1: "a"}, {"a": object()}, {1.5, 2.5}])
def test_what_cannot_be_keyed_is_refused(bad):
    with pytest.raises(TypeError):
        keys.canonical_json(bad)


def test_stable_key_is_sha256_of_the_canonical_text_in_any_process():
    obj = {"tissue": {"n_cells": 64, "seed": 1}, "p0": 3.8}
    want = hashlib.sha256(keys.canonical_json(obj).encode()).hexdigest()
    assert keys.stable_key(obj) == want[:16] and keys.stable_key(obj, length=40) == want[:40]
    code = (
        "from intercalate.keys import stable_key;"
        "print(stable_key({'p0': 3.8, 'tissue': {'seed': 1, 'n_cells': 64.0}}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == keys.stable_key(obj)


def test_plain_keeps_types_but_makes_json():
    p = keys.plain({"a": np.arange(2), "b": (1, 2.5), "c": np.float32(1.5), 3: "x"})
    assert p == {"a": [0, 1], "b": [1, 2.5], "c": 1.5, "3": "x"}
    assert type(p["b"][0]) is int and json.dumps(p)


def test_unknown_keys_name_the_nearest_one():
    msg = keys.unknown_key_message("kapa", ["p0", "kappa"], "model parameter")
    assert msg == "unknown model parameter key 'kapa' (did you mean 'kappa'?); known: kappa, p0"
    assert "did you mean" not in keys.unknown_key_message("zzz", ["kappa"])
    keys.check_keys(["kappa"], ["kappa", "p0"])
    with pytest.raises(ValueError, match="'tolerence' .*did you mean 'tolerance'"):
        keys.check_keys(["K", "tolerence"], ["K", "tolerance"], "accuracy")


def test_the_source_fingerprint_covers_every_package_file(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "keys.py").write_text(open(keys.__file__).read())
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")

    def fingerprint():
        code = (
            "import importlib.util, sys;"
            f"s = importlib.util.spec_from_file_location('k', {str(pkg / 'keys.py')!r});"
            "m = importlib.util.module_from_spec(s); s.loader.exec_module(m);"
            "print(m.source_fingerprint())"
        )
        return subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        ).stdout.strip()

    f0 = fingerprint()
    assert len(f0) == 16 and fingerprint() == f0
    (pkg / "sub" / "b.py").write_text("y = 3\n")  # an edit in a subpackage
    f1 = fingerprint()
    assert f1 != f0
    (pkg / "c.txt").write_text("not python")  # other files do not count
    assert fingerprint() == f1
    assert keys.source_fingerprint() == keys.source_fingerprint()  # once per process

"""The value checks of the scene schema (`intercalate.scene.validators`)."""

from __future__ import annotations

import math

import pytest

from intercalate.scene.validators import (
    REQUIRED,
    Invalid,
    Key,
    Problem,
    SceneError,
    v_accuracy,
    v_bool,
    v_choice,
    v_edges,
    v_float,
    v_int,
    v_list,
    v_pair,
)


def test_numbers_are_typed_and_ranged():
    check = v_int(4, 10)
    assert check(4) == 4 and check.doc == "integer >= 4, <= 10"
    for bad, phrase in ((True, "(a boolean)"), (4.0, "(a float)"), (3, ">= 4"), (11, "<= 10")):
        with pytest.raises(Invalid, match=phrase.replace("(", r"\(").replace(")", r"\)")):
            check(bad)
    pos = v_float(0.0, lo_open=True)
    assert pos(2) == 2.0 and isinstance(pos(2), float)
    for bad in (0.0, -1.0, math.inf, math.nan, "1"):
        with pytest.raises(Invalid):
            pos(bad)
    with pytest.raises(Invalid, match="true or false"):
        v_bool()(1)


def test_a_choice_suggests_the_nearest():
    check = v_choice("rsa", "poisson", "honeycomb")
    assert check("rsa") == "rsa"
    with pytest.raises(Invalid, match='did you mean "poisson"'):
        check("poison")


def test_lists_and_pairs_name_the_entry():
    check = v_list(v_int(0), unique=True)
    assert check([1, 2]) == [1, 2]
    with pytest.raises(Invalid, match="entry 2: must be >= 0"):
        check([1, -1])
    with pytest.raises(Invalid, match="must be different"):
        check([1, 1])
    with pytest.raises(Invalid, match="at least 1 entry"):
        check([])
    with pytest.raises(Invalid, match="low < high"):
        v_pair(v_float(), increasing=True)([2.0, 1.0])


def test_edges_and_accuracy():
    check = v_edges()
    assert check("all") == "all" and check(3) == 3 and check([[1, 2], 5]) == [[1, 2], 5]
    with pytest.raises(Invalid, match="must differ"):
        check([[2, 2]])
    with pytest.raises(Invalid):
        v_edges(allow_all=False)("all")
    acc = v_accuracy()({"preset": "fast", "K": 12})
    assert acc.K == 12 and acc.name == "fast+custom"
    with pytest.raises(Invalid, match="unknown preset"):
        v_accuracy()("quick")
    with pytest.raises(Invalid, match="must be >= 1"):
        v_accuracy()({"K": 0})


def test_keys_and_errors():
    assert Key(v_int(), REQUIRED).required and not Key(v_int(), 3).required
    err = SceneError([Problem("tissue.cells", "must be >= 4", 2, "a.toml"), Problem("x", "y")])
    assert "invalid scene <scene> (2 problems)" in str(err)
    assert "a.toml:2: tissue.cells: must be >= 4" in str(err)
    assert err.keys == ["tissue.cells", "x"]

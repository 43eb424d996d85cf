"""intercalate.scene.stages.base: a stage's Result and Context, the model parameters of a
scene's effects, and the helpers that turn values into file bytes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from intercalate.recipe import ModelSpec
from intercalate.scene import load_scene, parse_scene
from intercalate.scene.stages.base import (
    Context,
    Result,
    finite_or_none,
    json_bytes,
    jsonable,
    model_params,
    png,
    read_dir,
)


def test_model_params_of_each_effect_and_none_without_them():
    assert model_params({}) == {"area_k": None, "kappa": None}
    effects = {
        "area_elasticity": {"k": 2, "a0": 1.5},
        "perimeter_elasticity": {"kappa": 1, "p0": 3.7},
        "line_tension": {"gamma": "0.25"},
        "preferred_area_variation": {"spread": 0.1},
    }
    p = model_params(effects)
    assert p == {"area_k": 2.0, "a0": 1.5, "kappa": 1.0, "p0": 3.7, "gamma": 0.25, "a0_spread": 0.1}
    assert all(type(v) is float for v in p.values())
    only_perimeter = model_params({"perimeter_elasticity": {"kappa": 0.5, "p0": 3.9}})
    assert only_perimeter == {"area_k": None, "kappa": 0.5, "p0": 3.9}


def test_result_and_context_defaults_are_not_shared():
    a, b = Result(), Result()
    a.files["x.csv"] = b"1"
    a.notes.append("small sample")
    assert b.files == {} and b.notes == [] and b.value is None and b.kind == ""
    ctx = Context()
    assert ctx.survey_store() is None and ctx.sweep_store() is None
    assert ctx.chunk_size == 8 and ctx.progress is True and ctx.jobs is None
    got = []
    assert Context(log=got.append).log("hello") is None and got == ["hello"]


def test_json_bytes_are_sorted_indented_and_take_numpy_values():
    raw = json_bytes({"b": np.float64(0.5), "a": np.arange(3), "c": np.int64(7)})
    assert raw.endswith(b"\n")
    text = raw.decode()
    assert text.index('"a"') < text.index('"b"') < text.index('"c"')
    assert json.loads(text) == {"a": [0, 1, 2], "b": 0.5, "c": 7}
    assert jsonable(np.int32(4)) == 4 and type(jsonable(np.int32(4))) is int
    assert jsonable(np.array([[1.0, 2.0]])) == [[1.0, 2.0]]
    assert jsonable(object) == str(object)


@pytest.mark.parametrize(
    ("x", "expected"),
    [
        (1, 1.0),
        ("2.5", 2.5),
        (np.float32(0.25), 0.25),
        (math.inf, None),
        (math.nan, None),
        (None, None),
        ("abc", None),
        (-0.0, 0.0),
    ],
)
def test_finite_or_none(x, expected):
    assert finite_or_none(x) == expected


def test_read_dir_prefixes_relative_posix_paths(tmp_path):
    (tmp_path / "sub" / "deeper").mkdir(parents=True)
    (tmp_path / "a.txt").write_bytes(b"A")
    (tmp_path / "sub" / "deeper" / "b.bin").write_bytes(b"\x00B")
    assert read_dir(tmp_path, "paraview") == {
        "paraview/a.txt": b"A",
        "paraview/sub/deeper/b.bin": b"\x00B",
    }
    assert read_dir(tmp_path / "sub" / "deeper", "x") == {"x/b.bin": b"\x00B"}


def test_png_of_a_figure_is_a_png():
    from intercalate.render.figures.common import new_figure

    fig = new_figure((2.0, 1.0))
    fig.subplots().plot([0, 1], [1, 0])
    data = png(fig, dpi=50)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (100, 50)


def build_model(params, n_cells, seed):
    return ModelSpec.from_params(params).model(n_cells, seed)


def test_effects_map_onto_energy_terms():
    s = parse_scene("""
        [tissue]
        cells = 16
        [effects]
        area_elasticity = { k = 2.0 }
        line_tension = { gamma = 0.1 }
        preferred_area_variation = { spread = 0.2 }
        [outputs]
        trace = true
    """)
    mp = model_params(s.effects)
    assert mp == {"area_k": 2.0, "a0": 1.0, "kappa": None, "gamma": 0.1, "a0_spread": 0.2}
    m = build_model(mp, 16, 1)
    assert [type(t).__name__ for t in m.terms] == ["AreaElasticity", "LineTension"]
    a0 = m.terms[0].a0
    assert a0.shape == (16,) and abs(a0.mean() - 1) < 1e-12 and a0.std() > 0.05
    plain = build_model(model_params(load_scene("paper").effects), 64, 1)
    assert [type(t).__name__ for t in plain.terms] == ["AreaElasticity", "PerimeterElasticity"]

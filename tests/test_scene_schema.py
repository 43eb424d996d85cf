"""intercalate.scene.schema: what may be swept, the constants that are defaults of keys, the
generated reference tables, and the reading functions still importable from here."""

from __future__ import annotations

import re
import textwrap

import pytest

from intercalate.scene import reading
from intercalate.scene import schema as S


def test_the_scene_reference_lists_the_new_keys():
    from intercalate.scene.schema import schema_markdown

    md = schema_markdown()
    assert "edges_per_tissue" in md and "| `store` |" in textwrap.dedent(md)


def test_sweepable_keys_are_the_tissue_scalars_and_scalar_effect_keys():
    assert S.sweepable_key(("tissue", "cells")) is S.SCHEMA["tissue"]["cells"]
    assert S.sweepable_key(("tissue", "packing_fraction")) is S.SCHEMA["tissue"]["packing_fraction"]
    p0 = S.SCHEMA["effects"]["perimeter_elasticity"].keys["p0"]
    assert S.sweepable_key(("effects", "perimeter_elasticity", "p0")) is p0
    assert p0.default == 3.722
    for path in [
        ("tissue", "seed"),  # not a swept scalar
        ("tissue", "method"),
        ("effects", "noise", "x"),  # an array of values
        ("effects", "perimeter_elasticity", "nope"),
        ("effects", "nope", "p0"),
        ("effects", "perimeter_elasticity"),
        ("outputs", "trace"),
    ]:
        assert S.sweepable_key(path) is None, path


def test_constants_are_the_defaults_and_the_names_of_the_schema():
    effects, outputs = S.SCHEMA["effects"], S.SCHEMA["outputs"]
    assert effects["noise"].keys["x"].default == list(S.DEFAULT_X)
    assert effects["directed_motion"].keys["b"].default == list(S.DEFAULT_B)
    assert set(S.ENERGY_EFFECTS) <= set(effects)
    assert set(S.MIGRATION_OUTPUTS) <= set(outputs)


def test_schema_markdown_has_a_table_per_section_and_a_row_per_key():
    md = S.schema_markdown()
    heads = re.findall(r"^\*\*\[(\w+)\]\*\*$", md, flags=re.M)
    assert heads == list(S.SCHEMA)
    for sec, keys in S.SCHEMA.items():
        block = md.split(f"**[{sec}]**")[1].split("**[")[0]
        rows = [ln for ln in block.splitlines() if ln.startswith("| `")]
        assert [ln.split("`")[1] for ln in rows] == list(keys), sec
    assert "| `cells` | integer" in md and "| 64 | number of cells" in md
    assert "| `line_tension` | table | off |" in md  # a switch that needs its table
    assert "| `area_elasticity` | true / table | off |" in md
    assert "`gamma` (required)" in md


def test_presets_markdown_is_one_row_per_preset_of_equal_width():
    from intercalate.presets import PRESETS

    lines = S.presets_markdown().splitlines()
    assert len(lines) == 2 + len(PRESETS)
    assert {ln.count("|") for ln in lines} == {9}
    for name, ln in zip(PRESETS, lines[2:], strict=True):
        cells = [c.strip() for c in ln.strip("|").split("|")]
        assert cells[0] == f"`{name}`" and cells[1] == str(PRESETS[name].K)
        assert float(cells[2]) == pytest.approx(PRESETS[name].tolerance, rel=1e-5)


def test_reading_functions_are_reachable_from_here_and_other_names_are_not():
    for name in ("builtin_scene_path", "builtin_scenes", "load_scene", "parse_scene"):
        assert getattr(S, name) is getattr(reading, name)
    with pytest.raises(AttributeError, match="'intercalate.scene.schema' has no attribute 'nope'"):
        S.nope  # noqa: B018


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("0", "must be > 0, got 0"),
        ("-0.01", "must be > 0, got -0.01"),
        ("1", "must be < 1, got 1"),
        ("1.5", "must be < 1, got 1.5"),
        ("true", "must be a number, got true (a boolean)"),
        ('"0.01"', 'must be a number, got "0.01" (a string)'),
    ],
)
def test_a_bad_local_rtol_is_one_problem_naming_the_key_and_line(value, message):
    text = f'[scene]\naccuracy = "fast"\nlocal_rtol = {value}\n'
    with pytest.raises(S.SceneError) as err:
        reading.parse_scene(text)
    assert err.value.keys == ["scene.local_rtol"]
    assert str(err.value.problems[0]) == f"<string>:3: scene.local_rtol: {message}"


def test_local_rtol_is_read_and_absent_means_the_whole_tissue():
    s = reading.parse_scene("[scene]\nlocal_rtol = 0.005\n")
    assert s.local_rtol == 0.005 and s.to_dict()["scene"]["local_rtol"] == 0.005
    assert reading.parse_scene("[scene]\n").local_rtol is None
    assert "| `local_rtol` |" in S.schema_markdown()

"""cli/options.py: the options the subcommands share, parsed into the recipe's objects (the
accuracy is the preset with the options on it; the spec is the recipe's), and the small
parsers (int lists with ranges, NAME=VALUES pairs) with one clear error each."""

from __future__ import annotations

import argparse

import pytest

from intercalate.cli.options import (
    accuracy_of,
    int_list,
    key_values,
    model_args,
    parse_value,
    path_args,
    spec_of,
    tissue_args,
)
from intercalate.presets import PRESETS
from intercalate.recipe import TissueSpec


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser()
    model_args(p)
    tissue_args(p)
    path_args(p)
    return p


def test_no_options_are_the_default_preset_and_the_paper_tissue():
    args = parser().parse_args([])
    assert accuracy_of(args) == PRESETS["default"]
    assert spec_of(args) == TissueSpec(64, seed=1, params={"kappa": 1.0, "p0": 3.722})


def test_options_change_the_preset_field_by_field():
    args = parser().parse_args(["--accuracy", "fast", "-K", "12", "--minimizer", "fire"])
    acc = accuracy_of(args)
    assert (acc.K, acc.tolerance, acc.method) == (12, PRESETS["fast"].tolerance, "fire")
    assert acc.name == "fast+custom"
    spec = spec_of(parser().parse_args(["--cells", "36", "--seed", "4", "--p0", "3.8"]))
    assert (spec.n_cells, spec.seed, spec.params["p0"]) == (36, 4, 3.8)


def test_an_unknown_preset_is_an_error_naming_the_presets():
    with pytest.raises(ValueError, match="unknown accuracy preset 'fastest'"):
        accuracy_of(parser().parse_args(["--accuracy", "fastest"]))


@pytest.mark.parametrize(
    "text, want", [("1-3", [1, 2, 3]), ("0,3,5-7", [0, 3, 5, 6, 7]), (" 4 ,", [4]), ("2-2", [2])]
)
def test_int_lists(text, want):
    assert int_list(text) == want


@pytest.mark.parametrize(
    "text, match",
    [("a", "'a' is not a whole number"), ("5-1", "empty"), (",", "no values"), ("1-x", "1-x")],
)
def test_bad_int_lists_name_the_option(text, match):
    with pytest.raises(ValueError, match=f"--seeds: .*{match}"):
        int_list(text, "--seeds")


def test_values_are_json_else_text():
    assert [parse_value(t) for t in ("20", "1e-9", "true", "fast", "[1, 2]")] == [
        20,
        1e-9,
        True,
        "fast",
        [1, 2],
    ]
    assert key_values(["K=20", "p0=3.7,3.8", "m=fire"]) == {
        "K": [20],
        "p0": [3.7, 3.8],
        "m": ["fire"],
    }
    assert key_values(None) == {}
    with pytest.raises(SystemExit, match="expected NAME=VALUE, got 'K20'"):
        key_values(["K20"])

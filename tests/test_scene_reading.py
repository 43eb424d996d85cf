"""Reading scenes (`intercalate.scene.reading`): every bad scene has its own message, with
key and line; overrides; the line of every key in the TOML text."""

from __future__ import annotations

import textwrap

import pytest

from intercalate.scene import SceneError, load_scene, parse_scene
from intercalate.scene.reading import key_lines, parse_override


def test_parse_override_reads_toml_values_and_bare_words():
    assert parse_override("tissue.cells=16") == ("tissue.cells", 16)
    assert parse_override("scene.accuracy = fast") == ("scene.accuracy", "fast")
    assert parse_override("tissue.seeds=[1, 2]") == ("tissue.seeds", [1, 2])
    with pytest.raises(SceneError, match="KEY=VALUE"):
        parse_override("tissue.cells")


# ------------------------------------------------------------------------------------------
# validation: every bad scene has its own message, with key and line
# ------------------------------------------------------------------------------------------

BAD = [
    ("[tissue]\ncels = 16\n", "tissue.cels", 2, "unknown key 'cels'", "did you mean 'cells'"),
    ("[tisue]\ncells = 16\n", "tisue", 1, "unknown key 'tisue'", "did you mean 'tissue'"),
    ('[tissue]\ncells = "16"\n', "tissue.cells", 2, "must be an integer", '"16" (a string)'),
    ("[tissue]\ncells = 16.0\n", "tissue.cells", 2, "must be an integer", "(a float)"),
    ("[tissue]\ncells = 2\n", "tissue.cells", 2, "must be >= 4", "got 2"),
    ("[tissue]\nseed = 1\nseeds = [1, 2]\n", "tissue.seeds", 3, "seed or seeds", "not both"),
    ("[tissue]\nseeds = [1, 1]\n", "tissue.seeds", 2, "must be different", ""),
    ('[tissue]\nmethod = "voronoi"\n', "tissue.method", 2, "must be one of", '"rsa"'),
    ('[tissue]\nmethod = "honeycomb"\ncells = 20\n', "tissue.cells", 3, "honeycomb", "ny even"),
    ("[tissue]\npacking_fraction = 0.6\n", "tissue.packing_fraction", 2, "must be < 0.547", ""),
    ('[tissue]\nmesh = "missing.vtu"\n', "tissue.mesh", 2, "no such file", "missing.vtu"),
    (
        "[effects]\nline_tensoin = { gamma = 0.1 }\n",
        "effects.line_tensoin",
        2,
        "unknown key",
        "did you mean 'line_tension'",
    ),
    ("[effects]\nline_tension = true\n", "effects.line_tension", 2, "true is not enough", "gamma"),
    (
        "[effects]\nperimeter_elasticity = { kappa = -1.0 }\n",
        "effects.perimeter_elasticity.kappa",
        2,
        "must be >= 0",
        "got -1",
    ),
    (
        "[effects]\narea_elasticity = 1\n",
        "effects.area_elasticity",
        2,
        "must be true, false or a table",
        "(an integer)",
    ),
    (
        "[effects]\nperimeter_elasticity = true\npreferred_area_variation = { spread = 0.1 }\n",
        "effects.preferred_area_variation",
        3,
        "needs area_elasticity",
        "",
    ),
    (
        "[effects.preferred_area_variation]\nspread = 0.9\n",
        "effects.preferred_area_variation.spread",
        2,
        "must be <= 0.5",
        "",
    ),
    ("[outputs]\ntrace = true\n", "outputs.trace", 2, "needs a tissue", "area_elasticity"),
    (
        "[effects]\nline_tension = { gamma = 0.1 }\n[outputs]\ntrace = true\n",
        "effects.line_tension",
        2,
        "line tension alone",
        "add area_elasticity",
    ),
    (
        "[outputs]\ntrap_correlation = true\n",
        "outputs.trap_correlation",
        2,
        "needs the noise effect",
        "[effects]",
    ),
    (
        "[effects]\nnoise = { x = [0.9, 1.5] }\n[outputs]\ntrap_correlation = true\n",
        "effects.noise.x",
        2,
        "stationary only for x > 1",
        "",
    ),
    (
        "[effects]\nnoise = true\n[outputs]\ntau_contour = true\n",
        "outputs.tau_contour",
        4,
        "needs the directed_motion effect",
        "",
    ),
    (
        "[effects]\nnoise = true\n[outputs]\nwalks = { b = 0.1 }\n",
        "outputs.walks.b",
        4,
        "b > 0 is directed motion",
        "",
    ),
    ('[scene]\naccuracy = "ultra"\n', "scene.accuracy", 2, 'unknown preset "ultra"', '"fast"'),
    ("[scene]\naccuracy = { K = 10 }\n", "scene.accuracy", 2, "needs K and tolerance", "tolerance"),
    ("[scene]\naccuracy = { K = 0, tolerance = 1e-9 }\n", "scene.accuracy", 2, "must be >= 1", ""),
    (
        "[tissue]\ncells = 16\n[transitions]\nedges = 99\n",
        "transitions.edges",
        4,
        "edge 99 is not in a tissue of 16 cells",
        "0..47",
    ),
    (
        '[transitions]\nedges = "shortst"\n',
        "transitions.edges",
        2,
        "must be one of",
        'did you mean "shortest"',
    ),
    ("[transitions]\npath = [3, 3]\n", "transitions.path", 2, "must differ", ""),
    (
        "[tissue]\nseeds = [1, 2]\n[transitions]\npath_seed = 3\n",
        "transitions.path_seed",
        4,
        "must be one of the tissue's seeds",
        "[1, 2]",
    ),
    (
        "[effects]\narea_elasticity = true\n[outputs.render]\nfsp = 8\n",
        "outputs.render.fsp",
        4,
        "unknown key 'fsp'",
        "did you mean 'fps'",
    ),
    (
        "[effects]\narea_elasticity = true\n[outputs]\nrender = { size = [640] }\n",
        "outputs.render.size",
        4,
        "at least 2 entries",
        "",
    ),
    (
        "[effects]\narea_elasticity = true\n[outputs]\nparaview = { path = false, tissues = "
        "false }\n",
        "outputs.paraview",
        4,
        "nothing to export",
        "",
    ),
    ('[run]\nscheduler = "localhost:8786"\n', "run.scheduler", 2, "scheduler address", "tcp://"),
    ("[run]\njobs = 0\n", "run.jobs", 2, "must be >= 1", ""),
    (
        "[effects]\narea_elasticity = true\n[sweep]\nparameter = "
        '"effects.perimeter_elasticity.p0"\nvalues = [3.7]\n',
        "sweep.parameter",
        4,
        "is not enabled",
        "perimeter_elasticity",
    ),
    (
        '[effects]\narea_elasticity = true\n[sweep]\nparameter = "tissue.seeds"\nvalues = [1]\n',
        "sweep.parameter",
        4,
        "not a scalar key",
        "effects.perimeter_elasticity.p0",
    ),
    (
        "[effects]\narea_elasticity = true\nperimeter_elasticity = true\n[sweep]\nparameter = "
        '"effects.perimeter_elasticity.p0"\nvalues = [3.7, "x"]\n',
        "sweep.values",
        6,
        "entry 2",
        "must be a number",
    ),
    (
        "[effects]\narea_elasticity = true\n[outputs]\nsweep = true\n",
        "outputs.sweep",
        4,
        "needs a [sweep] section",
        "",
    ),
    ("[tissue]\ncells = = 3\n", "", 2, "not valid TOML", "line 2"),
]


@pytest.mark.parametrize(
    "text, key, line, phrase, hint", BAD, ids=[b[1] + ":" + b[3][:20] for b in BAD]
)
def test_bad_scene_gives_its_own_clear_message(text, key, line, phrase, hint):
    with pytest.raises(SceneError) as err:
        parse_scene(text, source="bad.toml")
    probs = [p for p in err.value.problems if p.key == key and phrase in p.message]
    assert probs, str(err.value)
    assert probs[0].line == line, str(err.value)
    msg = str(err.value)
    assert f"bad.toml:{line}:" in msg and hint in msg


def test_all_problems_are_reported_at_once():
    with pytest.raises(SceneError) as err:
        parse_scene("[tissue]\ncells = 2\nmethod = 3\nfoo = 1\n", source="s.toml")
    assert sorted(err.value.keys) == ["tissue.cells", "tissue.foo", "tissue.method"]
    assert "(3 problems)" in str(err.value)


def test_overrides_are_validated_and_named():
    s = load_scene("paper", overrides={"tissue.cells": 16, "tissue.seeds": [3]})
    assert s.tissue["cells"] == 16 and s.seeds == [3]
    with pytest.raises(SceneError) as err:
        load_scene("paper", overrides={"tissue.cells": "many"})
    assert "override: tissue.cells: must be an integer" in str(err.value)
    with pytest.raises(SceneError, match="no scene file"):
        load_scene("no_such_scene")


def test_key_lines_finds_headers_dotted_and_inline_keys():
    text = textwrap.dedent('''\
        # comment
        [scene]
        description = """two
        lines = not a key"""
        accuracy = { K = 4, tolerance = 1e-7 }

        [tissue]
        seeds = [
          1, 2,
        ]
        cells = 16   # trailing comment
        [outputs.render]
        fps = 8
        [effects]
        perimeter_elasticity.p0 = 3.8
        "area_elasticity" = { k = 1.0 }
    ''')
    lines = key_lines(text)
    assert lines[("scene", "description")] == 3
    assert ("scene", "lines") not in lines
    assert lines[("scene", "accuracy", "tolerance")] == 5
    assert lines[("tissue", "seeds")] == 8 and lines[("tissue", "cells")] == 11
    assert lines[("outputs", "render")] == 12 and lines[("outputs", "render", "fps")] == 13
    assert lines[("effects", "perimeter_elasticity", "p0")] == 15
    assert lines[("effects", "area_elasticity", "k")] == 16

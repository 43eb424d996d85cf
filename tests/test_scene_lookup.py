"""Reading a scene's results back from the cache (intercalate.scene.lookup)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from intercalate.scene import Cache, NullCache, lookup, parse_scene, run_scene

PATH_SCENE = """
[scene]
accuracy = { K = 4, tolerance = 1e-7 }
[tissue]
cells = 16
seed = 3
[effects]
area_elasticity = true
perimeter_elasticity = { kappa = 1.0, p0 = 3.722 }
[transitions]
path = "longest"
[outputs]
trace = true
"""


def test_nothing_cached_gives_nothing_and_computes_nothing(tmp_path):
    cache = Cache(tmp_path / "c")
    assert lookup.cached_results("path", parse_scene(PATH_SCENE), cache) == []
    assert cache.entries() == []  # looking up wrote nothing
    assert lookup.cached_results("survey", "paper", NullCache()) == []


def test_cached_results_are_the_run_s_results(tmp_path):
    cache = Cache(tmp_path / "c")
    run = run_scene(
        parse_scene(PATH_SCENE), out=tmp_path / "out", cache=cache, jobs=1, progress=False
    )
    assert run.exit_code == 0
    n_entries = len(cache.entries())
    (path,) = lookup.cached_results("path", parse_scene(PATH_SCENE), cache)
    (tissue,) = lookup.cached_results("tissue", parse_scene(PATH_SCENE), cache)
    assert path.kind == "path" and tissue.kind == "tissue"
    assert len(cache.entries()) == n_entries
    # another scene (other physics) has other keys: nothing of it is cached
    other = PATH_SCENE.replace("p0 = 3.722", "p0 = 3.7")
    assert lookup.cached_results("path", parse_scene(other), cache) == []


def test_paper_survey_table_is_none_without_a_cache(tmp_path):
    assert lookup.paper_survey_table(6, cache=Cache(tmp_path / "empty")) is None
    assert lookup.paper_survey_table(2, cache=Cache(tmp_path / "empty")) is None


def test_gallery_table_prefers_the_cache_unless_a_store_is_named(monkeypatch, capsys):
    cached = {"du": np.array([0.1, 0.2])}
    own = {"du": np.array([0.3])}
    cfg = SimpleNamespace(n_tissues=6, store="out/surveys/paper6.sqlite", table=lambda: own)
    monkeypatch.setattr(lookup, "paper_survey_table", lambda n: cached if n == 6 else None)
    assert lookup.gallery_survey_table(cfg, environ={}) is cached
    assert "scene cache" in capsys.readouterr().out
    assert lookup.gallery_survey_table(cfg, environ={"INTERCALATE_STORE": "x.sqlite"}) is own
    cfg.n_tissues = 3  # not in the cache: the script's own store
    assert lookup.gallery_survey_table(cfg, environ={}) is own
    assert "computed there when missing" in capsys.readouterr().out

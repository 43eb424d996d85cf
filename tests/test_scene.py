"""Scenes: the planner (what runs, counted), the cache in runs (hits, a damaged stage entry,
concurrent runs), the example scenes at small size, and the passive-T1 effect. The cache's own
tests are in test_scene_cache.py, the heartbeat in test_scene_run.py."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from intercalate.recipe import ModelSpec, SurveySettings
from intercalate.scene import (
    Cache,
    SceneError,
    builtin_scenes,
    load_scene,
    parse_scene,
    plan,
    run_scene,
)


def build_model(params, n_cells, seed):
    return ModelSpec.from_params(params).model(n_cells, seed)


ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "src" / "intercalate" / "data" / "scenes"

#: Small versions of the example scenes (16-cell tissues, K = 4, coarse figures).
SMALL_COMMON = {"scene.accuracy": {"K": 4, "tolerance": 1e-7}}
SMALL = {
    "paper": {
        "tissue.cells": 16,
        "tissue.seeds": [1, 2],
        "outputs.barrier_statistics.n_boot": 40,
        "outputs.barrier_statistics.n_sim": 10,
        "outputs.walks.tracks": 8,
        "outputs.walks.frames": 200,
        "outputs.tau_contour.resolution": [3, 2],
        "outputs.caging_time.points": 3,
        "outputs.caging_time.inset": False,
        "outputs.trap_correlation.kmc": 0,
        "outputs.trap_correlation.points": 20,
        "outputs.render.size": [240, 135],
        "effects.directed_motion.b": [0.01],
    },
    "t1_talk": {"tissue.cells": 16, "outputs.render.size": [240, 135]},
    "paraview": {"tissue.cells": 16},
    "p0_sweep": {
        "tissue.cells": 16,
        "tissue.seeds": [1],
        "sweep.values": [3.7, 3.8],
        "outputs.barrier_statistics.n_boot": 20,
        "outputs.barrier_statistics.n_sim": 10,
    },
    "trap_only": {
        "outputs.caging_time.points": 3,
        "outputs.caging_time.inset": False,
        "outputs.trap_correlation.points": 20,
        "effects.directed_motion.b": [0.01],
    },
}

#: A scene of one 16-cell T1 path (no rendering).
TRACE = """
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

#: Every barrier of two 16-cell tissues, and their statistics.
STATS = """
[scene]
accuracy = {{ K = 4, tolerance = 1e-7 }}
[tissue]
cells = 16
seeds = [1, 2]
[effects]
area_elasticity = true
perimeter_elasticity = true
{extra}
[outputs]
barrier_statistics = {{ n_boot = 20, n_sim = 10, lengths = false, bins = {bins} }}
"""


@pytest.fixture(autouse=True)
def _fewer_lr_samples(monkeypatch):
    """``analysis.paper.paper_numbers`` calibrates its likelihood-ratio test with 200
    synthetic samples (about 2 s per path set) and takes no argument for it: use 10 here."""
    import functools

    import intercalate.analysis.paper as paper

    monkeypatch.setattr(
        paper, "analyze_barriers", functools.partial(paper.analyze_barriers, n_sim_lr=10)
    )


def small(name: str) -> dict:
    return {**SMALL_COMMON, **SMALL[name]}


def run(scene, tmp_path, cache, **kw):
    kw.setdefault("jobs", 1)
    kw.setdefault("progress", False)
    return run_scene(scene, out=tmp_path / "out", cache=cache, **kw)


# ------------------------------------------------------------------------------------------
# example scenes
# ------------------------------------------------------------------------------------------


def test_the_scenes_are_kept_once_as_package_data():
    pkg = sorted(p.name for p in PKG.glob("*.toml"))
    assert {
        "paper.toml",
        "t1_talk.toml",
        "paraview.toml",
        "p0_sweep.toml",
        "trap_only.toml",
    } <= set(pkg)
    assert not (ROOT / "data" / "scenes").exists()
    assert sorted(builtin_scenes()) == [n[:-5] for n in pkg]


@pytest.mark.parametrize("name", sorted(SMALL))
def test_each_example_scene_validates(name):
    s = load_scene(PKG / f"{name}.toml")
    assert s.name == name and s.outputs
    p = plan(s, cache=False)
    assert p.targets and all(st == "run" for st in p.status.values())


def test_default_scene_is_the_paper():
    s = load_scene(None)
    assert s.name == "paper" and s.source == "builtin:paper"
    assert s.tissue["cells"] == 64 and len(s.seeds) >= 6
    assert s.effects["perimeter_elasticity"] == {"kappa": 1.0, "p0": 3.722}
    want = {
        "trace",
        "render",
        "barrier_statistics",
        "meanfield",
        "aboav_weaire",
        "trap_correlation",
        "caging_time",
        "walks",
        "tau_contour",
        "report",
    }
    assert want <= set(s.outputs)


@pytest.mark.parametrize("name", ["paper", "t1_talk", "paraview", "p0_sweep", "trap_only"])
def test_each_example_scene_runs_small(name, tmp_path):
    cache = Cache(tmp_path / "cache")
    r = run(name, tmp_path, cache, overrides=small(name))
    assert r.exit_code == 0, r.failures
    out = r.out
    expect = {
        "paper": [
            "figures/fig1_trace.png",
            "figures/fig1_t1_path.gif",
            "figures/fig2a_meanfield.png",
            "figures/fig2b_barrier_density.png",
            "figures/fig2c_qs_barriers.png",
            "figures/figS1_aboav_weaire.png",
            "figures/fig4a_trap_correlation.png",
            "figures/fig4b_caging_time.png",
            "figures/fig4cd_walks.png",
            "figures/figS3_tau_contour.png",
            "report.md",
            "report.html",
            "data/survey.csv",
        ],
        "t1_talk": [
            "figures/fig1_t1_path.gif",
            "figures/fig1_barrier_frame.png",
            "figures/fig1_tissue.png",
            "figures/fig1_trace.png",
            "report.html",
        ],
        "paraview": [
            "paraview/t1.pvd",
            "paraview/tissue_seed1.vtu",
            "paraview/tissue_seed2.vtu",
            "data/fig1_trace.csv",
        ],
        "p0_sweep": [
            "p0=3.7/figures/fig2b_barrier_density.png",
            "p0=3.8/figures/fig2b_barrier_density.png",
            "figures/sweep.png",
            "data/sweep.csv",
            "report.md",
        ],
        "trap_only": [
            "figures/fig4a_trap_correlation.png",
            "figures/fig4b_caging_time.png",
            "report.md",
        ],
    }[name]
    for rel in expect:
        assert (out / rel).is_file() and (out / rel).stat().st_size > 0, rel
    if name == "paper":
        md = (out / "report.md").read_text()
        assert "Our numbers beside the paper's" in md and "c = 1.18" in md
        assert "Q_S = 2" in md and "Fig. S3" in md and "Barrier statistics in detail" in md
    if name == "paraview":
        from intercalate import io

        series = io.read_path(out / "paraview" / "t1.pvd")
        assert len(series) == 2 * 4 + 1


# ------------------------------------------------------------------------------------------
# the planner: only what is needed runs (counted)
# ------------------------------------------------------------------------------------------


def test_trap_only_scene_builds_no_tissue(tmp_path, monkeypatch):
    def boom(*a, **k):
        raise AssertionError("a tissue was built")

    monkeypatch.setattr("intercalate.generate.voronoi_tissue", boom)
    monkeypatch.setattr("intercalate.scene.stages.paths.relax", boom)
    p = plan("trap_only", cache=False, overrides=small("trap_only"))
    assert {"tissue", "survey", "path"} <= set(p.skipped)
    r = run("trap_only", tmp_path, Cache(tmp_path / "c"), overrides=small("trap_only"))
    assert r.exit_code == 0, r.failures
    assert r.stats.ran("tissue") == 0 and r.stats.ran("survey") == 0
    assert r.stats.ran("trap_correlation") == 1 and r.stats.ran("caging_time") == 1


def test_a_single_path_scene_runs_no_survey(tmp_path, monkeypatch):
    def boom(*a, **k):
        raise AssertionError("a survey ran")

    monkeypatch.setattr("intercalate.survey.survey", boom)
    p = plan(parse_scene(TRACE), cache=False)
    assert "survey" in p.skipped and "statistics" in p.skipped
    assert [p.stages[i].kind for i in p.stages] == ["tissue", "path", "trace"]
    r = run(parse_scene(TRACE), tmp_path, Cache(tmp_path / "c"))
    assert r.exit_code == 0, r.failures
    assert r.stats.ran() == 3 and r.stats.ran("survey") == 0
    assert (r.out / "figures" / "fig1_trace.png").is_file()


def test_second_run_computes_nothing_and_plan_says_cached(tmp_path):
    cache = Cache(tmp_path / "c")
    r1 = run(parse_scene(TRACE), tmp_path, cache)
    assert r1.stats.ran() == 3 and r1.stats.hits() == 0
    trace1 = (r1.out / "data" / "fig1_trace.csv").read_bytes()
    p = plan(parse_scene(TRACE), cache)
    assert p.status == {"tissue[seed=3]": "unneeded", "path": "unneeded", "trace": "cached"}
    r2 = run(parse_scene(TRACE), tmp_path, cache)
    assert r2.stats.ran() == 0 and r2.stats.hits() == 1  # only the output is read
    assert (r2.out / "data" / "fig1_trace.csv").read_bytes() == trace1
    # another output folder gets the same files from the cache
    r3 = run_scene(parse_scene(TRACE), out=tmp_path / "elsewhere", cache=cache, progress=False)
    assert r3.stats.ran() == 0
    assert (tmp_path / "elsewhere" / "data" / "fig1_trace.csv").read_bytes() == trace1


def test_changing_one_output_recomputes_only_what_depends_on_it(tmp_path):
    cache = Cache(tmp_path / "c")
    r1 = run(parse_scene(STATS.format(extra="", bins=20)), tmp_path, cache)
    assert r1.exit_code == 0, r1.failures
    assert r1.stats.ran("survey") == 1 and r1.stats.ran("statistics") == 1
    r2 = run(parse_scene(STATS.format(extra="", bins=12)), tmp_path, cache)
    assert r2.stats.ran("survey") == 0 and r2.stats.ran("statistics") == 0
    assert r2.stats.ran("fig2b") == 1 and r2.stats.ran("fig2c") == 1
    assert r2.stats.hits("statistics") == 1 and r2.stats.hits("survey_csv") == 1
    assert r2.stats.ran() == 2


def test_changing_the_physics_recomputes_upstream(tmp_path):
    cache = Cache(tmp_path / "c")
    run(parse_scene(TRACE), tmp_path, cache)
    p = plan(parse_scene(TRACE.replace("p0 = 3.722", "p0 = 3.7")), cache)
    assert set(p.to_run) == {"tissue[seed=3]", "path", "trace"}
    p = plan(parse_scene(TRACE.replace('"longest"', '"shortest"')), cache)
    assert p.status["tissue[seed=3]"] == "cached" and set(p.to_run) == {"path", "trace"}


# ------------------------------------------------------------------------------------------
# the cache
# ------------------------------------------------------------------------------------------


def test_damaged_stage_entry_is_recomputed_in_a_run(tmp_path):
    cache = Cache(tmp_path / "c")
    r1 = run(parse_scene(TRACE), tmp_path, cache)
    trace_key = r1.plan.stages["trace"].key
    p = cache.path(trace_key)
    p.write_bytes(p.read_bytes()[:-100])  # truncated
    r2 = run(parse_scene(TRACE), tmp_path, cache)
    assert r2.exit_code == 0
    assert r2.stats.recomputed["trace"] == 1
    assert r2.stats.hits("path") == 1  # its input came from the cache
    assert cache.has(trace_key)


def test_two_concurrent_runs_compute_each_stage_once(tmp_path):
    scene = tmp_path / "trace.toml"
    scene.write_text(TRACE)
    code = textwrap.dedent("""
        import json, sys
        from intercalate.scene import run_scene
        r = run_scene(sys.argv[1], out=sys.argv[2], cache=sys.argv[3], progress=False)
        print(json.dumps(r.stats.to_dict()))
    """)
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", code, str(scene), str(tmp_path / f"o{i}"), str(tmp_path / "c")],
            stdout=subprocess.PIPE,
            text=True,
        )
        for i in range(2)
    ]
    import json

    stats = [json.loads(p.communicate(timeout=120)[0].strip().splitlines()[-1]) for p in procs]
    for kind in ("tissue", "path", "trace"):
        assert sum(s["computed"].get(kind, 0) for s in stats) == 1, (kind, stats)
    a, b = (tmp_path / f"o{i}" / "data" / "fig1_trace.csv" for i in range(2))
    assert a.read_bytes() == b.read_bytes()


# ------------------------------------------------------------------------------------------
# effects are real physics, and absent when left out
# ------------------------------------------------------------------------------------------


def test_passive_t1_effect_reaches_the_path_and_does_not_change_the_results(tmp_path):
    path = SurveySettings(K=4, tolerance=1e-7, passive_t1=True, threshold=1e-3).path(
        build_model({"kappa": 1.0, "p0": 3.7, "area_k": 1.0, "a0": 1.0}, 16, 1)
    )
    assert path.passive_t1 and path.minimizer.merge_length == 1e-3
    cache = Cache(tmp_path / "c")
    tables = {}
    for name, extra in (("off", ""), ("on", "passive_t1 = { threshold = 1e-6 }")):
        # the mean-field figure reads the survey's traces: a survey without the statistics
        text = STATS.format(extra=extra, bins=20).replace(
            "barrier_statistics = { n_boot = 20, n_sim = 10, lengths = false, bins = 20 }",
            "meanfield = true",
        )
        r = run(parse_scene(text), tmp_path, cache)
        assert r.exit_code == 0, r.failures
        st = r.plan.stages["survey"]
        assert st.params["settings"]["passive_t1"] is (name == "on")
        tables[name] = r.results["survey"].value["table"]
    off, on = tables["off"], tables["on"]
    assert np.array_equal(off["edge_id"], on["edge_id"])
    # paths on which no passive T1 happened are the same paths, to round-off
    same = on["passive_t1"] == 0
    assert same.sum() > 0.8 * same.size
    np.testing.assert_allclose(on["barrier"][same], off["barrier"][same], rtol=1e-9, atol=1e-12)
    # and the mean barrier agrees (the paper: passive T1s do not change the results)
    ok = (on["status"] != "failed") & (off["status"] != "failed")
    m_on, m_off = on["barrier"][ok].mean(), off["barrier"][ok].mean()
    assert abs(m_on - m_off) <= 0.05 * m_off


def test_a_mesh_file_tissue(tmp_path):
    from intercalate import io
    from intercalate.generate import voronoi_tissue

    io.write(tmp_path / "t.vtu", voronoi_tissue(16, seed=4))
    (tmp_path / "s.toml").write_text(TRACE.replace("cells = 16\nseed = 3", 'mesh = "t.vtu"'))
    r = run(tmp_path / "s.toml", tmp_path, Cache(tmp_path / "c"))
    assert r.exit_code == 0, r.failures
    assert "tissue[mesh]" in r.plan.stages
    assert r.results["tissue[mesh]"].value["tissue"].n_cells == 16


def test_a_failing_stage_does_not_stop_the_others(tmp_path, monkeypatch):
    def broken(*a, **k):
        raise RuntimeError("no renderer here")

    monkeypatch.setattr("intercalate.scene.stages.paths.render_modules", broken)
    text = TRACE.replace("trace = true", "trace = true\nrender = true\nreport = true")
    r = run(parse_scene(text), tmp_path, Cache(tmp_path / "c"))
    assert r.exit_code == 1 and "no renderer here" in r.failures["render"]
    assert (r.out / "figures" / "fig1_trace.png").is_file()
    assert "failed: RuntimeError: no renderer here" in (r.out / "report.md").read_text()
    assert not r.plan.cache.has(r.plan.stages["report"].key)  # an incomplete report is not kept


def test_every_accuracy_option_reaches_the_scene_paths(tmp_path):
    """``match_by_cells = false`` (and every other accuracy option) reaches the T1 paths of
    the path stage and of the survey, and relaxes the tissues at the accuracy's tolerance."""
    text = TRACE.replace(
        "accuracy = { K = 4, tolerance = 1e-7 }",
        'accuracy = { preset = "fast", K = 4, match_by_cells = false, refine_saddle = 2 }',
    )
    p = plan(parse_scene(text), cache=False)
    (path,) = [s for s in p.stages.values() if s.kind == "path"]
    (tissue,) = [s for s in p.stages.values() if s.kind == "tissue"]
    settings = SurveySettings.from_dict(path.params["settings"])
    t1 = settings.path(build_model({"kappa": 1.0, "p0": 3.722}, 16, 3))
    assert (t1.match_by_cells, t1.refine_saddle, t1.K) == (False, 2, 4)
    assert t1.minimizer.ftol == 1e-7 and tissue.params["accuracy"]["tolerance"] == 1e-7
    stats = plan(
        parse_scene(
            STATS.format(extra="", bins=20).replace(
                "accuracy = { K = 4, tolerance = 1e-7 }",
                'accuracy = { preset = "default", match_by_cells = false }',
            )
        ),
        cache=False,
    )
    (sv,) = [s for s in stats.stages.values() if s.kind == "survey"]
    acc = SurveySettings.from_dict(sv.params["settings"]).accuracy
    assert acc.match_by_cells is False and acc.refine_saddle == 8
    assert sv.params["task"] == "barrier/v3"


def test_an_unknown_accuracy_key_names_it_and_the_nearest():
    text = TRACE.replace(
        "accuracy = { K = 4, tolerance = 1e-7 }",
        'accuracy = { preset = "fast", match_by_cell = false }',
    )
    with pytest.raises(SceneError, match="match_by_cell.*did you mean 'match_by_cells'"):
        parse_scene(text)

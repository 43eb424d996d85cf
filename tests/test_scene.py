"""Scenes: the planner (what runs, counted), the cache (hits,
corruption, locks, killed runs), the example scenes at small size, and the passive-T1 effect."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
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
from intercalate.scene.cache import MAGIC, stage_key
from intercalate.scene.stages import model_params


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


def test_keys_follow_the_inputs():
    k = stage_key("x", {"a": 1, "b": [1.0, 2]})
    assert k == stage_key("x", {"b": [1, 2.0], "a": 1.0})
    assert k != stage_key("x", {"a": 2, "b": [1, 2]})
    assert k != stage_key("y", {"a": 1, "b": [1, 2]})
    assert k != stage_key("x", {"a": 1, "b": [1, 2]}, ["0" * 32])
    assert k != stage_key("x", {"a": 1, "b": [1, 2]}, version=2)
    assert k != stage_key("x", {"a": 1, "b": [1, 2]}, package_version="9.9")


@pytest.mark.parametrize("damage", ["truncate", "flip", "magic", "empty", "unpicklable"])
def test_damaged_entry_is_detected_and_recomputed(tmp_path, damage):
    cache = Cache(tmp_path / "c")
    key = stage_key("x", {"n": 1})
    cache.store(key, {"value": np.arange(1000)})
    path = cache.path(key)
    data = path.read_bytes()
    if damage == "truncate":  # a half-written entry
        path.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        b = bytearray(data)
        b[-10] ^= 0xFF
        path.write_bytes(bytes(b))
    elif damage == "magic":
        path.write_bytes(b"garbage" + data[7:])
    elif damage == "empty":
        path.write_bytes(b"")
    else:  # a valid header and checksum over bytes that are not plain data
        import hashlib
        import json

        payload = b"not a pickle"
        head = {"sha256": hashlib.sha256(payload).hexdigest(), "size": len(payload)}
        path.write_bytes(MAGIC + json.dumps(head).encode() + b"\n" + payload)
    if damage != "unpicklable":  # has() checks the checksum, not the payload
        assert not cache.has(key)
    calls = []
    value, status = cache.get_or_compute(key, lambda: calls.append(1) or "fresh")
    assert (value, status, calls) == ("fresh", "recomputed", [1])
    assert cache.corrupt == [key]
    assert cache.load(key).value == "fresh"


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


def test_concurrent_computations_of_one_entry_run_once(tmp_path):
    cache_a, cache_b = Cache(tmp_path / "c"), Cache(tmp_path / "c")
    key = stage_key("slow", {})
    calls, out = [], {}

    def slow():
        calls.append(1)
        time.sleep(0.3)
        return "v"

    def worker(name, cache):
        out[name] = cache.get_or_compute(key, slow)

    ts = [threading.Thread(target=worker, args=(n, c)) for n, c in (("a", cache_a), ("b", cache_b))]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert len(calls) == 1
    assert sorted(s for _, s in out.values()) == ["cached", "computed"]
    assert {v for v, _ in out.values()} == {"v"}


def test_a_killed_run_leaves_no_lock_and_no_entry(tmp_path):
    root = tmp_path / "c"
    key = stage_key("killed", {})
    code = textwrap.dedent(f"""
        import sys, time
        from intercalate.scene.cache import Cache
        c = Cache({str(root)!r})
        def compute():
            print("computing", flush=True)
            time.sleep(60)
        c.get_or_compute({key!r}, compute)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "computing"  # it holds the lock now
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    cache = Cache(root)
    assert not cache.has(key)
    t0 = time.perf_counter()
    value, status = cache.get_or_compute(key, lambda: 42)
    assert (value, status) == (42, "computed") and time.perf_counter() - t0 < 5
    # a temporary file left by a kill is ignored, then pruned
    stale = cache.path(key).parent / f".{key}.123.tmp"
    stale.write_bytes(b"half")
    os.utime(stale, (time.time() - 7200, time.time() - 7200))
    assert cache.load(key).value == 42
    assert cache.prune() == 1 and not stale.exists()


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


class _Boom:
    """Unpickling this would create the marker file (what a malicious entry would do)."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.mark.parametrize("magic", ["current", "v1"])
def test_a_malicious_pickle_entry_is_recomputed_never_executed(tmp_path, magic):
    import hashlib
    import json
    import pickle

    cache = Cache(tmp_path / "c")
    key = "ab" * 16
    marker = tmp_path / "pwned"
    payload = pickle.dumps(_Boom(str(marker)))
    head = {"sha256": hashlib.sha256(payload).hexdigest(), "size": len(payload)}
    header = MAGIC if magic == "current" else b"intercalate-cache/1\n"
    cache.path(key).parent.mkdir(parents=True, exist_ok=True)
    cache.path(key).write_bytes(header + json.dumps(head).encode() + b"\n" + payload)
    value, status = cache.get_or_compute(key, lambda: {"x": np.arange(3)})
    assert status == "recomputed" and value["x"].tolist() == [0, 1, 2]
    assert not marker.exists()  # the payload never ran
    assert cache.load(key).value["x"].tolist() == [0, 1, 2]  # replaced by a plain-data entry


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


def test_heartbeat_reports_a_long_stage():
    import time as _time

    from intercalate.scene.run import heartbeat

    lines = []
    with heartbeat(lines.append, "statistics", every=0.02):
        for _ in range(500):  # until the first beat (a loaded machine may be slow)
            if lines:
                break
            _time.sleep(0.01)
    assert lines and all(x.startswith("  statistics: still running, ") for x in lines)
    n = len(lines)
    _time.sleep(0.06)
    assert len(lines) == n  # stopped with the block
    with heartbeat(None, "quiet"):
        pass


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

"""A scene's ``[sweep]`` is a :class:`~intercalate.survey.sweep.Sweep` (scene/sweeps.py and
scene/stages/sweep.py): the same tissues, settings and rows as the sweep ``intercalate sweep``
makes of the same grid, one store shared with it, and a resumed run computes only the rows an
interrupted one did not store (counted, on 16-cell tissues at K = 4)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import intercalate.recipe as recipe
import intercalate.task as task
from intercalate.scene import Cache, SceneError, load_scene, parse_scene, plan, run_scene
from intercalate.scene.sweeps import SWEEP_AXES, point_index, scene_sweep, spec_params
from intercalate.survey.sweep import Sweep, tissue_settings

#: Two p0 values, two 16-cell tissues, two edges of each: 8 barriers and 4 tissue rows.
SCENE = """
[scene]
name = "tiny_sweep"
accuracy = {{ preset = "default", K = 4, tolerance = 1e-7 }}
[run]
store = "{store}"
chunk_size = 1
[tissue]
cells = 16
seeds = [1, 2]
[effects]
area_elasticity = true
perimeter_elasticity = {{ kappa = 1.0, p0 = 3.722 }}
[sweep]
parameter = "effects.perimeter_elasticity.p0"
values = [3.7, 3.8]
edges_per_tissue = 2
[outputs]
sweep = true
"""


def cli_sweep(values=(3.7, 3.8)) -> Sweep:
    """The sweep ``intercalate sweep --param p0=... --set kappa=1 --cells 16 --seeds 2
    --edges-per-tissue 2 --setting K=4 --setting tolerance=1e-7`` builds."""
    return Sweep(
        {"p0": list(values)},
        n_cells=16,
        seeds=2,
        params={"kappa": 1},
        settings={"K": 4, "tolerance": 1e-7},
        edges_per_tissue=2,
    )


NOISE = 'noise = { barriers = "exponential", eps0 = 0.1 }\n'


def tiny(tmp_path, **fmt):
    return parse_scene(SCENE.format(store=tmp_path / "sweep.sqlite", **fmt))


def test_spec_params_name_the_perimeter_term_and_leave_default_area_implicit():
    area = {"k": 1.0, "a0": 1.0}
    assert spec_params(
        {"area_elasticity": area, "perimeter_elasticity": {"kappa": 1.0, "p0": 3.8}}
    ) == {
        "kappa": 1.0,
        "p0": 3.8,
    }
    assert spec_params(
        {"area_elasticity": {"k": 2.0, "a0": 1.0}, "line_tension": {"gamma": 0.1}}
    ) == {
        "area_k": 2.0,
        "kappa": None,
        "gamma": 0.1,
    }
    # the same model either way
    a = recipe.ModelSpec.from_params({"area_k": 1.0, "a0": 1.0, "kappa": 1.0, "p0": 3.8})
    assert recipe.ModelSpec.from_params({"kappa": 1.0, "p0": 3.8}) == a


def test_a_scene_sweep_compiles_to_the_sweep_of_the_command_line(tmp_path):
    sw = scene_sweep(tiny(tmp_path))
    ref = cli_sweep()
    assert [p.label for p in sw.points] == ["p0=3.7", "p0=3.8"]
    for p, q in zip(sw.points, ref.points, strict=True):
        assert [s.key for s in p.specs] == [s.key for s in q.specs]
        assert p.settings.key == q.settings.key
        assert [sw.edges_for(s) for s in p.specs] == [ref.edges_for(s) for s in q.specs]
    assert Sweep.from_dict(sw.to_dict()).to_dict() == sw.to_dict()


def test_every_mapped_key_is_an_axis_and_others_change_no_row(tmp_path):
    assert SWEEP_AXES[("tissue", "cells")] == "n_cells"
    s = parse_scene(
        SCENE.format(store=tmp_path / "s.sqlite")
        .replace("effects.perimeter_elasticity.p0", "tissue.cells")
        .replace("values = [3.7, 3.8]", "values = [16, 25]")
    )
    sw = scene_sweep(s)
    assert [p.specs[0].n_cells for p in sw.points] == [16, 25]
    noise = parse_scene(
        SCENE.format(store=tmp_path / "s.sqlite")
        .replace("effects.perimeter_elasticity.p0", "effects.noise.eps0")
        .replace("p0 = 3.722 }\n", "p0 = 3.722 }\n" + NOISE)
        .replace("values = [3.7, 3.8]", "values = [0.1, 0.2]")
    )
    sw = scene_sweep(noise)
    assert len(sw.points) == 1 and point_index(sw, noise, 1) == 0


def test_a_mesh_scene_cannot_be_swept(tmp_path):
    s = tiny(tmp_path)
    s.tissue["mesh"] = "x.vtu"
    with pytest.raises(SceneError, match="generated tissues"):
        scene_sweep(s)


def test_no_barriers_with_barrier_statistics_is_refused(tmp_path):
    text = SCENE.format(store=tmp_path / "s.sqlite").replace(
        "edges_per_tissue = 2", "edges_per_tissue = 0"
    )
    with pytest.raises(SceneError, match="edges_per_tissue.*no barriers"):
        parse_scene(text + "barrier_statistics = true\n")


def test_the_plan_runs_one_sweep_and_reads_each_point_from_it(tmp_path):
    p = plan(tiny(tmp_path), cache=False)
    kinds = {sid: st.kind for sid, st in p.stages.items()}
    assert kinds == {"sweep_run": "sweep_run", "sweep": "sweep"}  # no survey of its own
    s = tiny(tmp_path)
    s.outputs["barrier_statistics"] = {"n_boot": 20, "n_sim": 10, "seed": 0, "bins": 10,
                                       "lengths": False, "csv": False}  # fmt: skip
    p = plan(s, cache=False)
    point_surveys = [st for st in p.stages.values() if st.kind == "sweep_point"]
    assert [st.id for st in point_surveys] == ["survey@p0=3.7", "survey@p0=3.8"]
    assert all(st.deps == ["sweep_run"] for st in point_surveys)
    assert not any(st.kind == "survey" for st in p.stages.values())


BARRIER_ROW = task.barrier_row


def count_barrier_rows(monkeypatch, stop_after=None):
    """Count the barrier rows computed in this process; raise Ctrl-C after ``stop_after``."""
    calls = []
    real = BARRIER_ROW

    def counting(*a, **k):
        if stop_after is not None and len(calls) >= stop_after:
            raise KeyboardInterrupt
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(task, "barrier_row", counting)
    return calls


def test_scene_sweep_and_the_command_line_sweep_share_the_store(tmp_path, monkeypatch):
    store = tmp_path / "sweep.sqlite"
    first = cli_sweep([3.7]).run(store, executor="serial", progress=False)
    assert first.surveys[-1].computed == 4
    calls = count_barrier_rows(monkeypatch)
    r = run_scene(tiny(tmp_path), out=tmp_path / "out", cache=Cache(tmp_path / "c"), jobs=1,
                  progress=False)  # fmt: skip
    assert r.exit_code == 0, r.failures
    assert len(calls) == 4  # only p0 = 3.8: the rows of p0 = 3.7 are the command line's
    # the scene's summary is the command line sweep's summary of the same store
    ref = cli_sweep().collect(store)
    with open(tmp_path / "out" / "data" / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(x["value"]) for x in rows] == [3.7, 3.8]
    for row, p in zip(rows, ref.points, strict=True):
        assert float(row["point_mean_du"]) == pytest.approx(p.mean_du, rel=1e-12)
        assert float(row["energy_per_cell"]) == pytest.approx(p.energy_per_cell, rel=1e-12)
        assert int(row["n_valid"]) == p.n_valid == 4
    assert (tmp_path / "out" / "figures" / "sweep.png").stat().st_size > 0


def test_an_interrupted_scene_sweep_resumes_without_recomputing_rows(tmp_path, monkeypatch):
    scene = tiny(tmp_path)
    kw = dict(out=tmp_path / "out", cache=Cache(tmp_path / "c"), jobs=1, progress=False)
    calls = count_barrier_rows(monkeypatch, stop_after=3)
    with pytest.raises(KeyboardInterrupt):
        run_scene(scene, **kw)
    assert len(calls) == 3  # chunk_size = 1: each of them is committed
    calls = count_barrier_rows(monkeypatch)
    r = run_scene(scene, **kw)
    assert r.exit_code == 0, r.failures
    assert len(calls) == 8 - 3
    # and the result is the one an uninterrupted run into a fresh store gives
    fresh = cli_sweep().run(tmp_path / "fresh.sqlite", executor="serial", progress=False)
    got = cli_sweep().collect(tmp_path / "sweep.sqlite")
    for a, b in zip(got.points, fresh.points, strict=True):
        assert np.allclose(a.barriers(), b.barriers(), rtol=0, atol=1e-12)
    # a third run computes nothing at all (everything is cached)
    calls = count_barrier_rows(monkeypatch)
    r = run_scene(scene, **kw)
    assert r.exit_code == 0 and len(calls) == 0 and r.stats.ran("sweep_run") == 0


def _same_rows(scene_sw: Sweep, study_sw: Sweep) -> None:
    """The two sweeps ask for the same rows: tissues, settings and edges, point by point."""
    assert len(scene_sw.points) == len(study_sw.points)
    for p, q in zip(scene_sw.points, study_sw.points, strict=True):
        assert p.values == q.values
        assert [s.key for s in p.specs] == [s.key for s in q.specs]
        assert p.settings.key == q.settings.key
    specs = study_sw.specs
    assert [scene_sw.edges_for(s) for s in specs] == [study_sw.edges_for(s) for s in specs]
    assert scene_sw.n_transitions() == study_sw.n_transitions()


@pytest.mark.parametrize("n", [64, 256, 1024])
def test_the_sizes_study_is_a_scene_per_size(n):
    from intercalate.survey.studies import p0_sizes_study

    study = p0_sizes_study()
    sw = scene_sweep(load_scene(f"rigidity_N{n}"))
    _same_rows(sw, study[f"N{n}"])
    # the tissue rows of the study's "-G" sweep are the scene's tissue rows too
    g = study[f"N{n}-G"]
    assert [s.key for s in sw.specs] == [s.key for s in g.specs]
    assert {tissue_settings(p.settings).key for p in sw.points} == {
        tissue_settings(p.settings).key for p in g.points
    }


@pytest.mark.parametrize("kind", ["passive", "poisson"])
def test_the_protocol_study_is_a_scene_per_choice(kind):
    from intercalate.survey.studies import p0_protocol_study

    _same_rows(scene_sweep(load_scene(f"rigidity_protocol_{kind}")), p0_protocol_study()[kind])


def test_a_study_scene_plans_one_sweep_into_the_given_store(tmp_path):
    store = tmp_path / "study.sqlite"
    p = plan(load_scene("rigidity_N1024", overrides={"run.store": str(store)}), cache=False)
    assert [st.kind for st in p.stages.values()] == ["sweep_run", "sweep", "report"]
    assert all(st == "run" for st in p.status.values())


def test_a_scene_sweep_with_local_rtol_is_the_command_line_sweeps_and_its_rows_are_local(
    tmp_path,
):
    import json
    import sqlite3

    text = SCENE.format(store=tmp_path / "sweep.sqlite").replace(
        'name = "tiny_sweep"', 'name = "tiny_sweep"\nlocal_rtol = 0.01'
    )
    s = parse_scene(text + "report = true\n")
    sw = scene_sweep(s)
    ref = Sweep(
        {"p0": [3.7, 3.8]},
        n_cells=16,
        seeds=2,
        params={"kappa": 1},
        settings={"K": 4, "tolerance": 1e-7, "local_rtol": 0.01},
        edges_per_tissue=2,
    )
    assert [p.settings.key for p in sw.points] == [p.settings.key for p in ref.points]
    assert sw.points[0].settings.key != cli_sweep().points[0].settings.key
    r = run_scene(s, out=tmp_path / "out", cache=False, jobs=1, progress=False)
    assert r.exit_code == 0, r.failures
    with sqlite3.connect(tmp_path / "sweep.sqlite") as db:
        rows = db.execute("select extra from transitions where task = 'barrier/v3'").fetchall()
    extra = [json.loads(x) for (x,) in rows]
    assert len(extra) == 8 and all("local_whole" in x and "local_rings" in x for x in extra)
    n_whole = sum(x["local_whole"] for x in extra)
    [line] = r.results["sweep"].value["local"]
    assert line.startswith(f"barriers from local patches at rtol 0.01: {8 - n_whole} of 8 ")
    assert line.endswith(f"{n_whole} on the whole tissue")
    md = (tmp_path / "out" / "report.md").read_text()
    assert "surveyed barriers from local patches at rtol 0.01" in md and line in md

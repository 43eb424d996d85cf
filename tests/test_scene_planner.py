"""scene/planner.py: the recipe objects a scene plans with (its tissue specs and path settings),
the stage graph of a sweep (values that change nothing share their stages; the others get
``@point`` ids and sub-folders), and the plan's bookkeeping after some stages are cached.
(The runs themselves: test_scene.py; the sweep: test_scene_sweeps.py.)"""

from __future__ import annotations

from intercalate.presets import PRESETS
from intercalate.recipe import TissueSpec
from intercalate.scene import Cache, parse_scene, plan
from intercalate.scene.planner import build_stages, path_settings, tissue_spec

BASE = """
[scene]
accuracy = "fast"
[tissue]
cells = 16
seeds = [1, 2]
[effects]
area_elasticity = {{ k = 2.0, a0 = 1.0 }}
perimeter_elasticity = {{ kappa = 1.0, p0 = 3.8 }}
{effects}
[outputs]
{outputs}
"""


def scene(effects="", outputs="trace = true", extra=""):
    return parse_scene(BASE.format(effects=effects, outputs=outputs) + extra)


def test_the_tissue_spec_is_the_recipes_spelled_as_surveys_spell_it():
    s = scene()
    spec = tissue_spec(s, 2)
    assert spec == TissueSpec(16, seed=2, params={"area_k": 2.0, "kappa": 1.0, "p0": 3.8})
    assert spec.model_spec.area_k == 2.0 and spec.model_spec.a0 == 1.0


def test_path_settings_carry_the_accuracy_and_the_passive_t1_effect():
    plain = path_settings(scene())
    assert plain.accuracy == PRESETS["fast"] and not plain.passive_t1 and plain.trace
    passive = path_settings(scene(effects="passive_t1 = { threshold = 1e-5 }"))
    assert passive.passive_t1 and passive.threshold == 1e-5
    assert passive.key != plain.key


def test_sweep_values_that_change_nothing_upstream_share_their_stages():
    s = scene(
        effects='noise = { barriers = "exponential", eps0 = 0.1 }',
        outputs="trace = true\ntrap_correlation = { points = 20 }",
        extra='[sweep]\nparameter = "effects.noise.eps0"\nvalues = [0.1, 0.2]\n',
    )
    stages, targets = build_stages(s)
    # the T1 path does not depend on eps0: one stage, no @point; the trap curve does
    assert "path" in stages and stages["path"].outdir == ""
    traps = sorted(i for i in stages if i.startswith("trap_correlation"))
    assert traps == ["trap_correlation@eps0=0.1", "trap_correlation@eps0=0.2"]
    assert stages[traps[0]].outdir == "eps0=0.1"
    assert stages[traps[0]].key != stages[traps[1]].key
    assert set(traps) <= set(targets)


def test_the_plan_counts_what_is_cached_and_what_is_no_longer_needed(tmp_path):
    s = scene(outputs="trace = true")
    cache = Cache(tmp_path / "c")
    p = plan(s, cache)
    assert p.counts()["run"] == len(p.stages) and p.from_cache == []
    trace = next(i for i, st in p.stages.items() if st.kind == "trace")
    cache.store(p.stages[trace].key, {"value": 1})  # as if the trace had been computed
    p2 = plan(s, cache)
    assert p2.from_cache == [trace]
    # its inputs are needed by nothing else now: neither run nor read
    assert set(p2.ids("unneeded")) == set(p.stages) - {trace}
    assert p2.counts() == {"run": 0, "cached": 1, "unneeded": len(p.stages) - 1,
                           "skipped": len(p2.skipped)}  # fmt: skip
    assert "survey" in p2.skipped


def test_without_local_rtol_survey_settings_are_the_path_settings_and_no_key_names_it():
    """The builtin scenes' keys are those of before ``local_rtol`` existed: their survey
    settings are the path settings (same dict, same key) and no stage parameter names it."""
    from intercalate.keys import canonical_json
    from intercalate.scene.planner import survey_settings
    from intercalate.scene.reading import builtin_scenes, load_scene

    for name in builtin_scenes():
        s = load_scene(name)
        assert s.local_rtol is None and "local_rtol" not in s.to_dict()["scene"]
        assert survey_settings(s).to_dict() == path_settings(s).to_dict()
        assert survey_settings(s).key == path_settings(s).key
        stages, _ = build_stages(s)
        assert not any("local_rtol" in canonical_json(st.params) for st in stages.values())


def test_local_rtol_changes_the_survey_and_what_reads_it_never_the_path_or_tissues():
    from intercalate.scene.planner import survey_settings

    text = "[transitions]\nedges = [0, 1]\n"
    outputs = "trace = true\nbarrier_statistics = true\nreport = true"
    whole = scene(outputs=outputs, extra=text)
    local = parse_scene(
        BASE.format(effects="", outputs=outputs).replace(
            'accuracy = "fast"', 'accuracy = "fast"\nlocal_rtol = 0.01'
        )
        + text
    )
    assert local.local_rtol == 0.01 and survey_settings(local).local_rtol == 0.01
    assert path_settings(local).local_rtol is None  # the single path: the whole tissue
    a, _ = build_stages(whole)
    b, _ = build_stages(local)
    assert set(a) == set(b)
    same = {i for i in a if a[i].key == b[i].key}
    assert {"path", "trace", "tissue[seed=1]"} <= same
    assert b["path"].params == a["path"].params
    changed = set(a) - same
    assert {"survey", "statistics", "fig2b", "survey_csv", "report"} <= changed
    assert b["survey"].params["settings"]["local_rtol"] == 0.01
    assert "local_rtol" not in a["survey"].params["settings"]
    assert "rtol 0.01" in plan(local, cache=False).format().splitlines()[0]

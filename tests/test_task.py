"""task.py: SurveySettings (keys follow every field, the flat and nested forms agree, bad input
names the key) and the barrier task's contract (one row per requested edge, failed rows for
edges that are not in the tissue), and that the recipe still offers both under its name.
End-to-end rows of the task are checked in test_recipe.py."""

from __future__ import annotations

import pytest

import intercalate.recipe as recipe
import intercalate.task as task
from intercalate.presets import PRESETS
from intercalate.recipe import TissueSpec
from intercalate.survey import resolve_task
from intercalate.task import SurveySettings, barrier_task, failed_row


def test_the_recipe_offers_the_task_under_its_own_name():
    assert recipe.SurveySettings is SurveySettings and recipe.barrier_task is barrier_task
    fn, name = resolve_task("intercalate.recipe:barrier_task")
    assert fn is barrier_task and name == "barrier/v3"
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        recipe.nothing  # noqa: B018


def test_settings_keys_follow_every_field():
    base = SurveySettings()
    assert base.accuracy == PRESETS["default"] and base.key == SurveySettings(None).key
    changed = [
        SurveySettings(K=20),
        SurveySettings(passive_t1=True),
        SurveySettings(threshold=1e-5),
        SurveySettings(max_iterations=100),
        SurveySettings(trace=False),
        SurveySettings(extra={"a": 1}),
        SurveySettings("fast"),
    ]
    assert len({s.key for s in changed} | {base.key}) == len(changed) + 1
    assert SurveySettings(K=20).accuracy.name == "default+custom"


def test_the_flat_and_nested_forms_are_the_same_settings():
    flat = SurveySettings.from_dict({"K": 4, "tolerance": 1e-7, "passive_t1": True})
    nested = SurveySettings.from_dict(flat.to_dict())
    assert flat == nested and flat.key == nested.key and hash(flat) == hash(nested)
    assert (flat.K, flat.tolerance, flat.passive_t1) == (4, 1e-7, True)
    # a table equal to a preset is that preset (its name survives the round trip)
    fast = SurveySettings.from_dict({"accuracy": PRESETS["fast"].to_dict()})
    assert fast.accuracy.name == "fast"


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"K": 2.5}, "K must be a positive integer"),
        ({"tolerence": 1e-9}, "tolerence.*did you mean 'tolerance'"),
        ({"max_iterations": 0}, "max_iterations must be a positive integer"),
        ({"threshold": -1.0}, "threshold must be a positive number"),
    ],
)
def test_bad_settings_name_the_problem(kw, match):
    with pytest.raises(ValueError, match=match):
        SurveySettings(**kw)


def test_the_settings_path_carries_every_option():
    model = TissueSpec(16, seed=1).model_spec.model(16, 1)
    s = SurveySettings(K=7, passive_t1=True, threshold=1e-5, max_iterations=123)
    path = s.path(model)
    assert path.K == 7 and path.passive_t1 is True
    assert path.minimizer.merge_length == 1e-5 and path.minimizer.maxiter == 123


def test_edges_outside_the_tissue_are_failed_rows_with_the_range():
    rows = list(barrier_task(TissueSpec(16, seed=2), [999, -1], SurveySettings(K=4)))
    assert [r["edge_id"] for r in rows] == [999, -1]
    assert all(r["status"] == "failed" and "is not in the tissue (0..47)" in r["reason"]
               for r in rows)  # fmt: skip
    assert failed_row(3, "why") == {"edge_id": 3, "status": "failed", "reason": "why"}


def test_check_spec_refuses_before_anything_is_built():
    with pytest.raises(ValueError):
        task.check_spec(TissueSpec(16, seed=1, params={"kappa": float("nan")}))
    with pytest.raises(ValueError, match="jams"):
        task.check_spec(TissueSpec(16, seed=1, packing_fraction=0.9))
    task.check_spec(TissueSpec(16, seed=1), SurveySettings())  # a good spec passes


# -- barriers on local patches (local_rtol) --------------------------------------------------


def test_local_rtol_is_a_setting_that_leaves_whole_tissue_keys_alone():
    base = SurveySettings()
    assert "local_rtol" not in base.to_dict() and base.local_rtol is None
    loc = SurveySettings(local_rtol=0.01)
    assert loc.key != base.key and loc.to_dict()["local_rtol"] == 0.01
    assert SurveySettings.from_dict(loc.to_dict()) == loc
    assert SurveySettings.from_dict({"local_rtol": 0.01, "K": 10}).key == loc.key
    assert "local_rtol=0.01" in repr(loc)
    for bad in (0, 1.5, True, -0.1):
        with pytest.raises(ValueError, match="local_rtol must be a number in"):
            SurveySettings(local_rtol=bad)


def test_local_rows_are_whole_tissue_rows_in_tissue_ids_within_the_tolerance():
    """The same edges of a relaxed 256-cell tissue through the task, on the whole tissue and
    on patches: the same contacts in the tissue's cell ids, the same U_A, the trace in the
    tissue's energies, and barriers within the tolerance (the patch barriers are above the
    whole tissue's before the far-field correction: ``local_raw``)."""
    import json

    spec = TissueSpec(256, seed=1, params={"kappa": 1.0, "p0": 3.722})
    edges = [0, 200, 500]
    rtol = 0.01
    full = list(barrier_task(spec, edges, SurveySettings()))
    loc = list(barrier_task(spec, edges, SurveySettings(local_rtol=rtol)))
    for a, b in zip(full, loc, strict=True):
        assert b["status"] == "ok" and b["edge_id"] == a["edge_id"]
        assert [b[k] for k in ("E1", "E2", "S1", "S2", "Z_E1", "Q_S")] == [
            a[k] for k in ("E1", "E2", "S1", "S2", "Z_E1", "Q_S")
        ]
        assert b["U_A"] == pytest.approx(a["U_A"], rel=1e-12)
        assert b["energy"][0] == pytest.approx(b["U_A"], rel=1e-12)
        assert abs(b["barrier"] - a["barrier"]) <= rtol * a["barrier"]
        if b["local_whole"]:  # a fragile patch path: the whole tissue's barrier itself
            assert b["barrier"] == a["barrier"] and b["local_error"] == 0
        else:
            assert b["local_raw"] > a["barrier"]
            assert 0 <= b["local_error"] <= rtol * b["barrier"] and b["local_rings"] >= 1
        json.dumps(b)  # a storable row
    assert sum(not b["local_whole"] for b in loc) >= 2  # patches, not only the whole tissue

"""``intercalate.analysis.paper``: path-set comparisons on synthetic barriers, gallery config."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from intercalate.analysis.paper import (
    GalleryConfig,
    compare_path_sets,
    numbers_markdown,
    paired_difference,
    paper_specs,
    paper_store,
    passive_comparison,
    summarize_paths,
)


def synthetic(n=3000, seed=0, slope=0.04, u0=0.02):
    """Barriers falling linearly with Q_S: u0 + Exp(scale), scale = 0.1 - slope Q_S."""
    rng = np.random.default_rng(seed)
    q = rng.integers(-2, 3, n)
    du = u0 + rng.exponential(0.1 - slope * q)
    flagged = rng.random(n) < 0.3
    return q, du, flagged


def test_summary_of_one_set():
    q, du, fl = synthetic()
    du[:5] = np.nan  # failed paths are left out
    s = summarize_paths("x", du, q, flagged=fl, n_boot=200, seed=3)
    ok = np.isfinite(du)
    assert s.n == ok.sum()
    assert s.mean == pytest.approx(np.mean(du[ok]))
    assert s.mean_ci[0] < s.mean < s.mean_ci[1] and s.c_ci[0] < s.c < s.c_ci[1]
    assert s.c == pytest.approx(s.mean / s.eps0)
    assert s.n_flagged == int(fl[ok].sum())
    assert s.mean_clean == pytest.approx(np.mean(du[ok & ~fl]))
    assert s.mean_flagged == pytest.approx(np.mean(du[ok & fl]))
    for k in range(-2, 3):
        m, e, n = s.mean_at(k)
        sel = ok & (q == k)
        assert n == sel.sum() and m == pytest.approx(np.mean(du[sel]))
        assert e == pytest.approx(np.std(du[sel], ddof=1) / np.sqrt(n))
    assert s.mean_at(7) == (pytest.approx(np.nan, nan_ok=True),) * 2 + (0,)
    assert np.all(np.diff(s.qs_mean) < 0)  # the synthetic trend is recovered


def test_sets_from_one_distribution_agree_and_shifted_ones_do_not():
    q, du, fl = synthetic(seed=1)
    q2, du2, fl2 = synthetic(seed=2)  # same law, independent draw
    q3, du3, _ = synthetic(seed=3, slope=0.0)  # no Q_S dependence, same <du> roughly
    q4, du4, _ = synthetic(seed=4, u0=0.12)  # a shifted body: c and <du> change
    cmp = compare_path_sets(
        {
            "fixed": {"du": du, "q_s": q, "flagged": fl},
            "again": {"du": du2, "q_s": q2, "flagged": fl2},
            "flat": {"du": du3, "q_s": q3},
            "shifted": {"du": du4, "q_s": q4},
        },
        n_boot=300,
        seed=5,
    )
    assert [s.name for s in cmp.sets] == ["fixed", "again", "flat", "shifted"]
    same = cmp.agreement("again")
    assert same["agree"] and same["qs_worst"] < 3
    flat = cmp.agreement("flat")
    assert not flat["qs_agree"] and flat["qs_worst"] > 5
    shifted = cmp.agreement("shifted")
    assert not shifted["mean_overlap"] and not shifted["agree"]
    np.testing.assert_array_equal(cmp.qs_values(), [-2, -1, 0, 1, 2])
    md = cmp.to_markdown()
    assert md.splitlines()[0] == "| | fixed | again | flat | shifted |"
    assert "| <du> at Q_S = -2 |" in md and "| c [95% CI] |" in md


@pytest.mark.filterwarnings("ignore:no candidate threshold")
def test_paired_difference_on_shared_edges():
    keys_a = [("t", e) for e in range(6)]
    du_a = np.array([0.1, 0.2, 0.3, np.nan, 0.5, 0.6])
    keys_b = [("t", e) for e in (5, 4, 3, 2, 1, 9)]  # another order, one edge not in a
    du_b = np.array([0.6, 0.5 + 1e-9, 0.4, 0.35, 0.2, 1.0])
    p = paired_difference(keys_a, du_a, keys_b, du_b)
    assert p["n_common"] == 4  # edges 5, 4, 2, 1 (3 is NaN in a, 9 missing)
    assert p["n_changed"] == 1 and p["frac_changed"] == 0.25
    assert p["mean_diff"] == pytest.approx((0.0 + 1e-9 + 0.05 + 0.0) / 4)
    assert p["max_abs_diff"] == pytest.approx(0.05)
    cmp = compare_path_sets(
        {
            "a": {"du": du_a, "q_s": np.zeros(6), "keys": keys_a},
            "b": {"du": du_b, "q_s": np.zeros(6), "keys": keys_b},
        },
        n_boot=50,
    )
    assert cmp.paired["b"]["n_common"] == 4
    assert "4 common edges, 1 (25.0%)" in cmp.to_markdown()


def test_gallery_config_from_the_environment(tmp_path):
    cfg = GalleryConfig.from_env({})
    assert cfg.out == Path("out/gallery") and cfg.n_tissues == 6 and cfg.jobs is None
    assert cfg.store == paper_store(6) == Path("out/surveys/paper6.sqlite")
    env = {"INTERCALATE_OUT": str(tmp_path / "g"), "INTERCALATE_TISSUES": "3",
           "INTERCALATE_JOBS": "1"}  # fmt: skip
    cfg = GalleryConfig.from_env(env)
    assert cfg.store == Path("out/surveys/paper3.sqlite") and cfg.jobs == 1
    assert [s.seed for s in cfg.specs] == [1, 2, 3]
    assert cfg.path("x.png") == tmp_path / "g" / "x.png" and (tmp_path / "g").is_dir()
    assert GalleryConfig.from_env({"INTERCALATE_GALLERY_OUT": "elsewhere"}).out == Path("elsewhere")
    with pytest.raises(ValueError):
        GalleryConfig.from_env({"INTERCALATE_TISSUES": "0"})
    assert paper_store(6, passive=True).name == "paper6_passive.sqlite"


def test_paper_specs_are_the_command_line_specs():
    """``intercalate survey --cells 64 --seeds 1-6`` stores rows under these keys."""
    import argparse

    from intercalate.cli.survey import add_arguments, specs_from_args
    from intercalate.survey import TissueSpec

    parser = add_arguments(argparse.ArgumentParser())
    cli, _, _ = specs_from_args(parser.parse_args(["--cells", "64", "--seeds", "1-6"]))
    assert [s.key for s in paper_specs(6)] == [s.key for s in cli]
    assert paper_specs(2, p0=3.8)[1] == TissueSpec(64, seed=2, params={"p0": 3.8})


def test_numbers_markdown_leaves_missing_entries_blank():
    md = numbers_markdown({"toy": {"n_tissues": 1, "n_paths": 10, "n_failed": 0}})
    lines = md.splitlines()
    assert lines[0] == "| quantity | paper | toy |"
    assert "| tissues × cells | 6 × 64 | 1 × 64 |" in lines
    assert any(line.startswith("| c, all paths [95% CI] | 1.18 | — |") for line in lines)


def test_passive_comparison_builds_the_three_sets():
    """(a) all fixed-topology paths, (b) the clean ones, (c) the passive survey, paired."""
    q, du, fl = synthetic(n=1200, seed=7)
    n = du.size
    fixed = {
        "tissue_key": np.array(["t1", "t2"] * (n // 2)),
        "edge_id": np.repeat(np.arange(n // 2), 2),
        "barrier": du,
        "Q_S": q.astype(float),
        "status": np.array(["ok"] * (n - 3) + ["failed"] * 3),
        "flagged": fl,
    }
    fixed["barrier"][-3:] = np.nan
    passive = dict(fixed)
    passive["barrier"] = np.where(fl, du * 0.9, du)  # only flagged paths change
    passive["flagged"] = np.zeros(n, bool)
    cmp = passive_comparison(fixed, passive, n_boot=100)
    a, b, c = cmp.sets
    valid = np.isfinite(fixed["barrier"])
    assert a.n == c.n == valid.sum() and b.n == (valid & ~fl).sum()
    assert a.n_flagged == (valid & fl).sum() and b.n_flagged == 0 and c.n_flagged == 0
    assert b.mean == pytest.approx(np.mean(du[valid & ~fl]))
    pc = cmp.paired["(c) passive T1s allowed"]
    assert pc["n_common"] == valid.sum() and pc["n_changed"] == (valid & fl).sum()
    assert pc["mean_diff"] == pytest.approx(np.mean(-0.1 * du[valid & fl]) * pc["frac_changed"])
    assert cmp.paired["(b) clean single-T1 paths"]["n_changed"] == 0


def test_survey_table_computes_a_missing_store_once(tmp_path, monkeypatch):
    """A missing store is computed (in this process); a complete one is only read."""
    from intercalate.analysis import paper
    from intercalate.survey import SurveySettings, TissueSpec, comparable, survey

    specs = [TissueSpec(16, seed=3)]
    settings = SurveySettings(K=4)
    store = tmp_path / "s.sqlite"
    first = paper.survey_table(specs, store, settings, executor=1, progress=False)
    assert first.n_rows == 48 and set(first["status"]) == {"ok"}

    def refuse(*args, **kwargs):
        raise AssertionError("a complete store was computed again")

    monkeypatch.setattr("intercalate.survey.survey", refuse)
    again = paper.survey_table(specs, store, settings)
    ref = survey(specs, settings=settings, executor="serial", progress=False)
    assert comparable(again.records()) == comparable(first.records()) == comparable(ref.records())
    with pytest.raises(AssertionError, match="computed again"):
        paper.survey_table(specs, store, SurveySettings(K=5))  # other settings: missing

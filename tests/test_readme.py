"""The README's side-by-side numbers are generated, and agree with the report's."""

from __future__ import annotations

import json
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from intercalate.scene import readme
from intercalate.scene.report import comparison_rows

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "guide" / "paper.md"
NUMBERS = ROOT / "docs" / "guide" / "paper_results.json"


def numbers() -> dict:
    return json.loads(NUMBERS.read_text())


def test_page_block_is_exactly_the_committed_numbers():
    assert readme.generated_block(PAGE.read_text()) == readme.render(numbers())


def _inputs(n):
    stat = SimpleNamespace(kind="statistics", point="", value={"summary": n["statistics"]})
    aw = SimpleNamespace(kind="aboav_weaire", point="", value=n["aboav_weaire"])
    return [stat, aw]


def test_table_and_report_quote_the_same_numbers():
    n = numbers()
    table = readme.render(n)
    rows = {r["quantity"]: r["ours"] for r in comparison_rows(_inputs(n))}
    c_row = rows["barrier density, tail exp(-c du/<du>)"]
    c, lo, hi = re.search(r"c = ([\d.]+), 95% interval \[([\d.]+), ([\d.]+)\]", c_row).groups()
    assert f"| {c} [{lo}, {hi}]" in table
    exp = re.search(r"log-log exponent ([\d.]+) \+- ([\d.]+)", rows["du against the edge length L"])
    assert f"log-log exponent {exp[1]} +- {exp[2]}" in table
    aw = re.search(
        r"a = ([\d.]+) \+- ([\d.]+) \(([^)]*)\)", rows[next(k for k in rows if "Aboav" in k)]
    )
    assert f"a = {aw[1]} +- {aw[2]} ({aw[3]})" in table
    # flagged: the rows of the survey whose flag is set, as the survey summary counts them
    s = n["statistics"]
    assert f"{s['n_flagged']} of {s['n_paths']}" in table


def test_collect_reads_a_run_folder(tmp_path):
    n = numbers()
    data = tmp_path / "data"
    data.mkdir()
    (data / "statistics.json").write_text(json.dumps(n["statistics"]))
    (data / "figS1_aboav_weaire.json").write_text(json.dumps({**n["aboav_weaire"], "r2": 0.9}))
    (data / "fig1_path.json").write_text(json.dumps({**n["path"], "E1": 3}))
    got = readme.collect(tmp_path)
    assert readme.render(got) == readme.render(n)
    page = tmp_path / "page.md"
    page.write_text(f"intro\n{readme.BEGIN}\nold table\n{readme.END}\noutro\n")
    assert readme.update_readme(page, got) is True
    assert readme.generated_block(page.read_text()) == readme.render(n)
    assert page.read_text().startswith("intro\n") and page.read_text().endswith("outro\n")
    assert readme.update_readme(page, got) is False  # idempotent
    with pytest.raises(FileNotFoundError, match="run the paper scene first"):
        readme.collect(tmp_path / "nothing")
    page.write_text("no markers")
    with pytest.raises(ValueError, match="no generated block"):
        readme.update_readme(page, got)


# the rigidity study (docs/guide/rigidity.md, README): generated from its report JSON
RIGIDITY_PAGE = ROOT / "docs" / "guide" / "rigidity.md"
RIGIDITY_NUMBERS = ROOT / "docs" / "guide" / "rigidity_sizes.json"


def test_rigidity_page_and_readme_blocks_are_exactly_the_committed_numbers():
    report = json.loads(RIGIDITY_NUMBERS.read_text())
    page = RIGIDITY_PAGE.read_text()
    got = readme.generated_block(page, readme.RIGIDITY_BEGIN, readme.RIGIDITY_END)
    assert got == readme.render_rigidity(report)
    text = (ROOT / "README.md").read_text()
    got = readme.generated_block(text, readme.RIGIDITY_SUMMARY_BEGIN, readme.RIGIDITY_SUMMARY_END)
    assert got == readme.render_rigidity_summary(report)


def test_rigidity_prose_quotes_only_numbers_of_the_generated_tables():
    """The hand-written reading of the study below the generated block quotes its p0
    estimates, intervals and counts from the block: after a recomputation a stale number in
    the prose fails here (every ``3.ddd``, every ``k/n`` and every ``k of n`` of the prose is in
    the block)."""
    page = RIGIDITY_PAGE.read_text()
    block = readme.generated_block(page, readme.RIGIDITY_BEGIN, readme.RIGIDITY_END)
    after = page.split(readme.RIGIDITY_END, 1)[1]
    prose = after.split("\n## ", 1)[0]
    quoted = set(re.findall(r"\b3\.\d{3}\b", prose)) | set(re.findall(r"\b\d+/\d+\b", prose))
    quoted |= set(re.findall(r"\b\d+ of \d+\b", prose))
    assert quoted, "the prose quotes no estimate"
    stale = sorted(q for q in quoted if q not in block)
    assert not stale, f"numbers in the prose that the generated tables do not hold: {stale}"


RIGIDITY_STORE = ROOT / "data" / "rigidity_sizes.sqlite.gz"


def test_rigidity_numbers_are_those_of_the_committed_store(tmp_path):
    """The JSON behind the page and the README is the study's store as committed: every
    point's counts and means recomputed from it (no bootstrap: intervals aside, nothing in a
    point depends on one)."""
    import gzip

    from intercalate.analysis.rigidity_sizes import sizes_report
    from intercalate.survey.studies import p0_sizes_study

    store = tmp_path / "sizes.sqlite"
    store.write_bytes(gzip.decompress(RIGIDITY_STORE.read_bytes()))
    done = {k: s.collect(str(store)) for k, s in p0_sizes_study().items()}
    got = sizes_report(done, n_boot=0)["points"]
    want = json.loads(RIGIDITY_NUMBERS.read_text())["points"]
    assert sorted(got) == sorted(want)
    for n in want:
        assert [r["p0"] for r in got[n]] == [r["p0"] for r in want[n]]
        for g, w in zip(got[n], want[n], strict=True):
            for key in ("n_tissues", "n_G", "n_rigid", "n_not_computed", "failed", "missing"):
                assert g.get(key) == w.get(key), (n, w["p0"], key)
            for key in ("mean_G", "mean_du", "frac_zero"):
                if w.get(key) is None:
                    assert g.get(key) is None or g[key] != g[key], (n, w["p0"], key)
                else:
                    want_v = pytest.approx(w[key], rel=1e-12, nan_ok=True)
                    assert g[key] == want_v, (n, w["p0"], key)


def _synthetic_report():
    est = {"value": 3.83, "ci": [3.82, 3.845]}
    row = {
        "p0": 3.8, "n_tissues": 4, "n_G": 4, "n_rigid": 3, "frac_rigid": 0.75, "mean_G": 0.01,
        "se_G": 0.002, "n_barriers": 8, "mean_du": 0.02, "se_du": 0.003, "frac_zero": 0.125,
        "failed": 1, "refused": 0, "missing": 2, "n_uncertified": 1, "n_relax_failed": 0,
        "n_not_computed": 0,
    }  # fmt: skip
    return {
        "published": 3.81,
        "points": {"64": [row], "256": [{**row, "n_barriers": 0}]},
        "p0_star": {"64": {"G_half": est, "zero_half": est}, "256": {"G_half": est}},
        "crossings": [
            {
                "observable": "rigid",
                "sizes": [64, 256],
                "value": None,
                "ci": [None, None],
                "fraction": 0.1,
            },
        ],  # fmt: skip
        "collapses": [
            {
                "observable": "rigid",
                "sizes": [64, 256],
                "p0_star": 3.84,
                "p0_star_ci": [3.8, 3.9],
                "exponent": 0.3,
                "exponent_ci": [0.1, 0.5],
                "quality": 1.2,
                "n_pairs": 9,
            },
        ],  # fmt: skip
    }


def test_rigidity_tables_show_counts_failures_and_missing_estimates():
    report = _synthetic_report()
    table = readme.render_rigidity(report)
    # the tissues left out of G are counted: uncertified / relaxation failed / not computed
    assert "| 3.80 | 3/4 | 0.01 (0.002) | 1/0/0 | 3/4 | 0.01 (0.002) | 1/0/0 |" in table
    assert "| 0.02 (0.003, n=8) | 0.12 | 1/0/2 |" in table  # failed paths are counted
    assert "| fraction rigid (G > 1e-8) = 1/2 | 256 | 3.830 | 3.820 .. 3.845 |" in table
    assert "| crossing of rigid(p0) | 64 and 256 | - |  (10% of replicates cross) |" in table
    assert "a = 0.30 [0.10, 0.50], misfit 1.20 | 64, 256 | 3.840 | 3.800 .. 3.900 |" in table
    line = readme.render_rigidity_summary(report)
    assert "3.830 [3.820, 3.845] at N = 64; 3.830 [3.820, 3.845] at N = 256" in line
    assert "rigid tissues at p0 = 3.80: 3/4 at N = 64, 3/4 at N = 256" in line
    assert "Bi et al. 2015: 3.81" in line


DYNAMICS = ROOT / "docs" / "guide" / "dynamics_data"


def test_readme_dynamics_sentence_is_generated_from_the_committed_runs():
    text = (ROOT / "README.md").read_text()
    block = readme.generated_block(text, readme.DYNAMICS_BEGIN, readme.DYNAMICS_END)
    assert block == readme.render_dynamics(readme.load_dynamics(DYNAMICS))


def _kramers(arr, se, nt, pref, du):
    per = {"barrier": arr, "barrier_se": se, "n_temperatures": nt, "prefactor": pref}
    return {"n_cells": 16, "barriers": du, "per_edge": per}


def test_dynamics_numbers_count_edges_within_two_standard_errors():
    nan = float("nan")
    k = _kramers(
        arr=[0.10, 0.30, nan, 0.2, 0.5],
        se=[0.01, 0.01, nan, 0.1, 0.3],
        nt=[2, 4, 0, 1, 3],  # the fourth has one temperature: not measurable
        pref=[0.02, 0.5, nan, 9.0, 0.1],
        du=[0.115, 0.2, 0.3, 0.2, 0.1],
    )
    t = {
        "thermal": [
            {
                "T": 0.01,
                "tau_cage": 100.0,
                "tau_cage_reached": False,
                "trap_edge": 1e8,
                "trap_cell": 1e6,
            },
            {
                "T": 0.02,
                "tau_cage": 50.0,
                "tau_cage_reached": True,
                "trap_edge": 500.0,
                "trap_cell": 10.0,
            },
        ]
    }
    d = readme.dynamics_numbers(k, t)
    # edge 0: |0.10 - 0.115| = 1.5 se (in); edge 1: 10 se (out); edge 4: 1.33 se (in)
    assert (d["n_measurable"], d["n_within"]) == (3, 2)
    assert d["prefactor_ratio"] == pytest.approx(0.5 / 0.02)  # the one-temperature edge is out
    assert d["edge_trap_orders"] == pytest.approx([1.0, 6.0])
    # only the reached row counts for the cell trap: 50 against 10
    assert d["cell_trap_factor"] == pytest.approx(5.0)
    assert d["cell_trap_T"] == [0.02, 0.02]
    assert "2 of 3 measurable edges of a 16-cell tissue" in readme.render_dynamics(d)


def test_dynamics_command_prints_the_sentence(capsys):
    assert readme.main(["--dynamics", str(DYNAMICS)]) == 0
    assert "measurable edges" in capsys.readouterr().out
    assert readme.main(["--dynamics", "/nonexistent/folder"]) == 2


def test_readme_docs_build_time_is_the_measured_one():
    """The README's docs-build paragraph is ``render`` of the committed measurement
    (``python benchmarks/bench_docs.py --write``), never typed by hand."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "bench_docs", ROOT / "benchmarks" / "bench_docs.py"
    )
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    n = json.loads((ROOT / "docs" / "guide" / "docs_build.json").read_text())
    assert bench.generated_block((ROOT / "README.md").read_text()) == bench.render(n)
    assert n["scripts"] and n["wall_s"] >= max(n["scripts"].values())
    assert bench.minutes(372.4) == "6 min 12 s" and bench.minutes(41.2) == "41 s"


def test_the_scene_guide_presets_table_is_generated_from_presets():
    from intercalate.presets import PRESETS
    from intercalate.scene.schema import PRESETS_BEGIN, PRESETS_END, presets_markdown

    page = (ROOT / "docs" / "guide" / "scenes.md").read_text()
    block = readme.generated_block(page, PRESETS_BEGIN, PRESETS_END)
    assert block == presets_markdown()
    for name, acc in PRESETS.items():  # each preset's K and tolerance, as the code has them
        assert f"| `{name}` | {acc.K} | {acc.tolerance:g} |" in block


def test_the_presets_option_rewrites_only_the_block(tmp_path, capsys):
    from intercalate.scene.schema import PRESETS_BEGIN, PRESETS_END

    page = tmp_path / "p.md"
    page.write_text(f"before\n{PRESETS_BEGIN}\n| stale |\n{PRESETS_END}\nafter\n")
    assert readme.main(["--presets", str(page)]) == 0
    text = page.read_text()
    assert "| stale |" not in text and text.startswith("before\n") and text.endswith("after\n")
    from intercalate.presets import PRESETS

    assert f"| `default` | {PRESETS['default'].K} |" in text
    assert readme.main(["--presets", str(page)]) == 0 and "unchanged" in capsys.readouterr().out

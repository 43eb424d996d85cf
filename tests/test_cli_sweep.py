"""``intercalate sweep`` (cli/sweep.py): a small grid run end to end into a store, resumed
from it without computing anything, its JSON records; the study and option errors are one
line with exit code 2. (The sweep itself: test_survey_sweep.py.)"""

from __future__ import annotations

import json

import pytest

from intercalate.cli import main as cli_main
from intercalate.cli.sweep import select_sweeps
from intercalate.survey.sweep import Sweep


def test_select_sweeps_keeps_the_named_ones_in_the_study_order():
    study = {n: Sweep({"p0": [3.7]}, seeds=1, name=n) for n in ("a", "b", "c")}
    assert list(select_sweeps(study, None)) == ["a", "b", "c"]
    assert list(select_sweeps(study, "c, a")) == ["a", "c"]
    with pytest.raises(ValueError, match="no sweep x; its sweeps are a, b, c"):
        select_sweeps(study, "a,x")


def test_a_grid_runs_into_the_store_and_resumes_from_it(tmp_path, capsys):
    store, out = tmp_path / "s.sqlite", tmp_path / "r.json"
    argv = ["sweep", "--param", "p0=3.7,3.8", "--set", "kappa=1", "--cells", "16",
            "--seeds", "2", "--edges-per-tissue", "1", "--setting", "K=4", "--store",
            str(store), "--executor", "serial", "-q", "--json", str(out)]  # fmt: skip
    assert cli_main(argv) == 0
    text = capsys.readouterr().out
    assert "2 points (p0 = 3.7, 3.8)" in text and "p0=3.7" in text
    first = json.loads(out.read_text())[0]
    assert [r["values"]["p0"] for r in first] == [3.7, 3.8]
    assert all(r["n_tissues"] == 2 and r["n_valid"] + r["counts"]["failed"] == 2 for r in first)
    # --no-compute reads the same store: the same summaries
    assert cli_main([*argv, "--no-compute"]) == 0
    again = json.loads(out.read_text())[0]
    assert [r["mean_du"] for r in again] == [r["mean_du"] for r in first]
    # the rows are the Sweep's own: the same sweep built in Python reads them
    sw = Sweep({"p0": [3.7, 3.8]}, n_cells=16, seeds=2, params={"kappa": 1},
               settings={"K": 4}, edges_per_tissue=1)  # fmt: skip
    assert [p.mean_du for p in sw.collect(store).points] == [r["mean_du"] for r in first]


@pytest.mark.parametrize(
    "argv, match",
    [
        (["sweep", "--param", "gama=1"], "unknown sweep parameter 'gama'"),
        (["sweep", "--param", "local_rtol=0.01,0"], "local_rtol must be a number in (0, 1)"),
        (["sweep", "--study", "sizes", "--tissues", "64=x", "--no-compute"], "--tissues"),
        (["sweep", "--study", "sizes", "--edges", "64=0", "--no-compute"], "N=EDGES with"),
        (["sweep", "--study", "protocol", "--only", "nothing", "--no-compute"], "no sweep"),
    ],
)
def test_bad_options_are_one_line_and_exit_code_2(argv, match, capsys, tmp_path):
    assert cli_main([*argv, "--store", str(tmp_path / "s.sqlite")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0] and "Traceback" not in err[0]


def test_sizes_study_edges_per_size_extend_the_store(tmp_path, capsys):
    """``--edges N=K``: K barrier edges a tissue of that size, the first K of the tissue's
    fixed permutation, so a larger K adds rows and keeps the stored ones."""
    import sqlite3

    store = tmp_path / "sizes.sqlite"
    base = ["sweep", "--study", "sizes", "--only", "N64", "--p0", "3.70", "--tissues", "64=1"]
    base += ["--n-boot", "0", "-q", "--store", str(store)]

    def barrier_rows():
        with sqlite3.connect(store) as db:
            q = "select edge_id, barrier from transitions where task like 'barrier%'"
            return dict(db.execute(q).fetchall())

    assert cli_main([*base, "--edges", "64=1"]) == 0
    one = barrier_rows()
    assert len(one) == 1
    assert cli_main([*base, "--edges", "64=2"]) == 0
    two = barrier_rows()
    assert len(two) == 2 and all(two[e] == b for e, b in one.items())
    capsys.readouterr()


def test_sizes_study_pairs_neighbouring_points_and_reports_it(tmp_path, capsys):
    """The study computes the rows that pair its edges across neighbouring points (once: a
    second run computes none) and reports the paired differences in its JSON and page."""
    store = tmp_path / "sizes.sqlite"
    out = tmp_path / "sizes.json"
    argv = ["sweep", "--study", "sizes", "--only", "N64", "--p0", "3.70,3.74"]
    argv += ["--tissues", "64=2", "--edges", "64=2", "--n-boot", "0", "-q"]
    argv += ["--store", str(store), "--json", str(out), "-j", "1"]
    assert cli_main(argv) == 0
    first = capsys.readouterr().out
    assert "N64: pairing neighbouring points:" in first
    paired = json.loads(out.read_text())["du_paired"]["64"]
    (q,) = paired["pairs"]
    assert q["p0"] == [3.70, 3.74] and q["n_tissues"] == 2
    assert 4 <= q["n_wanted"] <= 8 and q["n_matched"] <= q["n_wanted"]
    assert "Paired: the same pairs told apart" in first
    assert cli_main(argv) == 0
    again = capsys.readouterr().out
    assert " 0 to compute" in again
    assert json.loads(out.read_text())["du_paired"]["64"] == paired


def test_verify_recomputes_stored_rows_and_exits_1_when_one_moved(tmp_path, capsys):
    import sqlite3

    store = tmp_path / "sizes.sqlite"
    base = ["sweep", "--study", "sizes", "--only", "N64", "--p0", "3.70", "--tissues", "64=1"]
    base += ["--edges", "64=2", "--n-boot", "0", "-q", "--store", str(store)]
    assert cli_main(base) == 0
    capsys.readouterr()
    assert cli_main([*base, "--verify", "5"]) == 0
    out = capsys.readouterr().out
    assert "2 of 2 stored rows recomputed" in out and "2 equal (same bits and status)" in out
    with sqlite3.connect(store) as db:
        db.execute(
            "update transitions set barrier = barrier * 1.01 where task like 'barrier%' "
            "and edge_id = (select min(edge_id) from transitions where task like 'barrier%')"
        )
    assert cli_main([*base, "--verify", "5"]) == 1
    cap = capsys.readouterr()
    assert "1 moved" in cap.out and "verify: 1 rows moved beyond rel. 1e-09" in cap.err
    assert "Traceback" not in cap.err


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--study", "sizes", "--verify", "0"], "--verify: K must be >= 1"),
        (["--study", "p0", "--verify", "1"], "--verify works with --study sizes"),
        (["--study", "sizes", "--only", "N64", "--verify", "1"], "holds no barrier row"),
    ],
)
def test_verify_bad_requests_are_one_line(tmp_path, capsys, extra, match):
    assert cli_main(["sweep", *extra, "-q", "--store", str(tmp_path / "empty.sqlite")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]


def test_local_rtol_reaches_the_barrier_rows_and_the_text_says_so(tmp_path, capsys):
    import sqlite3

    store = tmp_path / "s.sqlite"
    argv = ["sweep", "--param", "p0=3.7", "--set", "kappa=1", "--cells", "16", "--seeds", "1",
            "--edges-per-tissue", "2", "--setting", "K=4", "--setting", "local_rtol=0.01",
            "--store", str(store), "--executor", "serial", "-q"]  # fmt: skip
    assert cli_main(argv) == 0
    out = capsys.readouterr().out
    with sqlite3.connect(store) as db:
        rows = db.execute(
            "select extra from transitions where task = 'barrier/v3' and status = 'ok'"
        ).fetchall()
    extra = [json.loads(x) for (x,) in rows]
    assert len(extra) == 2 and all(x["local_rings"] >= 1 and "local_reason" in x for x in extra)
    n_whole = sum(x["local_whole"] for x in extra)  # 16 cells: patches reach around the box
    assert "local_rtol=0.01 (barriers on local patches)" in out
    assert f"barriers from local patches at rtol 0.01: {2 - n_whole} of 2" in out
    assert f"{n_whole} on the whole tissue" in out

"""intercalate.cli.rosette: the ``rosette`` subcommand's options and its table."""

from __future__ import annotations

import argparse

import pytest

from intercalate.cli import rosette


def test_options_and_their_defaults():
    args = rosette.add_arguments(argparse.ArgumentParser()).parse_args([])
    assert (args.honeycomb, args.cells, args.seeds, args.first_edges) == (False, 64, "1", 6)
    assert (args.p0, args.kappa, args.K) == (3.722, 1.0, 20)
    sub = argparse.ArgumentParser().add_subparsers()
    rosette.register(sub)
    parsed = sub.choices["rosette"].parse_args(["--honeycomb", "-K", "5"])
    assert parsed.func is rosette.run_from_args and parsed.honeycomb and parsed.K == 5


def test_bad_option_value_exits_2_naming_it(capsys):
    with pytest.raises(SystemExit) as e:
        rosette.main(["--cells", "many"])
    assert e.value.code == 2
    assert "--cells" in capsys.readouterr().err


def test_honeycomb_table_rows_ratio_and_count(capsys):
    assert rosette.main(["--honeycomb", "-K", "4"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == [
        "tissue", "e1", "e2", "T1(e1)", "T1(e2)", "rosette", "ratio", "U4-UA", "U5-UA"
    ]  # fmt: skip
    rows = [ln for ln in lines[1:-1] if ln.startswith("honeycomb 4x4")]
    assert rows, lines
    n_ge = 0
    for ln in rows:
        cols = ln[len("honeycomb 4x4") :].split()
        t1_e1, t1_e2, barrier, ratio = (float(c) for c in cols[2:6])
        assert t1_e1 > 0 and t1_e2 > 0 and barrier > 0
        assert ratio == pytest.approx(barrier / max(t1_e1, t1_e2), abs=0.01)
        n_ge += barrier >= max(t1_e1, t1_e2)
    assert lines[-1] == f"rosette barrier >= max(T1(e1), T1(e2)) in {n_ge} of {len(rows)} rosettes"

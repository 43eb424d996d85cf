"""``intercalate paper`` (``intercalate.cli.paper``): ``numbers`` prints the side-by-side table
of its stores and ``passive`` the passive-T1 comparison of the tissues both stores hold, each
as :mod:`intercalate.analysis.paper` computes it (the analysis: test_analysis_paper.py)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from intercalate.analysis import paper
from intercalate.cli import main
from intercalate.survey import SurveySettings, SurveyStore, TissueSpec


def write_store(path, seeds, *, scale=1.0, n=60):
    """A survey store of synthetic rows (barriers falling with Q_S), one tissue per seed."""
    with SurveyStore(path) as st:
        for seed in seeds:
            rng = np.random.default_rng(seed)
            q = rng.integers(-2, 3, n)
            rows = [
                {
                    "edge_id": e,
                    "Q_S": float(q[e]),
                    "L": float(rng.uniform(0.2, 0.8)),
                    "barrier": float(scale * (0.02 + rng.exponential(0.1 - 0.03 * q[e]))),
                    "flagged": bool(e % 7 == 0),
                    "status": "failed" if e == n - 1 else "ok",
                }
                for e in range(n)
            ]
            st.put_rows("barrier", TissueSpec(16, seed=seed), SurveySettings(K=4), rows)
    return path


@pytest.fixture
def fewer_lr_samples(monkeypatch):
    """``paper_numbers`` calibrates its likelihood-ratio test with 200 synthetic samples: 2 here."""
    monkeypatch.setattr(
        paper, "analyze_barriers", functools.partial(paper.analyze_barriers, n_sim_lr=2)
    )


@pytest.mark.filterwarnings("ignore:no candidate threshold")
def test_numbers_prints_the_table_of_each_store(tmp_path, capsys, fewer_lr_samples):
    a = write_store(tmp_path / "one.sqlite", [1, 2], n=30)
    b = write_store(tmp_path / "two.sqlite", [3], scale=2.0, n=30)
    argv = ["paper", "numbers", str(a), str(b), "--no-tissues", "--n-boot", "20", "--n-sim", "9"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    expected = {}
    for p in (a, b):
        with SurveyStore(p) as st:
            expected[p.stem] = paper.paper_numbers(st.table(), None, n_boot=20, n_sim=9)
    table = paper.numbers_markdown(expected)
    assert out.startswith(table + "\n")
    assert table.splitlines()[0] == "| quantity | paper | one | two |"
    assert "| tissues × cells | 6 × 64 | 2 × 64 | 1 × 64 |" in table
    assert "| paths (valid / failed) | — | 58 / 2 | 29 / 1 |" in table
    assert "\none:\n" in out and "\ntwo:\n" in out  # the detailed report of each


@pytest.mark.filterwarnings("ignore:no candidate threshold")
def test_passive_compares_only_the_tissues_of_both_stores(tmp_path, capsys):
    fixed = write_store(tmp_path / "fixed.sqlite", [1, 2])
    passive = write_store(tmp_path / "passive.sqlite", [1], scale=1.1)
    assert main(["paper", "passive", str(fixed), str(passive), "--n-boot", "30"]) == 0
    out = capsys.readouterr().out
    with SurveyStore(fixed) as st:
        tab = st.table()
    with SurveyStore(passive) as st:
        ptab = st.table()
    one = np.asarray(tab["seed"]) == 1  # tissue 2 is not in the passive store: left out
    cmp = paper.passive_comparison({k: np.asarray(v)[one] for k, v in tab.items()}, ptab, n_boot=30)
    assert out.startswith(cmp.to_markdown() + "\n")
    assert [s.n for s in cmp.sets] == [59, 50, 59]  # (a) valid, (b) clean, (c) valid
    for s in cmp.sets[1:]:
        assert f"{s.name} vs {cmp.sets[0].name}: " in out


def test_a_subcommand_is_required(capsys):
    with pytest.raises(SystemExit) as e:
        main(["paper"])
    assert e.value.code == 2
    assert "numbers" in capsys.readouterr().err

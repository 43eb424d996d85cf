"""The barrier sample (`intercalate.analysis.barrier_sample`): tables, cleaning, histograms."""

from __future__ import annotations

import csv
import io
import sqlite3

import numpy as np
import pytest

from intercalate.analysis.barrier_sample import (
    as_columns,
    barrier_density,
    clean_barriers,
    prepare_barriers,
    survey_arrays,
)

# --------------------------------------------------------------------------------------------
# input handling
# --------------------------------------------------------------------------------------------


def test_prepare_barriers_zeros_negatives_and_failures():
    du = [0.5, 0.0, 3e-9, -4e-9, np.nan, np.inf, 1.5, -0.2]
    with pytest.warns(RuntimeWarning, match="1 barriers below"):
        s = prepare_barriers(du)
    assert s.n_input == 8
    assert s.n_nonfinite == 2
    assert s.n_negative == 1
    assert s.n_zero == 3  # 0, 3e-9 and -4e-9 are "no barrier"
    np.testing.assert_array_equal(s.values, [0.5, 0.0, 0.0, 0.0, 1.5])
    assert s.mean == pytest.approx(2.0 / 5)  # zeros count in <du>
    np.testing.assert_array_equal(s.positive, [0.5, 1.5])
    assert prepare_barriers(s) is s


def test_prepare_barriers_mask_and_clean_barriers():
    du = np.array([1.0, 2.0, 1e-12, 4.0])
    s = prepare_barriers(du, mask=[True, False, True, True])
    np.testing.assert_array_equal(s.values, [1.0, 0.0, 4.0])
    v, keep = clean_barriers(np.array([1.0, np.nan, 1e-10]))
    np.testing.assert_array_equal(keep, [True, False, True])
    assert v[2] == 0.0
    with pytest.raises(ValueError, match="mask"):
        prepare_barriers(du, mask=[True])


def test_as_columns_reads_every_table_form():
    text = "barrier,Q_S,status,clean\n0.5,1,ok,True\n,2,failed,false\n1.5,-1,flagged,FALSE\n"
    rows = list(csv.DictReader(io.StringIO(text)))
    cols = as_columns(rows)
    np.testing.assert_array_equal(cols["barrier"], [0.5, np.nan, 1.5])
    np.testing.assert_array_equal(cols["Q_S"], [1.0, 2.0, -1.0])
    assert cols["clean"].dtype == bool and cols["clean"].tolist() == [True, False, False]
    assert cols["status"].tolist() == ["ok", "failed", "flagged"]

    rec = np.array([(0.5, 1), (1.5, -1)], dtype=[("barrier", float), ("Q_S", int)])
    assert as_columns(rec)["Q_S"].tolist() == [1, -1]

    con = sqlite3.connect(":memory:")
    con.row_factory = sqlite3.Row
    con.execute("create table t (barrier real, Q_S integer)")
    con.executemany("insert into t values (?, ?)", [(0.5, 1), (None, 2)])
    cols = as_columns(con.execute("select * from t").fetchall())
    np.testing.assert_array_equal(cols["barrier"], [0.5, np.nan])

    assert as_columns({"a": [1, 2]})["a"].tolist() == [1, 2]
    assert as_columns({"a": [1], "b": [2]}, names=["b", "c"]).keys() == {"b"}
    # 0/1 text stays numeric; text that is neither numbers nor booleans stays text
    assert as_columns({"n": ["0", "1"]})["n"].tolist() == [0.0, 1.0]
    assert as_columns({"j": ['{"a": 1}', "x"]})["j"].dtype.kind == "U"
    with pytest.raises(TypeError):
        as_columns([1, 2, 3])


def test_survey_arrays_split_clean_and_valid():
    table = {
        "barrier": np.array([0.1, np.nan, 0.3, 0.4]),
        "Q_S": np.array([0.0, 1.0, 2.0, 0.0]),
        "L": np.array([0.5, 0.6, 0.7, 0.8]),
        "status": np.array(["ok", "failed", "flagged", "ok"]),
    }
    a = survey_arrays(table)
    assert a["valid"].tolist() == [True, False, True, True]
    assert a["clean"].tolist() == [True, False, False, True]  # no path flags: by status
    assert set(a) == {"du", "q_s", "L", "valid", "clean"}
    # the barrier task writes the path flags into the JSON extra column
    table["status"] = np.array(["ok", "failed", "ok", "ok"])
    table["extra"] = np.array(
        ['{"flagged": false, "n_collapsed": 0}', "", '{"flagged": true}', '{"n_collapsed": 2}']
    )
    a = survey_arrays(table)
    assert a["flagged"].tolist() == [False, False, True, True]
    assert a["clean"].tolist() == [True, False, False, False]
    # or a boolean column (or SQLite's 0/1)
    table["flagged"] = np.array([False, False, False, True])
    assert survey_arrays(table)["clean"].tolist() == [True, False, True, False]
    table["flagged"] = np.array([0, 0, 0, 1])
    assert survey_arrays(table)["clean"].tolist() == [True, False, True, False]
    # without a Q_S column, Q_S comes from the end cells' side numbers (-1: missing)
    z = survey_arrays({"barrier": [0.1, 0.2, 0.3], "Z_S1": [5, 7, -1], "Z_S2": [5, 6, 6]})
    np.testing.assert_array_equal(z["q_s"], [2.0, -1.0, np.nan])
    b = survey_arrays({"du": [1.0, np.nan]}, du="du")
    assert b["valid"].tolist() == [True, False] and b["clean"].tolist() == [True, False]
    with pytest.raises(KeyError):
        survey_arrays({"x": [1.0]})


def test_barrier_density_is_normalised_to_the_whole_sample():
    rng = np.random.default_rng(0)
    du = rng.exponential(2.0, 5000)
    du[:500] = 0.0
    h = barrier_density(du, bins=40)
    assert h.scale == pytest.approx(du.mean())
    assert np.sum(h.density * h.widths) == pytest.approx(1.0)
    hl = barrier_density(du, bins=20, log_bins=True)
    # zeros fall outside logarithmic bins but still count in n
    assert np.sum(hl.density * hl.widths) == pytest.approx(0.9)
    assert np.all(hl.centers > hl.edges[:-1]) and np.all(hl.centers < hl.edges[1:])

"""survey/sweep_results.py on hand-made rows: how each stored row counts (kinds), a tissue's
result, and a point's summary against numbers computed here by hand (pooled mean, the
cluster-robust error with tissues as units, floppy and frustrated tissues)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from intercalate.recipe import TissueSpec
from intercalate.survey.sweep_results import (
    ROW_KINDS,
    classify_row,
    summarise_point,
    tissue_result,
)

ZERO = 1e-8


def ok(e, b, **kw):
    return {"edge_id": e, "status": "ok", "reason": "", "barrier": b, **kw}


def failed(e, reason, **kw):
    return {"edge_id": e, "status": "failed", "reason": reason, **kw}


def trow(e_cell, **extra):
    return {"edge_id": 0, "status": "ok", "extra": {"energy_per_cell": e_cell,
            "shape_index_mean": 3.8, **extra}}  # fmt: skip


@pytest.mark.parametrize(
    "row, floppy, want",
    [
        (ok(1, 0.2), False, (0.2, "ok")),
        (ok(1, 5e-9), False, (0.0, "zero")),
        (ok(1, 5e-9), True, (0.0, "floppy_zero")),
        (failed(1, "refused: the flip would make a two-sided cell"), False, (np.nan, "refused")),
        (failed(1, "edge 99 is not in the tissue (0..47)"), False, (np.nan, "absent")),
        (failed(1, "did not converge", protocol_barrier=1e-12), True, (0.0, "floppy_zero")),
        (failed(1, "did not converge", protocol_barrier=1e-12), False, (np.nan, "failed")),
        (failed(1, "did not converge", protocol_barrier=0.3), True, (np.nan, "failed")),
        (ok(1, None), False, (np.nan, "failed")),
        (failed(-1, "task crashed"), False, (np.nan, "failed")),
    ],
)
def test_each_row_is_one_kind(row, floppy, want):
    du, kind = classify_row(row, floppy, ZERO)
    assert kind == want[1] and kind in ROW_KINDS
    assert (math.isnan(du) and math.isnan(want[0])) or du == want[0]


def test_a_tissue_result_sorts_rows_and_marks_what_counts():
    spec = TissueSpec(16, seed=1)
    rows = [ok(7, 0.3), failed(2, "refused: x"), ok(4, 1e-9)]
    t = tissue_result(spec, trow(0.02, G=0.5, G_certified=True), rows, 1, ZERO, 1e-10)
    assert t.edge_ids.tolist() == [2, 4, 7]
    assert t.kinds.tolist() == ["refused", "zero", "ok"]
    assert t.valid.tolist() == [False, True, True]
    assert t.du[t.valid].tolist() == [0.0, 0.3]
    assert t.energy_per_cell == 0.02 and not t.floppy and t.shear_modulus == 0.5
    assert t.n_missing == 1
    # an uncertified modulus is not a number; a missing tissue row is NaN, not floppy
    t2 = tissue_result(spec, trow(0.02, G=0.5, G_certified=False), [], 0, ZERO, 1e-10)
    assert math.isnan(t2.shear_modulus)
    t3 = tissue_result(spec, None, [], 0, ZERO, 1e-10)
    assert math.isnan(t3.energy_per_cell) and not t3.floppy


def test_the_point_summary_is_the_pooled_mean_with_tissues_as_units():
    specs = [TissueSpec(16, seed=s, params={"p0": 3.85, "kappa": 2.0}) for s in (1, 2, 3)]
    tissues = [
        tissue_result(specs[0], trow(0.01, min_sides=4), [ok(0, 0.1), ok(1, 0.3)], 0, ZERO, 1e-10),
        tissue_result(specs[1], trow(0.02, min_sides=5), [ok(0, 0.2)], 0, ZERO, 1e-10),
        tissue_result(
            specs[2], trow(1e-12, min_sides=4), [ok(0, 1e-13), failed(3, "x")], 2, ZERO, 1e-10
        ),  # fmt: skip
    ]
    point = SimpleNamespace(values={"p0": 3.85}, label="p0=3.85", specs=specs)
    s = summarise_point(point, tissues, ZERO, 1e-10)
    # by hand: sums per tissue 0.4, 0.2, 0.0 over sizes 2, 1, 1
    m = 0.6 / 4
    resid = np.array([0.4 - 2 * m, 0.2 - m, 0.0 - m])
    se = math.sqrt(3 / 2 * np.sum(resid**2)) / 4
    assert s.mean_du == pytest.approx(m, rel=1e-12) and s.se_du == pytest.approx(se, rel=1e-12)
    assert s.n_valid == 4 and s.n_tissues == 3
    assert s.frac_zero == pytest.approx(1 / 4)
    assert s.n_floppy == 1 and s.n_floppy_zero == 1 and s.frac_floppy == pytest.approx(1 / 3)
    # p0 = 3.85 >= 3.812: the rigid tissue with a square cell is counted as frustrated
    assert s.n_frustrated == 1
    assert s.counts["failed"] == 1 and s.counts["missing"] == 2
    assert s.kappa == 2.0 and s.mean_du_over_kappa == pytest.approx(m / 2)
    assert s.energy_per_cell == pytest.approx(np.mean([0.01, 0.02, 1e-12]))
    assert np.array_equal(np.sort(s.barriers()), np.sort([0.1, 0.3, 0.2, 0.0]))
    assert "tissues" not in s.as_dict() and s.as_dict()["frac_floppy"] == s.frac_floppy

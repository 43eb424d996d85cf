"""Parameter sweeps (`intercalate.survey.sweep`) on small real tissues: 16 cells, K = 5.

What is checked: the routing of swept names to specs and settings; the deterministic edge
subsets; that <du> falls with p0 on a fixed tissue set (and the relaxed energy falls, the
shape index rises); floppy detection well above p0* (every barrier reported as exactly 0
with the floppy flag, the raw values being solver noise) and at p0 = 4 (floppy, with the
real barriers of pentagons kept); that a sweep resumes after rows are lost, computing only
those rows and reproducing them; and the p0* estimators on synthetic data with known answers.
"""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from intercalate.analysis.rigidity_barriers import FLOPPY_ENERGY_TOL, regular_polygon_shape_index
from intercalate.recipe import barrier_task
from intercalate.survey import SurveySettings, SurveyStore, TissueSpec, comparable
from intercalate.survey.sweep import Sweep, parse_values, zero_tolerance

BARRIER = barrier_task.task_name

SMALL = dict(n_cells=16, edges_per_tissue=6, settings={"K": 5})


def test_parse_values_ranges_lists_and_words():
    assert parse_values("3.60:3.70:0.02") == [3.6, 3.62, 3.64, 3.66, 3.68, 3.7]
    assert parse_values("1,2.5,rsa,true") == [1, 2.5, "rsa", True]
    with pytest.raises(ValueError):
        parse_values("1:2:0")


def test_names_are_routed_to_specs_params_and_settings():
    sw = Sweep(
        {"p0": [3.7, 3.8], "method": ["rsa", "poisson"], "passive_t1": [False, True]},
        n_cells=16,
        seeds=[4, 5],
        params={"kappa": 2.0},
        extra={"relax_topology": "fixed"},
    )
    assert len(sw.points) == 8 and len(sw.specs) == 8  # settings do not make new tissues
    p = sw.points[-1]
    assert p.values == {"p0": 3.8, "method": "poisson", "passive_t1": True}
    assert p.settings.passive_t1 is True and sw.points[0].settings.passive_t1 is False
    s = p.specs[0]
    assert (s.method, s.seed, s.params, s.extra) == (
        "poisson",
        4,
        {"kappa": 2.0, "p0": 3.8},
        {"relax_topology": "fixed"},
    )
    z = Sweep({"kappa": [1, 2], "n_cells": [16, 36]}, zip_axes=True, seeds=1)
    assert [(q.specs[0].n_cells, q.specs[0].params["kappa"]) for q in z.points] == [
        (16, 1),
        (36, 2),
    ]
    with pytest.raises(ValueError, match="unknown sweep parameter 'gama'.*did you mean 'gamma'"):
        Sweep({"gama": [1.0]})
    with pytest.raises(ValueError, match="equal lengths"):
        Sweep({"kappa": [1, 2], "p0": [3.7]}, zip_axes=True)


def test_local_rtol_is_a_sweep_axis_of_the_settings():
    """Swept ``local_rtol``: one point per value, the same tissues, settings keyed apart
    from each other and from the whole-tissue settings (so no row is shared by mistake)."""
    sw = Sweep({"local_rtol": [0.01, 0.001]}, n_cells=16, seeds=[1, 2])
    assert [p.settings.local_rtol for p in sw.points] == [0.01, 0.001]
    assert len(sw.specs) == 2  # settings do not make new tissues
    keys = {p.settings.key for p in sw.points} | {SurveySettings().key}
    assert len(keys) == 3
    with pytest.raises(ValueError, match="local_rtol must be a number in"):
        _ = Sweep({"local_rtol": [1.5]}, n_cells=16, seeds=1).points


def test_edge_subsets_are_deterministic_and_shared_across_points():
    sw = Sweep({"p0": [3.7, 3.9]}, n_cells=64, seeds=3, edges_per_tissue=16)
    a, b = sw.points[0].specs[0], sw.points[1].specs[0]
    ea, eb = sw.edges_for(a), sw.edges_for(b)
    assert ea == eb  # same seed, same ids at every point
    assert len(ea) == 16 == len(set(ea)) and 0 <= min(ea) and max(ea) < 3 * 64
    assert sw.edges_for(sw.points[0].specs[1]) != ea  # another seed, another subset
    assert Sweep({"p0": [3.7]}, n_cells=64, seeds=3, edges_per_tissue=16).edges_for(a) == ea
    assert sw.n_transitions() == 2 * 3 * 16
    assert Sweep({"p0": [3.7]}, n_cells=4, seeds=1, edges_per_tissue=99).edges_for(
        TissueSpec(4, seed=1)
    ) == list(range(12))


def test_zero_tolerance_follows_the_solver_tolerance():
    assert zero_tolerance(SurveySettings()) == pytest.approx(1e-8)
    assert zero_tolerance(SurveySettings(tolerance=1e-7)) == pytest.approx(1e-6)
    assert regular_polygon_shape_index(6) == pytest.approx(3.7224, abs=1e-4)
    assert regular_polygon_shape_index(4) == pytest.approx(4.0)
    assert regular_polygon_shape_index(3) == pytest.approx(4.5590, abs=1e-4)


def test_mean_barrier_falls_with_p0_on_a_fixed_tissue_set(tmp_path):
    sw = Sweep({"p0": [3.65, 3.75, 3.85]}, seeds=3, **SMALL)
    res = sw.run(tmp_path / "s.sqlite", executor="serial", progress=False)
    du = res.column("mean_du")
    assert np.all(np.diff(du) < 0), du
    assert np.all(np.diff(res.column("energy_per_cell")) < 0)
    assert np.all(np.diff(res.column("shape_index")) > 0)
    for p in res:
        assert p.n_tissues == 3 and p.counts["missing"] == 0
        assert p.n_valid + p.counts["failed"] + p.counts["refused"] == 18
        assert p.se_du > 0
        # the pooled mean is the mean of the point's barriers
        assert p.mean_du == pytest.approx(p.barriers().mean())
    assert res[0].n_floppy == 0 and res[0].frac_zero == 0.0
    # the same tissues at every point: each tissue's own mean falls too, for most tissues
    per = np.array([[t.du[t.valid].mean() for t in p.tissues] for p in res])
    assert np.count_nonzero(np.all(np.diff(per, axis=0) < 0, axis=0)) >= 2
    assert "p0=3.75" in res.text()


def test_well_above_the_transition_barriers_are_zero_and_tissues_floppy(tmp_path):
    store = tmp_path / "f.sqlite"
    sw = Sweep({"p0": [4.6]}, seeds=2, **SMALL)
    (p,) = sw.run(store, executor="serial", progress=False)
    assert p.n_floppy == p.n_tissues == 2
    assert all(t.energy_per_cell <= FLOPPY_ENERGY_TOL for t in p.tissues)
    assert p.n_valid >= 8
    # every measured barrier is reported as exactly zero, flagged floppy
    for t in p.tissues:
        v = t.valid
        assert np.all(t.kinds[v] == "floppy_zero") and np.all(t.du[v] == 0.0)
        assert np.all(np.abs(t.raw[v]) <= p.zero_tol)
    assert p.mean_du == 0.0 and p.frac_zero == 1.0 and p.n_floppy_zero == p.n_valid
    # the path itself reports floppy noise as exactly 0 (T1Result.floppy), so the stored
    # barriers of a floppy tissue are zeros, not 1e-17 values, outside a sweep too
    raw = np.concatenate([t.raw[t.valid] for t in p.tissues])
    assert np.all(raw == 0.0)


def test_at_p0_4_tissues_are_floppy_and_only_pentagon_barriers_survive(tmp_path):
    """At p0 = 4 every cell can reach p = p0 except a square (4.0 is its least shape
    index): a T1 that leaves a cell a square keeps a barrier; the others vanish."""
    store = tmp_path / "p4.sqlite"
    sw = Sweep({"p0": [4.0]}, seeds=[1], n_cells=16, edges_per_tissue=12, settings={"K": 5})
    (p,) = sw.run(store, executor="serial", progress=False)
    (t,) = p.tissues
    assert t.floppy
    with SurveyStore(store) as st:
        rows = {
            r["edge_id"]: r
            for r in st.rows(task=BARRIER, tissue_keys=[t.spec.key])
            if r["edge_id"] in set(t.edge_ids.tolist())
        }
    hexagonal = [
        i
        for i, e in enumerate(t.edge_ids)
        if min(rows[e]["Z_E1"], rows[e]["Z_E2"]) >= 6 and t.kinds[i] != "refused"
    ]
    assert hexagonal, "no edge between two cells of 6 or more sides in the sample"
    assert all(t.kinds[i] == "floppy_zero" and t.du[i] == 0.0 for i in hexagonal)
    positive = t.du[t.kinds == "ok"]
    assert np.all(positive > p.zero_tol)
    rigid = Sweep({"p0": [3.7]}, seeds=[1], n_cells=16, edges_per_tissue=1, settings={"K": 5})
    assert rigid.run(store, executor="serial", progress=False)[0].n_floppy == 0


def test_a_sweep_resumes_computing_only_the_missing_rows(tmp_path):
    store = tmp_path / "r.sqlite"
    sw = Sweep({"p0": [3.7, 3.8]}, seeds=2, n_cells=16, edges_per_tissue=4, settings={"K": 4})
    first = sw.run(store, executor="serial", progress=False)
    assert [s.computed for s in first.surveys] == [4, 16]
    with SurveyStore(store) as st:
        before = comparable(st.rows())
    con = sqlite3.connect(store)
    with con:
        # lose three barrier rows and one tissue row, as a kill would
        key = "task, tissue_key, settings_key, edge_id"
        lost = con.execute(
            f"SELECT {key} FROM transitions WHERE task='{BARRIER}' ORDER BY {key} LIMIT 3"
        ).fetchall()
        lost += con.execute(
            f"SELECT {key} FROM transitions WHERE task='sweep-tissue/v2' LIMIT 1"
        ).fetchall()
        con.executemany(
            "DELETE FROM transitions WHERE task=? AND tissue_key=? AND settings_key=? "
            "AND edge_id=?",
            lost,
        )
    con.close()
    partial = sw.run(store, executor="serial", progress=False, compute=False)
    assert sum(p.counts["missing"] for p in partial) == 3
    second = sw.run(store, executor="serial", progress=False)
    assert [(s.computed, s.reused) for s in second.surveys] == [(1, 3), (3, 13)]
    with SurveyStore(store) as st:
        after = comparable(st.rows())
    assert after == before
    for p1, p2 in zip(first, second, strict=True):
        assert p1.mean_du == p2.mean_du and p1.energy_per_cell == p2.energy_per_cell
    third = sw.run(store, executor="serial", progress=False)
    assert [s.computed for s in third.surveys] == [0, 0]


def test_the_sizes_and_protocol_studies_share_their_rows():
    from intercalate.survey.studies import P0_VALUES_SIZES, p0_protocol_study, p0_sizes_study

    st = p0_sizes_study()
    assert list(st) == ["N64-G", "N256-G", "N1024-G", "N64", "N256", "N1024"]
    assert [len(st[f"N{n}"].seeds) for n in (64, 256, 1024)] == [40, 20, 8]
    assert all(st[k].edges_per_tissue == 0 for k in st if k.endswith("-G"))
    assert [p.values["p0"] for p in st["N64"].points] == P0_VALUES_SIZES
    assert {3.70, 3.78, 3.83, 3.88, 3.90} <= set(P0_VALUES_SIZES)
    # a subset of p0 values or tissues is a subset of the same rows
    sub = p0_sizes_study(tissues={64: 5}, p0_values=[3.80])
    assert list(sub) == ["N64-G", "N64"]
    full = {(s.key, p.settings) for p in st["N64"].points for s in p.specs}
    assert all((s.key, p.settings) in full for p in sub["N64"].points for s in p.specs)
    pr = p0_protocol_study()
    ref = {p.values["p0"]: p for p in st["N64"].points}
    for p in pr["rsa"].points:
        q = ref[p.values["p0"]]
        assert p.settings == q.settings and [s.key for s in p.specs] == [
            s.key for s in q.specs[: len(p.specs)]
        ]
        for s in p.specs:  # the protocol's edges are a prefix of the sizes study's
            assert set(pr["rsa"].edges_for(s)) <= set(st["N64"].edges_for(s))
    assert all(p.settings.passive_t1 for p in pr["passive"].points)
    assert all(s.method == "poisson" for p in pr["poisson"].points for s in p.specs)

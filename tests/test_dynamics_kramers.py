"""Tests of intercalate.dynamics.kramers on synthetic competing escapes with known rates,
and one short real escape run."""

import numpy as np
import pytest

from intercalate.dynamics.kramers import (
    arrhenius_across_edges,
    arrhenius_per_edge,
    edge_rates,
    escape_runs,
)
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer


def _synthetic(rates, n_runs, t_max, rng):
    total = rates.sum()
    t = rng.exponential(1 / total, n_runs)
    esc = t < t_max
    which = rng.choice(len(rates), n_runs, p=rates / total)
    pairs = np.array([(2 * k, 2 * k + 1) for k in range(len(rates))])
    lost = np.where(esc[:, None], pairs[which], -1)
    return {"lost": lost, "time": np.minimum(t, t_max), "escaped": esc}, pairs


def test_competing_risk_rates_are_recovered_within_their_intervals():
    rng = np.random.default_rng(3)
    du = np.array([0.02, 0.04, 0.05, 0.07, 0.09])
    T, w = 0.01, 0.8
    rates = w * np.exp(-du / T)
    runs, pairs = _synthetic(rates, 40000, 5.0, rng)  # censoring at t_max included
    er = edge_rates(runs, pairs)
    inside = (er["lo"] <= rates) & (rates <= er["hi"])
    assert inside.sum() >= 4
    fit = arrhenius_across_edges(du, er["rate"], er["counts"], T)
    lo, hi = fit["slope_interval"]
    assert lo < -1 < hi and hi - lo < 0.3
    plo, phi = fit["prefactor_interval"]
    assert plo < w < phi


def test_per_edge_arrhenius_recovers_barriers():
    rng = np.random.default_rng(5)
    du = np.array([0.02, 0.03, 0.045])
    temps = [0.008, 0.012, 0.018]
    R, N = [], []
    for T in temps:
        runs, pairs = _synthetic(1.5 * np.exp(-du / T), 30000, 1e9, rng)
        er = edge_rates(runs, pairs)
        R.append(er["rate"])
        N.append(er["counts"])
    out = arrhenius_per_edge(temps, np.array(R), np.array(N))
    assert np.all(np.abs(out["barrier"] - du) < 4 * out["barrier_se"] + 1e-3)


def test_too_few_edges_is_refused():
    with pytest.raises(ValueError, match="too few"):
        arrhenius_across_edges([0.1, 0.2], [1.0, 0.5], [10, 10], 0.01)


def test_real_escape_runs_find_t1s_of_edges_of_the_tissue():
    model = VertexModel(kappa=1.0, p0=3.7)
    t = Minimizer(model).relax(voronoi_tissue(16, seed=5)).tissue
    pairs = [tuple(sorted(map(int, p))) for p in t.edge_cells]
    runs = escape_runs(model, t, 0.02, n_runs=6, t_max=100.0, seed=1)
    er = edge_rates(runs, pairs)
    assert runs["escaped"].all()
    assert er["counts"].sum() + er["unassigned"] == 6
    assert er["exposure"] == pytest.approx(runs["time"].sum())
    assert np.all(runs["time"] > 0)

"""The whole barrier analysis (`intercalate.analysis.barriers`), both ways."""

from __future__ import annotations

import warnings

import numpy as np

from intercalate.analysis.barriers import (
    analyze_barriers,
)

# --------------------------------------------------------------------------------------------
# the whole analysis
# --------------------------------------------------------------------------------------------


def test_analyze_barriers_reports_both_ways():
    rng = np.random.default_rng(51)
    n = 1200
    du = 0.18 + rng.exponential(1.0, n)
    clean = rng.random(n) > 0.3  # about three paths in ten flagged
    du[5] = np.nan  # a failed path
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rep = analyze_barriers(du, clean=clean, n_boot=200, n_sim=50, n_sim_lr=10, seed=1)
    assert set(rep.results) == {"all", "clean"}
    assert rep.n_paths == n - 1
    assert rep.n_flagged == int(np.sum(~clean & np.isfinite(du)))
    assert rep["clean"].fit.n == int(np.sum(clean & np.isfinite(du)))
    assert rep["all"].fit.n == n - 1
    for r in rep.results.values():
        assert r.bootstrap.contains(1.18)
    text = rep.summary()
    assert "c = " in text and "95% interval" in text
    assert "passive T1" in text and "non-finite" in text
    assert str(rep) == text
    alone = analyze_barriers(du, n_boot=50, n_sim=20, n_sim_lr=0, seed=2)
    assert set(alone.results) == {"all"} and alone.n_flagged == 0

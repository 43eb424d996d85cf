"""intercalate.render.dynamics: the dynamics figures (observables, Kramers rates)."""

from __future__ import annotations

import numpy as np

from intercalate.render import dynamics as rd


def test_figures_draw_from_the_check_dicts():
    lag = np.logspace(-1, 2, 8)
    run = {"lag_t": lag, "msd": lag * 0.01, "alpha2": 0 * lag, "fs": np.exp(-lag / 10)}
    fig = rd.figure_observables([run, run], ["a", "b"])
    assert len(fig.axes) == 3 and len(fig.axes[0].lines) == 2
    du = np.array([0.01, 0.02, 0.03, 0.2])
    rows = [
        {
            "T": T,
            "counts": np.array([50, 10, 3, 0]),
            "rate": np.exp(-du / T),
            "lo": 0.8 * np.exp(-du / T),
            "hi": 1.2 * np.exp(-du / T),
            "fits": {"all": {"prefactor": 1.0}},
        }
        for T in (0.01, 0.02)
    ]
    per = {"barrier": np.array([0.011, 0.019, np.nan, np.nan]), "barrier_se": np.full(4, 0.002)}
    fig = rd.figure_kramers({"barriers": du, "rows": rows, "per_edge": per})
    assert len(fig.axes) == 2

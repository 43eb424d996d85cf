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


def test_trap_figure_fills_the_markers_of_reached_times_only():
    rows = [
        {"T": T, "tau_cage": 10 / T, "tau_cage_reached": T > 0.015, "tau_alpha": 20 / T,
         "tau_alpha_reached": True, "trap_edge": 5 / T, "trap_cell": 8 / T}
        for T in (0.01, 0.02, 0.04)
    ]  # fmt: skip
    ax = rd.figure_trap({"thermal": rows, "omega0_note": "omega0 = 1"}).axes[0]
    assert ax.get_yscale() == "log" and "omega0 = 1" in ax.get_title()
    reached, unreached = ax.lines[0], ax.lines[1]
    np.testing.assert_array_equal(reached.get_xdata(), [0.02, 0.04])
    np.testing.assert_array_equal(unreached.get_xdata(), [0.01])
    assert unreached.get_markerfacecolor() == "none"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[-2:] == ["trap model, edge traps", "trap model, cell traps"]
    assert len(ax.lines) == 5  # no open markers for tau_alpha: every one was reached


def test_rigidity_figure_has_tau_alpha_and_the_shape_index_on_two_axes():
    rows = [
        {"p0": p, "tau_alpha": t, "tau_alpha_reached": ok, "shape_index": q}
        for p, t, ok, q in (
            (3.7, 900.0, False, 3.8),
            (3.8, 50.0, True, 3.85),
            (3.9, 5.0, True, 3.9),
        )
    ]
    fig = rd.figure_rigidity({"rows": rows, "p0_star": 3.81, "T": 0.01, "n_cells": 64})
    ax, ax2 = fig.axes
    assert ax.get_title() == "rigidity at T = 0.01 (64 cells)"
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), [50.0, 5.0])
    np.testing.assert_array_equal(ax.lines[1].get_xdata(), [3.7])
    np.testing.assert_array_equal(ax2.lines[0].get_ydata(), [3.8, 3.85, 3.9])
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "p0* = 3.81" in labels and labels[-1] == "mean shape index"

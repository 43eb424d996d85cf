"""Tests of intercalate.dynamics.caging: persistence against a Poisson closed form, the
recrossing filter, and the cell-trap model against its single-rate limit."""

import numpy as np

from intercalate.dynamics.caging import (
    cell_trap_caging_time,
    cell_trap_correlation,
    committed,
    persistence,
    persistence_time,
)


def test_persistence_of_poisson_events_is_exponential():
    rng = np.random.default_rng(0)
    rate, span, n = 0.5, 4000.0, 20
    rows = []
    for c in range(0, n, 2):  # events on pairs of cells (c, c+1)
        t = np.cumsum(rng.exponential(1 / rate, int(2 * rate * span)))
        t = t[t < span]
        rows += [[0, x, c, c + 1, -1, -1] for x in t]
    tab = np.array(sorted(rows, key=lambda r: r[1]))
    lags = np.array([0.0, 0.5, 1.0, 2.0, 4.0])
    c = persistence(tab, n, 0.0, span, lags)
    assert np.allclose(c, np.exp(-rate * lags), atol=0.02)
    tau, ok = persistence_time(
        np.linspace(0, 10, 201), persistence(tab, n, 0, span, np.linspace(0, 10, 201))
    )
    assert ok and abs(tau - 1 / rate) < 0.1


def test_committed_drops_flickers_only():
    tab = np.array(
        [
            [10, 0.1, 0, 1, 2, 3],
            [12, 0.12, 2, 3, 0, 1],  # undone at once: a flicker
            [50, 0.5, 4, 5, 6, 7],
            [900, 9.0, 6, 7, 4, 5],  # undone much later: two real T1s
        ]
    )
    out = committed(tab, min_dwell=1.0)
    assert out.shape == (2, 6) and np.array_equal(out[:, 0], [50, 900])
    assert committed(tab, min_dwell=0.0).shape == (4, 6)


def test_cell_trap_model_with_equal_barriers_is_one_exponential():
    # a honeycomb-like count: every cell has 6 edges, every edge two cells
    n = 10
    cells = np.array([(i, (i + k) % n) for i in range(n) for k in (1, 2, 3)])
    du = np.full(len(cells), 0.1)
    T, w0 = 0.02, 2.0
    r = 6 * w0 * np.exp(-0.1 / T)
    t = np.array([0.0, 1 / r, 3 / r])
    assert np.allclose(cell_trap_correlation(t, du, cells, n, T, w0), np.exp(-r * t), rtol=1e-12)
    assert abs(cell_trap_caging_time(du, cells, n, T, w0) * r - 1) < 1e-9
    # a broader barrier spread at the same mean rate cages for longer (Jensen)
    du2 = du + np.linspace(-0.02, 0.02, len(du))
    assert cell_trap_caging_time(du2, cells, n, T, w0) > cell_trap_caging_time(du, cells, n, T, w0)

"""intercalate.render.figures.sweep: <du> and c (or the shear modulus) against the swept value."""

from __future__ import annotations

import numpy as np

from intercalate.render.figures.sweep import figure_sweep

ROWS = [
    {"value": 3.7, "mean_du": 0.02, "c": 1.1, "c_lo": 1.0, "c_hi": 1.3, "point_se_du": 0.001},
    {"value": 3.8, "mean_du": 0.01, "c": None, "c_lo": None, "c_hi": None},
    {"value": 3.9, "mean_du": 0.005, "c": 1.2, "c_lo": 1.1, "c_hi": 1.25},
]


def test_with_c_the_right_panel_is_c_and_the_paper_value():
    fig = figure_sweep("p0", ROWS)
    ax1, ax2 = fig.axes
    assert ax1.get_xlabel() == "p0" and ax2.get_xlabel() == "p0"
    assert ax1.get_yscale() == "log"  # every <du> positive
    np.testing.assert_array_equal(ax1.lines[0].get_xdata(), [3.7, 3.8, 3.9])
    np.testing.assert_array_equal(ax1.lines[0].get_ydata(), [0.02, 0.01, 0.005])
    assert ax2.get_ylabel() == "c"
    y = ax2.lines[0].get_ydata()
    assert y[0] == 1.1 and np.isnan(y[1]) and y[2] == 1.2  # a missing c is a gap
    assert any(np.all(np.asarray(ln.get_ydata()) == 1.18) for ln in ax2.lines)
    assert [t.get_text() for t in ax2.get_legend().get_texts()] == ["paper: c = 1.18"]


def test_without_c_the_right_panel_is_the_shear_modulus():
    rows = [
        {"value": v, "mean_du": du, "mean_G": g}
        for v, du, g in ((16, 0.0, 0.1), (36, 0.01, None), (64, 0.02, 0.3))
    ]
    ax1, ax2 = figure_sweep("cells", rows).axes
    assert ax1.get_yscale() == "linear"  # a zero <du> cannot be drawn on a log axis
    assert ax2.get_ylabel().startswith("shear modulus G")
    g = ax2.lines[0].get_ydata()
    assert g[0] == 0.1 and np.isnan(g[1]) and g[2] == 0.3
    assert ax2.get_legend() is None

"""intercalate.render.figures.migration: Fig. 4(a) and S3 draw the curves and grids given."""

from __future__ import annotations

import numpy as np

from intercalate.render.figures.migration import figure_4a, figure_s3


def test_figure_4a_draws_one_curve_per_x_and_kmc_points_when_given():
    t = np.geomspace(0.1, 100, 20)
    curves = {"2": np.exp(-t / 2), "1.1": np.exp(-t / 30)}
    ax = figure_4a(t, curves).axes[0]
    labelled = [ln for ln in ax.lines if not ln.get_label().startswith("_")]
    assert [ln.get_label() for ln in labelled] == ["x = 2", "x = 1.1"]
    np.testing.assert_array_equal(labelled[1].get_ydata(), curves["1.1"])
    assert ax.get_xscale() == "log" and ax.get_ylim() == (0, 1.02)
    assert any(np.allclose(ln.get_ydata(), np.exp(-1)) for ln in ax.lines)  # the 1/e line
    assert "KMC" not in ax.get_title()
    kmc = {x: (t[::5], c[::5], 0.01 * np.ones(4)) for x, c in curves.items()}
    ax = figure_4a(t, curves, kmc).axes[0]
    assert "KMC" in ax.get_title()
    assert len(ax.containers) == 2  # one errorbar set per x


def test_figure_s3_contours_log10_tau_on_the_grid():
    xs = np.linspace(1.0, 2.0, 4)
    bs = np.geomspace(1e-3, 1.0, 3)
    tau = 10.0 ** (3 - np.add.outer(np.log10(bs), xs))  # log10 tau from 0 to 5
    fig = figure_s3(xs, bs, tau)
    ax = fig.axes[0]
    assert ax.get_yscale() == "log"
    assert ax.get_title() == "Fig. S3: log10 tau (4 x 3 grid)"
    assert len(fig.axes) == 2  # and the colour bar
    assert len(ax.texts) > 0  # labelled contour lines at 0.5 ... 3 lie inside the range

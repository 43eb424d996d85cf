"""``intercalate.render.figures.meanfield``: the collapse, the barrier against Q_S and the
four-cell cluster draw what they are given; the collapse's profiles are told apart."""

from __future__ import annotations

import numpy as np

from intercalate.meanfield import HEXAGON_UNIT_EDGE, FourCellCluster, compare_barriers, du_mf
from intercalate.render.figures.meanfield import plot_barrier_vs_qs, plot_cluster, plot_collapse


def synthetic_traces():
    """Traces e = e0 + B (1 - x^2) on x = l / L in [1, -1]: peak B at the flip."""
    x = np.linspace(1, -1, 41)
    return [(x * L0, e0 + B * (1 - x**2), L0) for L0, e0, B in [(0.5, 3.0, 0.2), (1.1, -7.0, 2.5)]]


def test_plots_draw_what_they_are_given():
    ax = plot_collapse(synthetic_traces(), q_s=(-4, -2, 0, 2))
    grey = [ln for ln in ax.lines if ln.get_color() == "0.6"]
    assert len(grey) == 2
    labels = [ln.get_label() for ln in ax.lines if ln.get_label().startswith("MF")]
    assert labels == ["MF $Q_S$=-4", "MF $Q_S$=-2", "MF $Q_S$=0"]  # Q_S = 2 has no barrier
    ax = plot_collapse(synthetic_traces(), barriers=[0.4, 5.0], q_s=(0,))
    grey = [ln for ln in ax.lines if ln.get_color() == "0.6"]
    np.testing.assert_allclose([g.get_ydata().max() for g in grey], [0.5, 0.5])
    t = compare_barriers([-2, -2, 0], [0.5, 0.7, 0.2])
    ax = plot_barrier_vs_qs(t)
    x, y = ax.lines[0].get_data()
    np.testing.assert_array_equal(x, [-2, 0])
    np.testing.assert_allclose(y, du_mf([-2, 0]))
    assert len(ax.containers) == 1  # the simulated error bars
    ax = plot_cluster(FourCellCluster((5, 5)), 0.3 * HEXAGON_UNIT_EDGE)
    assert len(ax.lines) == 4


def test_collapse_profiles_are_distinguishable():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from intercalate.render.figures.meanfield import plot_collapse

    fig, ax = plt.subplots()
    plot_collapse((), ax, q_s=range(-4, 1))
    looks = {(ln.get_linestyle(), ln.get_marker(), ln.get_color()) for ln in ax.lines[:5]}
    assert len(looks) == 5  # five profiles, five looks
    (zoom,) = ax.child_axes  # the zoom of the band
    y0, y1 = zoom.get_ylim()
    assert 0 < y1 - y0 < 1  # zoomed: the band is far narrower than the main axis
    plt.close(fig)

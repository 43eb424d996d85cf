"""intercalate.render.figures.common: window-less figures, saving, PNG bytes, the legend below."""

from __future__ import annotations

import numpy as np
from matplotlib.image import imread

from intercalate.render.figures.common import new_figure, outside_legend, png_bytes, save_figure


def test_new_figure_is_constrained_and_sized_in_inches():
    fig = new_figure((3.0, 2.0))
    np.testing.assert_array_equal(fig.get_size_inches(), [3.0, 2.0])
    assert type(fig.get_layout_engine()).__name__ == "ConstrainedLayoutEngine"
    assert new_figure(layout=None).get_layout_engine() is None  # overridable
    np.testing.assert_array_equal(new_figure().get_size_inches(), [5.0, 4.0])


def test_png_bytes_and_save_figure_have_the_size_of_figsize_times_dpi(tmp_path):
    fig = new_figure((2.0, 1.5))
    fig.subplots().plot([0, 1], [0, 1])
    data = png_bytes(fig, dpi=40)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert (int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")) == (80, 60)
    p = save_figure(fig, tmp_path / "new" / "dir" / "f.png", dpi=40)
    assert p == tmp_path / "new" / "dir" / "f.png"
    assert imread(p).shape[:2] == (60, 80)
    assert save_figure(fig, str(tmp_path / "f.pdf")).read_bytes()[:4] == b"%PDF"


def test_outside_legend_replaces_earlier_legends_and_lists_every_labelled_curve():
    fig = new_figure()
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1], label="first")
    ax.legend()
    outside_legend(ax)
    ax.plot([0, 1], [1, 0], label="added later")
    ax.plot([0, 1], [0.5, 0.5])  # no label: not listed
    leg = outside_legend(ax, ncol=1)
    assert ax.get_legend() is None
    assert fig.legends == [leg]
    assert [t.get_text() for t in leg.get_texts()] == ["first", "added later"]

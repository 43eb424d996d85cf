"""``intercalate.render.figures.barriers``: Fig. 2(b), Fig. 2(c), Fig. S1, the threshold scan
and the edge lengths render off-screen to PNGs that have content (no image regression)."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.image import imread
from scipy.spatial import Delaunay

from intercalate.analysis.barriers import bootstrap_tail, threshold_scan
from intercalate.analysis.topology import aboav_weaire, qs_statistics
from intercalate.render.figures.barriers import (
    figure_2b,
    figure_2c,
    figure_edge_lengths,
    figure_s1,
    new_figure,
    plot_aboav_weaire,
    plot_barrier_distribution,
    plot_threshold_scan,
    save_figure,
)


def delaunay_edges(n_points: int, seed: int) -> np.ndarray:
    """Cell pairs of a (non-periodic) Voronoi tiling of random points: its Delaunay edges."""
    pts = np.random.default_rng(seed).random((n_points, 2))
    tri = Delaunay(pts).simplices
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]]), axis=1)
    return np.unique(e, axis=0)


@pytest.fixture(scope="module")
def survey():
    """A synthetic survey: barriers falling with Q_S, growing with L."""
    rng = np.random.default_rng(0)
    n = 800
    q = rng.choice([-2, -1, 0, 1, 2], n, p=[0.1, 0.25, 0.35, 0.2, 0.1])
    L = np.clip(rng.normal(0.5, 0.15, n), 0.02, None)
    du = (0.2 + rng.exponential(1.0, n)) * np.exp(-0.5 * q) * (0.2 + L**2)
    return {"q": q, "L": L, "du": du}


def assert_png_has_content(path, min_size=(200, 200)):
    img = imread(path)
    h, w = img.shape[:2]
    assert h >= min_size[0] and w >= min_size[1]
    rgb = img[..., :3]
    non_white = np.any(rgb < 0.95, axis=-1).mean()
    assert non_white > 0.02, f"{path} is nearly blank ({non_white:.1%} drawn)"
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 20  # more than a few flat colours


def test_figure_2b(survey, tmp_path):
    b = bootstrap_tail(survey["du"], n_boot=100, seed=1)
    fig = figure_2b(survey["du"], bootstrap=b)
    ax = fig.axes[0]
    assert ax.get_yscale() == "log"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(f"{b.fit.c:.2f}" in t and "95% interval" in t for t in labels)
    path = save_figure(fig, tmp_path / "fig2b.png")
    assert_png_has_content(path)


def test_figure_2c(survey, tmp_path):
    fig = figure_2c(survey["q"], survey["du"])
    assert len(fig.axes) >= 4  # heat map, f(Q_S), P(du), colour bar
    path = save_figure(fig, tmp_path / "fig2c.png", dpi=100)
    assert_png_has_content(path)
    # given statistics are drawn as they are; a linear colour scale works too
    st = qs_statistics(survey["q"], survey["du"], scale="mean", n_boot=0)
    fig = figure_2c(survey["q"], survey["du"], stats=st, log_color=False)
    assert_png_has_content(save_figure(fig, tmp_path / "fig2c_lin.png", dpi=80))


def test_figure_s1(tmp_path):
    edges = delaunay_edges(300, seed=2)
    path = save_figure(figure_s1(edges), tmp_path / "figS1.png")
    assert_png_has_content(path)
    aw = aboav_weaire(edges)
    ax = plot_aboav_weaire(aw, mu2_fixed=True)
    assert any("measured" in t.get_text() for t in ax.get_legend().get_texts())


def test_threshold_scan_and_edge_lengths(survey, tmp_path):
    ax = plot_threshold_scan(threshold_scan(survey["du"]))
    assert_png_has_content(save_figure(ax.figure, tmp_path / "scan.png"))
    fig = figure_edge_lengths(survey["L"], survey["du"])
    assert len(fig.axes) == 2
    assert_png_has_content(save_figure(fig, tmp_path / "lengths.png", dpi=80))
    assert len(figure_edge_lengths(survey["L"]).axes) == 1


def test_plot_on_given_axes(survey, tmp_path):
    fig = new_figure((8, 3))
    a, b = fig.subplots(1, 2)
    assert plot_barrier_distribution(survey["du"], ax=a, reference=False) is a
    assert plot_threshold_scan(survey["du"], ax=b) is b
    path = save_figure(fig, tmp_path / "sub" / "two.png", dpi=60)
    assert path.exists()
    assert_png_has_content(path, min_size=(150, 400))

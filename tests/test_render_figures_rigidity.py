"""``intercalate.render.figures.rigidity``: the finite-size rigidity figure counts what it
leaves out."""

from __future__ import annotations

from matplotlib.image import imread

from intercalate.render.figures.barriers import save_figure


def test_rigidity_sizes_figure_counts_what_is_left_out(tmp_path):
    from intercalate.render.figures.rigidity import figure_rigidity_sizes

    def rows(n_unc):
        return [
            {
                "p0": p, "n_G": 4, "n_rigid": r, "frac_rigid": r / 4, "mean_G": g, "se_G": 0.1 * g,
                "n_uncertified": n_unc, "n_relax_failed": 0, "n_not_computed": 0,
                "n_barriers": 4, "mean_du": d, "se_du": 0.1 * d, "failed": 1,
            }
            for p, r, g, d in [(3.80, 4, 1e-2, 2e-2), (3.84, 2, 1e-3, 5e-3), (3.88, 0, 1e-9, 1e-3)]
        ]  # fmt: skip

    report = {
        "published": 3.81,
        "rigid_G_tol": 1e-7,
        "points": {"64": rows(1), "256": rows(0)},
        "p0_star": {"64": {"G_half": {"value": 3.84}}},
        "collapses": [
            {"observable": "rigid", "p0_star": 3.84, "p0_star_ci": [3.83, 3.85], "exponent": 0.5}
        ],
    }
    fig = figure_rigidity_sizes(report)
    a, b = fig.axes[0], fig.axes[1]
    labels = [t.get_text() for t in a.get_legend().get_texts()]
    assert "N = 64 (up to 4 tissues; 3 uncertified or failed)" in labels
    assert "N = 256 (up to 4 tissues; 0 uncertified or failed)" in labels
    assert "10^{-7}" in b.get_ylabel()
    c_labels = [t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    assert "N = 64: 12 barriers, 3 failed paths" in c_labels
    save_figure(fig, tmp_path / "r.png")
    assert imread(tmp_path / "r.png").std() > 0.01


def test_the_collapse_panel_shows_the_first_collapse_that_locates_p0_star():
    from intercalate.render.figures.rigidity import figure_rigidity_sizes

    rows = [
        {"p0": p, "frac_rigid": f, "n_G": 4, "mean_G": 1e-3, "se_G": 1e-4}
        for p, f in [(3.80, 1.0), (3.85, 0.5), (3.90, 0.0)]
    ]
    common = {"observable": "rigid", "p0_star_ci": [3.84, 3.86], "exponent": 0.3}
    every = {**common, "sizes": [64, 256, 1024], "p0_star": 3.90, "at_bound": True}
    two = {**common, "sizes": [256, 1024], "p0_star": 3.85, "at_bound": False}
    report = {
        "points": {"64": rows, "256": rows, "1024": rows},
        "p0_star": {},
        "collapses": [every, two],
    }
    ax = figure_rigidity_sizes(report).axes[3]
    assert "collapse of N = 256, 1024" in ax.get_title() and "3.850" in ax.get_title()
    assert sorted(t.get_text() for t in ax.get_legend().get_texts()) == ["N = 1024", "N = 256"]
    # none located: the panel says so
    report["collapses"] = [every]
    ax = figure_rigidity_sizes(report).axes[3]
    assert "not located" in ax.get_title()


def test_barrier_means_over_part_of_the_sample_are_drawn_hollow_and_counted():
    from intercalate.render.figures.rigidity import figure_rigidity_sizes

    rows = [
        {"p0": p, "frac_rigid": 1.0, "n_G": 4, "mean_G": 1e-3, "se_G": 1e-4, "n_barriers": nb,
         "mean_du": d, "se_du": d and 0.1 * d, "failed": 0, "missing": m}
        for p, nb, d, m in [(3.80, 8, 2e-2, 0), (3.84, 5, 5e-3, 3), (3.86, 1, 1e-8, 7),
                            (3.88, 0, None, 8)]
    ]  # fmt: skip
    ax = figure_rigidity_sizes({"points": {"1024": rows}, "p0_star": {}}).axes[2]
    (label,) = [t.get_text() for t in ax.get_legend().get_texts() if "N = " in t.get_text()]
    assert label == "N = 1024: 14 barriers, 0 failed paths; open: 2 points with rows missing"
    hollow = [ln for ln in ax.get_lines() if ln.get_markerfacecolor() == "white"]
    assert len(hollow) == 1 and list(hollow[0].get_xdata()) == [3.84, 3.86]


def test_the_paired_figure_shows_slopes_and_counts_the_separated_pairs(tmp_path):
    import numpy as np

    from intercalate.render.figures.rigidity import figure_rigidity_paired

    def pair(a, b, mean, se, z):
        return {"p0": [a, b], "mean": mean, "se": se, "z": z, "n_matched": 4, "n_wanted": 4}

    report = {
        "du_paired": {
            "64": {
                "n_pairs": 2,
                "n_separated": 1,
                "z": 2.0,
                "pairs": [
                    pair(3.70, 3.74, -0.04, 0.005, 8.0),
                    pair(3.74, 3.76, -0.002, 0.002, 1.0),
                ],
            }
        }
    }
    fig = figure_rigidity_paired(report)
    a, b = fig.axes[0], fig.axes[1]
    assert [t.get_text() for t in a.get_legend().get_texts()] == ["N = 64: 1 of 2 pairs separated"]
    # (a) the drop per unit p0: 0.04 / 0.04 = 1 and 0.002 / 0.02 = 0.1, at the midpoints;
    # the separated pair solid, the other hollow
    solid, hollow = (line for line in a.get_lines() if line.get_marker() == "o")
    assert np.allclose(solid.get_ydata(), [1.0]) and np.allclose(hollow.get_ydata(), [0.1])
    assert np.allclose(solid.get_xdata(), [3.72]) and hollow.get_markerfacecolor() == "white"
    # (b) the distance in standard errors, with the threshold
    zline = [line for line in b.get_lines() if line.get_label() == "N = 64"][0]
    assert np.allclose(zline.get_ydata(), [8.0, 1.0])
    save_figure(fig, tmp_path / "p.png")
    assert imread(tmp_path / "p.png").std() > 0.01

"""
Fig. 2(b): the distribution of T1 energy barriers
=================================================

Every edge of the paper's relaxed 64-cell tissues (``kappa = 1``, ``p0 = 3.722``) is taken
through a T1 (:class:`intercalate.transition.T1Path`, ``K = 20``) and its barrier ``du`` is
stored in a survey. The density of ``du/<du>`` on semi-log axes has an exponential tail,
``rho ~ exp(-c du/<du>)``; the paper reports ``c = 1.18``. ``c`` is the ratio of the mean of all
barriers to the maximum-likelihood scale of the tail above a threshold, with a 95 % bootstrap
interval (``docs/guide/statistics.md``). Left: all paths at fixed topology (other edges that
close on the way stay closed while their tension holds them). Right: the clean single-T1
paths only, on which no other edge collapsed. A second figure shows how ``c`` depends on the
threshold.

The survey is the paper scene's, read from the scene cache that ``make run`` fills
(:func:`intercalate.scene.lookup.gallery_survey_table`); without it, or with
``$INTERCALATE_STORE`` set, it is read from that store (default
``out/surveys/paper6.sqlite`` for ``INTERCALATE_TISSUES=6``) and computed there first when it
is missing (about a minute on 2 cores for 6 tissues). Figures go to ``$INTERCALATE_OUT``
(default ``out/gallery``).
"""

# %%
import os

import matplotlib

from intercalate.analysis import analyze_barriers, survey_arrays, threshold_scan
from intercalate.analysis.paper import PAPER, GalleryConfig
from intercalate.render.figures import barriers as figures
from intercalate.scene.lookup import gallery_survey_table, paper_result

matplotlib.use("Agg")  # headless: nothing opens a window

cfg = GalleryConfig.from_env()


def table_from_scene(cfg) -> bool:
    """Whether the survey is the paper scene's (6 tissues, no store named)."""
    return cfg.n_tissues == 6 and not os.environ.get("INTERCALATE_STORE")


table = gallery_survey_table(cfg)  # the scene cache of `make run`, else its store
a = survey_arrays(table)
print(f"{cfg.n_tissues} tissues, {a['valid'].sum()} valid paths of {a['du'].size}")

# %%
# The fit, both ways
# ------------------
# ``analyze_barriers`` fits the tail, bootstraps ``c`` (threshold re-chosen in every
# replicate), tests the goodness of fit and compares with a power law with a cutoff.
# The paper scene's ``statistics`` stage made exactly this analysis of its survey (2000
# replicates, seed 1): after ``make run`` it is read from the scene cache, else computed here.
cached = paper_result("statistics") if table_from_scene(cfg) else None
if cached is not None:
    report = cached.value["numbers"]["report"]
else:
    report = analyze_barriers(a["du"], clean=a["clean"], valid=a["valid"], seed=1)
print(report)

# %%
# Fig. 2(b)
# ---------
# Points: the density with Poisson errors. Red: the fitted tail from the threshold (dashed
# line) on, slope ``-c``, with the 95 % interval in the legend. Dotted: ``exp(-x)``, c = 1.
fig = figures.new_figure((10.0, 4.2))
axes = fig.subplots(1, 2, sharey=True)
for ax, name, mask, title in (
    (axes[0], "all", a["valid"], "all paths (fixed topology)"),
    (axes[1], "clean", a["clean"], "clean single-T1 paths"),
):
    figures.plot_barrier_distribution(
        a["du"], bootstrap=report[name].bootstrap, mask=mask, bins=25, ax=ax
    )
    ax.set_title(f"{title}, {cfg.n_tissues} tissues", fontsize="medium")
axes[1].set_ylabel("")
fig.suptitle(f"paper: c = {PAPER['c']} (6 tissues of 64 cells)", fontsize="small")
print(figures.save_figure(fig, cfg.path("fig2b_barrier_distribution.png")))

# %%
# How c depends on the threshold
# ------------------------------
# ``c`` at thresholds from 0 to the 90 % quantile of the positive barriers, with the
# delta-method error at each fixed threshold, and the automatic choice (closest tail to an
# exponential in KS distance among the 10 % ... 80 % quantiles) marked. A plateau means the
# answer does not depend on the threshold.
fig = figures.new_figure((10.0, 4.0))
axes = fig.subplots(1, 2, sharey=True)
for ax, mask, title in ((axes[0], a["valid"], "all paths"), (axes[1], a["clean"], "clean")):
    scan = threshold_scan(a["du"], mask=mask)
    figures.plot_threshold_scan(scan, ax=ax)
    ax.set_title(title, fontsize="medium")
    print(title)
    cols = (scan.quantile, scan.u_min, scan.n_tail, scan.c, scan.c_se)
    for q, u, n, c, se in zip(*cols, strict=True):
        print(f"  q = {q:.2f}  u_min = {u:.4f}  n_tail = {n:5d}  c = {c:.3f} +- {se:.3f}")
print(figures.save_figure(fig, cfg.path("fig2b_threshold_scan.png")))

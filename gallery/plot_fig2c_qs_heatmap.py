"""
Fig. 2(c): barriers against the topological charge Q_S
======================================================

``Q_S = (6 - Z_S1) + (6 - Z_S2)`` is the topological charge of the two cells at the ends of the
shrinking edge, which gain a side in the T1. The heat map is the joint density
``p(Q_S, du/<du>)`` over every edge of the paper's tissues. White: the mean barrier per ``Q_S``
with its standard error. Top: ``f(Q_S)``, the fraction of edges. Side: ``P(du)``. Red dotted:
the four-cell mean field ``du_mf(Q_S)`` (:mod:`intercalate.meanfield`), in the same units;
it lies far above the simulated means where it is not zero. A second figure draws the same
means on absolute axes with the mean field, and the per-edge mean field that uses all four
side numbers of each edge.

Survey and output directories as in ``plot_fig2b_barrier_distribution.py``.
"""

# %%
import matplotlib
import matplotlib.ticker
import numpy as np

from intercalate.analysis import qs_statistics, survey_arrays
from intercalate.analysis.paper import PAPER, GalleryConfig
from intercalate.meanfield import compare_barriers, du_mf, du_mf_cells
from intercalate.render.figures import barriers as figures
from intercalate.render.figures.meanfield import draw_meanfield_line
from intercalate.scene.lookup import gallery_survey_table

matplotlib.use("Agg")  # headless: nothing opens a window

KAPPA, P0 = PAPER["kappa"], PAPER["p0"]
cfg = GalleryConfig.from_env()
table = gallery_survey_table(cfg)  # the scene cache of `make run`, else its store
a = survey_arrays(table)
valid = a["valid"]

# %%
# Mean barrier per Q_S
# --------------------
st = qs_statistics(a["q_s"], a["du"], mask=valid, seed=1)
print(st.table())
print("falls with Q_S (groups of >= 10 edges):", st.decreasing())

# %%
# Fig. 2(c) with the mean-field line
# ----------------------------------
fig = figures.figure_2c(a["q_s"], a["du"], mask=valid, bins=30)
ax = fig.axes[0]
mean = float(np.mean(a["du"][valid]))
q_line = np.arange(int(np.nanmin(a["q_s"][valid])), int(np.nanmax(a["q_s"][valid])) + 1)
mf = du_mf(q_line, KAPPA, P0)
# values above the top of the map are marked on its frame with their value; the legend sits
# below the figure, off the map
draw_meanfield_line(ax, q_line, mf / mean)
side = fig.axes[2]  # P(du) on a log axis: label the decades only
side.xaxis.set_major_locator(matplotlib.ticker.LogLocator(numticks=3))
side.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
fig.suptitle(f"{cfg.n_tissues} tissues, {valid.sum()} edges", fontsize="small")
print(figures.save_figure(fig, cfg.path("fig2c_qs_heatmap.png")))

# %%
# The same means on absolute axes, with the mean field
# ----------------------------------------------------
# ``du_mf_cells`` builds each edge's own four-cell cluster from all four side numbers
# (``Z_E1, Z_E2, Z_S1, Z_S2``); its mean per ``Q_S`` is the per-edge mean field.
per_edge = du_mf_cells(table["Z_E1"], table["Z_E2"], table["Z_S1"], table["Z_S2"], KAPPA, P0)
cmp = compare_barriers(
    a["q_s"][valid], a["du"][valid], KAPPA, P0, q_values=q_line, du_mf_edges=per_edge[valid]
)
print(cmp.to_markdown())
fig = figures.new_figure((5.5, 4.2))
ax = fig.add_subplot()
has = cmp.count > 0
ax.errorbar(
    cmp.q_s[has], cmp.du_mean[has], yerr=np.nan_to_num(cmp.du_sem[has]), fmt="ko", ms=4,
    capsize=2, label="simulation (mean ± s.e.)",
)  # fmt: skip
ax.plot(cmp.q_s, cmp.du_mf, "r:", lw=2, label="mean field, even split, other pair hexagons")
ax.plot(cmp.q_s, cmp.du_mf_edges, "s--", color="C1", ms=4, label="mean field per edge (mean)")
ax.set_yscale("symlog", linthresh=0.01)
ax.set_xlabel(r"$Q_S = (6 - Z_{S1}) + (6 - Z_{S2})$")
ax.set_ylabel(r"$\Delta u$  ($K_A A_0^2$)")
ax.legend(frameon=False, fontsize="small")
ax.set_title(f"p0 = {P0}, kappa = {KAPPA:g}", fontsize="small")
print(figures.save_figure(fig, cfg.path("fig2c_meanfield_vs_simulation.png")))

"""
Edge lengths and barriers against length
========================================

The paper says that the edge lengths of the relaxed tissues are Gaussian and that the energy
change of a T1 is quadratic in the initial length ``L``. Left: the distribution of ``L`` over
every edge of the paper's tissues with the Gaussian of the same mean and spread, and the
Anderson-Darling p-value (Lilliefors-style, valid for estimated parameters). Right: ``du``
against ``L`` with binned means, the quadratic ``b0 + b1 L + b2 L**2`` and ``k L**2`` with
the log-log slope.

Survey and output directories as in ``plot_fig2b_barrier_distribution.py``.
"""

# %%
import matplotlib

from intercalate.analysis import barrier_vs_length, edge_length_statistics, survey_arrays
from intercalate.analysis.paper import GalleryConfig
from intercalate.render.figures import barriers as figures
from intercalate.scene.lookup import gallery_survey_table

matplotlib.use("Agg")  # headless: nothing opens a window

cfg = GalleryConfig.from_env()
table = gallery_survey_table(cfg)  # the scene cache of `make run`, else its store
a = survey_arrays(table)

# %%
# Numbers
# -------
ls = edge_length_statistics(a["L"], seed=1)
print(
    f"L: n = {ls.n}, mean = {ls.mean:.4f}, sd = {ls.std:.4f}, skewness = {ls.skewness:.3f}, "
    f"excess kurtosis = {ls.excess_kurtosis:.3f}"
)
print(
    f"Gaussian? KS = {ls.ks:.4f} (p = {ls.ks_pvalue:.3f}), AD = {ls.ad:.3f} "
    f"(p = {ls.ad_pvalue:.3f}), Shapiro-Wilk p = {ls.shapiro_pvalue:.3g}"
)
fit = barrier_vs_length(a["L"], a["du"], mask=a["valid"])
b0, b1, b2 = fit.coef
e0, e1, e2 = fit.coef_se
print(
    f"du = b0 + b1 L + b2 L^2: b0 = {b0:.4f} +- {e0:.4f}, b1 = {b1:.4f} +- {e1:.4f}, "
    f"b2 = {b2:.4f} +- {e2:.4f}, R^2 = {fit.r2:.3f}"
)
print(f"du = k L^2: k = {fit.k:.4f} +- {fit.k_se:.4f}, R^2 = {fit.r2_k:.3f}")
print(f"log-log slope = {fit.exponent:.3f} +- {fit.exponent_se:.3f} (2 for a quadratic law)")

# %%
# The figure
# ----------
fig = figures.figure_edge_lengths(a["L"], a["du"], mask=a["valid"])
fig.suptitle(f"{cfg.n_tissues} tissues, {ls.n} edges", fontsize="small")
print(figures.save_figure(fig, cfg.path("edge_lengths.png")))

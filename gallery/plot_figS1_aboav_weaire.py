"""
Fig. S1: the Aboav-Weaire law of the relaxed tissues
====================================================

``m(n)`` is the mean side number of the neighbours of ``n``-sided cells. The Aboav-Weaire law
says ``n m(n) = (6 - a) n + 6 a + mu2``, with ``mu2`` the variance of the side numbers. The
relaxed tissues are the paper scene's (the ``aboav_weaire`` stage, read from the scene cache
that ``make run`` fills, :func:`intercalate.scene.lookup.paper_result`); without it they are
rebuilt here exactly as the survey's barrier task builds them (``intercalate.recipe.relax``,
about a second per 64-cell tissue). Their cell pairs (``tissue.edge_cells``, one row per shared
edge) and side numbers (``tissue.neighbour_counts()``) are pooled. ``a`` is also fitted tissue
by tissue, whose spread is the honest error (neighbouring cells are not independent).

Without the cache, ``INTERCALATE_TISSUES`` (default 6) sets the number of tissues; figures go to
``$INTERCALATE_OUT`` (default ``out/gallery``). No survey is needed.
"""

# %%
import matplotlib
import numpy as np

from intercalate.analysis.paper import GalleryConfig, aboav_weaire_of, relaxed_tissues
from intercalate.render.figures import barriers as figures
from intercalate.scene.lookup import paper_result

matplotlib.use("Agg")  # headless: nothing opens a window

cfg = GalleryConfig.from_env()
cached = paper_result("aboav_weaire")
if cached is not None:
    aw, per_tissue = cached.value["aw"], cached.value["aw_tissues"]
else:
    aw, per_tissue = aboav_weaire_of(relaxed_tissues(cfg.specs), per_tissue=True)
n_tissues = len(per_tissue)

# %%
# The pooled fit and the spread over tissues
# ------------------------------------------
a_t = np.array([t.a for t in per_tissue])
print(f"{n_tissues} tissues, {aw.sides.size} cells, <n> = {aw.mean_sides:.4f}")
print(f"mu2 measured = {aw.mu2:.4f}, fitted = {aw.mu2_fit:.4f} +- {aw.mu2_fit_se:.4f}")
print(f"a (free fit) = {aw.a:.4f} +- {aw.a_se:.4f} (cells as independent), R^2 = {aw.r2:.4f}")
print(f"a (mu2 fixed) = {aw.a_mu2_fixed:.4f} +- {aw.a_mu2_fixed_se:.4f}")
print(
    f"a per tissue: mean {np.nanmean(a_t):.4f}, s.e. over tissues "
    f"{np.nanstd(a_t, ddof=1) / np.sqrt(np.isfinite(a_t).sum()):.4f}"
)
print(f"Weaire sum {aw.weaire_sum:.4f} vs <n^2> {np.mean(aw.sides.astype(float) ** 2):.4f}")
for n, c, m, e in zip(aw.n, aw.count, aw.m, aw.m_sem, strict=True):
    print(f"  n = {n}: {c:4d} cells, m(n) = {m:.3f} +- {e:.3f}")

# %%
# Fig. S1
# -------
# Left: ``n m(n)`` against ``n`` with the fitted line (with ``<n> = 6`` the free fit's ``mu2``
# equals the measured one, by Weaire's identity). Right: ``m(n)`` itself, with the law's
# ``m(n) = 6 - a + (6 a + mu2) / n``: cells with few sides have neighbours with many.
fig = figures.new_figure((9.0, 4.0))
ax1, ax2 = fig.subplots(1, 2)
figures.plot_aboav_weaire(aw, ax=ax1)
ax1.set_title(f"{n_tissues} relaxed tissues", fontsize="medium")
ax2.errorbar(aw.n, aw.m, yerr=aw.m_sem, fmt="o", ms=5, capsize=3, label="$m(n)$")
n = np.linspace(aw.n.min() - 0.5, aw.n.max() + 0.5, 100)
ax2.plot(n, aw.predict_nm(n) / n, "-", color="C3", label="Aboav-Weaire fit")
ax2.axhline(6.0, color="0.6", ls=":", lw=1)
ax2.set_xlabel(r"$n$ (sides)")
ax2.set_ylabel(r"$m(n)$, mean sides of the neighbours")
ax2.set_xticks(aw.n)
ax2.legend(frameon=False, fontsize="small")
print(figures.save_figure(fig, cfg.path("figS1_aboav_weaire.png")))

"""
Fig. S3: contour plot of the caging time tau(x, b) of the SGR-like model
========================================================================

``log10(omega0 tau)`` over the reduced temperature ``x = eps/eps0`` and the ramp
``b/(omega0 eps0)``. At small ``b`` the contours crowd against ``x = 1`` (the trap model's
divergence); a finite ramp melts the glass.

The map is the paper scene's ``tau_contour`` stage (a 17 x 13 grid), read from the scene cache
that ``make run`` fills (:func:`intercalate.scene.lookup.paper_result`); without it the same grid
is computed here (two to three minutes). Figures go to ``$INTERCALATE_OUT`` (default
``out/gallery``).
"""

# %%
import numpy as np

from intercalate.analysis.paper import GalleryConfig
from intercalate.analysis.sgr import sgr_caging_time
from intercalate.render.figures import save_figure
from intercalate.render.figures.migration import figure_s3
from intercalate.scene.lookup import paper_result

cfg = GalleryConfig.from_env()
cached = paper_result("tau_contour")
if cached is not None:
    xs, bs, tau = cached.value["x"], cached.value["b"], cached.value["tau"]
else:
    xs = np.linspace(0.4, 2.0, 17)
    bs = np.geomspace(1e-4, 1.0, 13)
    X, B = np.meshgrid(xs, bs)
    tau = sgr_caging_time(X, B)

# %%
fig = figure_s3(xs, bs, tau)
print(save_figure(fig, cfg.path("figS3_tau_contour.png")))
print(
    f"{len(xs)} x {len(bs)} grid: log10 tau from {np.log10(tau.min()):.2f} to "
    f"{np.log10(tau.max()):.2f}"
)

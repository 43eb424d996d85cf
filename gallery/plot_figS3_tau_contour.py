"""
Fig. S3: contour plot of the caging time tau(x, b) of the SGR-like model
========================================================================

``log10(omega0 tau)`` over the reduced temperature ``x = eps/eps0`` and the ramp
``b/(omega0 eps0)``. At small ``b`` the contours crowd against ``x = 1`` (the trap model's
divergence); a finite ramp melts the glass.
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from intercalate.analysis.sgr import sgr_caging_time

OUT = os.environ.get("INTERCALATE_GALLERY_OUT", "out/gallery")
os.makedirs(OUT, exist_ok=True)

xs = np.linspace(0.4, 2.0, 33)
bs = np.geomspace(1e-4, 1.0, 25)
X, B = np.meshgrid(xs, bs)
TAU = sgr_caging_time(X, B)

# %%
fig, ax = plt.subplots(figsize=(5, 3.8))
cs = ax.contourf(X, B, np.log10(TAU), levels=20, cmap="viridis")
lines = ax.contour(X, B, np.log10(TAU), levels=[0.5, 1, 1.5, 2, 3], colors="w", linewidths=0.6)
ax.clabel(lines, fmt="%g", fontsize=7)
ax.set_yscale("log")
ax.set_xlabel(r"$x = \epsilon/\epsilon_0$")
ax.set_ylabel(r"$b/\omega_0\epsilon_0$")
fig.colorbar(cs, ax=ax, label=r"$\log_{10}\,\omega_0\tau$")
fig.tight_layout()
fig.savefig(os.path.join(OUT, "figS3_tau_contour.png"), dpi=150)

"""
Fig. 4(c), 4(d): MSD and non-Gaussian parameter of caged random walks
=====================================================================

Each track is a region of the SGR-like model (``b/(omega0 eps0) = 0.01``) followed exactly by
its renewal process: the cell rattles in its cage (``cage_size`` per component) while the region
stays in a trap, and the cage centre hops (``hop_size`` per component) at every escape. The
steady-state MSD is exactly ``4 cage**2 + 2 hop**2 t/<T>`` (dashed), a plateau followed by
diffusion; with the default matched scales ``hop**2 = 2 cage**2 <T>/tau`` the crossover is at
the caging time ``tau`` (dotted lines) and the non-Gaussian parameter ``alpha2`` peaks close to
it. Averages are over 400 tracks and all time origins (FFT estimator).
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from intercalate.analysis.sgr import SGRModel
from intercalate.analysis.walks import CagedWalk

OUT = os.environ.get("INTERCALATE_GALLERY_OUT", "out/gallery")
os.makedirs(OUT, exist_ok=True)

B = 0.01
XS = (1.001, 1.005, 1.01)

# %%
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.6))
for i, x in enumerate(XS):
    walk = CagedWalk(SGRModel(eps=x, b=B), cage_size=0.1)
    d = walk.moments(400, 8000, seed=i)
    (line,) = ax1.loglog(d.time, d.msd, label=f"x = {x:g}")
    ax1.loglog(d.time, walk.msd_exact(d.time), "--", color=line.get_color(), lw=0.7)
    ax2.semilogx(d.time, d.alpha2, color=line.get_color(), label=f"x = {x:g}")
    for ax in (ax1, ax2):
        ax.axvline(walk.tau, color=line.get_color(), lw=0.6, ls=":")
    print(
        f"x = {x}: tau = {walk.tau:.4g}, <T> = {walk.mean_lifetime:.4g}, "
        f"hop = {walk.hop_size:.4g}, alpha2 peak at t = {d.time[np.argmax(d.alpha2)]:.4g}"
    )
t_guide = np.array([100.0, 3000.0])
ax1.loglog(t_guide, 4e-4 * t_guide, "k-", lw=1)
ax1.text(400, 4e-4 * 250, "slope 1", fontsize=8)
ax1.set_xlabel(r"$\omega_0 t$")
ax1.set_ylabel("MSD")
ax1.legend(fontsize=8, frameon=False)
ax2.set_xlabel(r"$\omega_0 t$")
ax2.set_ylabel(r"$\alpha_2$")
ax2.set_xlim(1, 5000)
fig.suptitle(rf"caged walks, SGR-like model, $b/\omega_0\epsilon_0$ = {B}", fontsize=9)
fig.tight_layout()
fig.savefig(os.path.join(OUT, "fig4cd_walks.png"), dpi=150)

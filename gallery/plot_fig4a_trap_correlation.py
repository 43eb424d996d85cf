"""
Fig. 4(a): stationary correlation C(t) of the trap model
========================================================

``C(t)`` is the probability that a region seen at a random moment of the steady state has not
escaped its trap within a further time ``t``. For exponential barriers it is the closed form
``phi_{x-1}(omega0 t)`` (an incomplete gamma function); its tail ``Gamma(x) (omega0 t)**(1-x)``
becomes flat as ``x -> 1+`` (the glass transition), and the caging time ``C(tau) = 1/e``
diverges as ``exp(1/(x-1) - gamma_E)``. Kinetic Monte Carlo of 1e5 independent regions (exact
stationary start) is overlaid for two of the curves.
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from intercalate.analysis.kmc import RegionsKMC
from intercalate.analysis.trap import TrapModel

OUT = os.environ.get("INTERCALATE_GALLERY_OUT", "out/gallery")
os.makedirs(OUT, exist_ok=True)

XS = (2.00, 1.32, 1.10, 1.06, 1.02)
t = np.geomspace(1e-2, 1e8, 400)

# %%
fig, ax = plt.subplots(figsize=(5, 3.8))
for x in XS:
    m = TrapModel(eps=x)
    (line,) = ax.semilogx(t, m.correlation(t), label=f"x = {x:.2f}")
    if x in (2.00, 1.32):
        kmc = RegionsKMC(m, 100_000, seed=1).compute()
        tk = np.geomspace(1e-1, 1e3, 12)
        c, err = kmc.correlation(tk)
        ax.errorbar(tk, c, yerr=err, fmt="o", ms=3, color=line.get_color(), mfc="none")
ax.axhline(np.exp(-1), color="k", lw=0.6, ls=":")
ax.text(1.5e-2, np.exp(-1) + 0.02, "1/e", fontsize=8)
ax.set_xlabel(r"$\omega_0 t$")
ax.set_ylabel(r"$C(t)$")
ax.set_ylim(0, 1.02)
ax.set_title("Trap model (lines: exact; circles: KMC)", fontsize=9)
ax.legend(fontsize=8, frameon=False)
fig.tight_layout()
fig.savefig(os.path.join(OUT, "fig4a_trap_correlation.png"), dpi=150)

# %%
# Caging times of these curves (omega0 = 1).
for x in XS:
    m = TrapModel(eps=x)
    print(f"x = {x:.2f}: tau = {m.caging_time():.6g}, asymptotic {m.caging_time_asymptotic():.6g}")

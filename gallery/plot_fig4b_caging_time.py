"""
Fig. 4(b): caging time versus x, trap model and SGR-like model
==============================================================

The trap model's caging time diverges at the glass transition ``x = 1``; the ramp ``b`` of the
SGR-like model cuts the deep-trap tail off and keeps ``tau`` finite for every ``x > 0``. The
inset shows ``tau`` against ``b`` at ``x = 1.1``: a power law ``tau ~ b**(-0.48)`` over
``1e-3 < b/(omega0 eps0) < 1e-1``, whose local exponent drifts to 0 as ``b -> 0`` where ``tau``
saturates at the trap value -- reached only for astronomically small ``b`` (2% at 1e-30).
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from intercalate.analysis.sgr import sgr_caging_time
from intercalate.analysis.trap import trap_caging_time

OUT = os.environ.get("INTERCALATE_GALLERY_OUT", "out/gallery")
os.makedirs(OUT, exist_ok=True)

x_trap = np.linspace(1.06, 2.5, 60)
x_sgr = np.linspace(0.5, 2.5, 41)
BS = (1e-1, 1e-2, 1e-3, 1e-4)

# %%
fig, ax = plt.subplots(figsize=(5, 3.8))
ax.semilogy(x_trap, trap_caging_time(x_trap), "k", lw=2, label="trap model (b = 0)")
for b in BS:
    ax.semilogy(x_sgr, sgr_caging_time(x_sgr, b), label=rf"$b/\omega_0\epsilon_0$ = {b:g}")
ax.axvline(1.0, color="0.6", lw=0.6, ls=":")
ax.set_xlabel(r"$x = \epsilon/\epsilon_0$")
ax.set_ylabel(r"$\omega_0 \tau$")
ax.legend(fontsize=7, frameon=False, loc="upper right")

ins = ax.inset_axes([0.42, 0.42, 0.33, 0.3])
b_in = np.geomspace(1e-4, 1.0, 17)
tau_in = sgr_caging_time(1.1, b_in)
ins.loglog(b_in, tau_in, "o-", ms=2.5, lw=1)
fit = (b_in >= 1e-3) & (b_in <= 1e-1)
slope, icpt = np.polyfit(np.log(b_in[fit]), np.log(tau_in[fit]), 1)
ins.loglog(b_in[fit], np.exp(icpt) * b_in[fit] ** slope, "k--", lw=0.8)
ins.set_title(rf"x = 1.1: $\tau\sim b^{{{slope:.2f}}}$", fontsize=7)
ins.tick_params(labelsize=6)
ins.set_xlabel("b", fontsize=7, labelpad=0)
fig.tight_layout()
fig.savefig(os.path.join(OUT, "fig4b_caging_time.png"), dpi=150)
print(f"exponent at x = 1.1 over 1e-3 <= b <= 1e-1: {slope:.3f}")

"""
Fig. 4(b): caging time versus x, trap model and SGR-like model
==============================================================

The trap model's caging time diverges at the glass transition ``x = 1``; the ramp ``b`` of the
SGR-like model cuts the deep-trap tail off and keeps ``tau`` finite for every ``x > 0``. The
inset shows ``tau`` against ``b`` at ``x = 1.1``: a power law over
``1e-3 < b/(omega0 eps0) < 1e-1`` (the exponent is printed below), whose local exponent drifts
to 0 as ``b -> 0`` where ``tau`` saturates at the trap value -- reached only for astronomically
small ``b`` (2% at 1e-30).

The curves are the paper scene's ``caging_time`` stage, read from the scene cache that
``make run`` fills (:func:`intercalate.scene.lookup.paper_result`); without it they are computed
here on the same grid (41 points a curve, a few minutes: every ``tau`` is an integral over the
barrier density). Figures go to ``$INTERCALATE_OUT`` (default ``out/gallery``).
"""

# %%
import numpy as np

from intercalate.analysis.paper import GalleryConfig
from intercalate.analysis.sgr import sgr_caging_time
from intercalate.analysis.trap import trap_caging_time
from intercalate.render.figures import save_figure
from intercalate.render.figures.migration import figure_4b
from intercalate.scene.lookup import paper_result

cfg = GalleryConfig.from_env()
BS = (0.1, 0.01, 0.001, 0.0001)  # the paper scene's effects.directed_motion.b

cached = paper_result("caging_time")
if cached is not None:
    v = cached.value
    x_trap, tau_trap, x_sgr, tau_sgr = v["x_trap"], v["tau_trap"], v["x_sgr"], v["tau_sgr"]
    ins = v["inset"]
    b_in, tau_in, fit, icpt = ins["b"], ins["tau"], ins["fit"], ins["intercept"]
    slope = v["inset_slope"]
else:
    x_trap = np.linspace(1.06, 2.5, 41)
    x_sgr = np.linspace(0.5, 2.5, 41)
    tau_trap = trap_caging_time(x_trap)
    tau_sgr = {str(b): sgr_caging_time(x_sgr, b) for b in BS}
    b_in = np.geomspace(1e-4, 1.0, 17)
    tau_in = sgr_caging_time(1.1, b_in)
    fit = (b_in >= 1e-3) & (b_in <= 1e-1)
    slope, icpt = np.polyfit(np.log(b_in[fit]), np.log(tau_in[fit]), 1)

# %%
# Fig. 4(b)
# ---------
# Black: the trap model (``b = 0``); colours: the SGR-like model for each ``b``. The dotted line
# is the glass transition ``x = 1``.
fig = figure_4b(x_trap, tau_trap, x_sgr, tau_sgr, (b_in, tau_in, fit, slope, icpt))
print(save_figure(fig, cfg.path("fig4b_caging_time.png")))
print(f"exponent at x = 1.1 over 1e-3 <= b <= 1e-1: {slope:.3f}")
for b, tau in tau_sgr.items():
    i = int(np.argmin(np.abs(np.asarray(x_sgr) - 1.0)))
    print(f"b = {b}: tau(x = {x_sgr[i]:.2f}) = {tau[i]:.4g}")

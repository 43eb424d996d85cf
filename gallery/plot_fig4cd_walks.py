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

Top: the paper's parameters, ``x = 1.001, 1.005, 1.01``. At this ``b`` their caging times
differ by about 3%, so the three curves coincide: this close to ``x = 1`` the ramp ``b``, not
``x``, sets ``tau``. The paper's curves shift right as ``x -> 1``; the model gives that shift at
the same ``b`` for ``x`` further apart (bottom: ``x = 1.1, 1.5, 2``), and at the paper's ``x``
only for a far smaller ramp (the scan printed below). The numbers are the ones the scene
report states.

The walks are the paper scene's ``walks`` stage, read from the scene cache that ``make run``
fills (:func:`intercalate.scene.lookup.paper_result`); without it they are computed here (about
a minute). Figures go to ``$INTERCALATE_OUT`` (default ``out/gallery``).
"""

# %%
import numpy as np

from intercalate.analysis.paper import GalleryConfig
from intercalate.analysis.sgr import SGRModel
from intercalate.analysis.walks import CagedWalk
from intercalate.render.figures import save_figure
from intercalate.render.figures.migration import figure_4cd
from intercalate.scene.lookup import paper_result
from intercalate.scene.report import walks_shift

cfg = GalleryConfig.from_env()
B = 0.01
XS = (1.001, 1.005, 1.01)  # the paper's
SHIFT_X = (1.1, 1.5, 2.0)  # the same b, x further apart
SCAN_B = (1e-4, 1e-8, 1e-12)


def walks_at(xs, seed0):
    """Caged walks at each x: the curves and the caging time (as the scene's stage)."""
    rows = {}
    for i, x in enumerate(xs):
        walk = CagedWalk(SGRModel(eps=x, b=B), cage_size=0.1)
        d = walk.moments(400, 8000, seed=seed0 + i)
        a2 = np.asarray(d.alpha2, dtype=float)
        rows[str(x)] = {
            "tau": walk.tau,
            "alpha2_peak_time": float(d.time[np.nanargmax(a2)]),
            "time": d.time,
            "msd": d.msd,
            "msd_exact": walk.msd_exact(d.time),
            "alpha2": a2,
        }
    return rows


cached = paper_result("walks")
if cached is not None:
    v = cached.value
else:
    lo, hi = min(XS), max(XS)
    scan = [[SGRModel(eps=x, b=b).caging_time() for x in (lo, hi)] for b in SCAN_B]
    v = {
        "b": B,
        "walks": walks_at(XS, 0),
        "shift": walks_at(SHIFT_X, len(XS)),
        "scan": {"x": [lo, hi], "b": list(SCAN_B), "tau": scan},
    }

# %%
# Fig. 4(c), 4(d)
# ---------------
# Left: MSD (solid: the walks; dashed: the exact MSD of the renewal process). Right:
# ``alpha2``. Dotted: the caging times.
sets = [(f"the paper's x, b = {v['b']:g}", v["walks"])]
if v.get("shift"):
    sets.append((f"x where the caging times differ, b = {v['b']:g}", v["shift"]))
fig = figure_4cd(sets, v["b"])
print(save_figure(fig, cfg.path("fig4cd_walks.png")))
for title, rows in sets:
    for x, w in rows.items():
        print(
            f"{title}: x = {x}: tau = {w['tau']:.4g}, "
            f"alpha2 peak at t = {w['alpha2_peak_time']:.4g}"
        )

# %%
# What the report says
# --------------------
# The scene report's statements, made from these numbers
# (:func:`intercalate.scene.report.walks_shift`).
for claim, paper, ours, verdict in walks_shift(v):
    print(f"{claim}\n  paper: {paper}\n  ours: {ours}\n  verdict: {verdict}\n")

"""
The four-cell mean field of a T1 barrier: Fig. 2(a) and the red dotted line of Fig. 2(c)
=========================================================================================

Four regular polygons with the unit-area hexagon's edge ``L = 0.6204``: two share the T1 edge
and are hexagons, and two sit at its ends with ``Z_S1`` and ``Z_S2`` sides, whose topological
charge is ``Q_S = (6 - Z_S1) + (6 - Z_S2)``. The shared edge shrinks to zero while every other
vertex stays put (:mod:`intercalate.meanfield`). The script draws the cluster along the path,
the energy profiles for several ``Q_S``, their Fig. 2(a) rescaling, and ``du_mf(Q_S)``. It also
prints the README tables. The last cell lays the simulated T1s of the paper survey over the
mean field: the Fig. 2(a) collapse of their energy traces, and the mean barrier per ``Q_S``
against ``du_mf``. It runs only when ``intercalate.survey`` can be imported, and computes the
survey when its store is missing (``plot_fig2b_barrier_distribution.py`` explains the
environment variables).

Figures go to ``$INTERCALATE_OUT`` (default ``out/gallery``).
"""

# %%
import json
import os
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from intercalate.meanfield import (
    DEFAULT_KAPPA,
    DEFAULT_P0,
    cluster_for_qs,
    compare_barriers,
    du_mf,
    du_mf_cells,
    plot_barrier_vs_qs,
    plot_cluster,
    plot_collapse,
    plot_profiles,
    qs_splits,
    rescale_traces,
)

matplotlib.use("Agg")  # headless: nothing opens a window

KAPPA, P0 = DEFAULT_KAPPA, DEFAULT_P0  # kappa = 1, p0 = 3.722
Q_RANGE = range(-4, 5)
Q_BARRIER = range(-4, 1)  # the mean field has a barrier for Q_S <= 0 only
OUT = Path(os.environ.get("INTERCALATE_OUT") or "out/gallery")
OUT.mkdir(parents=True, exist_ok=True)

# %%
# The cluster along the path
# --------------------------
# Top: Q_S = 0 with hexagonal end cells, where the four hexagons tile and this is a honeycomb
# T1 with its neighbours pinned. Bottom: Q_S = -2 (two heptagons at the ends). Regular
# heptagons and hexagons cannot meet at a vertex without a gap, so the mean field treats each
# cell on its own.
fig, axes = plt.subplots(2, 4, figsize=(13, 6.5))
for row, q in zip(axes, (0, -2), strict=True):
    cluster = cluster_for_qs(q)
    for ax, frac in zip(row, (1.0, 0.5, 0.0, -0.5), strict=True):
        plot_cluster(cluster, frac * cluster.edge, ax, lw=1)
        ax.set_axis_off()
    row[0].text(-0.05, 0.5, f"$Q_S$ = {q}", transform=row[0].transAxes, ha="right", va="center")
fig.tight_layout()
fig.savefig(OUT / "meanfield_cluster.png", dpi=120)

# %%
# Fig. 2(a): the mean-field energy profiles
# -----------------------------------------
# Left: ``u(l) - u(L)``. The dotted continuation past the flip keeps the outer vertices pinned
# and only climbs, so it is forced work and no part of the barrier. Right: the Fig. 2(a)
# rescaling, ``l / L`` against ``(u - u(L)) / du_mf``. The mean-field shapes do not collapse
# onto one curve: they run from nearly linear (Q_S = -4) to quadratic (Q_S = 0). Q_S >= 1 has
# no barrier and is left out.
fig, (ax_u, ax_r) = plt.subplots(1, 2, figsize=(11, 4.2))
plot_profiles(Q_BARRIER, ax_u, KAPPA, P0, rescaled=False, after=True)
ax_u.axvline(0.0, color="k", lw=0.5)
ax_u.set_xlim(1.05, -1.05)  # the path runs left to right, from l = L through the flip
ax_u.legend(frameon=False, fontsize=8)
plot_collapse([], ax_r, KAPPA, P0, q_s=Q_BARRIER)
ax_r.set_xlim(1.05, -0.05)
fig.suptitle(f"four-cell mean field, kappa = {KAPPA:g}, p0 = {P0:g}")
fig.tight_layout()
fig.savefig(OUT / "fig2a_meanfield.png", dpi=150)

# %%
# Fig. 2(c): the mean-field barrier against Q_S
# ---------------------------------------------
# The red dotted line is the even split, ``Z_S1 = Z_S2`` (or differing by one). The crosses are
# the unequal splits at the same Q_S, which always have a lower barrier.
fig, ax = plt.subplots(figsize=(5, 4))
plot_barrier_vs_qs(None, ax, KAPPA, P0, q_s=Q_RANGE)
fig.tight_layout()
fig.savefig(OUT / "fig2c_meanfield.png", dpi=150)

# %%
# The README tables (mean field only) and the unequal splits
# ----------------------------------------------------------
print(compare_barriers([], [], KAPPA, P0, q_values=Q_RANGE).to_markdown())
print()
print("| Q_S | (Z_S1, Z_S2) | du_mf |\n|---:|:---:|---:|")
for q in Q_RANGE:
    for split in qs_splits(q):
        print(f"| {q} | {split} | {cluster_for_qs(q, split).barrier(KAPPA, P0):.3f} |")
print()
for on, start in (("shared", "edge"), ("ends", "unit_area"), ("shared", "unit_area")):
    print(f"q_on={on!r}, start={start!r}:")
    print("  " + " ".join(f"{q}: {du_mf(q, KAPPA, P0, q_on=on, start=start):.3f}" for q in Q_RANGE))

# %%
# Simulated T1s over the mean field
# ---------------------------------
# The survey's barrier task stores each path's trace in the row's JSON ``extra``:
# ``signed_length`` (negative before the flip, positive after, the T1Path convention) and the
# total ``energy``. The mean field's ``l`` is positive before the flip, so ``l = -signed``.
# Each trace is rescaled by its own saddle barrier (the survey's ``barrier``); paths with a
# barrier below 1e-3 are left out of the collapse. The mean over traces is drawn in black.
try:
    import intercalate.recipe  # noqa: F401
    from intercalate.analysis import survey_arrays
    from intercalate.analysis.paper import GalleryConfig
    from intercalate.scene.lookup import gallery_survey_table
    from intercalate.survey import survey  # noqa: F401
except ImportError:
    GalleryConfig = None

if GalleryConfig is not None:
    cfg = GalleryConfig.from_env()
    rows = gallery_survey_table(cfg)  # the scene cache of `make run`, else its store
    arr = survey_arrays(rows)
    ok = arr["valid"]
    q_s = arr["q_s"][ok].astype(int)
    du = arr["du"][ok]
    per_edge = du_mf_cells(rows["Z_E1"], rows["Z_E2"], rows["Z_S1"], rows["Z_S2"], KAPPA, P0)[ok]
    table = compare_barriers(q_s, du, KAPPA, P0, q_values=Q_RANGE, du_mf_edges=per_edge)
    print(table.to_markdown())
    traces, own = [], []
    for extra, length, b in zip(rows["extra"][ok], rows["L"][ok], du, strict=True):
        ex = json.loads(extra or "null") or {}
        if "signed_length" in ex and "energy" in ex and length > 0 and b > 1e-3:
            traces.append((-np.asarray(ex["signed_length"]), np.asarray(ex["energy"]), length))
            own.append(b)
    scaled = rescale_traces(traces, own)
    x_grid = np.linspace(1.0, -1.0, 81)
    y_mean = np.mean([np.interp(x_grid, x[::-1], y[::-1]) for x, y in scaled], axis=0)

    fig, (ax_a, ax_c) = plt.subplots(1, 2, figsize=(12, 4.6))
    plot_collapse(traces, ax_a, KAPPA, P0, q_s=Q_BARRIER, barriers=own)
    ax_a.plot(x_grid, y_mean, "k-", lw=2.5, label=f"simulation, mean of {len(scaled)}")
    ax_a.set_xlim(1.05, -1.05)
    ax_a.set_ylim(-1.5, 3.0)
    ax_a.legend(frameon=False, fontsize=7, loc="upper left")
    ax_a.set_title("Fig. 2(a): traces rescaled by their own barrier", fontsize="medium")
    plot_barrier_vs_qs(table, ax_c, KAPPA, P0)
    ax_c.plot(table.q_s, table.du_mf_edges, "s--", color="C1", ms=4, label="mean field per edge")
    ax_c.set_yscale("symlog", linthresh=0.01)
    ax_c.legend(frameon=False, fontsize=8)
    ax_c.set_title(f"{cfg.n_tissues} tissues: simulation vs mean field", fontsize="medium")
    fig.tight_layout()
    fig.savefig(OUT / "fig2_simulated.png", dpi=150)

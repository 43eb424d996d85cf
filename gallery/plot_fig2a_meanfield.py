"""
The four-cell mean field of a T1 barrier: Fig. 2(a) and the red dotted line of Fig. 2(c)
=========================================================================================

Four regular polygons with the unit-area hexagon's edge ``L = 0.6204``: two share the T1 edge
and have ``Z_S1 + Z_S2 = Q_S`` sides, and two hexagons sit at its ends. The shared edge shrinks
to zero while every other vertex stays put (:mod:`intercalate.meanfield`). The script draws the
cluster along the path, the energy profiles for several ``Q_S``, their Fig. 2(a) rescaling, and
``du_mf(Q_S)``. It also prints the README table. The last cell lays simulated T1s over the mean
field. It runs only once ``intercalate.survey`` can be imported.

Figures go to ``out/gallery/``.
"""

# %%
import json
from pathlib import Path

import matplotlib.pyplot as plt

from intercalate.meanfield import (
    DEFAULT_KAPPA,
    DEFAULT_P0,
    cluster_for_qs,
    compare_barriers,
    du_mf,
    plot_barrier_vs_qs,
    plot_cluster,
    plot_collapse,
    plot_profiles,
    qs_splits,
)

KAPPA, P0 = DEFAULT_KAPPA, DEFAULT_P0  # kappa = 1, p0 = 3.722
Q_RANGE = range(8, 17)
OUT = Path("out/gallery")
OUT.mkdir(parents=True, exist_ok=True)

# %%
# The cluster along the path
# --------------------------
# Top: Q_S = 12, where the four hexagons tile and this is a honeycomb T1 with its neighbours
# pinned. Bottom: Q_S = 10 (two pentagons). Regular pentagons and hexagons cannot meet at a
# vertex without a gap, so the mean field treats each cell on its own.
fig, axes = plt.subplots(2, 4, figsize=(13, 6.5))
for row, q in zip(axes, (12, 10), strict=True):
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
# onto one curve: they run from nearly linear (Q_S = 8) to quadratic (Q_S = 12). Q_S >= 14 has
# no barrier and is left out.
fig, (ax_u, ax_r) = plt.subplots(1, 2, figsize=(11, 4.2))
plot_profiles(range(8, 14), ax_u, KAPPA, P0, rescaled=False, after=True)
ax_u.axvline(0.0, color="k", lw=0.5)
ax_u.set_xlim(1.05, -1.05)  # the path runs left to right, from l = L through the flip
ax_u.legend(frameon=False, fontsize=8)
plot_collapse([], ax_r, KAPPA, P0, q_s=range(8, 14))
ax_r.set_xlim(1.05, -0.05)
fig.suptitle(f"four-cell mean field, kappa = {KAPPA:g}, p0 = {P0:g}")
fig.tight_layout()
fig.savefig(OUT / "fig2a_meanfield.png", dpi=150)

# %%
# Fig. 2(c): the mean-field barrier against Q_S
# ---------------------------------------------
# The red dotted line is the even split, ``Z_S1 = Z_S2`` (or differing by one). The crosses are
# the unequal splits at the same Q_S, which always have a higher barrier.
fig, ax = plt.subplots(figsize=(5, 4))
plot_barrier_vs_qs(None, ax, KAPPA, P0, q_s=Q_RANGE)
fig.tight_layout()
fig.savefig(OUT / "fig2c_meanfield.png", dpi=150)

# %%
# The README table (no simulated column yet) and the unequal splits
# ----------------------------------------------------------------
print(compare_barriers([], [], KAPPA, P0, q_values=Q_RANGE).to_markdown())
print()
print("| Q_S | (Z_S1, Z_S2) | du_mf |\n|---:|:---:|---:|")
for q in Q_RANGE:
    for split in qs_splits(q):
        print(f"| {q} | {split} | {cluster_for_qs(q, split).barrier(KAPPA, P0):.3f} |")
print()
print("Q_S on the end cells instead (the issue's literal wording):")
print(" ".join(f"{q}: {du_mf(q, KAPPA, P0, q_on='ends'):.3f}" for q in Q_RANGE))

# %%
# WIRE-UP CELL: simulated T1s over the mean field
# -----------------------------------------------
# This cell runs only when the simulation side can be imported: ``intercalate.survey`` and its
# barrier task, ``intercalate.survey.tasks``, which is not written yet. The survey call follows
# the survey module as it stands. Where each T1's energy trace lives is a placeholder
# (``extra["signed_length"]`` / ``extra["energy"]``). ``docs/readme/meanfield.md`` lists what the
# mean field needs from each simulated T1.
try:
    import intercalate.survey.tasks  # noqa: F401

    from intercalate.survey import TissueSpec, survey
except ImportError:
    survey = None

if survey is not None:
    specs = [TissueSpec(64, seed=s, params={"kappa": KAPPA, "p0": P0}) for s in range(1, 9)]
    rows = survey(specs, store=OUT / "survey.sqlite")  # a re-run only adds what is missing
    ok = rows["status"] == "ok"
    # The survey calls the cells that share the edge E1, E2 and the end cells S1, S2. The mean
    # field's default Q_S counts the sharing pair. For the end pair, use Z_S1 + Z_S2 and
    # q_on="ends" in both calls below.
    q_s = (rows["Z_E1"] + rows["Z_E2"])[ok]
    table = compare_barriers(q_s, rows["barrier"][ok], KAPPA, P0, q_values=Q_RANGE)
    traces = []
    for extra, length in zip(rows["extra"][ok], rows["L"][ok], strict=True):
        ex = json.loads(extra or "null") or {}
        if "signed_length" in ex and "energy" in ex:  # TODO(wire-up): where the trace is stored
            traces.append((ex["signed_length"], ex["energy"], length))
    fig, (ax_a, ax_c) = plt.subplots(1, 2, figsize=(11, 4.2))
    plot_collapse(traces, ax_a, KAPPA, P0, q_s=range(8, 14))
    ax_a.set_xlim(1.05, -1.05)
    plot_barrier_vs_qs(table, ax_c, KAPPA, P0)
    fig.tight_layout()
    fig.savefig(OUT / "fig2_simulated.png", dpi=150)
    print(table.to_markdown())

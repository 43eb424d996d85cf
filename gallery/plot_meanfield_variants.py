"""
The four-cell mean field against the simulated barriers: which reading gives the magnitude?
===========================================================================================

The paper says its four-cell mean field "correctly predicts the magnitude of the energy
barrier"; ours (outer vertices pinned) is about 6 times the simulated mean at ``Q_S = 0``.
This compares, as functions of ``Q_S`` (``kappa = 1``, ``p0 = 3.722``):

* the cluster variants of :mod:`intercalate.meanfield_variants` (pinned, pinned from unit
  areas, perimeter terms only, outer vertices free);
* the four cells embedded in a relaxed 8 x 8 honeycomb (``Q_S = 0``): full T1 path, and the
  restricted relaxations (edge's vertices, four cells, rings 1-3 free);
* the simulated barriers on the paper's six tissues, with the same restricted relaxations,
  read from the rows ``gallery/plot_locality.py`` saved (``locality_rows.json`` in the
  gallery output directory), or, before that script has run, from the rows embedded in
  ``gallery/data/locality_rows.json.gz``.

Prints the table of docs/guide/meanfield.md and writes ``meanfield_variants.png``.
"""

# %%
import gzip
import json
import os
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from intercalate.meanfield_variants import honeycomb_barrier, variant_table

OUT = os.environ.get("INTERCALATE_OUT") or "out/gallery"
QS = (-2, -1, 0, 1, 2)
tab = variant_table(QS)
hexenv = honeycomb_barrier()
saved = Path(OUT) / "locality_rows.json"
if saved.exists():
    with open(saved) as fh:
        rows = json.load(fh)
else:
    with gzip.open(
        Path(sys.argv[0]).resolve().parent / "data" / "locality_rows.json.gz", "rt"
    ) as fh:
        rows = json.load(fh)
rows = [r for r in rows if r["converged"]]
levels = ["edge", "ring0", "ring1", "ring2", "ring3", "all"]
sim = {}
for q in QS:
    sel = [r for r in rows if r["Q_S"] == q]
    sim[q] = {"n": len(sel), "saddle": np.mean([r["barrier"] for r in sel])}
    for n in levels:
        sim[q][n] = np.mean([r[f"barrier_{n}"] for r in sel])

print(
    "| Q_S | pinned (paper) | pinned, unit-area start | perimeter only | outer free |"
    " tissue: edge free | tissue: four cells free | tissue: full (shrink) |"
    " tissue: saddle barrier | edges |"
)
print("|---:|" + "---:|" * 9)
for q in QS:
    s = sim[q]
    print(
        f"| {q:+d} | {tab['pinned'][q]:.3f} | {tab['pinned_unit_area'][q]:.3f} |"
        f" {tab['perimeter_only'][q]:.3f} | {tab['outer_free'][q]:.4f} |"
        f" {s['edge']:.3f} | {s['ring0']:.3f} | {s['all']:.3f} | {s['saddle']:.3f} | {s['n']} |"
    )
print("\nhexagonal environment (8 x 8 honeycomb, Q_S = 0):")
for n in levels:
    print(f"  {n}: {hexenv[f'barrier_{n}']:.4f}")
print(f"  saddle barrier of the full path: {hexenv['barrier']:.4f}")

# %%
fig, ax = plt.subplots(figsize=(7.5, 5.5))
q = np.array(QS)


def pos(v):
    """Zero barriers (the pinned cluster for Q_S >= 1) cannot be drawn on a log axis."""
    v = np.asarray(v, float)
    return np.where(v > 0, v, np.nan)


ax.plot(
    q,
    pos([tab["pinned"][x] for x in QS]),
    "k-o",
    label="mean field, pinned (paper; 0 for Q_S >= 1)",
)
ax.plot(
    q, pos([tab["pinned_unit_area"][x] for x in QS]), "k--s", ms=4, label="pinned, unit-area start"
)
ax.plot(
    q,
    pos([tab["perimeter_only"][x] for x in QS]),
    "k:^",
    ms=4,
    label="pinned, perimeter only (0 for Q_S >= 1)",
)
ax.plot(
    q,
    pos([tab["outer_free"][x] for x in QS]),
    "-v",
    color="grey",
    ms=4,
    label="outer vertices free",
)
ax.plot(q, [sim[x]["edge"] for x in QS], "C3-o", ms=4, label="tissue, only the edge free")
ax.plot(q, [sim[x]["ring0"] for x in QS], "C1-o", ms=4, label="tissue, four cells free")
ax.plot(q, [sim[x]["all"] for x in QS], "C0-o", ms=4, label="tissue, full relaxation")
ax.plot([0], [hexenv["barrier_ring0"]], "C2*", ms=10, label="honeycomb, four cells free")
ax.plot([0], [hexenv["barrier"]], "C2X", ms=8, label="honeycomb, full")
ax.set_yscale("log")
ax.set_xlabel("Q_S")
ax.set_ylabel("barrier (kappa = 1, p0 = 3.722)")
ax.set_title("four-cell mean field variants against the paper's six tissues")
ax.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.13))
fig.tight_layout()
fig.savefig(os.path.join(OUT, "meanfield_variants.png"), dpi=120)
print(f"wrote {os.path.join(OUT, 'meanfield_variants.png')}")

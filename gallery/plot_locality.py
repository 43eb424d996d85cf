"""
How local is a T1 barrier? Energy shares by rings of cells, and restricted relaxations
======================================================================================

The four-cell mean field rests on "most of the change in energy is localized to the four
cells". On the paper's six tissues (64 cells, seeds 1-6, ``kappa = 1``, ``p0 = 3.722``,
relaxed as the survey relaxes them) this measures, for a sample of edges
(``INTERCALATE_LOCALITY_STRIDE``: every n-th edge, default 3),

(a) the cumulative share of the energy change at the barrier carried by the four cells and
    by rings 1, 2, 3 of neighbours (:func:`intercalate.locality.edge_locality`), along the
    shrink half of the path too;
(b) the barrier (shrink half, up to the four-fold state) with only the edge's two vertices
    free, the four cells' vertices, rings 1, 2, 3, and all of them, the rest held at A.

Prints the table of docs/guide/locality.md and writes ``locality.png``.

The measurement takes about ten minutes on two cores (631 s for the run behind
docs/guide/locality.md). Its rows are embedded in ``gallery/data/locality_rows.json.gz`` (that
run's output), which this script reads for the default stride unless
``INTERCALATE_RECOMPUTE=1``; ``tests/test_locality.py`` checks that they give the guide's
table. Either way the rows are written to ``locality_rows.json`` in the output directory, which
``plot_meanfield_variants.py`` reads.
"""

# %%
import gzip
import json
import os
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from intercalate.locality import LEVELS, edge_locality, summarize_locality
from intercalate.presets import PRESETS
from intercalate.recipe import TissueSpec, model_for, relax
from intercalate.topology import TopologyError

OUT = os.environ.get("INTERCALATE_OUT") or "out/gallery"
STRIDE = int(os.environ.get("INTERCALATE_LOCALITY_STRIDE", "3"))
os.makedirs(OUT, exist_ok=True)
acc = PRESETS["default"]

DATA = Path(sys.argv[0]).resolve().parent / "data" / "locality_rows.json.gz"
RECOMPUTE = os.environ.get("INTERCALATE_RECOMPUTE") == "1"


def load_rows(path):
    """Rows saved as JSON, with the per-path lists back as arrays."""
    with gzip.open(path, "rt") as fh:
        return [
            {k: (np.asarray(v) if isinstance(v, list) else v) for k, v in r.items()}
            for r in json.load(fh)
        ]


rows, refused = [], 0
t0 = time.perf_counter()
if STRIDE == 3 and DATA.exists() and not RECOMPUTE:
    rows, refused = load_rows(DATA), None
    print(f"{len(rows)} rows read from {DATA.name} (INTERCALATE_RECOMPUTE=1 computes them)")
else:
    for seed in range(1, 7):
        spec = TissueSpec(64, seed=seed)
        tissue, model = relax(spec).tissue, model_for(spec)
        path = acc.t1_path(model)
        for e in range(0, tissue.n_edges, STRIDE):
            try:
                row = edge_locality(tissue, model, e, path)
            except TopologyError:
                refused += 1
                continue
            row["seed"] = seed
            rows.append(row)
        print(f"tissue {seed}: {len(rows)} edges so far, {time.perf_counter() - t0:.0f} s")

with open(os.path.join(OUT, "locality_rows.json"), "w") as fh:
    keep = [
        {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in r.items()} for r in rows
    ]
    json.dump(keep, fh)


def table(s):
    print(f"shares over the {s['n_shares']} edges with barrier > 1e-3 (mean, median)")
    print("| cells | signed share | share of abs changes |")
    print("|---|---:|---:|")
    for k in range(4):
        a, b = s["share"][k], s["abs_share"][k]
        print(f"| {names[k]} | {a[0]:.3f} ({a[1]:.3f}) | {b[0]:.3f} ({b[1]:.3f}) |")
    print("\n| free | mean barrier | barrier / free barrier (mean, median) |")
    print("|---|---:|---:|")
    for n, (mean, med) in s["barrier"].items():
        print(
            f"| {label.get(n, n.replace('ring', '+ ring '))} | {s['mean_barrier'][n]:.4f} |"
            f" {mean:.2f} ({med:.2f}) |"
        )


names = ["the four cells", "+ ring 1", "+ ring 2", "+ ring 3"]
label = {"edge": "edge's 2 vertices", "ring0": "four cells", "all": "all (full relaxation)"}
s = summarize_locality(rows)
refusals = (
    "T1s refused: not recorded in the data file" if refused is None else f"{refused} T1s refused"
)
print(f"\n{len(rows)} edges (every {STRIDE}th of 192 per tissue, 6 tissues), {refusals}")
print(
    f"converged: {s['n']}, failed (a path or a restricted relaxation): {s['n_failed']}, "
    f"flagged (another edge closed on the full or a restricted path): {s['n_flagged']}"
)
table(s)
print("\nwithout the flagged edges:")
table(summarize_locality(rows, include_flagged=False))
print()
print("mean barriers by Q_S: | Q_S | edges | edge | four | +r1 | +r2 | +r3 | all | saddle |")
for q in (-2, -1, 0, 1, 2):
    sel = [r for r in rows if r["Q_S"] == q and r["converged"]]
    if sel:
        vals = " | ".join(f"{np.mean([r[f'barrier_{n}'] for r in sel]):.4f}" for n in s["barrier"])
        sad = np.mean([r["barrier"] for r in sel])
        print(f"| {q:+d} | {len(sel)} | {vals} | {sad:.4f} |")

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 4))
ax = axes[0]
good = [r for r in rows if r["converged"] and r["shrink_barrier"] > 1e-3]
x = np.mean([r["share_path_l"] for r in good], axis=0)
for k, name in enumerate(names):
    y = np.nanmedian([r["share_path"][:, k] for r in good], axis=0)
    ax.plot(x, y, "o-", ms=3, label=name)
ax.axhline(1.0, color="k", lw=0.5)
ax.set_xlabel("edge length l / L (shrink half: 1 = A, 0 = four-fold)")
ax.set_ylabel("cumulative share of the energy change (median)")
ax.invert_xaxis()
ax.set_title(f"(a) where the energy goes ({len(good)} edges)")
ax.legend(fontsize=8)
ax = axes[1]
keys = [
    f"barrier_{'edge' if v == 'edge' else ('all' if v is None else f'ring{v}')}" for v in LEVELS
]
xt = ["edge", "four", "+r1", "+r2", "+r3", "all"]
ratios = np.array([[r[k] / r["barrier_all"] for k in keys] for r in good])
ax.boxplot(ratios, showfliers=False)
ax.plot(np.arange(1, len(keys) + 1), ratios.mean(axis=0), "rs", ms=5, label="mean")
ax.set_xticks(np.arange(1, len(keys) + 1), xt)
ax.set_yscale("log")
ax.set_ylabel("barrier with the rest held / full barrier")
ax.set_title("(b) restricted relaxations")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(os.path.join(OUT, "locality.png"), dpi=120)
print(f"wrote {os.path.join(OUT, 'locality.png')}")

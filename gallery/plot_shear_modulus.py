"""
The rigidity transition from the shear modulus: G(p0) per tissue, fraction rigid, p0*
=====================================================================================

For RSA Voronoi tissues of ``N`` cells (``INTERCALATE_G_CELLS``, default 64; seeds 1 ..
``INTERCALATE_G_TISSUES``, default 9), each relaxed from its Voronoi start at every ``p0``
of a grid dense between 3.78 and 3.88 (``kappa = 1``, passive T1s allowed, L-BFGS to a
force of 1e-10), the pure-shear modulus ``G`` from the linear response
(:func:`intercalate.elasticity.shear_modulus_scan`). A tissue is rigid where ``G > 1e-8``.
Prints the fraction rigid and ``p0*`` two ways (:mod:`intercalate.analysis.rigidity`);
writes ``shear_modulus.png``. Rows are cached per tissue in the output directory
(``shear_modulus_N{N}.json``), so the run resumes.

The rows of the run behind docs/guide/elasticity.md (9 tissues at ``N = 64``, about half an
hour on two shared cores) are embedded in ``gallery/data/shear_modulus_N64.json`` and start
that cache, so with the defaults nothing is relaxed; ``INTERCALATE_RECOMPUTE=1`` ignores them.
"""

# %%
import json
import os
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from intercalate.analysis.rigidity import rigidity_estimate
from intercalate.elasticity import shear_modulus_scan
from intercalate.generate import voronoi_tissue

OUT = os.environ.get("INTERCALATE_OUT") or "out/gallery"
N = int(os.environ.get("INTERCALATE_G_CELLS", "64"))
N_TISSUES = int(os.environ.get("INTERCALATE_G_TISSUES", "9"))
os.makedirs(OUT, exist_ok=True)
GRID = np.round(
    np.concatenate([np.arange(3.70, 3.78, 0.02), np.arange(3.78, 3.8801, 0.005), [3.90]]), 4
)
cache = os.path.join(OUT, f"shear_modulus_N{N}.json")
embedded = Path(sys.argv[0]).resolve().parent / "data" / f"shear_modulus_N{N}.json"
done = {}
if embedded.exists() and os.environ.get("INTERCALATE_RECOMPUTE") != "1":
    done = json.loads(embedded.read_text())
    print(f"rows of {len(done)} tissues read from {embedded.name}")
if os.path.exists(cache):
    with open(cache) as fh:
        done.update(json.load(fh))
t0 = time.perf_counter()
for seed in range(1, N_TISSUES + 1):
    if str(seed) in done and [r["p0"] for r in done[str(seed)]] == GRID.tolist():
        continue
    done[str(seed)] = shear_modulus_scan(voronoi_tissue(N, seed=seed), GRID)
    with open(cache, "w") as fh:
        json.dump(done, fh)
    print(f"tissue {seed}: {time.perf_counter() - t0:.0f} s", flush=True)

seeds = [s for s in range(1, N_TISSUES + 1)]
rows = [done[str(s)] for s in seeds]
G = np.array([[r["G"] for r in rs] for rs in rows])
cert = np.array([[r["certified"] for r in rs] for rs in rows])
zero_modes = np.array([[r["n_zero_modes"] for r in rs] for rs in rows])
n_bad = int((~cert).sum())
print(f"N = {N}, {len(seeds)} tissues x {len(GRID)} p0 values; uncertified states: {n_bad}")
for s, rs in zip(seeds, rows, strict=True):
    for r in rs:
        if not r["certified"]:
            print(f"  seed {s}, p0 = {r['p0']}: {r['message']}")
# a rigid state has only the two translations as zero modes; a floppy one has many
rigid = G > 1e-8
mixed = int(np.sum(rigid & (zero_modes > 2)) + np.sum(~rigid & (zero_modes == 2)))
print(f"states where G > 1e-8 and 'only translations are zero modes' disagree: {mixed}")
est = rigidity_estimate(GRID, np.where(cert, G, np.nan))
print(est)
print("| p0 | fraction rigid | mean G | s.e. |")
print("|---:|---:|---:|---:|")
for p, f, g, e in zip(GRID, est.fraction, est.mean_G, est.se_G, strict=True):
    print(f"| {p:.3f} | {f:.2f} | {g:.2e} | {e:.1e} |")

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 4))
ax = axes[0]
for g in G:
    ax.plot(GRID, np.where(g > 1e-8, g, np.nan), "-", color="0.7", lw=0.7)
ax.errorbar(GRID, est.mean_G, yerr=est.se_G, fmt="C0o-", ms=3, label="mean over tissues")
ax.set_yscale("log")
ax.set_xlabel("p0")
ax.set_ylabel("shear modulus G (grey: each tissue, where > 1e-8)")
ax.set_title(f"(a) G(p0), N = {N}, {len(seeds)} tissues")
ax.legend(fontsize=8)
ax = axes[1]
ax.plot(GRID, est.fraction, "C0o-", ms=3, label="fraction rigid (G > 1e-8)")
ax.axvspan(*est.p0_half_ci, color="C0", alpha=0.2)
ax.axvline(est.p0_half, color="C0", lw=1, label=f"p0* (half rigid) = {est.p0_half:.3f}")
ax.axvline(3.81, color="k", ls="--", lw=1, label="3.81 (Bi et al. 2015)")
# the barrier route's p0* at N = 64, from the rigidity study's committed numbers (rigidity.md)
study = Path(sys.argv[0]).resolve().parent.parent / "docs" / "guide" / "rigidity_sizes.json"
du_fit = json.loads(study.read_text())["p0_star"]["64"]["du_fit"]["value"]
ax.axvline(du_fit, color="C3", ls=":", lw=1, label=f"{du_fit:.3f} (barrier route, rigidity.md)")
ax.set_xlabel("p0")
ax.set_ylabel("fraction of rigid tissues")
ax.set_title("(b) fraction rigid")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(os.path.join(OUT, "shear_modulus.png"), dpi=120)
print(f"wrote {os.path.join(OUT, 'shear_modulus.png')}")

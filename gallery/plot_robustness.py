"""
Robustness of the exponential barrier tail: c against kappa, p0, A0 spread, method, passive T1s
===============================================================================================

Bi et al. (Soft Matter 2014) report ``rho(du) ~ exp(-c du/<du>)`` with ``c = 1.18`` and say
it is robust to ``kappa``, ``p0``, cell-to-cell variation of ``A0``, the way cells are
initialised, and passive T1s. This figure reads the sweeps of
:func:`intercalate.survey.studies.robustness_study` from their store (run
``intercalate sweep --study robustness --store out/sweeps/robustness.sqlite``
first) and, at every point, fits the exponential tail by maximum likelihood with the
threshold chosen by the KS rule (:func:`intercalate.analysis.barriers.bootstrap_tail`); the
error bars are 95% bootstrap intervals of ``c``, and the number above each point is the
goodness-of-fit p-value of the exponential tail (small: rejected). When the ``p0`` study's
store exists its 64-cell points below the transition are added to the ``p0`` panel.
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from intercalate.analysis.rigidity_barriers import tail_by_point
from intercalate.survey.studies import p0_study, robustness_study

OUT = os.environ.get("INTERCALATE_GALLERY_OUT", "out/gallery")
STORE = os.environ.get("INTERCALATE_ROBUSTNESS_STORE", "out/sweeps/robustness.sqlite")
P0_STORE = os.environ.get("INTERCALATE_P0_STORE", "out/sweeps/p0.sqlite")
os.makedirs(OUT, exist_ok=True)
PAPER_C = 1.18

study = robustness_study()
tails = {
    name: tail_by_point(sw.collect(STORE), n_boot=500, n_sim=200) for name, sw in study.items()
}
extra_p0 = []
if os.path.exists(P0_STORE):
    r = p0_study()["N64"].collect(P0_STORE)
    keep = [i for i, p in enumerate(r) if p.p0 <= 3.76 and p.n_valid > 0]
    if keep:
        from intercalate.survey.sweep import SweepResult

        extra_p0 = tail_by_point(SweepResult(r.sweep, [r[i] for i in keep]), n_boot=500, n_sim=200)

print(
    f"{'varied':<11} {'point':<18} {'n':>4} {'zeros':>5} {'<du>':>8} {'c':>6} "
    f"{'95% interval':>16} {'KS p':>5}"
)
for name, rows in list(tails.items()) + [("p0 (sweep)", extra_p0)]:
    for t in rows:
        if "error" in t:
            print(f"{name:<11} {t['label']:<18} {t['n']:>4}  {t['error']}")
            continue
        print(
            f"{name:<11} {t['label']:<18} {t['n']:>4} {t['n_zero']:>5} {t['mean_du']:>8.4f} "
            f"{t['c']:>6.3f} [{t['c_ci'][0]:.3f}, {t['c_ci'][1]:.3f}] {t['ks_p']:>5.2f}"
        )

# %%
names = list(tails)
fig, axes = plt.subplots(1, len(names), figsize=(3.0 * len(names), 3.2), sharey=True)
for ax, name in zip(axes, names, strict=True):
    rows = [t for t in tails[name] if "error" not in t]
    vals = [t["values"][name] for t in rows]
    categorical = not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals)
    x = np.arange(len(vals)) if categorical else np.array(vals, dtype=float)
    c = np.array([t["c"] for t in rows])
    lo = c - np.array([t["c_ci"][0] for t in rows])
    hi = np.array([t["c_ci"][1] for t in rows]) - c
    ax.errorbar(x, c, yerr=[lo, hi], fmt="o", ms=4, capsize=3, color="C0", label="robustness")
    for xi, ci, t in zip(x, c + hi, rows, strict=True):
        ax.annotate(
            f"{t['ks_p']:.2f}",
            (xi, ci),
            textcoords="offset points",
            xytext=(0, 3),
            ha="center",
            fontsize=6,
            color="0.3",
        )
    if name == "p0" and extra_p0:
        rows2 = [t for t in extra_p0 if "error" not in t]
        x2 = np.array([t["values"]["p0"] for t in rows2])
        c2 = np.array([t["c"] for t in rows2])
        e2 = [c2 - [t["c_ci"][0] for t in rows2], [t["c_ci"][1] for t in rows2] - c2]
        ax.errorbar(
            x2 + 0.003,
            c2,
            yerr=e2,
            fmt="s",
            ms=3,
            capsize=2,
            color="C1",
            mfc="none",
            label="p0 sweep",
        )
        ax.legend(fontsize=6, frameon=False, loc="lower left")
    if name == "kappa":
        ax.set_xscale("log")
        ax.minorticks_off()
    if categorical or name == "kappa":
        ax.set_xticks(x, [str(v) for v in vals])
    if categorical:
        ax.set_xlim(-0.5, len(vals) - 0.5)
    ax.axhline(PAPER_C, color="C2", ls=":", lw=1)
    ax.axhline(1.0, color="0.7", ls="-", lw=0.5)
    ax.set_xlabel({"a0_spread": r"s.d. of $A_{0,i}$", "passive_t1": "passive T1s"}.get(name, name))
ax0 = axes[0]
ax0.set_ylabel(r"$c$ in $\rho(\Delta u)\sim e^{-c\,\Delta u/\langle\Delta u\rangle}$")
ax0.text(
    0.02,
    0.97,
    "dotted: paper's c = 1.18",
    transform=ax0.transAxes,
    fontsize=6,
    va="top",
    color="C2",
)
fig.tight_layout()
fig.savefig(os.path.join(OUT, "robustness_c.png"), dpi=150)

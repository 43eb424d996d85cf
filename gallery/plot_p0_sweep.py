"""
The rigidity transition in p0: mean barrier, vanishing barriers, energy and shape index
=======================================================================================

Bi, Lopez, Schwarz & Manning (Nat. Phys. 11, 1074, 2015) found that the mean T1 barrier of
the vertex model vanishes as the target shape index ``p0`` approaches ``p0* ~ 3.81``. This
figure reads the sweeps of :func:`intercalate.survey.studies.p0_study` from their store (nothing is
computed here; run ``intercalate sweep --study p0 --store out/sweeps/p0.sqlite``
first) and shows

(a) ``<du>/kappa`` against ``p0`` for 64 and 256 cells (error bars: s.e. over tissues), with
    our ``p0*`` (fit of ``A (p0* - p0)^beta`` to the 64-cell points, band: 95% bootstrap
    interval) and the published 3.81;
(b) the fraction of vanishing barriers and the fraction of floppy tissues;
(c) the relaxed tissue's energy per cell;
(d) its mean shape index ``q = <p/sqrt(a)>``, with ``q = p0``.
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from intercalate.analysis.rigidity_barriers import P0_FIT_WINDOW, p0_report
from intercalate.survey.studies import p0_study

OUT = os.environ.get("INTERCALATE_GALLERY_OUT", "out/gallery")
STORE = os.environ.get("INTERCALATE_P0_STORE", "out/sweeps/p0.sqlite")
os.makedirs(OUT, exist_ok=True)
PUBLISHED = 3.81

study = p0_study()
results = {name: sw.collect(STORE) for name, sw in study.items()}
est = p0_report(results, n_boot=300)
for name, e in est.items():
    print(f"{name}: {e}")

# %%
fig, axes = plt.subplots(2, 2, figsize=(9, 7))
colors = {64: "C0", 256: "C3"}
ax = axes[0, 0]
for key in ("N64", "N256"):
    r = results[key]
    n = r[0].n_cells
    x, y, e = r.column("p0"), r.column("mean_du_over_kappa"), r.column("se_du")
    ok = np.isfinite(y)
    if not np.any(ok):
        continue
    k = r.column("kappa")
    ax.errorbar(
        x[ok],
        y[ok],
        yerr=e[ok] / k[ok],
        fmt="o-",
        ms=3,
        lw=1,
        capsize=2,
        color=colors[n],
        label=f"N = {n} ({r[0].n_tissues} tissues)",
    )
fit = est.get("du_fit_N64")
if fit is not None:
    d = fit.details
    xx = np.linspace(P0_FIT_WINDOW[0], 3.9, 300)  # the fit's window starts here
    ax.plot(
        xx,
        d["A"] * np.clip(d["p_star"] - xx, 0, None) ** d["beta"],
        "k--",
        lw=0.8,
        label=rf"fit: $p_0^*$ = {fit.value:.3f}, $\beta$ = {d['beta']:.2f}",
    )
    ax.axvspan(*fit.ci, color="0.85", zorder=0)
    ax.axvline(fit.value, color="k", lw=0.8)
ax.axvline(PUBLISHED, color="C2", lw=1, ls=":", label="Bi et al. 2015: 3.81")
ax.set_yscale("log")
ax.set_xlabel(r"$p_0$")
ax.set_ylabel(r"$\langle \Delta u\rangle/\kappa$")
ax.legend(fontsize=7, frameon=False, loc="lower left")
ax.set_title("(a) mean energy barrier", fontsize=9)

ax = axes[0, 1]
for key in ("N64", "N256"):
    r = results[key]
    n = r[0].n_cells
    y = r.column("frac_zero")
    if np.any(np.isfinite(y)):
        ax.errorbar(
            r.column("p0"),
            y,
            yerr=r.column("se_frac_zero"),
            fmt="o-",
            ms=3,
            lw=1,
            capsize=2,
            color=colors[n],
            label=f"vanishing barriers, N = {n}",
        )
for key in ("N64-tissues", "N256-tissues"):
    r = results[key]
    n = r[0].n_cells
    ax.plot(
        r.column("p0"),
        r.column("frac_floppy"),
        "s--",
        ms=3,
        lw=1,
        mfc="none",
        color=colors[n],
        label=f"floppy tissues, N = {n} ({r[0].n_tissues})",
    )
ax.axvline(PUBLISHED, color="C2", lw=1, ls=":")
ax.set_xlabel(r"$p_0$")
ax.set_ylabel("fraction")
ax.legend(fontsize=7, frameon=False, loc="upper left")
ax.set_title("(b) vanishing barriers and floppy tissues", fontsize=9)

ax = axes[1, 0]
for key in ("N64-tissues", "N256-tissues"):
    r = results[key]
    n = r[0].n_cells
    x, y = r.column("p0"), r.column("energy_per_cell")
    # a floppy tissue's energy is ~1e-19: show the mean of all tissues, floored for the log
    ax.errorbar(
        x,
        np.maximum(y, 1e-12),
        yerr=r.column("se_energy_per_cell"),
        fmt="o-",
        ms=3,
        lw=1,
        capsize=2,
        color=colors[n],
        label=f"N = {n}",
    )
ax.axvline(PUBLISHED, color="C2", lw=1, ls=":")
ax.set_yscale("log")
ax.set_ylim(5e-6, None)
ax.set_xlabel(r"$p_0$")
ax.set_ylabel("relaxed energy per cell")
ax.legend(fontsize=7, frameon=False)
ax.set_title("(c) minimised-tissue energy", fontsize=9)

ax = axes[1, 1]
for key in ("N64-tissues", "N256-tissues"):
    r = results[key]
    n = r[0].n_cells
    ax.errorbar(
        r.column("p0"),
        r.column("shape_index"),
        yerr=r.column("se_shape_index"),
        fmt="o-",
        ms=3,
        lw=1,
        capsize=2,
        color=colors[n],
        label=f"N = {n}",
    )
xx = np.array([3.6, 3.9])
ax.plot(xx, xx, "k:", lw=0.8, label=r"$q = p_0$")
ax.axvline(PUBLISHED, color="C2", lw=1, ls=":")
ax.set_xlabel(r"$p_0$")
ax.set_ylabel(r"$q = \langle p/\sqrt{a}\rangle$")
ax.legend(fontsize=7, frameon=False)
ax.set_title("(d) mean shape index of the relaxed tissue", fontsize=9)
fig.tight_layout()
fig.savefig(os.path.join(OUT, "p0_sweep.png"), dpi=150)

"""The figure of the three-size rigidity study, from its report (plain JSON data)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from .common import new_figure

__all__ = ["figure_rigidity_paired", "figure_rigidity_sizes"]

COLORS = {"64": "C0", "256": "C3", "1024": "C2"}


def _col(rows, key):
    return np.array([np.nan if r.get(key) is None else r[key] for r in rows], dtype=float)


def _positive_errorbar(ax, x, y, err, color, label: str) -> bool:
    """Plot the finite, positive points of ``y`` with error bars (log axes); whether any."""
    ok = np.isfinite(y) & (y > 0)
    if np.any(ok):
        ax.errorbar(x[ok], y[ok], yerr=np.nan_to_num(err[ok]), fmt="o-", ms=3, lw=1,
                    capsize=2, color=color, label=label)  # fmt: skip
    return bool(np.any(ok))


def figure_rigidity_sizes(report: Mapping) -> Figure:
    """Four panels: ``G(p0)``, the fraction rigid, ``<du>(p0)`` and the collapse.

    Parameters
    ----------
    report : mapping
        :func:`intercalate.analysis.rigidity_sizes.sizes_report` output (or its JSON).

    Returns
    -------
    Figure
        (a) mean pure-shear modulus per size (error bars: s.e. over tissues; log scale; the
        legend counts the tissues left out: ``G`` uncertified or relaxation failed);
        (b) fraction of rigid tissues (``G > report["rigid_G_tol"]``) with each size's half
        point;
        (c) mean barrier ``<du>`` per size, with the failed paths counted in the legend;
        (d) the fraction rigid against ``(p0 - p0*) N**a`` at the best collapse.
    """
    fig = new_figure((10.0, 7.6))
    axes = fig.subplots(2, 2)
    published = report.get("published", 3.81)
    pts = report["points"]
    for ax in axes.ravel()[:3]:
        ax.axvline(published, color="0.4", lw=1, ls=":", label=f"Bi et al. 2015: {published}")
    ax = axes[0, 0]
    for n, rows in pts.items():
        x, g, e = _col(rows, "p0"), _col(rows, "mean_G"), _col(rows, "se_G")
        nt = max(int(r["n_G"] or 0) for r in rows)
        bad = int(np.nansum(_col(rows, "n_uncertified")) + np.nansum(_col(rows, "n_relax_failed")))
        label = f"N = {n} (up to {nt} tissues; {bad} uncertified or failed)"
        _positive_errorbar(ax, x, g, e, COLORS.get(n), label)
    ax.set_yscale("log")
    ax.set_xlabel(r"$p_0$")
    ax.set_ylabel(r"mean shear modulus $\langle G\rangle$")
    ax.set_title("(a) shear modulus", fontsize=9)
    ax.legend(fontsize=7, frameon=False, loc="lower left")

    ax = axes[0, 1]
    for n, rows in pts.items():
        x, f = _col(rows, "p0"), _col(rows, "frac_rigid")
        ok = np.isfinite(f)
        if np.any(ok):
            ax.plot(x[ok], f[ok], "o-", ms=3, lw=1, color=COLORS.get(n), label=f"N = {n}")
        half = report["p0_star"].get(n, {}).get("G_half")
        if half and half.get("value") is not None:
            ax.axvline(half["value"], color=COLORS.get(n), lw=0.8, ls="--")
    ax.axhline(0.5, color="0.7", lw=0.8)
    ax.set_xlabel(r"$p_0$")
    tol = float(report.get("rigid_G_tol", 1e-8))
    ax.set_ylabel(rf"fraction of rigid tissues ($G > 10^{{{int(np.round(np.log10(tol)))}}}$)")
    ax.set_title("(b) fraction rigid; dashed: half points", fontsize=9)
    ax.legend(fontsize=7, frameon=False, loc="lower left")

    ax = axes[1, 0]
    any_du = False
    for n, rows in pts.items():
        x, d, e = _col(rows, "p0"), _col(rows, "mean_du"), _col(rows, "se_du")
        failed = int(np.nansum(_col(rows, "failed")))
        nb = int(np.nansum(_col(rows, "n_barriers")))
        partial = (np.nan_to_num(_col(rows, "missing")) > 0) & np.isfinite(d) & (d > 0)
        label = f"N = {n}: {nb} barriers, {failed} failed paths"
        if partial.any():
            label += f"; open: {int(partial.sum())} points with rows missing"
        any_du |= _positive_errorbar(ax, x, d, e, COLORS.get(n), label)
        # a mean over part of the sample is drawn hollow: it is not yet the point's value
        ax.plot(x[partial], d[partial], "o", ms=5, mfc="white", color=COLORS.get(n), zorder=3)
    if any_du:
        ax.set_yscale("log")
    ax.set_xlim(axes[0, 0].get_xlim())
    ax.set_xlabel(r"$p_0$")
    ax.set_ylabel(r"mean barrier $\langle \Delta u\rangle$ ($\kappa = 1$)")
    ax.set_title("(c) mean T1 barrier", fontsize=9)
    ax.legend(fontsize=7, frameon=False, loc="lower left")

    ax = axes[1, 1]
    col = _shown_collapse(report.get("collapses", []))
    if col is not None and col.get("p0_star") is not None:
        ps, a = col["p0_star"], col["exponent"]
        for n, rows in pts.items():
            if "sizes" in col and int(n) not in col["sizes"]:
                continue
            x, f = _col(rows, "p0"), _col(rows, "frac_rigid")
            ok = np.isfinite(f)
            ax.plot(
                (x[ok] - ps) * float(n) ** a, f[ok], "o-", ms=3, lw=1, color=COLORS.get(n),
                label=f"N = {n}",
            )  # fmt: skip
        lo, hi = col["p0_star_ci"]
        if col.get("at_bound") or col.get("flat"):
            title = rf"(d) best collapse at the search bound: $p_0^*$ not located ($a$ = {a:.2f})"
        else:
            sizes = ", ".join(map(str, col.get("sizes", pts)))
            title = (
                rf"(d) collapse of N = {sizes}: $p_0^*$ = {ps:.3f} [{lo:.3f}, {hi:.3f}], "
                rf"$a$ = {a:.2f}"
            )
        ax.set_title(title, fontsize=9)
        ax.axvline(0.0, color="0.7", lw=0.8)
        ax.legend(fontsize=7, frameon=False, loc="lower left")
    else:
        ax.text(0.5, 0.5, "collapse needs two sizes", ha="center", transform=ax.transAxes)
        ax.set_title("(d) collapse", fontsize=9)
    ax.set_xlabel(r"$(p_0 - p_0^*)\, N^{a}$")
    ax.set_ylabel("fraction rigid")
    return fig


def figure_rigidity_paired(report: Mapping) -> Figure:
    """The paired steps of ``<du>`` between neighbouring points, per size.

    Parameters
    ----------
    report : mapping
        :func:`intercalate.analysis.rigidity_sizes.sizes_report` output with ``du_paired``.

    Returns
    -------
    Figure
        (a) the slope ``-(du_b - du_a) / (b - a)`` of the same contacts' barriers from each
        point ``a`` to the next ``b``, at the pair's midpoint (error bars: 2 s.e. over
        tissues; sizes offset a little for legibility; log scale); (b) the drop in standard
        errors, with the separation threshold. Hollow: a pair not separated.
    """
    fig = new_figure((10.0, 3.8))
    ax, bx = fig.subplots(1, 2)
    paired = report.get("du_paired") or {}
    offsets = np.linspace(-0.0012, 0.0012, len(paired)) if len(paired) > 1 else [0.0]
    zs = 2.0
    for off, (n, sep) in zip(offsets, paired.items(), strict=False):
        zs = float(sep.get("z", 2.0))
        q = [r for r in sep["pairs"] if r["mean"] is not None and np.isfinite(r["mean"])]
        if not q:
            continue
        x = np.array([(r["p0"][0] + r["p0"][1]) / 2 for r in q]) + off
        step = np.array([r["p0"][1] - r["p0"][0] for r in q], dtype=float)
        drop = -np.array([r["mean"] for r in q], dtype=float) / step
        se = np.array([np.nan if r["se"] is None else r["se"] for r in q], dtype=float) / step
        z = np.array([np.nan if r["z"] is None else r["z"] for r in q], dtype=float)
        sep_ok = z > zs
        color = COLORS.get(n)
        label = f"N = {n}: {sep['n_separated']} of {sep['n_pairs']} pairs separated"
        ax.errorbar(x, drop, yerr=2 * se, fmt="none", ecolor=color, lw=1, capsize=2)
        ax.plot(x[sep_ok], drop[sep_ok], "o", ms=4, color=color, label=label)
        ax.plot(x[~sep_ok], drop[~sep_ok], "o", ms=4, mfc="white", color=color)
        bx.plot(x, z, "o-", ms=4, lw=1, color=color, label=f"N = {n}")
    ax.set_yscale("log")
    ax.set_xlabel(r"$p_0$ (midpoint of the pair)")
    ax.set_ylabel(r"$-\langle \Delta u_b - \Delta u_a\rangle / (p_{0,b} - p_{0,a})$")
    ax.set_title("(a) paired slope of the barrier: the same contacts at both points", fontsize=9)
    ax.legend(fontsize=7, frameon=False, loc="lower left")
    bx.axhline(zs, color="0.4", lw=1, ls="--", label=f"{zs:g} s.e.")
    bx.set_ylim(bottom=0)
    bx.set_xlabel(r"$p_0$ (midpoint of the pair)")
    bx.set_ylabel("paired drop / its s.e.")
    bx.set_title("(b) separation of neighbouring points", fontsize=9)
    bx.legend(fontsize=7, frameon=False, loc="upper right")
    return fig


def _shown_collapse(collapses: list) -> dict | None:
    """The collapse of the fraction rigid that panel (d) shows: the first one that locates
    ``p0*`` (every size before the two largest), else the first one."""
    rigid = [c for c in collapses if c["observable"] == "rigid"]
    located = [c for c in rigid if not (c.get("at_bound") or c.get("flat"))]
    return (located or rigid or [None])[0]

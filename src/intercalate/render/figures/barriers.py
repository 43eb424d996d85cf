"""Matplotlib figures of the barrier statistics: Fig. 2(b), Fig. 2(c), Fig. S1 and checks.

Figures are made with :class:`matplotlib.figure.Figure` directly, never through
``pyplot``: nothing opens a window, no global state changes, and any backend (or none, on a
machine with no display) works. ``plot_*`` functions draw on an ``ax`` (a new figure's when
it is None) and return it; ``figure_*`` functions build a whole figure and return it; save
with :func:`save_figure`.

* :func:`figure_2b` -- density of ``du/<du>`` on semi-log axes with the fitted exponential
  tail, its slope ``-c`` and interval (:func:`plot_barrier_distribution`);
* :func:`figure_2c` -- ``p(Q_S, du)`` as a heat map with the mean barrier per ``Q_S``,
  ``f(Q_S)`` on top and ``P(du)`` at the side;
* :func:`figure_s1` -- the Aboav-Weaire plot ``n m(n)`` against ``n`` with its fit;
* :func:`plot_threshold_scan` -- ``c`` against the tail threshold (the stability plot);
* :func:`figure_edge_lengths` -- distribution of ``L`` with its Gaussian, and ``du`` against
  ``L`` with the quadratic fit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

from ...analysis.barriers import (
    ExponentialTailFit,
    TailBootstrap,
    ThresholdScan,
    barrier_density,
    fit_exponential_tail,
    threshold_scan,
)
from ...analysis.topology import (
    AboavWeaire,
    LengthDistribution,
    QSStatistics,
    aboav_weaire,
    barrier_vs_length,
    edge_length_statistics,
    qs_barrier_histogram,
    qs_statistics,
)
from .common import new_figure, outside_legend, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from numpy.typing import ArrayLike

    from ...analysis.barrier_sample import BarrierSample

__all__ = [
    "DU_LABEL",
    "figure_2b",
    "figure_2c",
    "figure_edge_lengths",
    "figure_s1",
    "new_figure",
    "plot_aboav_weaire",
    "plot_barrier_distribution",
    "plot_barrier_vs_length",
    "plot_length_distribution",
    "plot_threshold_scan",
    "save_figure",
]

#: Axis label of scaled barriers.
DU_LABEL = r"$\Delta\varepsilon/\langle\Delta\varepsilon\rangle$"


def _axes(ax, figsize=(5.0, 4.0)):
    return new_figure(figsize).add_subplot() if ax is None else ax


# --------------------------------------------------------------------------------------------
# Fig. 2(b)
# --------------------------------------------------------------------------------------------


def plot_barrier_distribution(
    du: ArrayLike | BarrierSample,
    *,
    fit: ExponentialTailFit | None = None,
    bootstrap: TailBootstrap | None = None,
    bins: int = 25,
    mask: ArrayLike | None = None,
    reference: bool = True,
    ax: Axes | None = None,
) -> Axes:
    """Density of ``du/<du>`` on semi-log axes with the fitted tail ``f c exp(-c x)``.

    Parameters
    ----------
    du : array_like or BarrierSample
        The barriers.
    fit, bootstrap : optional
        The tail fit, or a bootstrap (whose fit is used and whose interval of ``c`` goes in
        the legend); default: :func:`~intercalate.analysis.barriers.fit_exponential_tail`.
    reference : bool
        Also draw ``exp(-x)``, the pure exponential (``c = 1``), dotted.
    """
    ax = _axes(ax)
    if bootstrap is not None:
        fit = bootstrap.fit
    if fit is None:
        fit = fit_exponential_tail(du, mask=mask)
    h = barrier_density(du, bins=bins, mask=mask)
    ok = h.counts > 0
    ax.errorbar(
        h.centers[ok],
        h.density[ok],
        yerr=h.error[ok],
        fmt="o",
        ms=4,
        capsize=2,
        color="C0",
        label=f"barriers (n = {h.n})",
    )
    x0 = fit.u_min / fit.mean
    x = np.linspace(x0, h.edges[-1], 200)
    label = rf"fit: slope $-c$ = $-${fit.c:.2f}"
    if bootstrap is not None:
        pct = round(100 * bootstrap.level)
        label += f"\n{pct}% interval [{bootstrap.c_ci[0]:.2f}, {bootstrap.c_ci[1]:.2f}]"
    ax.semilogy(x, fit.pdf_scaled(x), "-", color="C3", lw=2, label=label)
    if reference:
        xr = np.linspace(0, h.edges[-1], 200)
        ax.semilogy(xr, np.exp(-xr), ":", color="0.4", label=r"$e^{-x}$ ($c$ = 1)")
    ax.axvline(x0, color="0.6", ls="--", lw=1)
    ax.set_xlabel(DU_LABEL)
    ax.set_ylabel("probability density")
    pos = h.density[ok]
    if pos.size:
        ax.set_ylim(0.5 * pos.min(), 2.0 * max(pos.max(), 1.0))
    ax.legend(frameon=False, fontsize="small")
    return ax


def figure_2b(du: ArrayLike | BarrierSample, **kwargs: Any) -> Figure:
    """Fig. 2(b) as a figure; keywords go to :func:`plot_barrier_distribution`."""
    ax = plot_barrier_distribution(du, ax=new_figure((5.0, 4.0)).add_subplot(), **kwargs)
    return ax.figure


def plot_threshold_scan(
    du_or_scan: ArrayLike | BarrierSample | ThresholdScan,
    *,
    ax: Axes | None = None,
    mask: ArrayLike | None = None,
) -> Axes:
    """``c`` (with its delta-method error) against the threshold ``u_min/<du>``.

    A plateau means the estimate does not hang on the threshold; the automatic choice is
    marked. Takes barriers or a :class:`~intercalate.analysis.barriers.ThresholdScan`.
    """
    ax = _axes(ax)
    scan = (
        du_or_scan
        if isinstance(du_or_scan, ThresholdScan)
        else threshold_scan(du_or_scan, mask=mask)
    )
    x = scan.u_min / scan.mean
    ax.errorbar(x, scan.c, yerr=scan.c_se, fmt="o-", ms=4, capsize=2, label="c at threshold")
    if scan.chosen is not None:
        ax.axvline(
            scan.chosen.u_min / scan.mean,
            color="C3",
            ls="--",
            lw=1,
            label=f"chosen (q = {scan.chosen.quantile:.2f}): c = {scan.chosen.c:.3f}",
        )
    ax.axhline(1.0, color="0.6", ls=":", lw=1)
    ax.set_xlabel(r"threshold $u_{\min}/\langle\Delta\varepsilon\rangle$")
    ax.set_ylabel(r"$c = \langle\Delta\varepsilon\rangle/\varepsilon_0$")
    ax2 = ax.secondary_xaxis("top", functions=(lambda v: v, lambda v: v))
    # label ~5 thresholds evenly spread in x with their tail sizes
    ticks = np.unique([np.argmin(np.abs(x - t)) for t in np.linspace(x.min(), x.max(), 5)])
    ax2.set_xticks(x[ticks])
    ax2.set_xticklabels([f"{n}" for n in scan.n_tail[ticks]])
    ax2.set_xlabel("barriers in the tail", fontsize="small")
    ax.legend(frameon=False, fontsize="small")
    return ax


# --------------------------------------------------------------------------------------------
# Fig. 2(c)
# --------------------------------------------------------------------------------------------


def figure_2c(
    q_s: ArrayLike,
    du: ArrayLike,
    *,
    bins: int = 25,
    scale: str | float | None = "mean",
    stats: QSStatistics | None = None,
    mask: ArrayLike | None = None,
    log_color: bool = True,
    cmap: str = "viridis",
    q_label: str = r"$Q_S = (6 - Z_{S1}) + (6 - Z_{S2})$",
    figsize: tuple[float, float] = (6.0, 5.5),
) -> Figure:
    """``p(Q_S, du)`` as a heat map with the mean curve, ``f(Q_S)`` on top, ``P(du)`` aside.

    The heat map is the joint density (columns: ``Q_S``; rows: ``du/<du>`` bins); the white
    curve is the mean barrier per ``Q_S`` with its standard error (``stats``, or
    :func:`~intercalate.analysis.topology.qs_statistics` in the same units). ``fig.axes`` are,
    in order, the heat map, ``f(Q_S)``, ``P(du)`` and the colour bar's panel: draw more on the
    heat map (e.g. the mean-field curve of :mod:`intercalate.meanfield`) with ``fig.axes[0]``.
    """
    h = qs_barrier_histogram(q_s, du, bins=bins, scale=scale, mask=mask)
    if stats is None:
        stats = qs_statistics(q_s, du, scale=h.scale, n_boot=0, mask=mask)
    fig = new_figure(figsize)
    gs = fig.add_gridspec(2, 2, width_ratios=(4, 1.2), height_ratios=(1.2, 4))
    ax = fig.add_subplot(gs[1, 0])
    top = fig.add_subplot(gs[0, 0], sharex=ax)
    side = fig.add_subplot(gs[1, 1], sharey=ax)
    corner = fig.add_subplot(gs[0, 1])
    q_edges = np.append(h.q - 0.5, h.q[-1] + 0.5)
    z = np.ma.masked_less_equal(h.joint.T, 0.0)
    if log_color and z.count():
        norm = LogNorm(vmin=z.min(), vmax=z.max())
    else:
        norm = Normalize(vmin=0.0, vmax=float(h.joint.max()) or 1.0)
    mesh = ax.pcolormesh(q_edges, h.edges, z, norm=norm, cmap=cmap, shading="flat")
    ax.errorbar(
        stats.q,
        stats.mean,
        yerr=stats.sem,
        fmt="o-",
        color="w",
        mec="k",
        ms=5,
        capsize=2,
        lw=1.5,
        label=r"$\langle\Delta\varepsilon\rangle_{Q_S}$",
    )
    ax.set_xlabel(q_label)
    ax.set_ylabel(DU_LABEL if scale == "mean" else r"$\Delta\varepsilon$")
    ax.set_xticks(h.q)
    ax.set_ylim(h.edges[0], h.edges[-1])
    outside_legend(ax)  # below the figure: the top rows of the map stay visible
    top.bar(h.q, h.f, width=0.8, color="C0")
    top.set_ylabel(r"$f(Q_S)$")
    top.tick_params(labelbottom=False)
    ok = h.marginal > 0
    side.semilogx(h.marginal[ok], h.centers[ok], "o-", ms=3, color="C0")
    side.set_xlabel(r"$P(\Delta\varepsilon)$")
    side.tick_params(labelleft=False)
    corner.axis("off")
    cax = corner.inset_axes([0.08, 0.3, 0.84, 0.14])  # inside the empty corner, not over it
    fig.colorbar(mesh, cax=cax, orientation="horizontal")
    cax.set_title(r"$p(Q_S, \Delta\varepsilon)$", fontsize="small")
    return fig


# --------------------------------------------------------------------------------------------
# Fig. S1
# --------------------------------------------------------------------------------------------


def plot_aboav_weaire(aw: AboavWeaire, *, ax: Axes | None = None, mu2_fixed: bool = False) -> Axes:
    """``n m(n)`` against ``n`` with the Aboav-Weaire line (free fit, or ``mu2`` fixed)."""
    ax = _axes(ax)
    ax.errorbar(
        aw.n, aw.nm, yerr=aw.n * aw.m_sem, fmt="o", ms=5, capsize=3, color="C0", label=r"$n\,m(n)$"
    )
    if aw.n.size >= 2:
        n = np.linspace(aw.n.min() - 0.5, aw.n.max() + 0.5, 50)
        if mu2_fixed:
            a, a_se, mu2 = aw.a_mu2_fixed, aw.a_mu2_fixed_se, aw.mu2
            txt = rf"$a$ = {a:.2f} $\pm$ {a_se:.2f}, $\mu_2$ = {mu2:.2f} (measured)"
        else:
            a, a_se, mu2 = aw.a, aw.a_se, aw.mu2_fit
            txt = rf"$a$ = {a:.2f} $\pm$ {a_se:.2f}, $\mu_2$ = {mu2:.2f} (measured {aw.mu2:.2f})"
        ax.plot(
            n,
            aw.predict_nm(n, mu2_fixed=mu2_fixed),
            "-",
            color="C3",
            label=r"$(6-a)\,n + 6a + \mu_2$" + "\n" + txt,
        )
    ax.set_xlabel(r"$n$ (sides)")
    ax.set_ylabel(r"$n\,m(n)$")
    ax.set_xticks(aw.n)
    ax.legend(frameon=False, fontsize="small", loc="upper left")
    return ax


def figure_s1(
    aw_or_edges: AboavWeaire | ArrayLike, sides: ArrayLike | None = None, **kwargs: Any
) -> Figure:
    """Fig. S1: the Aboav-Weaire plot, from an :class:`AboavWeaire` or an edge list of cell
    pairs (with optional side numbers); keywords go to :func:`plot_aboav_weaire`."""
    aw = aw_or_edges if isinstance(aw_or_edges, AboavWeaire) else aboav_weaire(aw_or_edges, sides)
    return plot_aboav_weaire(aw, ax=new_figure((5.0, 4.0)).add_subplot(), **kwargs).figure


# --------------------------------------------------------------------------------------------
# edge lengths
# --------------------------------------------------------------------------------------------


def plot_length_distribution(
    L_or_stats: ArrayLike | LengthDistribution, *, ax: Axes | None = None, bins: int = 30
) -> Axes:
    """Histogram of edge lengths with the fitted Gaussian and the test's p-value."""
    ax = _axes(ax)
    st = (
        L_or_stats
        if isinstance(L_or_stats, LengthDistribution)
        else edge_length_statistics(L_or_stats, bins=bins)
    )
    h = st.histogram
    ax.stairs(h.density, h.edges, fill=True, alpha=0.5, color="C0", label=f"edges (n = {st.n})")
    x = np.linspace(h.edges[0], h.edges[-1], 200)
    ax.plot(
        x,
        st.pdf(x),
        "-",
        color="C3",
        label=rf"Gaussian, $\mu$ = {st.mean:.3f}, $\sigma$ = {st.std:.3f}"
        + f"\nAD p = {st.ad_pvalue:.3g}",
    )
    ax.set_xlabel(r"edge length $L$")
    ax.set_ylabel("probability density")
    ax.legend(frameon=False, fontsize="small", loc="upper left")
    return ax


def plot_barrier_vs_length(
    L: ArrayLike,
    du: ArrayLike,
    *,
    ax: Axes | None = None,
    bins: int = 12,
    mask: ArrayLike | None = None,
) -> Axes:
    """``du`` against ``L``: the edges, binned means, and the quadratic fit."""
    ax = _axes(ax)
    fit = barrier_vs_length(L, du, bins=bins, mask=mask)
    L = np.asarray(L, dtype=float)
    du = np.asarray(du, dtype=float)
    if mask is not None:
        m = np.asarray(mask, dtype=bool)
        L, du = L[m], du[m]
    ax.plot(L, du, ".", ms=2, alpha=0.3, color="0.5", label="edges")
    ok = fit.bin_count > 0
    ax.errorbar(
        fit.bin_centers[ok],
        fit.bin_mean[ok],
        yerr=fit.bin_sem[ok],
        fmt="o",
        ms=5,
        capsize=2,
        color="C0",
        label="binned mean",
    )
    finite = np.isfinite(L)
    x = np.linspace(np.nanmin(L[finite]), np.nanmax(L[finite]), 200)
    ax.plot(
        x, fit.predict(x), "-", color="C3", label=rf"$b_0 + b_1 L + b_2 L^2$, $R^2$ = {fit.r2:.2f}"
    )
    ax.plot(
        x,
        fit.predict(x, "k"),
        "--",
        color="C1",
        label=rf"$k L^2$ (log-log slope {fit.exponent:.2f} $\pm$ {fit.exponent_se:.2f})",
    )
    ax.set_xlabel(r"edge length $L$")
    ax.set_ylabel(r"$\Delta\varepsilon$")
    ax.legend(frameon=False, fontsize="small")
    return ax


def figure_edge_lengths(
    L: ArrayLike, du: ArrayLike | None = None, *, mask: ArrayLike | None = None
) -> Figure:
    """Distribution of ``L`` (and, with ``du``, barrier against ``L``) side by side."""
    fig = new_figure((9.0, 4.0) if du is not None else (5.0, 4.0))
    axes = fig.subplots(1, 2 if du is not None else 1, squeeze=False)[0]
    Lm = np.asarray(L, dtype=float)
    plot_length_distribution(Lm if mask is None else Lm[np.asarray(mask, bool)], ax=axes[0])
    if du is not None:
        plot_barrier_vs_length(L, du, ax=axes[1], mask=mask)
    return fig

"""Figures of the migration models: Fig. 4(a) trap-model ``C(t)``, Fig. 4(b) caging time,
Fig. 4(c), 4(d) caged walks, Fig. S3 ``tau(x, b)``; and the ``plot`` of the kinetic Monte
Carlo and walk estimates (:meth:`intercalate.analysis.kmc.RegionsKMC.plot`,
:meth:`intercalate.analysis.walks.DisplacementMoments.plot` call these lazily).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure

from .common import new_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from numpy.typing import ArrayLike

    from ...analysis.kmc import RegionsKMC
    from ...analysis.walks import DisplacementMoments

__all__ = [
    "figure_4a",
    "figure_4b",
    "figure_4cd",
    "figure_s3",
    "plot_kmc_correlation",
    "plot_moments",
]


def _axes(ax):
    return new_figure().add_subplot() if ax is None else ax


def plot_kmc_correlation(
    kmc: RegionsKMC, t: ArrayLike | None = None, ax: Axes | None = None, **kwargs: Any
) -> Axes:
    """The estimated ``C(t)`` of a computed :class:`~intercalate.analysis.kmc.RegionsKMC`
    with its one-sigma band.

    Parameters
    ----------
    kmc : RegionsKMC
        Computed.
    t : array_like, optional
        Times (default: 200 log-spaced over the residence times).
    ax : matplotlib Axes, optional
    **kwargs
        To ``ax.semilogx``.

    Returns
    -------
    Axes
    """
    ax = _axes(ax)
    if t is None:
        r = kmc.residuals
        t = np.geomspace(max(r[r > 0].min(), 1e-6), r.max(), 200)
    c, err = kmc.correlation(t)
    (line,) = ax.semilogx(t, c, **kwargs)
    ax.fill_between(t, c - err, c + err, color=line.get_color(), alpha=0.3, lw=0)
    return ax


def plot_moments(
    moments: DisplacementMoments, ax: Axes | None = None, which: str = "msd", **kwargs: Any
) -> Axes:
    """Log-log ``msd`` or semilog-x ``alpha2`` of
    :class:`~intercalate.analysis.walks.DisplacementMoments`.

    Returns
    -------
    Axes
    """
    ax = _axes(ax)
    if which == "msd":
        ax.loglog(moments.time, moments.msd, **kwargs)
    else:
        ax.semilogx(moments.time, moments.alpha2, **kwargs)
    return ax


def figure_4a(
    t: np.ndarray,
    curves: Mapping[str, np.ndarray],
    kmc: Mapping[str, tuple] | None = None,
) -> Figure:
    """Fig. 4(a): the trap model's stationary correlation ``C(t)`` for each ``x``.

    Parameters
    ----------
    t : ndarray
        Times ``omega0 t``.
    curves : mapping of str to ndarray
        ``C(t)`` by ``x`` (as text), in drawing order.
    kmc : mapping of str to (tk, ck, err), optional
        Kinetic Monte Carlo estimates by ``x`` (circles).

    Returns
    -------
    Figure
    """
    fig = new_figure((5.0, 3.8))
    ax = fig.add_subplot()
    for x, c in curves.items():
        (line,) = ax.semilogx(t, c, label=f"x = {float(x):g}")
        if kmc:
            tk, ck, err = kmc[x]
            ax.errorbar(tk, ck, yerr=err, fmt="o", ms=3, color=line.get_color(), mfc="none")
    ax.axhline(np.exp(-1), color="k", lw=0.6, ls=":")
    ax.set_xlabel(r"$\omega_0 t$")
    ax.set_ylabel(r"$C(t)$")
    ax.set_ylim(0, 1.02)
    ax.set_title("Fig. 4(a): trap model" + (" (circles: KMC)" if kmc else ""), fontsize=9)
    ax.legend(fontsize=8, frameon=False)
    return fig


def figure_4b(
    x_trap: np.ndarray,
    tau_trap: np.ndarray,
    x_sgr: np.ndarray,
    tau_sgr: Mapping[str, np.ndarray],
    inset: tuple | None = None,
) -> Figure:
    """Fig. 4(b): caging time against ``x``, trap model and the SGR-like model for each ``b``.

    Parameters
    ----------
    x_trap, tau_trap : ndarray
    x_sgr : ndarray
    tau_sgr : mapping of str to ndarray
        ``tau`` by ``b`` (as text).
    inset : (b, tau, fit mask, slope, intercept), optional
        ``tau(b)`` at ``x = 1.1`` with its power-law fit.

    Returns
    -------
    Figure
    """
    fig = new_figure((5.0, 3.8))
    ax = fig.add_subplot()
    ax.semilogy(x_trap, tau_trap, "k", lw=2, label="trap model (b = 0)")
    for b, tau in tau_sgr.items():
        ax.semilogy(x_sgr, tau, label=rf"$b/\omega_0\epsilon_0$ = {float(b):g}")
    if inset is not None:
        b_in, tau_in, fit, slope, icpt = inset
        ins = ax.inset_axes([0.42, 0.42, 0.33, 0.3])
        ins.loglog(b_in, tau_in, "o-", ms=2.5, lw=1)
        ins.loglog(b_in[fit], np.exp(icpt) * b_in[fit] ** slope, "k--", lw=0.8)
        ins.set_title(rf"x = 1.1: $\tau\sim b^{{{slope:.2f}}}$", fontsize=7)
        ins.tick_params(labelsize=6)
    ax.axvline(1.0, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel(r"$x = \epsilon/\epsilon_0$")
    ax.set_ylabel(r"$\omega_0 \tau$")
    ax.set_title("Fig. 4(b): caging time", fontsize=9)
    ax.legend(fontsize=7, frameon=False, loc="upper right")
    return fig


def figure_4cd(sets: Sequence[tuple[str, Mapping]], b: float) -> Figure:
    """Fig. 4(c), 4(d): MSD and non-Gaussian parameter of caged random walks.

    One row of two panels (MSD, ``alpha2``) per set of walks, sharing the time axis, so
    that a set whose curves coincide can be read beside one whose curves shift.

    Parameters
    ----------
    sets : sequence of (title, walks)
        ``walks`` maps ``str(x)`` to a row of
        :func:`intercalate.scene.stages.migration.walk_set`: ``time``, ``msd``,
        ``msd_exact``, ``alpha2`` (arrays of one length, time in units of ``1/omega0``)
        and ``tau`` (the caging time, drawn as a dotted line).
    b : float
        The SGR-like ramp ``b/(omega0 eps0)`` (0: the trap model).

    Returns
    -------
    Figure
    """
    sets = [(t, w) for t, w in sets if w]
    n = max(len(sets), 1)
    fig = new_figure((9.0, 3.0 * n + 0.6))
    axes = np.atleast_2d(fig.subplots(n, 2, sharex=True, squeeze=False))
    for (title, walks), (ax1, ax2) in zip(sets, axes, strict=False):
        taus = [float(w["tau"]) for w in walks.values()]
        spread = max(taus) / min(taus) if min(taus) > 0 else np.inf
        for x, w in sorted(walks.items(), key=lambda kv: float(kv[0])):
            lab = rf"x = {float(x):g}, $\omega_0\tau$ = {float(w['tau']):.3g}"
            (line,) = ax1.loglog(w["time"], w["msd"], label=lab)
            ax1.loglog(w["time"], w["msd_exact"], "--", color=line.get_color(), lw=0.7)
            ax2.semilogx(w["time"], w["alpha2"], color=line.get_color())
            for ax in (ax1, ax2):
                ax.axvline(w["tau"], color=line.get_color(), lw=0.6, ls=":")
        ax1.set_ylabel("MSD")
        ax2.set_ylabel(r"$\alpha_2$")
        ax1.legend(fontsize=7, frameon=False, loc="lower right")
        by = f"a factor {spread:.2g}" if spread >= 2 else f"{100 * (spread - 1):.2g}%"
        ax1.set_title(f"{title}: caging times differ by {by}", fontsize=8)
        ax2.set_title("dotted: the caging times", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel(r"$\omega_0 t$")
    model = "SGR-like" if b > 0 else "trap"
    fig.suptitle(f"Fig. 4(c), 4(d): caged walks, {model} model, b = {b:g}", fontsize=9)
    return fig


def figure_s3(xs: np.ndarray, bs: np.ndarray, tau: np.ndarray) -> Figure:
    """Fig. S3: contour of ``log10 tau(x, b)`` of the SGR-like model.

    Parameters
    ----------
    xs : ndarray, shape (nx,)
    bs : ndarray, shape (nb,)
    tau : ndarray, shape (nb, nx)

    Returns
    -------
    Figure
    """
    X, B = np.meshgrid(xs, bs)
    fig = new_figure((5.0, 3.8))
    ax = fig.add_subplot()
    lt = np.log10(tau)
    cs = ax.contourf(X, B, lt, levels=20, cmap="viridis")
    levels = [v for v in (0.5, 1, 1.5, 2, 3) if np.nanmin(lt) < v < np.nanmax(lt)]
    if levels:
        lines = ax.contour(X, B, lt, levels=levels, colors="w", linewidths=0.6)
        ax.clabel(lines, fmt="%g", fontsize=7)
    ax.set_yscale("log")
    ax.set_xlabel(r"$x = \epsilon/\epsilon_0$")
    ax.set_ylabel(r"$b/\omega_0\epsilon_0$")
    ax.set_title(f"Fig. S3: log10 tau ({len(xs)} x {len(bs)} grid)", fontsize=9)
    fig.colorbar(cs, ax=ax, label=r"$\log_{10}\,\omega_0\tau$")
    return fig

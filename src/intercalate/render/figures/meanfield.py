"""Figures of the four-cell mean field (:mod:`intercalate.meanfield`): the cluster, the
profiles, Fig. 2(a) (simulated traces over the mean field) and the mean-field line of Fig. 2(c).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure

from ...meanfield import (
    DEFAULT_KAPPA,
    DEFAULT_P0,
    BarrierTable,
    FourCellCluster,
    cluster_for_qs,
    du_mf,
    qs_splits,
    rescale_traces,
)
from .common import new_figure, outside_legend

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "draw_meanfield_line",
    "figure_2a",
    "plot_barrier_vs_qs",
    "plot_cluster",
    "plot_collapse",
    "plot_profiles",
]


def _axes(ax):
    return new_figure().add_subplot() if ax is None else ax


def plot_cluster(cluster: FourCellCluster, l: float, ax: Axes | None = None, **kwargs: Any) -> Axes:
    """Draw the four cells at signed edge length ``l`` (shared pair blue, end pair orange)."""
    ax = _axes(ax)
    colors = {"shared1": "C0", "shared2": "C0", "end1": "C1", "end2": "C1"}
    for name, xy in cluster.polygons(l).items():
        closed = np.vstack([xy, xy[:1]])
        ax.fill(*closed.T, color=colors[name], alpha=0.25, lw=0)
        ax.plot(*closed.T, color=colors[name], **kwargs)
    ax.set_aspect("equal")
    ax.set_title(f"$l/L$ = {l / cluster.edge:.2f}")
    return ax


def plot_profiles(
    q_s: Iterable[int] = (-4, -2, 0),
    ax: Axes | None = None,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    rescaled: bool = True,
    after: bool = False,
    q_on: str = "ends",
    start: str = "edge",
    n: int = 201,
    **kwargs: Any,
) -> Axes:
    """Mean-field profiles against ``l / L`` for the even split of each ``Q_S``.

    ``rescaled=True`` draws ``(u - u(L)) / du_mf``, the Fig. 2(a) curve, and skips ``Q_S`` with
    ``du_mf = 0``. ``rescaled=False`` draws ``u - u(L)``. ``after=True`` also draws the
    pinned-vertex continuation past the flip (``-1 <= l/L < 0``), dotted. That branch is not a
    relaxation path.
    """
    ax = _axes(ax)
    for k, q in enumerate(q_s):
        c = cluster_for_qs(q, q_on=q_on, start=start)
        du = c.barrier(kappa, p0)
        if rescaled and du <= 0:
            continue
        scale = du if rescaled else 1.0
        x = np.linspace(1.0, 0.0, n)
        u0 = c.energy(c.edge, kappa, p0)
        style = PROFILE_STYLES[k % len(PROFILE_STYLES)]
        (line,) = ax.plot(
            x,
            (c.energy(x * c.edge, kappa, p0) - u0) / scale,
            label=f"MF $Q_S$={q}",
            **{"color": f"C{k}", **style, "markevery": max(1, n // 7), "ms": 4, **kwargs},
        )
        if after:
            xa = np.linspace(0.0, -1.0, n)
            ax.plot(
                xa, (c.energy(xa * c.edge, kappa, p0) - u0) / scale, ":", color=line.get_color()
            )
    ax.set_xlabel("$l / L$")
    ax.set_ylabel(r"$\Delta u / \Delta u_{\rm barrier}$" if rescaled else r"$u - u(L)$")
    return ax


#: Line styles and markers of the mean-field profiles, so that nearly coincident curves can
#: still be told apart (in colour and in grey print).
PROFILE_STYLES = (
    {"ls": "-", "marker": "o"},
    {"ls": "--", "marker": "s"},
    {"ls": "-.", "marker": "^"},
    {"ls": ":", "marker": "D"},
    {"ls": (0, (5, 1, 1, 1)), "marker": "v"},
)


def plot_collapse(
    traces: Iterable[tuple[Sequence[float], Sequence[float], float]] = (),
    ax: Axes | None = None,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    q_s: Iterable[int] = (-4, -2, 0),
    q_on: str = "ends",
    start: str = "edge",
    barriers: Sequence[float] | None = None,
) -> Axes:
    """Fig. 2(a): rescaled simulated traces (grey) over the rescaled mean-field profiles.

    ``traces`` takes the same input as :func:`rescale_traces` and may be empty; ``barriers``
    is passed on to it (default: each trace's own maximum). The mean field is drawn for each
    ``Q_S`` in ``q_s``. Its rescaled shape depends on ``Q_S``: it is nearly linear at
    ``Q_S = -4`` and quadratic at ``Q_S = 0``, so it is a band, not one universal curve.
    """
    ax = _axes(ax)
    for x, y in rescale_traces(traces, barriers):
        ax.plot(x, y, color="0.6", lw=0.6, alpha=0.6)
    plot_profiles(q_s, ax, kappa, p0, rescaled=True, q_on=q_on, start=start, lw=2)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.legend(frameon=False)
    # the profiles differ by a few per cent: a zoom of their band where it is widest
    zoom = ax.inset_axes([0.06, 0.04, 0.36, 0.24])  # below the profiles, left of the flip
    plot_profiles(q_s, zoom, kappa, p0, rescaled=True, q_on=q_on, start=start, lw=1.2)
    zoom.set_xlim(0.65, 0.35)
    lines = [
        ln.get_ydata()[(ln.get_xdata() <= 0.65) & (ln.get_xdata() >= 0.35)] for ln in zoom.lines
    ]
    if lines and all(len(y) for y in lines):
        lo = min(float(np.min(y)) for y in lines)
        hi = max(float(np.max(y)) for y in lines)
        pad = 0.05 * (hi - lo or 1.0)
        zoom.set_ylim(lo - pad, hi + pad)
    zoom.set_xlabel("")
    zoom.set_ylabel("")
    zoom.tick_params(labelsize=6)
    zoom.set_title("zoom: the mean-field band", fontsize=7)
    return ax


def plot_barrier_vs_qs(
    table: BarrierTable | None = None,
    ax: Axes | None = None,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    q_s: Iterable[int] | None = None,
    splits: bool = True,
    q_on: str = "ends",
    start: str = "edge",
) -> Axes:
    """Fig. 2(c): mean simulated barrier per ``Q_S`` with the mean-field red dotted line.

    ``table`` (from :func:`compare_barriers`) supplies the simulated means and standard errors
    and is optional. ``q_s`` sets the range of the line: the table's rows if given, else -4..4.
    ``splits=True`` also marks ``du_mf`` for the other splits of each ``Q_S`` into two side
    numbers (:func:`qs_splits`). The even split is the line.
    """
    ax = _axes(ax)
    if q_s is None:
        q_s = table.q_s if table is not None else np.arange(-4, 5)
    q_s = np.asarray(list(q_s), dtype=int)
    ax.plot(
        q_s,
        du_mf(q_s, kappa, p0, q_on=q_on, start=start),
        "r:",
        lw=2,
        label="mean field (even split)",
    )
    if splits:
        pts = [
            (q, cluster_for_qs(q, sp, q_on=q_on, start=start).barrier(kappa, p0))
            for q in q_s
            for sp in qs_splits(q)
            if sp[1] - sp[0] > 1
        ]
        if pts:
            ax.plot(*np.array(pts).T, "r+", label="mean field, other splits")
    if table is not None:
        has = table.count > 0
        ax.errorbar(
            table.q_s[has],
            table.du_mean[has],
            yerr=np.nan_to_num(table.du_sem[has]),
            fmt="ko",
            ms=4,
            capsize=2,
            label="simulation",
        )
    ax.set_xlabel("$Q_S$")
    ax.set_ylabel(r"$\Delta u$")
    ax.legend(frameon=False)
    return ax


def figure_2a(
    traces: Sequence,
    barriers: Sequence[float],
    table: BarrierTable | None,
    kappa: float,
    p0: float,
    q_profiles: Iterable[int],
    q_lo: int,
) -> tuple[Figure, list[str]]:
    """Fig. 2(a) with its companion: simulated traces over the mean field, and the mean barrier
    per ``Q_S`` against the mean field.

    Parameters
    ----------
    traces : sequence of (l, energy, L)
        The survey's traces (``l`` positive before the flip), see :func:`rescale_traces`.
    barriers : sequence of float
        Each trace's own barrier.
    table : BarrierTable or None
        :func:`~intercalate.meanfield.compare_barriers` of the survey (None without one).
    kappa, p0 : float
    q_profiles : iterable of int
        The ``Q_S`` of the mean-field profiles.
    q_lo : int
        The lowest ``Q_S`` of the mean-field line when there is no table.

    Returns
    -------
    Figure, list of str
        The figure and the warnings raised while drawing it.
    """
    fig = new_figure((11.0, 4.4))
    ax_a, ax_c = fig.subplots(1, 2)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plot_collapse(traces, ax_a, kappa, p0, q_s=q_profiles, barriers=list(barriers) or None)
        if traces:
            scaled = rescale_traces(traces, list(barriers))
            x_grid = np.linspace(1.0, -1.0, 81)
            y_mean = np.mean([np.interp(x_grid, x[::-1], y[::-1]) for x, y in scaled], axis=0)
            ax_a.plot(x_grid, y_mean, "k-", lw=2.5, label=f"simulation, mean of {len(scaled)}")
            ax_a.set_ylim(-1.5, 3.0)
        plot_barrier_vs_qs(
            table, ax_c, kappa, p0, **({} if table is not None else {"q_s": range(q_lo, 5)})
        )
        if table is not None and table.du_mf_edges is not None:
            ax_c.plot(
                table.q_s, table.du_mf_edges, "s--", color="C1", ms=4, label="mean field per edge"
            )
            ax_c.set_yscale("symlog", linthresh=0.01)
    notes = sorted({str(w.message) for w in caught})
    ax_a.set_xlim(1.05, -1.05)
    ax_a.legend(frameon=False, fontsize=7, loc="upper left")
    ax_a.set_title(f"Fig. 2(a): {len(traces)} simulated traces over the mean field", fontsize=9)
    ax_c.legend(frameon=False, fontsize=7)
    ax_c.set_title("mean barrier per Q_S against the mean field", fontsize=9)
    return fig, notes


def draw_meanfield_line(ax: Axes, q_line: Sequence[int], y: np.ndarray) -> None:
    """The mean field's ``du_mf(Q_S) / <du>`` on a Fig. 2(c) heat map, values above the top
    of the axes written at the top.

    Parameters
    ----------
    ax : matplotlib Axes
        The heat map's axes (:func:`~intercalate.render.figures.barriers.figure_2c`).
    q_line : sequence of int
    y : ndarray
        ``du_mf / <du>`` at each ``Q_S``.
    """
    top = ax.get_ylim()[1]
    ax.plot(q_line, y, "r:", lw=2.5, label=r"mean field $\Delta u_{\rm mf}(Q_S)$")
    ax.set_ylim(top=top)
    off = [(q, yy) for q, yy in zip(q_line, y, strict=True) if yy > top]
    if off:  # off-scale values: a marker on the frame, the value just above it
        ax.plot(
            [q for q, _ in off],
            [top] * len(off),
            "r^",
            ms=6,
            clip_on=False,
            label=r"mean field above the axis (value in $\langle\Delta\varepsilon\rangle$)",
        )
        for q, yy in off:
            ax.annotate(
                f"{yy:.0f}",
                (q, top),
                xytext=(0, 5),
                textcoords="offset points",
                ha="center",
                va="bottom",
                color="r",
                fontsize="x-small",
                annotation_clip=False,
            )
    outside_legend(ax)

"""Figures and movies of the vertex-model dynamics runs (:mod:`intercalate.dynamics`).

Figures are :class:`matplotlib.figure.Figure` objects built directly (no ``pyplot``): each
``figure_*`` takes the plain dicts the dynamics checks produce (``benchmarks/check_dynamics.py``
writes them as JSON; the ``dynamics`` scene stage makes one per run) and returns a figure;
save with ``fig.savefig(path, dpi=150)``.

* :func:`figure_observables` -- MSD, non-Gaussian parameter alpha2 and F_s(q, t) of runs;
* :func:`figure_kramers` -- per-edge T1 rates against ``du/T`` (Kramers), and the per-edge
  Arrhenius barriers against the T1Path barriers;
* :func:`figure_trap` -- caging time against T beside the trap-model predictions;
* :func:`figure_rigidity` -- tau_alpha and shape index against p0 beside p0*;
* :func:`render_trajectory` -- a trajectory (``.pvd`` or tissues) rendered off-screen as a
  GIF/MP4 movie.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from ..energy import VertexModel
    from ..tissue import Tissue

__all__ = [
    "figure_observables",
    "figure_kramers",
    "figure_trap",
    "figure_rigidity",
    "render_trajectory",
]


def _fig(figsize):
    return Figure(figsize=figsize, layout="constrained")


def figure_observables(
    runs: Iterable[Mapping[str, Any]], labels: Iterable[str], *, q: float = 2 * np.pi
) -> Figure:
    """MSD, alpha2 and F_s(q, t) of several runs (dicts with ``lag_t, msd, alpha2, fs``)."""
    fig = _fig((11.0, 3.4))
    axs = fig.subplots(1, 3)
    for r, lab in zip(runs, labels, strict=True):
        t = np.asarray(r["lag_t"])
        axs[0].loglog(t, r["msd"], label=lab)
        axs[1].semilogx(t, r["alpha2"], label=lab)
        axs[2].semilogx(t, r["fs"], label=lab)
    axs[0].set(xlabel="t", ylabel="MSD (cell centres)", title="mean squared displacement")
    axs[1].set(xlabel="t", ylabel=r"$\alpha_2$", title="non-Gaussian parameter")
    axs[2].axhline(np.exp(-1), color="0.6", lw=0.8, ls="--")
    axs[2].set(xlabel="t", ylabel=r"$F_s(q, t)$", title=f"self-intermediate, q = {q:.3g}")
    axs[2].set_ylim(-0.05, 1.05)
    axs[0].legend(fontsize=7)
    return fig


def figure_kramers(data: Mapping[str, Any]) -> Figure:
    """Left: ``r_e`` against ``du_e/T`` at each T with Poisson intervals and the line
    ``omega exp(-du/T)`` of slope -1; right: Arrhenius barriers against T1Path barriers."""
    fig = _fig((10.0, 4.0))
    ax, ax2 = fig.subplots(1, 2)
    du = np.asarray(data["barriers"])
    for r in data["rows"]:
        c = np.asarray(r["counts"])
        use = c > 0
        x = du[use] / r["T"]
        y = np.asarray(r["rate"])[use]
        lo, hi = np.asarray(r["lo"])[use], np.asarray(r["hi"])[use]
        ax.errorbar(x, y, yerr=[y - lo, hi - y], fmt="o", ms=4, capsize=2, label=f"T = {r['T']}")
    xmax = max(
        [
            float(np.max(du[np.asarray(r["counts"]) > 0] / r["T"]))
            for r in data["rows"]
            if np.any(np.asarray(r["counts"]) > 0)
        ]
        + [1.0]
    )
    xs = np.linspace(0, 1.15 * xmax, 50)
    fits = [r["fits"]["all"] for r in data["rows"] if "prefactor" in r["fits"]["all"]]
    if fits:
        w = float(np.median([f["prefactor"] for f in fits]))
        ax.semilogy(xs, w * np.exp(-xs), "k--", lw=1, label=rf"{w:.2g} exp(-$\Delta u$/T)")
    ax.set_yscale("log")
    ax.set_xlim(0, 1.15 * xmax)
    ax.set(xlabel=r"$\Delta u_e / T$ (T1Path barrier)", ylabel="T1 rate of edge e")
    ax.set_title("Kramers: spontaneous T1s per edge")
    ax.legend(fontsize=7)
    pe = data["per_edge"]
    b = np.asarray(pe["barrier"], dtype=float)
    se = np.asarray(pe["barrier_se"], dtype=float)
    ok = np.isfinite(b)
    ax2.errorbar(du[ok], b[ok], yerr=se[ok], fmt="o", ms=4, capsize=2)
    m = max(du[ok].max(), b[ok].max()) * 1.1 if ok.any() else 1
    ax2.plot([0, m], [0, m], "k--", lw=1, label="equal")
    ax2.set(xlabel=r"$\Delta u_e$ (T1Path)", ylabel=r"$\Delta u_e$ (Arrhenius fit of rates)")
    ax2.set_title("per-edge barriers")
    ax2.legend(fontsize=7)
    return fig


def figure_trap(data: Mapping[str, Any]) -> Figure:
    """Caging time (neighbour persistence) and tau_alpha against T, beside the trap models."""
    fig = _fig((5.6, 4.2))
    ax = fig.subplots()
    rows = data["thermal"]
    T = np.array([r["T"] for r in rows])

    def meas(key, flag):
        v = np.array([r[key] for r in rows])
        ok = np.array([r[flag] for r in rows])
        return v, ok

    for key, flag, lab, mk in (
        ("tau_cage", "tau_cage_reached", "caging time (dynamics)", "o"),
        ("tau_alpha", "tau_alpha_reached", r"$\tau_\alpha$ (F$_s$, dynamics)", "s"),
    ):
        v, ok = meas(key, flag)
        ax.semilogy(T[ok], v[ok], mk, label=lab)
        if (~ok).any():
            ax.semilogy(T[~ok], v[~ok], mk, mfc="none", color=ax.lines[-1].get_color())
    ax.semilogy(T, [r["trap_edge"] for r in rows], "-", label="trap model, edge traps")
    ax.semilogy(T, [r["trap_cell"] for r in rows], "--", label="trap model, cell traps")
    ax.set(xlabel="T", ylabel="time")
    ax.set_title(f"caging against the trap model ({data['omega0_note']})", fontsize=8)
    ax.legend(fontsize=7)
    return fig


def figure_rigidity(data: Mapping[str, Any]) -> Figure:
    """tau_alpha (left axis) and mean shape index (right axis) against p0."""
    fig = _fig((5.6, 4.2))
    ax = fig.subplots()
    rows = data["rows"]
    p0 = np.array([r["p0"] for r in rows])
    tau = np.array([r["tau_alpha"] for r in rows])
    ok = np.array([r["tau_alpha_reached"] for r in rows])
    ax.semilogy(p0[ok], tau[ok], "o-", label=r"$\tau_\alpha$")
    ax.semilogy(p0[~ok], tau[~ok], "o", mfc="none", color="C0", label=r"$\tau_\alpha$ > (run)")
    ax.axvline(data["p0_star"], color="0.5", ls=":", label=f"p0* = {data['p0_star']}")
    ax.set(xlabel="p0", ylabel=r"$\tau_\alpha$")
    ax2 = ax.twinx()
    ax2.plot(p0, [r["shape_index"] for r in rows], "s--", color="C1", label="mean shape index")
    ax2.plot(p0, p0, color="C1", lw=0.6, alpha=0.5)
    ax2.set_ylabel("mean shape index p/sqrt(a)", color="C1")
    ax.set_title(f"rigidity at T = {data['T']} ({data['n_cells']} cells)", fontsize=9)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower left")
    return fig


def render_trajectory(
    source: str | os.PathLike[str] | Sequence[Tissue],
    path: str | os.PathLike[str],
    *,
    fps: float = 8.0,
    model: VertexModel | None = None,
    **style: Any,
) -> str:
    """Render a trajectory off-screen as a movie (``.gif`` or ``.mp4``).

    Parameters
    ----------
    source : str or PathLike or sequence of Tissue
        A ``.pvd`` written by :func:`intercalate.io.trajectory.write`, or the frames.
    path : str or PathLike
        The movie file.
    **style
        :class:`intercalate.render.tissue.Style` fields (``color_by``, ``size`` ...). A
        common colour range over all frames is used unless ``clim`` is given.
    """
    from .movie import write_movie
    from .tissue import render_tissue

    if isinstance(source, (str, bytes)) or hasattr(source, "__fspath__"):
        from ..io import trajectory

        times, frames = trajectory.read(source)
    else:
        frames = list(source)
        times = np.arange(len(frames), dtype=float)
    style.setdefault("color_by", "shape_index")
    if "clim" not in style and style["color_by"] == "shape_index":
        q = np.concatenate([f.shape_indices() for f in frames])
        style["clim"] = (float(q.min()), float(q.max()))
    images = []
    for t, f in zip(times, frames, strict=True):
        images.append(render_tissue(f, model=model, title=f"t = {t:.4g}", **style))
    return write_movie(path, images, fps=fps)

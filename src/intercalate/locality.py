"""How local a T1 barrier is: energy shares by rings of cells, and restricted relaxations.

The four-cell mean field (:mod:`intercalate.meanfield`) rests on the claim that most of the
energy change of a T1 sits in the four cells of the transition (E1, E2 sharing the edge, S1,
S2 at its ends). Two measurements test it on a relaxed tissue:

* **Shares.** Cells are grouped by their distance in the cell adjacency graph from the four
  (:func:`cell_rings`: ring 0 the four, ring ``k`` the cells ``k`` steps away). Along a path
  every cell's energy change from A, ``du_c = u_c - u_c(A)``, is summed ring by ring
  (:func:`ring_energy_changes`); the share of ring ``k`` is its sum over the total change.
  A ring's sum can be negative (cells that relax while the four are squeezed), so the
  cumulative share of rings ``0..k`` is the quantity to read, alongside the share of the
  absolute changes ``sum |du_c|``.
* **Restricted relaxations.** The shrink half of the path is repeated with only some vertices
  free and every other held where it is in A (:func:`restricted_barrier`): only the edge's two
  vertices (the tissue version of the mean field's pinned cluster), the vertices of the four
  cells, of the four and ring 1, and so on, then all of them. The barrier of each is the
  highest energy from A up to and including the four-fold state (the saddle search of
  :class:`~intercalate.transition.T1Path` is not repeated: with the rest of the tissue held
  the release into C is not defined). Holding vertices can only raise each state's
  constrained minimum, so the restricted barriers come down to the free one as the region
  grows; how fast says how local the barrier is.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import topology as topo
from .energy import VertexModel, cell_geometry
from .minimize import EdgeLength, Minimizer, State
from .pathsteps import set_length
from .tissue import Tissue

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Iterable, Mapping, Sequence

    from .transition import T1Path

__all__ = [
    "cell_rings",
    "state_cell_energies",
    "ring_energy_changes",
    "RestrictedPath",
    "restricted_barrier",
    "free_vertices",
    "LEVELS",
    "edge_locality",
    "summarize_locality",
]

#: The restricted relaxations of :func:`edge_locality`, from the most held to none held.
LEVELS = ("edge", 0, 1, 2, 3, None)


def cell_rings(
    cells: Sequence[np.ndarray], seeds: Iterable[int], n_rings: int | None = None
) -> np.ndarray:
    """Graph distance of every cell from a set of cells (breadth-first on shared edges).

    Parameters
    ----------
    cells : list of int arrays
        The tiling's cells.
    seeds : iterable of int
        Ring 0 (e.g. the four cells of a T1).
    n_rings : int, optional
        Stop after this ring; farther cells get ``n_rings + 1``.

    Returns
    -------
    ndarray of int, shape (F,)

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> t = honeycomb(6, 6)
    >>> np.bincount(cell_rings(t.cells, [0])).tolist()
    [1, 6, 12, 13, 4]
    """
    nb = topo.neighbour_lists(cells)
    far = len(cells) if n_rings is None else int(n_rings) + 1
    ring = np.full(len(cells), far, dtype=np.int64)
    front = sorted({int(c) for c in seeds})
    if not front:
        raise ValueError("ring 0 needs at least one cell")
    for c in front:
        ring[c] = 0
    k = 0
    while front and k + 1 < far:
        k += 1
        nxt = []
        for c in front:
            for n in nb[c]:
                if ring[n] > k:
                    ring[n] = k
                    nxt.append(n)
        front = nxt
    return ring


def state_cell_energies(model: VertexModel, state: State) -> np.ndarray:
    """Energy of each cell of a working state, shape (F,) (cell ids are stable on a path)."""
    _, _, area, perim = cell_geometry(state.x, state.corners, state.box)
    u, _, _ = model.coefficients(area, perim)
    return u


def ring_energy_changes(
    model: VertexModel, states: Sequence[State], rings: np.ndarray, n: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Energy change from the first state, summed ring by ring, for every state.

    Parameters
    ----------
    model : VertexModel
    states : sequence of State
        A path's states (``T1Result.states``); the first is A.
    rings : ndarray of int, shape (F,)
        Ring of each cell (:func:`cell_rings`).
    n : int, optional
        Number of rings ``R`` in the output (default ``rings.max() + 1``).

    Returns
    -------
    signed : ndarray, shape (S, R)
        ``sum du_c`` over the cells of each ring (``R = rings.max() + 1``).
    absolute : ndarray, shape (S, R)
        ``sum |du_c|`` over the cells of each ring.
    """
    nr = int(rings.max()) + 1 if n is None else max(int(n), int(rings.max()) + 1)
    u0 = state_cell_energies(model, states[0])
    signed = np.zeros((len(states), nr))
    absolute = np.zeros((len(states), nr))
    for i, s in enumerate(states):
        du = state_cell_energies(model, s) - u0
        signed[i] = np.bincount(rings, du, minlength=nr)
        absolute[i] = np.bincount(rings, np.abs(du), minlength=nr)
    return signed, absolute


def free_vertices(
    tissue: Tissue, edge: int | tuple[int, int], level: str | int | None
) -> np.ndarray:
    """The vertices a restricted relaxation moves, for a T1 of ``edge``.

    Parameters
    ----------
    tissue : Tissue
    edge : int or (int, int)
    level : "edge", int or None
        ``"edge"``: the edge's two vertices only; ``k >= 0``: the vertices of the four cells
        and of rings 1..k; ``None``: every vertex.

    Returns
    -------
    ndarray of int (sorted vertex ids)
    """
    e = tissue.resolve_edge(edge)
    a, b = (int(v) for v in tissue.edges[e])
    if level is None:
        return np.unique(np.concatenate(tissue.cells))
    if level == "edge":
        return np.array(sorted((a, b)), dtype=np.int64)
    if isinstance(level, bool) or int(level) != level or level < 0:
        raise ValueError(f"level must be 'edge', a ring number >= 0 or None, got {level!r}")
    roles = topo.t1_roles(tissue.cells, a, b)
    four = [roles[k] for k in ("E1", "E2", "S1", "S2")]
    rings = cell_rings(tissue.cells, four, int(level))
    inside = np.flatnonzero(rings <= int(level))
    return np.unique(np.concatenate([tissue.cells[c] for c in inside]))


@dataclass
class RestrictedPath:
    """The shrink half of a T1 path with only some vertices free.

    Attributes
    ----------
    level : "edge", int or None
        Which vertices were free (see :func:`free_vertices`).
    n_free : int
        Number of free vertices.
    lengths : ndarray, shape (K + 1,)
        Edge length of each state, from ``L`` down to 0 (the four-fold state).
    energies : ndarray, shape (K + 1,)
    barrier : float
        ``max(energies) - energies[0]``: up to and including the four-fold state.
    converged : bool
        Every constrained relaxation converged.
    reason : str
    events : list of Event
        Other edges that closed (merged, and stayed merged: fixed topology) on the way.
    """

    level: object
    n_free: int
    lengths: np.ndarray
    energies: np.ndarray
    barrier: float
    converged: bool
    reason: str = "ok"
    events: list = field(default_factory=list)

    @property
    def flagged(self) -> bool:
        """Whether another edge closed on the way (as ``T1Result.flagged``)."""
        return bool(self.events)


def restricted_barrier(
    tissue: Tissue,
    model: VertexModel,
    edge: int | tuple[int, int],
    level: str | int | None = None,
    *,
    K: int = 10,
    minimizer: Minimizer | None = None,
) -> RestrictedPath:
    """Shrink an edge to a four-fold vertex with only some vertices free; the barrier.

    Parameters
    ----------
    tissue : Tissue
        The relaxed state A (it is not relaxed again: the held vertices stay at A).
    model : VertexModel
    edge : int or (int, int)
    level : "edge", int or None
        Free vertices (:func:`free_vertices`); ``None``: all (the ordinary shrink path).
    K : int, default 10
        Steps from ``L`` to 0.
    minimizer : Minimizer, optional
        Default: L-BFGS, ``ftol=1e-9``, fixed topology.

    Returns
    -------
    RestrictedPath

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> t, m = honeycomb(4, 4), VertexModel(p0=3.6)
    >>> pinned = restricted_barrier(t, m, 0, "edge", K=4).barrier
    >>> free = restricted_barrier(t, m, 0, None, K=4).barrier
    >>> bool(pinned > free > 0)
    True
    """
    if int(K) != K or K < 1:
        raise ValueError(f"K must be a positive integer, got {K}")
    mini = minimizer or Minimizer(model, topology="fixed")
    e = tissue.resolve_edge(edge)
    a, b = (int(v) for v in tissue.edges[e])
    topo.t1_allowed(tissue.cells, a, b)
    free = free_vertices(tissue, e, level)
    state = State.from_tissue(tissue)
    live = state.live()
    state.frozen = frozenset(int(v) for v in np.setdiff1d(live, free))
    ref = topo.adjacency_pairs(state.cells)
    L = float(np.linalg.norm(state.edge_vector(a, b)))
    lengths = [L]
    energies = [float(model.energy(tissue))]
    ok, reason, events = True, "ok", []
    for k in range(1, int(K)):
        lk = L * (1.0 - k / K)
        set_length(state, a, b, lk)
        res = mini.minimize(state, constraint=EdgeLength(a, b, lk), allowed_pairs=ref)
        events += res.events
        if not res.converged and ok:
            ok, reason = False, f"step {k} (l = {lk:.4g}): {res.reason}"
        lengths.append(lk)
        energies.append(res.energy)
    state.x[a] = state.x[a] + 0.5 * state.edge_vector(a, b)
    state.set_cells(topo.merge_edge(state.cells, a, b))
    res = mini.minimize(state, allowed_pairs=ref, pinned={a})
    events += res.events
    if not res.converged and ok:
        ok, reason = False, f"four-fold state: {res.reason}"
    lengths.append(0.0)
    energies.append(res.energy)
    en = np.asarray(energies)
    return RestrictedPath(
        level=level,
        n_free=len(free),
        lengths=np.asarray(lengths),
        energies=en,
        barrier=float(max(en.max() - en[0], 0.0)),
        converged=ok,
        reason=reason,
        events=events,
    )


def _level_name(level) -> str:
    return {"edge": "edge", None: "all"}.get(level, f"ring{level}")


def edge_locality(
    tissue: Tissue,
    model: VertexModel,
    edge: int | tuple[int, int],
    path: T1Path,
    *,
    levels: Sequence[str | int | None] = LEVELS,
    n_rings: int = 3,
    minimizer: Minimizer | None = None,
) -> dict:
    """Both locality measurements for one edge of a relaxed tissue, as one row.

    Parameters
    ----------
    tissue : Tissue
        The relaxed state A.
    model : VertexModel
    edge : int or (int, int)
    path : T1Path
        Runs the full path (its saddle barrier, and the states whose energy is shared out).
    levels : sequence
        Restricted relaxations (:func:`restricted_barrier`), default ``LEVELS``.
    n_rings : int, default 3
        Rings counted in the shares (farther cells are pooled as ring ``n_rings + 1``).
    minimizer : Minimizer, optional
        For the restricted relaxations (default: the path's).

    Returns
    -------
    dict
        ``Q_S``, ``L``, ``barrier`` (the path's saddle barrier), ``shrink_barrier`` (its
        maximum up to the four-fold state), ``converged``; ``share_k`` / ``abs_share_k``:
        cumulative share of rings ``0..k`` in the energy change at the saddle-barrier state
        (signed sums, and sums of ``|du_c|``); ``share_path``: the cumulative signed shares
        along the shrink half, shape ``(K, n_rings + 2)`` (states 1..four-fold);
        ``barrier_<level>`` and ``ok_<level>`` for each restricted relaxation; ``flagged``:
        another edge closed on the full path or on a restricted one.
    """
    e = tissue.resolve_edge(edge)
    r = path.run(tissue, e)
    four = [r.roles[k] for k in ("E1", "E2", "S1", "S2")]
    rings = cell_rings(tissue.cells, four, n_rings)
    signed, absolute = ring_energy_changes(model, r.states, rings, n_rings + 2)
    total = signed.sum(axis=1)
    ib = int(
        np.argmin(np.abs(r.energies - r.u_a - r.barrier) + np.abs(r.lengths - r.barrier_length))
    )
    row = {
        "edge": e,
        "Q_S": r.q_s,
        "L": r.L,
        "barrier": r.barrier,
        "shrink_barrier": float(r.energies[: r.flip_index + 1].max() - r.u_a),
        "barrier_index": ib,
        "flip_index": r.flip_index,
        "converged": r.converged,
        "flagged": r.flagged,
        "ring_sizes": np.bincount(rings, minlength=n_rings + 2).tolist(),
    }
    csum = np.cumsum(signed, axis=1)
    cabs = np.cumsum(absolute, axis=1)
    for k in range(n_rings + 1):
        ok = total[ib] > 0
        row[f"share_{k}"] = float(csum[ib, k] / total[ib]) if ok else np.nan
        row[f"abs_share_{k}"] = float(cabs[ib, k] / cabs[ib, -1]) if ok else np.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        sp = csum[1 : r.flip_index + 1] / total[1 : r.flip_index + 1, None]
    row["share_path"] = sp
    row["share_path_l"] = -r.lengths[1 : r.flip_index + 1] / r.L
    mini = minimizer or path.minimizer
    for lev in levels:
        rp = restricted_barrier(tissue, model, e, lev, K=path.K, minimizer=mini)
        row[f"barrier_{_level_name(lev)}"] = rp.barrier
        row[f"ok_{_level_name(lev)}"] = rp.converged
        row["flagged"] = row["flagged"] or rp.flagged
        row[f"n_free_{_level_name(lev)}"] = rp.n_free
    return row


def summarize_locality(
    rows: Sequence[Mapping[str, Any]],
    *,
    levels: Sequence[str | int | None] = LEVELS,
    n_rings: int = 3,
    include_flagged: bool = True,
) -> dict:
    """Means and medians over edges of the shares and of the restricted barriers.

    Only rows whose full path and every restricted relaxation converged count (the others
    are counted in ``n_failed``); shares and ratios only where the barrier exceeds ``1e-3``.

    Parameters
    ----------
    include_flagged : bool, default True
        Count rows on which another edge closed (``flagged``; ``n_flagged`` says how many).

    Returns
    -------
    dict
        ``n``, ``n_failed``, ``n_flagged``, ``share`` / ``abs_share``: ``{k: (mean, median)}``;
        ``barrier``: ``{level name: (mean, median of barrier / free barrier)}``;
        ``mean_barrier``: ``{level name: mean barrier}``.
    """
    names = [_level_name(v) for v in levels]
    conv = [r for r in rows if r["converged"] and all(r[f"ok_{n}"] for n in names)]
    good = [r for r in conv if include_flagged or not r["flagged"]]
    out = {
        "n": len(good),
        "n_failed": len(rows) - len(conv),
        "n_flagged": sum(1 for r in conv if r["flagged"]),
    }
    big = [r for r in good if r["shrink_barrier"] > 1e-3 and r["barrier"] > 1e-3]
    out["n_shares"] = len(big)
    for key in ("share", "abs_share"):
        out[key] = {
            k: (
                float(np.mean([r[f"{key}_{k}"] for r in big])),
                float(np.median([r[f"{key}_{k}"] for r in big])),
            )
            for k in range(n_rings + 1)
        }
    out["barrier"] = {}
    out["mean_barrier"] = {}
    for n in names:
        ratio = [r[f"barrier_{n}"] / r["barrier_all"] for r in big]
        out["barrier"][n] = (float(np.mean(ratio)), float(np.median(ratio)))
        out["mean_barrier"][n] = float(np.mean([r[f"barrier_{n}"] for r in good]))
    return out

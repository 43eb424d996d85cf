"""The named steps of a T1 path, shared by :class:`~intercalate.transition.T1Path` and
:class:`~intercalate.pathways.RosettePath`.

* :class:`EdgeStepper` and :func:`shrink_edge`: the constrained relaxations of an edge at
  prescribed lengths (``|a - b| = l`` exactly, :class:`~intercalate.workstate.EdgeLength`),
  each starting from the previous relaxed state with the edge set to the new length
  (:func:`set_length`), or from the linear extrapolation of the two previous states
  (:func:`extrapolate`);
* :func:`close_edge`: the edge at length 0, its ends merged into one vertex that stays
  multi-fold while the tissue relaxes (the four-fold state of a T1, the five-fold rosette);
* :func:`split_for` (the flip): a four-fold vertex opened so that a given pair of cells
  shares the new edge;
* the comparisons of the saddle test: :func:`same_positions`, :func:`same_by_cells`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import topology as topo
from .geometry import minimum_image
from .workstate import EdgeLength, State, cells_at

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Callable, Collection, Sequence

    from .minimize import Minimizer, MinimizeResult

__all__ = [
    "EdgeStepper",
    "shrink_edge",
    "close_edge",
    "set_length",
    "extrapolate",
    "split_for",
    "merged_vertex",
    "snapshot",
    "shares_edge",
    "has_pair",
    "same_positions",
    "vertex_keys",
    "same_by_cells",
]


class EdgeStepper:
    """Constrained relaxations of one edge after another, with an optional linear warm start.

    Parameters
    ----------
    minimizer : Minimizer
        Merges and relaxes the closed edge (:func:`close_edge`) and evaluates warm starts.
    state : State
        Relaxed in place, step after step.
    step_minimizer : Minimizer, optional
        Relaxes the constrained steps (a copy at a looser path tolerance); default
        ``minimizer``.
    linear : bool, default False
        Start each step from ``x_k + (x_k - x_{k-1})`` (:func:`extrapolate`) when the last two
        states have the same cells.

    Attributes
    ----------
    last : tuple of (ndarray, list) or None
        Positions and cells before the last step (the warm start's previous state); set it
        to None to start afresh, or to another state to extrapolate from.
    """

    def __init__(self, minimizer, state: State, *, step_minimizer=None, linear: bool = False):
        self.minimizer = minimizer
        self.step_minimizer = step_minimizer or minimizer
        self.state = state
        self.linear = bool(linear)
        self.last = None

    def warm_start(self, pair: tuple[int, int]) -> None:
        """Extrapolate the state linearly (if ``linear`` and the cells did not change)."""
        if self.linear and self.last is not None and self.last[1] is self.state.cells:
            extrapolate(self.minimizer, self.state, self.last[0], pair)

    def step(
        self,
        p: int,
        q: int,
        length: float,
        allowed: set[tuple[int, int]] | None,
        reference: set[tuple[int, int]] | None,
        pinned: Collection[int] = (),
    ) -> tuple[MinimizeResult, EdgeLength]:
        """Relax the state with ``|p - q| = length`` (length units).

        Parameters
        ----------
        p, q : int
            The edge's vertices.
        length : float
        allowed, reference : set of (int, int) or None
            The minimiser's ``allowed_pairs`` and ``reference_pairs``.
        pinned : collection of int
            Multi-fold vertices that stay merged.

        Returns
        -------
        MinimizeResult, EdgeLength
            The relaxation and its constraint.
        """
        state = self.state
        before = (state.x.copy(), state.cells)
        self.warm_start((p, q))
        set_length(state, p, q, length)
        con = EdgeLength(p, q, length)
        res = self.step_minimizer.minimize(
            state, constraint=con, allowed_pairs=allowed, reference_pairs=reference, pinned=pinned
        )
        self.last = before
        return res, con


def shrink_edge(
    stepper: EdgeStepper,
    a: int,
    b: int,
    L: float,
    K: int,
    allowed: set[tuple[int, int]] | None,
    reference: set[tuple[int, int]] | None,
    on_step: Callable[[int, float, MinimizeResult, EdgeLength], object],
    pinned: Collection[int] = (),
) -> None:
    """Shrink edge ``a-b`` from ``L`` towards 0: constrained steps ``l_k = L (1 - k/K)``.

    Parameters
    ----------
    stepper : EdgeStepper
    a, b : int
    L : float
        The edge's relaxed length (length units).
    K : int
        Steps from ``L`` to 0; the ``K - 1`` with ``l > 0`` are taken here (the last is
        :func:`close_edge`).
    allowed, reference : set of (int, int) or None
    on_step : callable
        ``on_step(k, l_k, result, constraint)`` after each step.
    pinned : collection of int
    """
    for k in range(1, K):
        lk = L * (1.0 - k / K)
        res, con = stepper.step(a, b, lk, allowed, reference, pinned)
        on_step(k, lk, res, con)


def close_edge(
    stepper: EdgeStepper,
    a: int,
    b: int,
    allowed: set[tuple[int, int]] | None,
    reference: set[tuple[int, int]] | None,
    pinned: Collection[int] = (),
) -> MinimizeResult:
    """Merge edge ``a-b`` at its midpoint into vertex ``a`` and relax with ``a`` pinned.

    Parameters
    ----------
    stepper : EdgeStepper
        Its state is changed in place; a linear warm start is applied first.
    a, b : int
    allowed, reference : set of (int, int) or None
    pinned : collection of int
        Further vertices that stay merged.

    Returns
    -------
    MinimizeResult
        The relaxation of the merged state (by ``stepper.minimizer``).
    """
    state = stepper.state
    stepper.warm_start((a, b))
    state.x[a] = state.x[a] + 0.5 * state.edge_vector(a, b)
    state.set_cells(topo.merge_edge(state.cells, a, b))
    return stepper.minimizer.minimize(
        state, allowed_pairs=allowed, reference_pairs=reference, pinned={a, *pinned}
    )


def set_length(state: State, a: int, b: int, length: float) -> None:
    """Move ``a`` and ``b`` symmetrically about their midpoint to the given separation."""
    d = state.edge_vector(a, b)
    n = np.linalg.norm(d)
    m = state.x[a] + 0.5 * d
    u = d / n
    state.x[a] = m - 0.5 * length * u
    state.x[b] = m + 0.5 * length * u


def extrapolate(mini: Minimizer, state: State, x_prev: np.ndarray, pair: tuple[int, int]) -> bool:
    """Move ``state`` on by its last step, ``x + (x - x_prev)``: a linear warm start.

    Refused (``state`` left as it is, returns False) if the vertex sets differ or if the
    extrapolated state inverts a cell, turns an edge round or halves an edge's length (the
    edge between the two vertices of ``pair``, whose length is set next, excepted).
    """
    x = state.x
    if x_prev.shape != x.shape:
        return False
    xn = x + minimum_image(x - x_prev, state.box)
    d0, l0 = mini.full_evaluation(x, state)[2:4]
    d1, l1, a1 = mini.full_evaluation(xn, state)[2:5]
    if np.any(a1 <= 0):
        return False
    bad = (np.einsum("ij,ij->i", d0, d1) <= 0) | (l1 < 0.5 * l0)
    if np.any(bad):
        cv, _, cn, _, _ = state.corners
        ends = np.minimum(cv, cv[cn]), np.maximum(cv, cv[cn])
        lo, hi = min(pair), max(pair)
        if np.any(bad & ~((ends[0] == lo) & (ends[1] == hi))):
            return False
    state.x = xn
    return True


def split_for(
    mini: Minimizer,
    state: State,
    v: int,
    pair: tuple[int, int],
    delta: float,
    cells_s: tuple[int, int],
) -> int:
    """Split the four-fold vertex so that ``pair`` share a new edge of length ``delta``."""
    options = mini.split_rates(state, v)
    tried = []
    for _rate, p, u in options:
        if (min(p), max(p)) == pair and u is not None:
            tried.append(u)
    # fall back to the two directions perpendicular to the line joining the S-cells' centres
    for sign in (1.0, -1.0):
        for base in tried[:1]:
            tried.append(sign * np.array([-base[1], base[0]]))
    tried += [
        np.array([1.0, 0.0]),
        np.array([0.0, 1.0]),
        np.array([-1.0, 0.0]),
        np.array([0.0, -1.0]),
    ]
    p_order = None
    for c, _, _ in topo.ring(state.cells, v, cells_at(state, v)):
        if c in pair:
            p_order = c if p_order is None else p_order
    for u in tried:
        for d in (delta, delta * 1e-2, delta * 1e-4):
            try:
                return mini.split(state, v, (p_order, pair[0] + pair[1] - p_order), u, d)
            except topo.TopologyError:
                continue
    raise topo.TopologyError(f"could not split the four-fold vertex {v} towards cells {cells_s}")


def merged_vertex(state: State, e1: int, e2: int, s1: int, s2: int) -> int:
    """The vertex shared by all four cells (the four-fold point)."""
    common = set(state.cells[e1].tolist()) & set(state.cells[e2].tolist())
    common &= set(state.cells[s1].tolist()) & set(state.cells[s2].tolist())
    if len(common) != 1:
        raise topo.TopologyError("the edge closed but its four cells do not meet at one vertex")
    return int(common.pop())


def snapshot(state: State) -> State:
    """A recorded copy of a state: its own positions, the same (never modified) cell arrays."""
    return state.snapshot()


def shares_edge(cells: Sequence[np.ndarray], a: int, b: int) -> bool:
    """Whether vertices ``a`` and ``b`` are both in exactly two cells (the edge between them)."""
    n = 0
    for verts in cells:
        if a in verts and b in verts:
            n += 1
    return n == 2


def has_pair(cells: Sequence[np.ndarray], c1: int, c2: int) -> bool:
    """Whether cells ``c1`` and ``c2`` share an edge."""
    return topo.cells_share_edge(cells, c1, c2)


def same_positions(s1: State, s2: State, x2: np.ndarray, tol: float = 1e-4) -> bool:
    """Whether ``s1`` has the live vertices of ``s2`` at positions ``x2`` (shape (V, 2)) to ``tol``,
    up to a rigid translation.
    """
    live1, live2 = s1.live(), s2.live()
    if len(live1) != len(live2) or np.any(live1 != live2):
        return False
    d = s1.x[live1] - x2[live2]
    d -= s1.box * np.round(d / s1.box)
    # allow a rigid translation (the energy's zero mode)
    d -= d.mean(axis=0)
    return bool(np.max(np.abs(d)) < tol)


def vertex_keys(state: State, skip: Collection[int] = ()) -> dict | None:
    """Each live vertex by the cells around it (sorted tuple); None if two share a key.

    Vertices in ``skip`` are left out (the held rim of a patch, whose outer vertices touch
    one or two of its cells, so that several share a key).
    """
    cv, cc, _, _, _ = state.corners
    order = np.lexsort((cc, cv))
    v, c = cv[order], cc[order]
    starts = np.flatnonzero(np.r_[True, v[1:] != v[:-1]])
    keys = {}
    for s0, s1 in zip(starts, np.r_[starts[1:], len(v)], strict=True):
        if skip and int(v[s0]) in skip:
            continue
        k = tuple(c[s0:s1].tolist())
        if k in keys:
            return None
        keys[k] = int(v[s0])
    return keys


def same_by_cells(s1: State, s2: State, tol: float = 1e-4) -> bool:
    """:func:`same_positions` with vertices matched by the cells around them, not by id.

    Merges and splits on the way renumber vertices, so the same configuration can carry other
    vertex ids (a state released from another point of the path, say). Same cells around
    every vertex, and the same positions up to a rigid translation, within ``tol``. Frozen
    vertices (``State.frozen``, the held rim of a patch: never renumbered, and on an open
    tiling several of them share the cells around them) are matched by id.
    """
    held = frozenset(getattr(s1, "frozen", ()))
    if held != frozenset(getattr(s2, "frozen", ())):
        return False
    k1, k2 = vertex_keys(s1, held), vertex_keys(s2, held)
    if k1 is None or k2 is None or k1.keys() != k2.keys():
        return False
    keys = list(k1)
    i1, i2 = [k1[k] for k in keys], [k2[k] for k in keys]
    if held:
        h = sorted(held)
        if not (np.isin(h, s1.live()).all() and np.isin(h, s2.live()).all()):
            return False
        i1, i2 = i1 + h, i2 + h
    d = s1.x[i1] - s2.x[i2]
    d -= s1.box * np.round(d / s1.box)
    d -= d.mean(axis=0)
    return bool(np.max(np.abs(d)) < tol)

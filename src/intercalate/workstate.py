"""The minimiser's working state: a mutable tissue, its coordinates, merges and splits.

:class:`State` is the working copy of a tissue that a :class:`~intercalate.minimize.Minimizer`
relaxes (vertex ids are kept; merged vertices become unused); :class:`Coordinates` maps it to
the minimiser's coordinates ``z``, with an exact :class:`EdgeLength` constraint. The functions
are the topological events of a minimisation:

* :func:`merge_vertices`: an edge that closed becomes one multi-fold vertex at its midpoint;
* :func:`split_rates`: for each way of cutting a multi-fold vertex's fan of cells into two
  arcs, the first-order energy change of opening a new edge of length ``delta`` in direction
  ``u``, ``dE/d(delta) = T + u . (g_B - g_A) / 2`` (``T``: the tension of the new edge, the sum
  of ``dU/dP`` of the two cells that share it; ``g_A``, ``g_B``: the parts of the vertex's
  energy gradient that go with the two arcs), at the best direction ``T - |g_B - g_A| / 2``;
* :func:`split_vertex` (checked by :func:`split_valid`): open a multi-fold vertex into two;
* :func:`try_splits`: the split test after convergence (open where the energy falls);
* :func:`stalled_edge`: the edge to merge when a line search stalls.

The functions that need the energy take the minimiser (its ``model``, its energy evaluation,
``merge_length`` and ``split_tol``); the others change the state alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import topology as topo
from .energy import cell_geometry
from .geometry import minimum_image, segments_intersect
from .tissue import Tissue

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Collection, Sequence

    from .minimize import Minimizer

__all__ = [
    "EdgeLength",
    "Event",
    "State",
    "Coordinates",
    "merge_vertices",
    "split_rates",
    "split_vertex",
    "split_valid",
    "try_splits",
    "stalled_edge",
    "cells_at",
    "joined",
]


@dataclass(frozen=True)
class EdgeLength:
    """Holonomic constraint: the edge between vertices ``a`` and ``b`` has length ``length``."""

    a: int
    b: int
    length: float

    def __post_init__(self):
        if not np.isfinite(self.length) or self.length < 0:
            raise ValueError(
                f"a constrained edge length must be finite and >= 0, got {self.length}"
            )
        if self.a == self.b:
            raise ValueError("a constrained edge needs two different vertices")


@dataclass
class Event:
    """A topological event during a minimisation."""

    kind: str  # "merge" or "split"
    cells: tuple  # merge: the two cells that shared the closed edge; split: the new pair
    vertex: int
    passive_t1: bool = False
    iteration: int = 0


class State:
    """Mutable working copy of a tissue for the minimiser (vertices may be unused).

    Attributes
    ----------
    x : ndarray, shape (V, 2)
    cells : list of int arrays
    box : ndarray, shape (2,)
    frozen : frozenset of int
        Vertices every minimisation of this state holds where they are (default none; e.g.
        the tissue outside a neighbourhood, :mod:`intercalate.locality`).
    """

    def __init__(self, x, cells, box):
        self.x = np.array(x, dtype=float)
        self.cells = [np.asarray(c, dtype=np.int64) for c in cells]
        self.box = np.asarray(box, dtype=float)
        self.frozen: frozenset = frozenset()
        self._corners = None
        self._live = None

    @classmethod
    def from_tissue(cls, tissue: Tissue) -> State:
        """A working state of ``tissue`` (its vertices, cells and box, copied)."""
        return cls(tissue.vertices, tissue.cells, tissue.box)

    @classmethod
    def _of_arrays(
        cls,
        x: np.ndarray,
        cells: list[np.ndarray],
        box: np.ndarray,
        frozen: frozenset,
        corners: tuple | None,
        live: tuple | None,
    ) -> State:
        """A state of arrays already converted (float positions, int64 cells): no copies."""
        out = cls.__new__(cls)
        out.x, out.cells, out.box, out.frozen = x, cells, box, frozen
        out._corners, out._live = corners, live
        return out

    def copy(self) -> State:
        """An independent copy (positions and cells), sharing the corner arrays."""
        # the same cells: share the (never modified) corner arrays and live vertices
        cells = [np.array(c, dtype=np.int64) for c in self.cells]
        return State._of_arrays(
            self.x.copy(), cells, self.box.copy(), self.frozen, self._corners, self._live
        )

    def snapshot(self) -> State:
        """A recorded copy: its own positions, the same (never modified) cell arrays and
        frozen vertices (so that a recorded state relaxed again holds them too)."""
        cells = [c if c.dtype == np.int64 else np.asarray(c, dtype=np.int64) for c in self.cells]
        return State._of_arrays(
            self.x.copy(), cells, self.box, self.frozen, self._corners, self._live
        )

    @property
    def corners(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The corner arrays of the cells (:func:`intercalate.topology.corner_arrays`), cached."""
        if self._corners is None:
            self._corners = topo.corner_arrays(self.cells)
        return self._corners

    def set_cells(self, cells: list[np.ndarray]) -> None:
        """Replace the cells (after a merge or split); the cached corner arrays are dropped."""
        self.cells = cells
        self._corners = None
        self._live = None

    def live(self) -> np.ndarray:
        """Ids of the vertices used by some cell, increasing (a read-only array)."""
        n = len(self.x)
        if self._live is None or self._live[0] != n:
            cv = self.corners[0]
            live = np.flatnonzero(np.bincount(cv, minlength=n) > 0) if n else cv[:0]
            live.setflags(write=False)
            self._live = (n, live)
        return self._live[1]

    def degrees(self) -> np.ndarray:
        """Number of cells at each vertex slot, shape (V,) (:func:`topology.vertex_degrees`,
        from the cached corner arrays)."""
        return np.bincount(self.corners[0], minlength=len(self.x))

    def to_tissue(self, validate: bool = True) -> tuple[Tissue, np.ndarray]:
        """Compact into a :class:`Tissue`; also returns the old index of each kept vertex."""
        cells, keep = topo.compact(self.cells, len(self.x))
        return Tissue(self.x[keep], cells, self.box, validate=validate), keep

    def edge_vector(self, a: int, b: int) -> np.ndarray:
        """Minimum-image vector from vertex ``a`` to vertex ``b``, shape (2,)."""
        # minimum_image's arithmetic without its conversions (the box is a float array)
        d = self.x[b] - self.x[a]
        return d - self.box * (d / self.box).round()


class Coordinates:
    """Map between full vertex coordinates and the minimiser's coordinates ``z``.

    ``z`` holds the free vertices' positions (live vertices in increasing order, without the
    constrained and frozen ones), then, for an :class:`EdgeLength` constraint of positive
    length, the edge's midpoint ``m`` and ``h * phi`` (its angle, scaled by ``h``).
    """

    def __init__(self, state: State, constraint: EdgeLength | None, frozen=()):
        live = state.live()
        self.constraint = constraint
        self.frozen = set(int(v) for v in frozen) | set(getattr(state, "frozen", ()))
        drop = set(self.frozen)
        if constraint is not None and constraint.length > 0:
            a, b = constraint.a, constraint.b
            drop.update((int(a), int(b)))
            d = state.edge_vector(a, b)
            self.phi0 = float(np.arctan2(d[1], d[0]))
            self.h = max(0.5 * constraint.length, 1e-3)
        # the live vertices in increasing order, without the constrained and frozen ones
        n = len(state.x)
        drop = [v for v in drop if 0 <= v < n]
        if drop:
            keep = np.zeros(n, dtype=bool)
            keep[live] = True
            keep[drop] = False
            live = np.flatnonzero(keep)
        self.free = np.ascontiguousarray(live, dtype=np.int64)
        self.nfree = len(self.free)

    def pack(self, state: State) -> np.ndarray:
        """The minimiser's coordinates ``z`` of ``state`` (free positions, then ``m, h * phi``)."""
        z = state.x[self.free].ravel()
        c = self.constraint
        if c is not None and c.length > 0:
            d = state.edge_vector(c.a, c.b)
            m = state.x[c.a] + 0.5 * d
            phi = np.arctan2(d[1], d[0])
            phi = self.phi0 + (phi - self.phi0 + np.pi) % (2 * np.pi) - np.pi
            z = np.concatenate([z, m, [self.h * phi]])
        return z

    def unpack(self, z: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Full positions, shape (V, 2): ``x`` with the free and constrained vertices set from
        ``z``.
        """
        x = x.copy()
        n = 2 * self.nfree
        x[self.free] = z[:n].reshape(-1, 2)
        c = self.constraint
        if c is not None and c.length > 0:
            m = z[n : n + 2]
            phi = z[n + 2] / self.h
            u = np.array([np.cos(phi), np.sin(phi)])
            x[c.a] = m - 0.5 * c.length * u
            x[c.b] = m + 0.5 * c.length * u
        return x

    def pull(self, g: np.ndarray, z: np.ndarray) -> np.ndarray:
        """The gradient in ``z`` of the full gradient ``g`` (shape (V, 2)) at ``z`` (the chain
        rule).
        """
        gz = g[self.free].ravel()
        c = self.constraint
        if c is not None and c.length > 0:
            n = 2 * self.nfree
            phi = z[n + 2] / self.h
            perp = np.array([-np.sin(phi), np.cos(phi)])
            gm = g[c.a] + g[c.b]
            gs = 0.5 * c.length * np.dot(g[c.b] - g[c.a], perp) / self.h
            gz = np.concatenate([gz, gm, [gs]])
        return gz


def merge_vertices(
    state: State,
    a: int,
    b: int,
    constraint: EdgeLength | None = None,
    pinned: Collection[int] = (),
    it: int = 0,
) -> Event | str | None:
    """Merge vertices ``a`` and ``b`` of ``state`` into one at the edge's midpoint, in place.

    The survivor keeps the identity of a constrained or pinned vertex.

    Parameters
    ----------
    state : State
    a, b : int
        The two ends of the edge that closed.
    constraint : EdgeLength, optional
    pinned : collection of int
        Vertices that must survive (the T1 point).
    it : int
        Iteration recorded in the event.

    Returns
    -------
    Event or str or None
        The merge event; a reason (str) if the edge cannot be merged; None if ``a-b`` is no
        longer an edge (an earlier merge in the same batch changed it).
    """
    if constraint is not None and b in (constraint.a, constraint.b):
        a, b = b, a
    if b in pinned:
        a, b = b, a
    if a in pinned and b in pinned:
        return "two pinned vertices met"
    with_a, with_b = topo.cells_at(state.cells, a, b)
    shared = tuple(sorted(set(with_a) & set(with_b)))
    if len(shared) != 2:
        return None  # no longer an edge (an earlier merge in this batch changed it)
    try:
        cells = topo.merge_edge(state.cells, a, b)
    except topo.TopologyError as exc:
        return f"edge between cells {shared} closed but cannot be merged: {exc}"
    d = state.edge_vector(a, b)
    state.x[a] = state.x[a] + 0.5 * d
    state.set_cells(cells)
    return Event("merge", shared, a, iteration=it)


def _fan_coefficients(mini, state: State, fan_cells) -> tuple[dict, dict]:
    """``dU/dA`` and ``dU/dP`` of the cells ``fan_cells`` only (the geometry of those cells,
    not of the tissue: a split test is local), as dicts by cell."""
    cv, _, cn, _, off = state.corners
    cells = np.asarray(fan_cells, dtype=np.int64)
    sizes = off[cells + 1] - off[cells]
    starts = np.cumsum(sizes) - sizes
    k = np.repeat(off[cells] - starts, sizes) + np.arange(int(sizes.sum()))
    d = state.x[cv[cn[k]]] - state.x[cv[k]]
    d -= state.box * np.round(d / state.box)
    cs = np.cumsum(d, axis=0) - d
    r = cs - np.repeat(cs[starts], sizes, axis=0)  # from each cell's first corner
    area = 0.5 * np.add.reduceat(r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0], starts)
    perim = np.add.reduceat(np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2), starts)
    nf = len(off) - 1
    ka, a0, kp, p0, lam = (
        np.broadcast_to(np.asarray(q, dtype=np.float64), (nf,))[cells]
        for q in mini.model.quadratic_form(nf)
    )
    ua = 2.0 * ka * (area - a0)
    up = 2.0 * kp * (perim - p0) + lam
    return dict(zip(fan_cells, ua.tolist(), strict=True)), dict(
        zip(fan_cells, up.tolist(), strict=True)
    )


def split_rates(
    mini: Minimizer, state: State, v: int, constraint: EdgeLength | None = None
) -> list[tuple[float, tuple[int, int], np.ndarray | None]]:
    """For each way of splitting multi-fold vertex ``v``: ``(rate, pair, direction A->B)``.

    ``rate = T - |g_B - g_A| / 2`` is the first-order energy change per length of opening
    (energy per length, most negative first); ``pair`` the two cells that share the new edge;
    the direction a unit 2-vector (None where the two arcs pull equally). If ``v`` is an end of
    a constrained edge, the constraint's reaction force (the Lagrange multiplier times the
    constraint gradient) goes with the half that keeps the constrained edge.

    Parameters
    ----------
    mini : Minimizer
        Gives the model and the energy gradient.
    state : State
    v : int
    constraint : EdgeLength, optional
    """
    fan = topo.ring(state.cells, v, cells_at(state, v))
    order = [c for c, _, _ in fan]
    ua, up = _fan_coefficients(mini, state, order)
    reaction, w_cell = None, None
    if constraint is not None and v in (constraint.a, constraint.b) and constraint.length > 0:
        w = constraint.b if v == constraint.a else constraint.a
        _, g = mini.evaluate(state.x, state)
        t = state.edge_vector(v, w)
        t = t / np.linalg.norm(t)
        mu = 0.5 * (np.dot(g[v], t) - np.dot(g[w], t))
        reaction = -mu * t
        w_cell = next((c for c, prv, _ in fan if prv == w), None)
    parts = {}
    for c, prv, nxt in fan:
        din = state.edge_vector(prv, v)
        dout = state.edge_vector(v, nxt)
        gin = 0.5 * ua[c] * np.array([din[1], -din[0]]) + up[c] * din / np.linalg.norm(din)
        gout = 0.5 * ua[c] * np.array([dout[1], -dout[0]]) - up[c] * dout / np.linalg.norm(dout)
        parts[c] = (gin, gout)
    n = len(order)
    out = []
    for p, q in topo.split_options(order):
        i, j = order.index(p), order.index(q)
        arc_x = [order[(i + k) % n] for k in range(1, (j - i) % n)]
        arc_y = [order[(j + k) % n] for k in range(1, (i - j) % n)]
        ga = sum((parts[c][0] + parts[c][1] for c in arc_x), np.zeros(2))
        gb = sum((parts[c][0] + parts[c][1] for c in arc_y), np.zeros(2))
        ga = ga + parts[p][0] + parts[q][1]
        gb = gb + parts[p][1] + parts[q][0]
        if reaction is not None:
            if w_cell in arc_x or w_cell == p:
                ga = ga + reaction
            else:
                gb = gb + reaction
        dvec = 0.5 * (gb - ga)
        nd = np.linalg.norm(dvec)
        tension = up[p] + up[q]
        u = -dvec / nd if nd > 0 else None
        out.append((tension - nd, (p, q), u))
    out.sort(key=lambda r: r[0])
    return out


def split_vertex(
    state: State,
    v: int,
    pair: tuple[int, int],
    u: np.ndarray,
    delta: float,
    keep_with: int | None = None,
) -> int:
    """Split multi-fold vertex ``v`` along ``u`` into ``v`` and a new vertex.

    The new edge (shared by ``pair``) has length ``delta``; ``v`` moves to
    ``x - delta*u/2`` and the new vertex sits at ``x + delta*u/2``.

    ``keep_with``: a vertex that must stay joined to ``v`` by an edge (the other end of a
    constrained edge); if the split would give that edge to the new vertex, the two
    halves swap ids.

    Returns
    -------
    int
        Id of the new vertex.

    Raises
    ------
    TopologyError
        If the split is not allowed or leaves crossing edges.
    """
    nb = len(state.x)
    cells = topo.split_vertex(state.cells, v, nb, pair)
    x = state.x[v].copy()
    newx = np.vstack([state.x, x + 0.5 * delta * u])
    newx[v] = x - 0.5 * delta * u
    if keep_with is not None and not joined(cells, v, keep_with):
        swap = np.arange(nb + 1)
        swap[v], swap[nb] = nb, v
        cells = [swap[c] for c in cells]
        newx[[v, nb]] = newx[[nb, v]]
    old_x, old_cells = state.x, state.cells
    state.x = newx
    state.set_cells(cells)
    if not split_valid(state, v, len(newx) - 1):
        state.x = old_x
        state.set_cells(old_cells)
        raise topo.TopologyError("the split leaves crossing edges")
    return len(newx) - 1


def split_valid(state: State, a: int, b: int) -> bool:
    """Local check that the edges at ``a`` and ``b`` do not cross and no cell inverts."""
    _, _, area, _ = cell_geometry(state.x, state.corners, state.box)
    if np.any(area <= 0):
        return False
    # the edges at a or b, cell by cell and corner by corner (from the corner arrays)
    cv, _, cn, _, _ = state.corners
    u_, w_ = cv, cv[cn]
    at = (u_ == a) | (u_ == b) | (w_ == a) | (w_ == b)
    segs = list(zip(u_[at].tolist(), w_[at].tolist(), strict=True))
    base = state.x[a]
    pts = {v: base + minimum_image(state.x[v] - base, state.box) for s in segs for v in s}
    uniq = {tuple(sorted(s)) for s in segs}
    lst = list(uniq)
    for i in range(len(lst)):
        for j in range(i + 1, len(lst)):
            s1, s2 = lst[i], lst[j]
            if set(s1) & set(s2):
                continue
            if segments_intersect(pts[s1[0]], pts[s1[1]], pts[s2[0]], pts[s2[1]]):
                return False
    return True


def try_splits(
    mini: Minimizer,
    state: State,
    pinned: Collection[int],
    allowed_pairs: set[tuple[int, int]] | None,
    reference_pairs: set[tuple[int, int]],
    constraint: EdgeLength | None,
    it: int,
    history: dict | None = None,
) -> Event | None:
    """Open one multi-fold vertex whose opening lowers the energy, in place.

    The split test after convergence: the most negative :func:`split_rates` below
    ``-mini.split_tol`` whose pair is allowed, opened by 100 then 10 merge lengths (100 only
    for an edge that opened and closed twice already, ``history``) and kept if the energy
    falls.

    Parameters
    ----------
    mini : Minimizer
    state : State
    pinned : collection of int
        Vertices that stay merged.
    allowed_pairs : set of (int, int) or None
        Cell pairs a split may create (None: any).
    reference_pairs : set of (int, int)
        Adjacency against which a split counts as a passive T1.
    constraint : EdgeLength or None
    it : int
        Iteration recorded in the event.
    history : dict, optional
        Openings per cell pair in this minimisation (updated).

    Returns
    -------
    Event or None
        The split, or None if no vertex wants to open.
    """
    deg = state.degrees()
    e0 = None
    history = {} if history is None else history
    for v in np.flatnonzero(deg > 3):
        v = int(v)
        if v in pinned:
            continue
        for rate, pair, u in split_rates(mini, state, v, constraint):
            if rate >= -mini.split_tol or u is None:
                break
            key = (min(pair), max(pair))
            if allowed_pairs is not None and key not in allowed_pairs:
                continue
            # Hysteresis: an edge that was opened and closed again twice in this
            # minimisation reopens only if the energy falls at 100 merge lengths.
            cycling = history.get(key, 0) >= 2
            if e0 is None:
                e0 = mini.evaluate(state.x, state)[0]
            # Open by 100 and 10 merge lengths only: if the energy does not fall even at
            # 10 * merge_length, the optimal opening is shorter than that, the merged
            # vertex is the minimum to within |rate| * 10 * merge_length, and a shorter
            # opening would only be pulled shut again (a merge/split cycle).
            delta = 100.0 * mini.merge_length
            while delta > (100.0 if cycling else 10.0) * mini.merge_length * 0.99:
                saved = (state.x.copy(), [c.copy() for c in state.cells])
                keep = None
                if constraint is not None and v in (constraint.a, constraint.b):
                    keep = constraint.b if v == constraint.a else constraint.a
                try:
                    nb = split_vertex(state, v, pair, u, delta, keep_with=keep)
                except topo.TopologyError:
                    delta *= 0.1
                    continue
                e1 = mini.evaluate(state.x, state)[0]
                if e1 < e0:
                    history[key] = history.get(key, 0) + 1
                    passive = key not in reference_pairs
                    return Event("split", key, v, passive_t1=passive, iteration=it)
                state.x, cells = saved
                state.set_cells(cells)
                delta *= 0.1
                del nb
    return None


def stalled_edge(
    mini: Minimizer,
    state: State,
    protect: Collection[tuple[int, int]],
    stall_length: float = 0.05,
) -> tuple[int, int] | None:
    """The shortest edge below ``stall_length`` that its tension pulls shut, if any.

    Returns
    -------
    tuple of (int, int) or None
        The edge's vertices (lower id first), never a ``protect`` pair.
    """
    cv, _, cn, _, _ = state.corners
    d, length, _, _ = cell_geometry(state.x, state.corners, state.box)
    _, g = mini.evaluate(state.x, state)
    best = None
    for k in np.argsort(length):
        if length[k] >= stall_length:
            break
        a, b = int(cv[k]), int(cv[cn[k]])
        key = (min(a, b), max(a, b))
        if key in protect:
            continue
        t = d[k] / length[k]
        if 0.5 * np.dot(g[b] - g[a], t) > 0:
            best = key
            break
    return best


def cells_at(state: State, v: int) -> list[int]:
    """The cells that contain vertex ``v``, in increasing order (from the corner arrays)."""
    cv, cc, _, _, _ = state.corners
    return np.unique(cc[cv == v]).tolist()


def joined(cells: Sequence[np.ndarray], a: int, b: int) -> bool:
    """Whether vertices ``a`` and ``b`` are consecutive in some cell."""
    for verts in cells:
        n = len(verts)
        idx = np.flatnonzero(verts == a)
        if len(idx):
            i = int(idx[0])
            if verts[(i + 1) % n] == b or verts[i - 1] == b:
                return True
    return False

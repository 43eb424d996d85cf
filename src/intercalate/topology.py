"""Pure functions on the combinatorics of a polygon tiling.

A tiling's topology is a list ``cells`` of integer arrays; ``cells[c]`` lists the vertices of
cell ``c`` counter-clockwise. Nothing here looks at coordinates except where a function says
so. These functions never modify their input: they return new lists.

Vertex *degree* here means the number of cells meeting at a vertex (3 for a generic tiling,
4 at the T1 point, more in a rosette).
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np


class TopologyError(ValueError):
    """A topological operation or tiling that is not allowed (names the problem)."""


def corner_arrays(
    cells: list[np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Flat corner ("half-edge") arrays of a tiling, corners of one cell contiguous.

    Returns
    -------
    corner_vertex : ndarray of int, shape (C,)
        Vertex at each corner.
    corner_cell : ndarray of int, shape (C,)
        Cell of each corner.
    corner_next : ndarray of int, shape (C,)
        Index of the next corner (counter-clockwise) of the same cell.
    corner_prev : ndarray of int, shape (C,)
        Index of the previous corner of the same cell.
    offsets : ndarray of int, shape (F + 1,)
        Corners of cell ``c`` are ``offsets[c]:offsets[c+1]``.
    """
    sizes = np.fromiter((len(c) for c in cells), dtype=np.int64, count=len(cells))
    offsets = np.zeros(len(cells) + 1, dtype=np.int64)
    np.cumsum(sizes, out=offsets[1:])
    n = int(offsets[-1])
    corner_vertex = (
        np.concatenate([np.asarray(c, dtype=np.int64) for c in cells])
        if cells
        else np.zeros(0, dtype=np.int64)
    )
    corner_cell = np.repeat(np.arange(len(cells), dtype=np.int64), sizes)
    idx = np.arange(n, dtype=np.int64)
    start = offsets[corner_cell]
    size = sizes[corner_cell]
    corner_next = start + (idx - start + 1) % size
    corner_prev = start + (idx - start - 1) % size
    return corner_vertex, corner_cell, corner_next, corner_prev, offsets


def edge_table(cells: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Unique edges of a tiling with the two cells that share each one.

    Returns
    -------
    edges : ndarray of int, shape (E, 2)
        Vertex pairs ``(u, v)``, oriented counter-clockwise in ``edge_cells[:, 0]``.
    edge_cells : ndarray of int, shape (E, 2)
        ``(c_left, c_right)``: the cell in which the edge runs ``u -> v`` and the cell in
        which it runs ``v -> u``.

    Raises
    ------
    TopologyError
        If a directed edge appears twice or an edge has only one cell (not a closed tiling).
    """
    cv, cc, cn, _, _ = corner_arrays(cells)
    u = cv
    v = cv[cn]
    directed = {}
    for k in range(len(u)):
        key = (int(u[k]), int(v[k]))
        if key in directed:
            raise TopologyError(
                f"directed edge {key} appears in cells {directed[key]} and {int(cc[k])}: "
                "cells overlap or are not all counter-clockwise"
            )
        directed[key] = int(cc[k])
    edges, edge_cells = [], []
    for (a, b), c in directed.items():
        if (b, a) not in directed:
            raise TopologyError(
                f"edge ({a}, {b}) of cell {c} has no cell on its other side: not a closed tiling"
            )
        if a < b:
            edges.append((a, b))
            edge_cells.append((c, directed[(b, a)]))
    return (
        np.asarray(edges, dtype=np.int64).reshape(-1, 2),
        np.asarray(edge_cells, dtype=np.int64).reshape(-1, 2),
    )


def vertex_cells(cells: list[np.ndarray], n_vertices: int) -> list[list[int]]:
    """Cells touching each vertex (unordered), a list of length ``n_vertices``."""
    out: list[list[int]] = [[] for _ in range(n_vertices)]
    for c, verts in enumerate(cells):
        for v in verts:
            out[int(v)].append(c)
    return out


def cells_at(cells: list[np.ndarray], *vertices: int) -> list[list[int]]:
    """Cells containing each of ``vertices``, in increasing order (one list per vertex).

    One vectorised pass over the corners instead of a membership test per cell (a scan of
    ``len(cells)`` small arrays costs some microseconds a cell).

    >>> cells_at([np.array([0, 1, 2]), np.array([2, 1, 3])], 1, 3)
    [[0, 1], [1]]
    """
    if not cells:
        return [[] for _ in vertices]
    lens = np.fromiter((len(c) for c in cells), dtype=np.int64, count=len(cells))
    flat = np.concatenate(cells)
    owner = np.repeat(np.arange(len(cells)), lens)
    return [np.unique(owner[flat == v]).tolist() for v in vertices]


def ring(
    cells: list[np.ndarray], v: int, around: list[int] | None = None
) -> list[tuple[int, int, int]]:
    """Cells around vertex ``v`` in counter-clockwise order, with their prev/next vertices.

    Parameters
    ----------
    cells : list of int arrays
    v : int
    around : list of int, optional
        The cells that contain ``v`` (found by a scan if not given).

    Returns
    -------
    list of tuple (cell, prev_vertex, next_vertex)
        Cell ``c`` spans the sector from the ray ``v -> next`` counter-clockwise to the ray
        ``v -> prev``; the following cell in the list has ``next == prev`` of this one.

    Raises
    ------
    TopologyError
        If the cells around ``v`` do not close into one fan.
    """
    if around is None:
        (around,) = cells_at(cells, v)
    info = {}
    for c in around:
        verts = cells[c]
        idx = np.flatnonzero(verts == v)
        if len(idx) != 1:
            raise TopologyError(f"vertex {v} appears {len(idx)} times in cell {c}")
        i = int(idx[0])
        info[c] = (int(verts[i - 1]), int(verts[(i + 1) % len(verts)]))
    by_next = {nxt: c for c, (prv, nxt) in info.items()}
    if len(by_next) != len(info):
        raise TopologyError(f"the cells around vertex {v} do not form a single fan")
    start = around[0]
    order = [start]
    c = start
    for _ in range(len(around)):
        prv = info[c][0]
        c = by_next.get(prv)
        if c is None:
            raise TopologyError(f"the fan of cells around vertex {v} is open")
        if c == start:
            break
        order.append(c)
    if len(order) != len(around):
        raise TopologyError(f"vertex {v} is a pinch point of {len(around)} cells")
    return [(c, info[c][0], info[c][1]) for c in order]


def merge_edge(cells: list[np.ndarray], a: int, b: int) -> list[np.ndarray]:
    """Collapse the edge ``a-b``: vertex ``b`` is replaced by ``a`` everywhere.

    The two cells sharing the edge lose one corner; the cells at its ends now meet at ``a``
    (a four-fold vertex if both ends were three-fold). Vertex ``b`` becomes unused; its index
    is not reused or renumbered.

    Raises
    ------
    TopologyError
        If ``a-b`` is not an edge, if a cell sharing it is a triangle (that would be a T2
        collapse), or if the merge would pinch a cell.
    """
    new = list(cells)
    shared = 0
    with_a, with_b = cells_at(cells, a, b)
    both = set(with_a)
    for c in with_b:  # the cells of b change; the others are kept as they are
        verts = cells[c]
        if c in both:
            n = len(verts)
            ia = int(np.flatnonzero(verts == a)[0])
            ib = int(np.flatnonzero(verts == b)[0])
            if (ia + 1) % n != ib and (ib + 1) % n != ia:
                raise TopologyError(
                    f"vertices {a} and {b} are both in cell {c} but not adjacent: merging "
                    "them would pinch the cell"
                )
            if n <= 3:
                raise TopologyError(
                    f"collapsing edge ({a}, {b}) would leave cell {c} with {n - 1} sides (T2)"
                )
            shared += 1
            new[c] = np.delete(verts, ib)
        else:
            out = verts.copy()
            out[out == b] = a
            new[c] = out
    if shared != 2:
        raise TopologyError(f"({a}, {b}) is not an edge shared by two cells")
    return new


def split_vertex(
    cells: list[np.ndarray], v: int, new: int, pair: tuple[int, int]
) -> list[np.ndarray]:
    """Split vertex ``v`` into ``v`` and ``new`` joined by an edge shared by ``pair``.

    The cells around ``v`` are cut into two arcs by the two cells of ``pair``, which must not
    be neighbours around ``v``. Cells on the arc counter-clockwise after ``pair[0]`` keep
    ``v``; those on the other arc get ``new``; ``pair[0]`` becomes ``... -> v -> new -> ...``
    and ``pair[1]`` becomes ``... -> new -> v -> ...``.

    Raises
    ------
    TopologyError
        If ``pair`` are not both around ``v``, are neighbours around it, or ``v`` has fewer
        than four cells.
    """
    fan = ring(cells, v)
    order = [c for c, _, _ in fan]
    n = len(order)
    p, q = pair
    if p not in order or q not in order:
        raise TopologyError(f"cells {pair} do not both meet at vertex {v}")
    if n < 4:
        raise TopologyError(f"vertex {v} has {n} cells: only a vertex of 4 or more can split")
    i, j = order.index(p), order.index(q)
    if (j - i) % n in (0, 1, n - 1):
        raise TopologyError(
            f"cells {p} and {q} are neighbours around vertex {v}: splitting there would "
            "leave a two-fold vertex"
        )
    arc_a = {order[(i + k) % n] for k in range(1, (j - i) % n)}
    out = [verts for verts in cells]
    for c in order:
        verts = cells[c]
        k = int(np.flatnonzero(verts == v)[0])
        if c == p:
            out[c] = np.insert(verts, k + 1, new)
        elif c == q:
            out[c] = np.insert(verts, k, new)
        elif c not in arc_a:
            nv = verts.copy()
            nv[k] = new
            out[c] = nv
    return out


def split_options(fan_cells: list[int]) -> list[tuple[int, int]]:
    """All pairs of non-neighbouring cells around a vertex: the ways it can split in two.

    ``fan_cells`` is the counter-clockwise order of cells (from :func:`ring`). A four-fold
    vertex has two options, a five-fold one five.
    """
    n = len(fan_cells)
    opts = []
    for i in range(n):
        for j in range(i + 2, n):
            if (j - i) % n in (0, 1, n - 1):
                continue
            opts.append((fan_cells[i], fan_cells[j]))
    return opts


def t1_flip(cells: list[np.ndarray], a: int, b: int) -> tuple[list[np.ndarray], dict]:
    """The T1 swap of edge ``a-b``: its two cells stop sharing it, its two end cells start.

    Returns
    -------
    new_cells : list of int arrays
        Same vertex ids: ``a`` and ``b`` become the ends of the new edge.
    roles : dict
        ``E1, E2`` (cells that shared the old edge) and ``S1, S2`` (cells at its ends, which
        share the new one), taken before the flip.

    Raises
    ------
    TopologyError
        If the flip would leave a cell with fewer than 3 sides, if ``S1`` and ``S2`` already
        share an edge (they would share two), or if ``a-b`` is not an interior edge of two
        three-fold vertices.
    """
    roles = t1_allowed(cells, a, b)
    merged = merge_edge(cells, a, b)
    return split_vertex(merged, a, b, (roles["S1"], roles["S2"])), roles


def t1_allowed(cells: list[np.ndarray], a: int, b: int) -> dict:
    """The roles of edge ``a-b`` (see :func:`t1_roles`) if its T1 is allowed.

    Raises
    ------
    TopologyError
        If E1 or E2 is a triangle (it would lose a side) or S1 and S2 already share an edge.
    """
    roles = t1_roles(cells, a, b)
    for c in (roles["E1"], roles["E2"]):
        if len(cells[c]) <= 3:
            raise TopologyError(f"T1 refused: cell {c} is a triangle and would lose a side")
    s1, s2 = roles["S1"], roles["S2"]
    if cells_share_edge(cells, s1, s2):
        raise TopologyError(
            f"T1 refused: cells {s1} and {s2} already share an edge and would share two"
        )
    return roles


def allowed_t1_edges(cells: list[np.ndarray], edges: np.ndarray) -> list[int]:
    """Indices of the edges whose T1 is allowed (:func:`t1_allowed`), in order.

    Parameters
    ----------
    cells : list of int arrays
    edges : ndarray of int, shape (E, 2)
        End vertices of each edge (``Tissue.edges``).

    Returns
    -------
    list of int

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> t = honeycomb(4, 4)
    >>> len(allowed_t1_edges(t.cells, t.edges)) == t.n_edges
    True
    """
    out = []
    for e, (a, b) in enumerate(np.asarray(edges)):
        try:
            t1_allowed(cells, int(a), int(b))
        except TopologyError:
            continue
        out.append(e)
    return out


def t1_roles(cells: list[np.ndarray], a: int, b: int) -> dict:
    """Roles of the four cells of edge ``a-b``: E1, E2 share it; S1 touches ``a``, S2 ``b``.

    Raises
    ------
    TopologyError
        If ``a-b`` is not an edge of two cells with three-fold ends.
    """
    with_a, with_b = cells_at(cells, a, b)
    shared = sorted(set(with_a) & set(with_b))
    if len(shared) != 2:
        raise TopologyError(f"({a}, {b}) is not an edge shared by two cells")
    only_a = [c for c in with_a if c not in shared]
    only_b = [c for c in with_b if c not in shared]
    if len(only_a) != 1 or len(only_b) != 1:
        raise TopologyError(
            f"edge ({a}, {b}) has end vertices of degree {len(with_a)} and {len(with_b)}: "
            "a T1 needs two three-fold ends"
        )
    # E1: the cell in which the edge runs a -> b (counter-clockwise).
    e1, e2 = shared
    verts = cells[e1]
    ia = int(np.flatnonzero(verts == a)[0])
    if verts[(ia + 1) % len(verts)] != b:
        e1, e2 = e2, e1
    return {"E1": e1, "E2": e2, "S1": only_a[0], "S2": only_b[0]}


def cells_share_edge(cells: list[np.ndarray], c1: int, c2: int) -> bool:
    """Whether cells ``c1`` and ``c2`` share at least one edge."""
    v1 = cells[c1]
    e1 = {(int(v1[k]), int(v1[(k + 1) % len(v1)])) for k in range(len(v1))}
    v2 = cells[c2]
    return any((int(v2[(k + 1) % len(v2)]), int(v2[k])) in e1 for k in range(len(v2)))


def shared_edge(cells: list[np.ndarray], c1: int, c2: int) -> tuple[int, int]:
    """The end vertices ``(u, v)``, ``u < v``, of the one edge cells ``c1`` and ``c2`` share.

    Needs no edge table, so it also works on an open tiling (a patch of a tissue,
    :mod:`intercalate.patch`); on a closed one it gives the pair of ``edge_table``.

    Raises
    ------
    TopologyError
        If the two cells do not share exactly one edge.
    """
    v1 = cells[c1]
    e1 = {(int(v1[k]), int(v1[(k + 1) % len(v1)])) for k in range(len(v1))}
    v2 = cells[c2]
    hits = [
        (int(v2[k]), int(v2[(k + 1) % len(v2)]))
        for k in range(len(v2))
        if (int(v2[(k + 1) % len(v2)]), int(v2[k])) in e1
    ]
    if len(hits) != 1:
        raise TopologyError(f"cells {c1} and {c2} share {len(hits)} edges, not one")
    u, v = hits[0]
    return (min(u, v), max(u, v))


def adjacency_pairs(cells: list[np.ndarray]) -> set[tuple[int, int]]:
    """Set of cell pairs ``(i, j)``, ``i < j``, that share at least one edge.

    Every directed edge ``u -> v`` of a cell belongs to that cell (the last one listing it,
    were there several); two cells are a pair when one owns ``u -> v`` and the other
    ``v -> u``. Computed on arrays of the corners (a sort, no loop over them).
    """
    sizes = np.fromiter((len(c) for c in cells), dtype=np.int64, count=len(cells))
    if not sizes.sum():
        return set()
    u = np.concatenate([np.asarray(c, dtype=np.int64) for c in cells])
    owner = np.repeat(np.arange(len(cells), dtype=np.int64), sizes)
    starts = np.cumsum(sizes) - sizes
    nxt = np.arange(1, len(u) + 1, dtype=np.int64)
    full = sizes > 0
    nxt[(starts + sizes - 1)[full]] = starts[full]
    v = u[nxt]
    m = int(max(u.max(), 0)) + 1
    keys = u * m + v
    order = np.argsort(keys, kind="stable")
    keys, owner = keys[order], owner[order]
    last = np.r_[keys[1:] != keys[:-1], True]  # the last owner of each directed edge
    keys, owner = keys[last], owner[last]
    back = (keys % m) * m + keys // m
    pos = np.minimum(np.searchsorted(keys, back), len(keys) - 1)
    other = owner[pos]
    hit = (keys[pos] == back) & (other != owner)
    lo = np.minimum(owner, other)[hit]
    hi = np.maximum(owner, other)[hit]
    return set(zip(lo.tolist(), hi.tolist(), strict=True))


def vertex_degrees(cells: list[np.ndarray], n_vertices: int) -> np.ndarray:
    """Number of cells at each vertex, shape (n_vertices,) (0 for unused vertices)."""
    if not cells:
        return np.zeros(n_vertices, dtype=np.int64)
    return np.bincount(np.concatenate(cells), minlength=n_vertices)


def compact(cells: list[np.ndarray], n_vertices: int) -> tuple[list[np.ndarray], np.ndarray]:
    """Drop unused vertices and renumber.

    Returns
    -------
    new_cells : list of int arrays
    keep : ndarray of int
        Old index of each kept vertex (``new_vertices = old_vertices[keep]``).
    """
    used = vertex_degrees(cells, n_vertices) > 0
    keep = np.flatnonzero(used)
    remap = -np.ones(n_vertices, dtype=np.int64)
    remap[keep] = np.arange(len(keep))
    return [remap[c] for c in cells], keep


def neighbour_lists(cells: list[np.ndarray]) -> list[list[int]]:
    """For each cell, the sorted list of cells it shares an edge with."""
    out: list[set[int]] = [set() for _ in cells]
    for i, j in adjacency_pairs(cells):
        out[i].add(j)
        out[j].add(i)
    return [sorted(s) for s in out]


def euler_characteristic(cells: list[np.ndarray], n_vertices: int) -> int:
    """V - E + F over used vertices; 0 for a tiling of the torus."""
    deg = vertex_degrees(cells, n_vertices)
    v = int(np.count_nonzero(deg))
    e = int(sum(len(c) for c in cells) // 2)
    return v - e + len(cells)


def fan_map(cells: list[np.ndarray], n_vertices: int) -> dict[int, list[int]]:
    """Cells around each vertex, as a dict ``vertex -> [cells]`` (unordered)."""
    out: dict[int, list[int]] = defaultdict(list)
    for c, verts in enumerate(cells):
        for v in verts:
            out[int(v)].append(c)
    return out

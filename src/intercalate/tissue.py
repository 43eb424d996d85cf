"""`Tissue`: a periodic polygonal tiling of a rectangular box, backed by a pyvista PolyData.

The mesh stores vertex positions (z = 0) wrapped into the primary box ``[0, Lx) x [0, Ly)``,
one polygon face per cell (vertex ids counter-clockwise), and the box in its field data
(``"box"``). Each cell's edges join consecutive vertices by the minimum-image displacement,
so a cell that crosses the box edge is stored with vertices on both sides. All geometry is
computed with numpy on views of the mesh arrays.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import pyvista as pv

from . import topology as topo
from .geometry import minimum_image, wrap

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Sequence

    from numpy.typing import ArrayLike


def _faces_to_cells(faces: np.ndarray) -> list[np.ndarray]:
    cells, i = [], 0
    while i < len(faces):
        n = int(faces[i])
        cells.append(np.asarray(faces[i + 1 : i + 1 + n], dtype=np.int64))
        i += n + 1
    return cells


def vertex_indices(cell: ArrayLike, i: int = 0) -> np.ndarray:
    """The vertex indices of cell ``i`` as int64, refusing non-integers instead of truncating.

    Examples
    --------
    >>> vertex_indices([0, 1.0, 2]).tolist()
    [0, 1, 2]
    >>> vertex_indices([0, 1.5, 2], 3)
    Traceback (most recent call last):
    ...
    ValueError: cell 3 has non-integer vertex indices [1.5]
    """
    a = np.asarray(cell).reshape(-1)
    if a.dtype.kind in "iu":
        return a.astype(np.int64)
    if a.dtype == bool or a.dtype.kind not in "f" and len(a):
        raise ValueError(f"cell {i} has vertex indices of type {a.dtype}, not integers")
    if len(a) == 0:
        return a.astype(np.int64)
    bad = a[~(np.isfinite(a) & (a == np.round(a)))]
    if len(bad):
        raise ValueError(f"cell {i} has non-integer vertex indices {bad[:5].tolist()}")
    return a.astype(np.int64)


def _cells_to_faces(cells: list[np.ndarray]) -> np.ndarray:
    if not cells:
        return np.zeros(0, dtype=np.int64)
    return np.concatenate([np.concatenate([[len(c)], c]) for c in cells]).astype(np.int64)


def validate_box(box: ArrayLike) -> np.ndarray:
    """Return the box as a float array ``(Lx, Ly)``; refuse anything not finite and positive."""
    b = np.asarray(box, dtype=float).reshape(-1)
    if b.shape != (2,):
        raise ValueError(f"box must be two side lengths (Lx, Ly), got shape {b.shape}")
    if not np.all(np.isfinite(b)) or np.any(b <= 0):
        raise ValueError(f"box side lengths must be finite and positive, got {b.tolist()}")
    return b


class Tissue:
    """A confluent tissue: a periodic tiling of the box by polygonal cells.

    Parameters
    ----------
    vertices : array_like, shape (V, 2)
        Vertex coordinates (any periodic image; they are wrapped into the box).
    cells : sequence of sequence of int
        For each cell, its vertex indices counter-clockwise.
    box : array_like, shape (2,)
        Box side lengths ``(Lx, Ly)`` in units of the preferred cell length.
    validate : bool, default True
        Check that the arrays form a valid periodic tiling (see :meth:`check`).

    Attributes
    ----------
    mesh : pyvista.PolyData
        Backing mesh. ``mesh.field_data["box"]`` is the box.

    Examples
    --------
    >>> from intercalate import generate
    >>> t = generate.honeycomb(4, 4)
    >>> t.n_cells, round(float(t.areas().sum()), 9) == round(float(t.box.prod()), 9)
    (16, True)
    """

    def __init__(self, vertices, cells, box, *, validate: bool = True):
        box = validate_box(box)
        x = np.asarray(vertices, dtype=float)
        if x.ndim != 2 or x.shape[1] not in (2, 3):
            raise ValueError(f"vertices must have shape (V, 2), got {x.shape}")
        x = x[:, :2]
        if not np.all(np.isfinite(x)):
            bad = np.flatnonzero(~np.all(np.isfinite(x), axis=1))
            raise ValueError(
                f"vertex coordinates must be finite; vertices {bad[:10].tolist()} are not"
            )
        cells = [vertex_indices(c, i) for i, c in enumerate(cells)]
        if len(cells) == 0:
            raise ValueError("a tissue needs at least one cell")
        for i, c in enumerate(cells):
            if len(c) and (c.min() < 0 or c.max() >= len(x)):
                raise ValueError(f"cell {i} refers to a vertex outside 0..{len(x) - 1}")
        pts = np.zeros((len(x), 3))
        pts[:, :2] = wrap(x, box)
        mesh = pv.PolyData(pts, faces=_cells_to_faces(cells))
        mesh.field_data["box"] = box
        self.mesh = mesh
        self._cells = cells
        if validate:
            self.check()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_polygons(
        cls,
        vertices: ArrayLike,
        cells: Sequence[ArrayLike],
        box: ArrayLike,
        *,
        validate: bool = True,
    ) -> Tissue:
        """Build a tissue from plain arrays (e.g. a segmented image or another code).

        Parameters
        ----------
        vertices : array_like, shape (V, 2)
            Vertex coordinates.
        cells : sequence of sequence of int
            Each cell's vertex indices, counter-clockwise (clockwise cells are refused).
        box : array_like, shape (2,)
            Periodic box ``(Lx, Ly)``.
        validate : bool
            Check the tiling (:meth:`check`) and that no two vertices coincide
            (:meth:`check_distinct_vertices`).

        Raises
        ------
        ValueError
            Non-integer vertex indices, coincident vertices, or not a tiling
            (:class:`~intercalate.topology.TopologyError`).
        """
        t = cls(vertices, cells, box, validate=validate)
        if validate:
            t.check_distinct_vertices()
        return t

    @classmethod
    def from_mesh(
        cls, mesh: pv.PolyData, box: ArrayLike | None = None, *, validate: bool = True
    ) -> Tissue:
        """Wrap a PolyData whose faces are the cells; the box from ``box`` or its field data."""
        if box is None:
            if "box" not in mesh.field_data:
                raise ValueError("mesh has no 'box' field data and no box was given")
            box = np.asarray(mesh.field_data["box"]).reshape(-1)[:2]
        t = cls(
            np.asarray(mesh.points)[:, :2],
            _faces_to_cells(np.asarray(mesh.faces)),
            box,
            validate=validate,
        )
        if validate:
            t.check_distinct_vertices()
        return t

    def copy(self) -> Tissue:
        """A deep copy (mesh arrays included)."""
        return Tissue(
            self.vertices.copy(), [c.copy() for c in self._cells], self.box.copy(), validate=False
        )

    # ------------------------------------------------------------------ data
    @property
    def box(self) -> np.ndarray:
        """Box side lengths ``(Lx, Ly)``, shape (2,)."""
        return np.asarray(self.mesh.field_data["box"], dtype=float)

    @property
    def vertices(self) -> np.ndarray:
        """Vertex coordinates, shape (V, 2): a numpy view of the mesh points (z dropped)."""
        return np.asarray(self.mesh.points)[:, :2]

    @vertices.setter
    def vertices(self, x: ArrayLike) -> None:
        """Move the vertices to ``x``, shape (V, 2), wrapped into the box."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_vertices, 2):
            raise ValueError(f"vertices must have shape {(self.n_vertices, 2)}, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("vertex coordinates must be finite")
        pts = np.asarray(self.mesh.points)
        pts[:, :2] = wrap(x, self.box)
        self.mesh.points = pts

    @property
    def cells(self) -> list[np.ndarray]:
        """Each cell's vertex ids counter-clockwise (a list of int arrays; do not modify)."""
        return self._cells

    @property
    def n_cells(self) -> int:
        """Number of cells ``F``."""
        return len(self._cells)

    @property
    def n_vertices(self) -> int:
        """Number of vertices ``V`` (mesh points)."""
        return int(self.mesh.n_points)

    @property
    def n_edges(self) -> int:
        """Number of edges ``E`` (each shared by two cells)."""
        return len(self.edges)

    # ------------------------------------------------------------------ topology caches
    def _reset(self) -> None:
        for name in ("_corners", "_edge_data", "_adjacency"):
            self.__dict__.pop(name, None)

    @cached_property
    def _corners(self):
        return topo.corner_arrays(self._cells)

    @cached_property
    def _edge_data(self):
        return topo.edge_table(self._cells)

    @cached_property
    def _adjacency(self):
        return {tuple(p): k for k, p in enumerate(np.sort(self._edge_data[1], axis=1).tolist())}

    def set_topology(
        self, vertices: np.ndarray, cells: list[np.ndarray], *, validate: bool = True
    ) -> None:
        """Replace vertices and cells (e.g. after a T1); the box is kept."""
        box = self.box
        x = np.asarray(vertices, dtype=float)[:, :2]
        pts = np.zeros((len(x), 3))
        pts[:, :2] = wrap(x, box)
        mesh = pv.PolyData(pts, faces=_cells_to_faces(cells))
        mesh.field_data["box"] = box
        for k in self.mesh.cell_data.keys():
            if len(self.mesh.cell_data[k]) == len(cells):
                mesh.cell_data[k] = self.mesh.cell_data[k]
        self.mesh = mesh
        self._cells = [np.asarray(c, dtype=np.int64) for c in cells]
        self._reset()
        if validate:
            self.check()

    # ------------------------------------------------------------------ edges
    @property
    def edges(self) -> np.ndarray:
        """Vertex pairs of the unique edges, shape (E, 2)."""
        return self._edge_data[0]

    @property
    def edge_cells(self) -> np.ndarray:
        """The two cells sharing each edge, shape (E, 2) (first: edge runs u -> v in it)."""
        return self._edge_data[1]

    def edge(self, i: int, j: int) -> int:
        """Index of the edge shared by cells ``i`` and ``j``.

        Raises
        ------
        ValueError
            If the cells do not share exactly one edge.
        """
        for c in (i, j):
            if not 0 <= int(c) < self.n_cells:
                raise ValueError(f"cell {c} is not in the tissue (0..{self.n_cells - 1})")
        k = self._adjacency.get((min(i, j), max(i, j)))
        if k is None:
            raise ValueError(f"cells {i} and {j} do not share an edge")
        return int(k)

    def edge_vectors(self) -> np.ndarray:
        """Minimum-image vectors ``x[v] - x[u]`` of the edges, shape (E, 2)."""
        e = self.edges
        x = self.vertices
        return minimum_image(x[e[:, 1]] - x[e[:, 0]], self.box)

    def edge_lengths(self) -> np.ndarray:
        """Edge lengths, shape (E,)."""
        return np.linalg.norm(self.edge_vectors(), axis=1)

    def edge_end_cells(self) -> np.ndarray:
        """For each edge, the cells at its two ends that do not share it, shape (E, 2).

        ``-1`` where an end vertex is not three-fold (no unique end cell).
        """
        e, ec = self.edges, self.edge_cells
        vc = topo.vertex_cells(self._cells, self.n_vertices)
        out = -np.ones_like(e)
        for k in range(len(e)):
            for s in range(2):
                others = [c for c in vc[e[k, s]] if c != ec[k, 0] and c != ec[k, 1]]
                if len(others) == 1:
                    out[k, s] = others[0]
        return out

    def resolve_edge(self, edge: int | tuple[int, int]) -> int:
        """An edge index from an index or a pair of cells ``(i, j)``; clear error otherwise."""
        if isinstance(edge, (tuple, list, np.ndarray)) and len(edge) == 2:
            return self.edge(int(edge[0]), int(edge[1]))
        if isinstance(edge, (int, np.integer)):
            if not 0 <= int(edge) < self.n_edges:
                raise ValueError(f"edge {edge} is not in the tissue (0..{self.n_edges - 1})")
            return int(edge)
        raise ValueError(f"an edge is an index or a pair of cells, got {edge!r}")

    def t1(self, edge: int | tuple[int, int], length: float | None = None) -> Tissue:
        """The tissue after a T1 swap of one edge (a new tissue; this one is unchanged).

        E1 and E2 (the cells sharing the edge) stop sharing it; S1 and S2 (the cells at its
        ends) share the new edge, which is the old one turned by 90 degrees about its
        midpoint, with the old length unless ``length`` is given. No relaxation is done: use
        :class:`~intercalate.minimize.Minimizer` afterwards, or
        :class:`~intercalate.transition.T1Path` for the energy along the way.

        Parameters
        ----------
        edge : int or (int, int)
            Edge index or the pair of cells sharing it.
        length : float, optional
            Length of the new edge (default: the old edge's length).

        Raises
        ------
        TopologyError
            If the flip would leave a cell with fewer than 3 sides, two cells sharing two
            edges, or if an end of the edge is not three-fold.
        """
        e = self.resolve_edge(edge)
        a, b = (int(v) for v in self.edges[e])
        cells, _ = topo.t1_flip(self._cells, a, b)
        x = self.vertices.copy()
        d = minimum_image(x[b] - x[a], self.box)
        n = float(np.hypot(*d))
        new_len = n if length is None else float(length)
        if not (np.isfinite(new_len) and new_len > 0):
            raise ValueError(f"the new edge's length must be positive, got {length}")
        mid = x[a] + 0.5 * d
        perp = np.array([-d[1], d[0]]) / n
        for sign in (1.0, -1.0):
            y = x.copy()
            y[a] = mid - 0.5 * sign * new_len * perp
            y[b] = mid + 0.5 * sign * new_len * perp
            flipped = Tissue(y, cells, self.box, validate=False)
            if np.all(flipped.areas() > 0):
                try:
                    flipped.check()
                except topo.TopologyError:
                    continue
                return flipped
        raise topo.TopologyError(
            f"T1 of edge {e}: no placement of the new edge keeps every cell simple"
        )

    # ------------------------------------------------------------------ geometry
    def _edge_d(self) -> np.ndarray:
        cv, _, cn, _, _ = self._corners
        x = self.vertices
        return minimum_image(x[cv[cn]] - x[cv], self.box)

    def areas(self) -> np.ndarray:
        """Signed cell areas (positive for counter-clockwise cells), shape (F,)."""
        _, cc, _, _, off = self._corners
        d = self._edge_d()
        r = _cell_positions(d, off, cc)
        cross = r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0]
        return 0.5 * np.bincount(cc, cross, minlength=self.n_cells)

    def perimeters(self) -> np.ndarray:
        """Cell perimeters, shape (F,)."""
        _, cc, _, _, _ = self._corners
        return np.bincount(cc, np.linalg.norm(self._edge_d(), axis=1), minlength=self.n_cells)

    def shape_indices(self) -> np.ndarray:
        """Shape index ``p / sqrt(a)`` of each cell, shape (F,)."""
        return self.perimeters() / np.sqrt(np.abs(self.areas()))

    def neighbour_counts(self) -> np.ndarray:
        """Number of sides ``Z`` of each cell (= number of edges), shape (F,)."""
        return np.fromiter((len(c) for c in self._cells), dtype=np.int64, count=self.n_cells)

    def vertex_degrees(self) -> np.ndarray:
        """Number of cells meeting at each vertex, shape (V,)."""
        return topo.vertex_degrees(self._cells, self.n_vertices)

    def neighbours(self) -> list[list[int]]:
        """Cells sharing an edge with each cell."""
        return topo.neighbour_lists(self._cells)

    def centroids(self) -> np.ndarray:
        """Cell centroids wrapped into the box, shape (F, 2)."""
        cv, cc, _, _, off = self._corners
        d = self._edge_d()
        r = _cell_positions(d, off, cc)
        r2 = r + d
        cross = r[:, 0] * r2[:, 1] - r2[:, 0] * r[:, 1]
        a = 0.5 * np.bincount(cc, cross, minlength=self.n_cells)
        cx = np.bincount(cc, (r[:, 0] + r2[:, 0]) * cross, minlength=self.n_cells) / (6 * a)
        cy = np.bincount(cc, (r[:, 1] + r2[:, 1]) * cross, minlength=self.n_cells) / (6 * a)
        origin = self.vertices[cv[off[:-1]]]
        return wrap(origin + np.column_stack([cx, cy]), self.box)

    def unwrapped_polygons(self) -> list[np.ndarray]:
        """Each cell as a whole polygon (its first vertex in the box, the rest unwrapped)."""
        cv, cc, _, _, off = self._corners
        d = self._edge_d()
        r = _cell_positions(d, off, cc)
        origin = self.vertices[cv[off[:-1]]]
        pos = origin[cc] + r
        return [pos[off[c] : off[c + 1]] for c in range(self.n_cells)]

    def unwrapped_mesh(self) -> pv.PolyData:
        """A PolyData in which every cell is a whole polygon (points duplicated per cell).

        Cell data ``cell_id`` maps faces to cells; the box is in the field data. Use it for
        export and drawing; it is not a periodic tiling itself.
        """
        polys = self.unwrapped_polygons()
        pts = np.zeros((sum(len(p) for p in polys), 3))
        pts[:, :2] = np.concatenate(polys)
        faces, k = [], 0
        for p in polys:
            faces.append(np.concatenate([[len(p)], np.arange(k, k + len(p))]))
            k += len(p)
        mesh = pv.PolyData(pts, faces=np.concatenate(faces))
        mesh.cell_data["cell_id"] = np.arange(self.n_cells, dtype=np.int64)
        mesh.field_data["box"] = self.box
        return mesh

    # ------------------------------------------------------------------ checks
    def check(self, *, allow_multifold: bool = True) -> None:
        """Check that this is a valid periodic tiling.

        Every cell has at least 3 sides and positive area, each edge has exactly two cells,
        every vertex is used and has at least three cells (exactly three unless
        ``allow_multifold``), the cells around each vertex close into one fan, the areas add
        up to the box area, and ``V - E + F = 0`` (torus).

        Raises
        ------
        TopologyError
            Naming the first problem found.
        """
        cells, nv = self._cells, self.n_vertices
        for i, c in enumerate(cells):
            if len(c) < 3:
                raise topo.TopologyError(f"cell {i} has {len(c)} sides; at least 3 are needed")
            if len(np.unique(c)) != len(c):
                raise topo.TopologyError(f"cell {i} repeats a vertex")
        topo.edge_table(cells)
        deg = self.vertex_degrees()
        if np.any(deg == 0):
            raise topo.TopologyError(
                f"vertices {np.flatnonzero(deg == 0)[:10].tolist()} are unused"
            )
        if np.any(deg < 3):
            raise topo.TopologyError(
                f"vertices {np.flatnonzero(deg < 3)[:10].tolist()} have fewer than 3 cells"
            )
        if not allow_multifold and np.any(deg > 3):
            raise topo.TopologyError(
                f"vertices {np.flatnonzero(deg > 3)[:10].tolist()} are more than three-fold"
            )
        chi = topo.euler_characteristic(cells, nv)
        if chi != 0:
            raise topo.TopologyError(f"V - E + F = {chi}, but a tiling of the torus has 0")
        a = self.areas()
        if np.any(a <= 0):
            raise topo.TopologyError(
                f"cells {np.flatnonzero(a <= 0)[:10].tolist()} have non-positive area "
                "(clockwise, inverted, or an edge longer than half the box)"
            )
        total = float(self.box.prod())
        if abs(a.sum() - total) > 1e-8 * total:
            raise topo.TopologyError(
                f"cell areas add up to {a.sum():.12g}, not the box area {total:.12g}: "
                "cells overlap or leave gaps"
            )
        vc = topo.vertex_cells(cells, nv)
        for v in np.flatnonzero(deg > 3):
            topo.ring(cells, int(v), vc[v])

    def check_distinct_vertices(self, rtol: float = 1e-9) -> None:
        """Refuse two vertices at the same point (closer than ``rtol`` times the cell size).

        Such a pair is a zero-length edge or two stacked vertices: the energy's gradient is
        undefined there and a relaxation returns ``inf``.

        Raises
        ------
        TopologyError
            Naming the first coincident pair.
        """
        from scipy.spatial import cKDTree

        x = self.vertices
        if len(x) < 2:
            return
        scale = float(np.sqrt(self.box.prod() / self.n_cells))
        tree = cKDTree(wrap(x, self.box), boxsize=self.box * (1 + 1e-15))
        pairs = tree.query_pairs(r=rtol * scale, output_type="ndarray")
        if len(pairs):
            i, j = sorted(int(v) for v in pairs[0])
            raise topo.TopologyError(
                f"vertices {i} and {j} are at the same point {x[i].tolist()} "
                f"({len(pairs)} coincident pair(s)); merge them into one vertex"
            )

    def __repr__(self) -> str:
        b = self.box
        return (
            f"Tissue({self.n_cells} cells, {self.n_vertices} vertices, box {b[0]:.6g} x {b[1]:.6g})"
        )


def _cell_positions(d: np.ndarray, offsets: np.ndarray, corner_cell: np.ndarray) -> np.ndarray:
    """Position of each corner relative to its cell's first corner, from the edge vectors.

    ``d`` (C, 2) are the minimum-image vectors from each corner to the next; the result is
    the exclusive cumulative sum within each cell (corners of a cell contiguous).
    """
    cs = np.cumsum(d, axis=0)
    excl = cs - d
    start = offsets[:-1]
    return excl - excl[start][corner_cell]

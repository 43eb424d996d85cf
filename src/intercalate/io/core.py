"""Tissues to and from meshio meshes: the format-independent half of :mod:`intercalate.io`.

Layout of an exported tissue (what every writer puts in the file)
-----------------------------------------------------------------
* **points**: every cell is written whole, as its own polygon, so a cell crossing the
  periodic box sticks out of it instead of being cut; the points are therefore duplicated
  (one copy per cell corner). Each point is ``x[v] + k * box`` for an integer image ``k``,
  with ``k = 0`` wherever possible, so the periodic coordinates are read back bit for bit.
* **cells**: one polygon per tissue cell, written in tissue cell order (meshio keeps one
  block per run of equal polygon sizes, in order). ``cell_id`` (int64) is the tissue cell of
  each polygon, so a reader that regrouped the blocks still restores the order.
* **cell data**: ``cell_id``, ``area``, ``perimeter``, ``shape_index``, ``neighbour_count``;
  with a model also ``cell_energy`` (the energy of each cell: a per-cell total, not a density,
  so integrating it over area means nothing) and ``preferred_area``; during a transition
  ``role`` (:data:`ROLE_CODES`: 0 other, 1 E1, 2 E2, 3 S1, 4 S2; the ``.vtu`` writer adds the
  same as the string array ``role_name``); in a tiled file ``image`` (0 the central copy).
* **point data**: ``vertex_id`` (int64, the periodic vertex of each written point),
  ``coordination`` (int64, cells meeting at that vertex); with a model ``force`` (3 components,
  z = 0, so ParaView's glyphs take it as it is).
* **field data**: ``box`` (one 2-component tuple Lx, Ly); for a re-centred frame
  ``frame_origin`` (drawn point + origin = periodic position) and the exact periodic
  coordinates as ``periodic_position`` point data; with a model ``kappa`` and ``p0`` when
  they are numbers and ``energy_total``; for a snapshot of a T1 path also ``t1_roles``
  (E1, E2, S1, S2),
  ``step``, ``signed_length``, ``TimeValue`` (ParaView's time), ``flip_index``, ``u_a``,
  ``barrier``, ``barrier_length``, ``protocol_barrier``.

All integer arrays are int64 and all floats float64.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import meshio
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..geometry import minimum_image, wrap
from ..tissue import Tissue, validate_box
from ..topology import TopologyError

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Mapping

    from numpy.typing import ArrayLike

    from ..energy import VertexModel

__all__ = [
    "ROLE_CODES",
    "ROLE_NAMES",
    "TilingError",
    "Snapshot",
    "to_meshio",
    "from_meshio",
    "role_array",
    "centred_points",
    "frame_centre",
]

#: Integer code of each role in the ``role`` cell data (0 is every other cell).
ROLE_CODES = {"other": 0, "E1": 1, "E2": 2, "S1": 3, "S2": 4}
#: Role name of each code.
ROLE_NAMES = {v: k for k, v in ROLE_CODES.items()}
ROLE_ORDER = ("E1", "E2", "S1", "S2")

#: Two-dimensional meshio cell types a tissue can be read from.
POLYGON_TYPES = ("triangle", "quad", "polygon")
#: Cell types that are skipped silently on reading (markers, outlines).
SKIPPED_TYPES = ("vertex", "line", "line3")


class TilingError(ValueError):
    """A mesh that is not a valid periodic tiling (the message names the file and the problem)."""


@dataclass
class Snapshot:
    """A tissue read from a file, with the arrays stored beside it.

    Attributes
    ----------
    tissue : Tissue
        The periodic tissue (same topology, coordinates and cell order as was written).
    cell_data : dict of str -> ndarray
        Every cell array of the file, in tissue cell order.
    point_data : dict of str -> ndarray
        Every point array of the file, one row per periodic vertex (its first copy).
    field_data : dict of str -> ndarray
    source : str
        Where it was read from (``"<memory>"`` for an in-memory mesh).
    """

    tissue: Tissue
    cell_data: dict = field(default_factory=dict)
    point_data: dict = field(default_factory=dict)
    field_data: dict = field(default_factory=dict)
    source: str = "<memory>"

    def scalar(self, name: str, default: Any = None) -> Any:
        """A scalar from the field data (``default`` when absent)."""
        v = self.field_data.get(name)
        if v is None:
            return default
        v = np.asarray(v).reshape(-1)
        if v.size == 0:
            return default
        return v[0].item()

    @property
    def roles(self) -> dict | None:
        """``{"E1": .., "E2": .., "S1": .., "S2": ..}`` of a transition snapshot, else None."""
        r = self.field_data.get("t1_roles")
        if r is None:
            return None
        r = np.asarray(r, dtype=np.int64).reshape(-1)
        if r.size != 4:
            return None
        return {k: int(v) for k, v in zip(ROLE_ORDER, r, strict=True)}

    @property
    def signed_length(self) -> float | None:
        """The snapshot's signed T1 edge length (``signed_length`` field data), or None."""
        return self.scalar("signed_length")

    @property
    def step(self) -> int | None:
        """The snapshot's step index on its path (``step`` field data), or None."""
        s = self.scalar("step")
        return None if s is None else int(s)

    def cell_values(self, name: str, model: VertexModel | None = None) -> np.ndarray:
        """A cell quantity by name: from the file, else computed from the tissue.

        ``area``, ``perimeter``, ``shape_index``, ``neighbour_count``, ``cell_id`` can always be
        computed; ``energy`` needs the file's array or a ``model``.
        """
        if name in self.cell_data:
            return np.asarray(self.cell_data[name])
        if name == "energy" and "cell_energy" in self.cell_data:
            return np.asarray(self.cell_data["cell_energy"])
        t = self.tissue
        computed = {
            "area": t.areas,
            "perimeter": t.perimeters,
            "shape_index": t.shape_indices,
            "neighbour_count": t.neighbour_counts,
            "cell_id": lambda: np.arange(t.n_cells, dtype=np.int64),
        }
        if name in computed:
            return np.asarray(computed[name]())
        if name in ("energy", "cell_energy") and model is not None:
            return model.cell_energies(t)
        if name == "role":
            return role_array(t.n_cells, self.roles)
        known = sorted(set(self.cell_data) | set(computed) | {"role"})
        raise KeyError(f"{self.source}: no cell quantity {name!r}; available: {', '.join(known)}")


# ----------------------------------------------------------------------------- writing
def role_array(n_cells: int, roles: dict | None) -> np.ndarray:
    """The ``role`` cell array (int64, :data:`ROLE_CODES`) for a roles dict (or all 0)."""
    out = np.zeros(n_cells, dtype=np.int64)
    for name, c in (roles or {}).items():
        if name in ROLE_CODES and c is not None and 0 <= int(c) < n_cells:
            out[int(c)] = ROLE_CODES[name]
    return out


def _placed_points(tissue: Tissue):
    """Whole polygons of every cell, as ``x[v] + k * box``; ``k = 0`` wherever possible.

    Each cell is whole (consecutive corners joined by the minimum image); its periodic
    translation is free. Cells inside the box keep ``k = 0``; each cell crossing the box is
    translated so that the largest number of its vertices not yet written at ``k = 0``
    elsewhere are at ``k = 0`` in it. A vertex with a ``k = 0`` copy reads back exactly.

    Returns
    -------
    points : ndarray (C, 2), corner_vertex : ndarray (C,), offsets : ndarray (F+1,)
    """
    x, box = tissue.vertices, tissue.box
    cells = tissue.cells
    cv = np.concatenate(cells).astype(np.int64)
    sizes = np.array([len(c) for c in cells], dtype=np.int64)
    off = np.concatenate([[0], np.cumsum(sizes)])
    pos = np.concatenate(tissue.unwrapped_polygons())
    k = np.rint((pos - x[cv]) / box).astype(np.int64)
    covered = np.zeros(len(x), dtype=bool)
    crossing = []
    for c in range(len(cells)):
        kc = k[off[c] : off[c + 1]]
        if not kc.any():
            covered[cv[off[c] : off[c + 1]]] = True
        else:
            crossing.append(c)
    for c in crossing:
        s = slice(off[c], off[c + 1])
        kc, vc = k[s], cv[s]
        best, best_n = None, -1
        for t in np.unique(-kc, axis=0):
            n = int(np.count_nonzero(~covered[vc] & ~(kc + t).any(axis=1)))
            if n > best_n:
                best, best_n = t, n
        k[s] = kc + best
        covered[vc[~k[s].any(axis=1)]] = True
    pts = x[cv] + k * box
    return pts, cv, off


def centred_points(tissue: Tissue, centre: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Whole polygons of every cell drawn in the box-sized window centred on ``centre``.

    Each cell is translated by a whole number of boxes so that its centroid falls in
    ``centre - box/2 <= c < centre + box/2``, then the window is moved to ``[0, Lx) x [0,
    Ly)`` (``centre`` lands on the box centre). Cells around ``centre`` are therefore drawn
    side by side, however the periodic coordinates wrap.

    Returns
    -------
    points : ndarray (C, 2), corner_vertex : ndarray (C,), offsets : ndarray (F+1,)
        As ``_placed_points``; the points are the drawn ones (``frame_origin`` added to
        them gives a periodic image of each vertex).
    """
    box = tissue.box
    centre = np.asarray(centre, dtype=float).reshape(2)
    cells = tissue.cells
    cv = np.concatenate(cells).astype(np.int64)
    off = np.concatenate([[0], np.cumsum([len(c) for c in cells])]).astype(np.int64)
    polys = tissue.unwrapped_polygons()
    low = centre - 0.5 * box
    out = []
    for poly in polys:
        c = poly.mean(axis=0)
        k = -np.floor((c - low) / box)
        out.append(poly + k * box - low)
    return np.concatenate(out), cv, off


def frame_centre(tissue: Tissue, roles: dict) -> np.ndarray:
    """The midpoint of the edge shared by ``roles["E1"]`` and ``roles["E2"]`` (periodic)."""
    e = tissue.edge(int(roles["E1"]), int(roles["E2"]))
    u, v = (int(i) for i in tissue.edges[e])
    x = tissue.vertices
    return wrap(x[u] + 0.5 * minimum_image(x[v] - x[u], tissue.box), tissue.box)


def _model_arrays(model, tissue: Tissue):
    cell, point, fdata = {}, {}, {}
    if model is None:
        return cell, point, fdata
    e = model.cell_energies(tissue)
    cell["cell_energy"] = e  # energy of each cell (not a density: do not integrate over area)
    fdata["energy_total"] = np.array([float(e.sum())])
    try:
        p = model.params()
    except Exception:  # a custom model without params(): energy and forces only
        p = {}
    if "a0" in p:
        cell["preferred_area"] = np.broadcast_to(
            np.asarray(p["a0"], dtype=float), (tissue.n_cells,)
        ).copy()
    for name in ("kappa", "p0"):
        if name in p and np.ndim(p[name]) == 0:
            fdata[name] = np.array([float(p[name])])
    f = np.zeros((tissue.n_vertices, 3))
    f[:, :2] = model.forces(tissue)
    point["force"] = f
    return cell, point, fdata


def to_meshio(
    tissue: Tissue,
    *,
    model: VertexModel | None = None,
    roles: dict | None = None,
    cell_data: Mapping[str, ArrayLike] | None = None,
    point_data: Mapping[str, ArrayLike] | None = None,
    field_data: Mapping[str, ArrayLike] | None = None,
    centre: ArrayLike | None = None,
    tile: bool = False,
) -> meshio.Mesh:
    """The exported form of a tissue (see the module docstring for the layout).

    Parameters
    ----------
    tissue : Tissue
    model : VertexModel, optional
        Adds ``energy``, ``preferred_area`` (cell data) and ``force`` (point data).
    roles : dict, optional
        ``E1, E2, S1, S2`` cell ids during a transition: adds ``role`` and ``t1_roles``.
    cell_data : dict of name -> array (F,) or (F, k), optional
        Extra per-cell arrays, in tissue cell order.
    point_data : dict of name -> array (V,) or (V, k), optional
        Extra per-vertex arrays (periodic vertex order); copied onto every written point.
    field_data : dict of name -> array, optional
        Extra field data (numbers; written as float64 or int64).
    centre : array_like (2,), optional
        Draw the cells in the box-sized window centred here, moved onto the box
        (:func:`centred_points`): ``frame_origin`` field data says by how much, and
        ``periodic_position`` point data keeps the exact periodic coordinates (reading uses
        them, so the tissue still reads back bit for bit).
    tile : bool, default False
        Also draw the eight neighbouring periodic images around the box (3 x 3 copies), so
        that the boundary has no holes in ParaView. ``image`` cell data is 0 on the
        central copy, 1-8 on the ghosts; reading keeps image 0 only.
    """
    if not isinstance(tissue, Tissue):
        raise TypeError(f"expected a Tissue, got {type(tissue).__name__}")
    if centre is None:
        pts2, cv, off = _placed_points(tissue)
        origin = None
    else:
        pts2, cv, off = centred_points(tissue, centre)
        origin = np.asarray(centre, dtype=float).reshape(2) - 0.5 * tissue.box
    sizes = np.diff(off)
    pts = np.zeros((len(pts2), 3))
    pts[:, :2] = pts2
    conn = np.arange(len(pts2), dtype=np.int64)
    # one block per run of equal sizes: keeps the file's cell order = tissue cell order
    runs = np.flatnonzero(np.diff(sizes)) + 1
    starts = np.concatenate([[0], runs])
    ends = np.concatenate([runs, [len(sizes)]])
    blocks = [
        meshio.CellBlock("polygon", conn[off[a] : off[b]].reshape(b - a, int(sizes[a])))
        for a, b in zip(starts, ends, strict=True)
    ]

    cell = {
        "cell_id": np.arange(tissue.n_cells, dtype=np.int64),
        "area": tissue.areas(),
        "perimeter": tissue.perimeters(),
        "shape_index": tissue.shape_indices(),
        "neighbour_count": tissue.neighbour_counts().astype(np.int64),
    }
    point = {
        "vertex_id": np.arange(tissue.n_vertices, dtype=np.int64),
        "coordination": tissue.vertex_degrees().astype(np.int64),
    }
    fdata = {"box": tissue.box.astype(np.float64).reshape(1, 2)}  # one (Lx, Ly) tuple
    if origin is not None:
        fdata["frame_origin"] = origin.reshape(1, 2)
        point["periodic_position"] = tissue.vertices.astype(np.float64)
    mc, mp, mf = _model_arrays(model, tissue)
    cell.update(mc)
    point.update(mp)
    fdata.update(mf)
    if roles is not None:
        cell["role"] = role_array(tissue.n_cells, roles)
        fdata["t1_roles"] = np.array([int(roles[k]) for k in ROLE_ORDER], dtype=np.int64)
    for name, v in (cell_data or {}).items():
        v = np.asarray(v)
        if len(v) != tissue.n_cells:
            raise ValueError(f"cell data {name!r} has {len(v)} rows, the tissue {tissue.n_cells}")
        cell[name] = v
    for name, v in (point_data or {}).items():
        v = np.asarray(v)
        if len(v) != tissue.n_vertices:
            raise ValueError(
                f"point data {name!r} has {len(v)} rows, the tissue {tissue.n_vertices} vertices"
            )
        point[name] = v
    for name, v in (field_data or {}).items():
        fdata[name] = np.atleast_1d(np.asarray(v))

    def norm(a):
        a = np.asarray(a)
        if a.dtype.kind in "biu":
            return a.astype(np.int64)
        if a.dtype.kind == "f":
            return a.astype(np.float64)
        raise ValueError(f"only numeric arrays can be exported, got dtype {a.dtype}")

    cell_blocks = {
        n: [norm(v)[a:b] for a, b in zip(starts, ends, strict=True)] for n, v in cell.items()
    }
    point_rows = {n: norm(v)[cv] for n, v in point.items()}
    if tile:
        pts, blocks, point_rows, cell_blocks = _tiled(
            pts, blocks, point_rows, cell_blocks, tissue.box
        )
    return meshio.Mesh(
        pts,
        blocks,
        point_data=point_rows,
        cell_data=cell_blocks,
        field_data={
            n: v.astype(str) if v.dtype.kind in "USO" else norm(v) for n, v in fdata.items()
        },
    )


def _tiled(pts, blocks, point_rows, cell_blocks, box):
    """3 x 3 periodic copies: the central one first (``image`` 0), then the eight ghosts."""
    shifts = [(0, 0)] + [(i, j) for j in (-1, 0, 1) for i in (-1, 0, 1) if (i, j) != (0, 0)]
    n = len(pts)
    all_pts = np.concatenate([pts + np.array([i * box[0], j * box[1], 0.0]) for i, j in shifts])
    new_blocks = [
        meshio.CellBlock(b.type, b.data + k * n) for k in range(len(shifts)) for b in blocks
    ]
    rows = {name: np.concatenate([v] * len(shifts)) for name, v in point_rows.items()}
    cells = {name: [part for _ in shifts for part in v] for name, v in cell_blocks.items()}
    cells["image"] = [
        np.full(len(b.data), k, dtype=np.int64) for k in range(len(shifts)) for b in blocks
    ]
    return all_pts, new_blocks, rows, cells


# ----------------------------------------------------------------------------- reading
def _polygons(mesh: meshio.Mesh, source: str):
    """Polygon connectivity (list of int arrays) and each polygon's (block, row)."""
    polys, where = [], []
    for b, block in enumerate(mesh.cells):
        if block.type in SKIPPED_TYPES:
            continue
        if block.type not in POLYGON_TYPES:
            raise TilingError(
                f"{source}: cell type {block.type!r} is not a polygon; a tissue file holds "
                f"only {', '.join(POLYGON_TYPES)} cells"
            )
        data = np.asarray(block.data, dtype=np.int64)
        for r in range(len(data)):
            polys.append(data[r])
            where.append((b, r))
    if not polys:
        raise TilingError(f"{source}: the mesh has no polygon cells")
    return polys, where


def _gather_cell_data(mesh: meshio.Mesh, where) -> dict:
    out = {}
    for name, blocks in mesh.cell_data.items():
        try:
            out[name] = np.asarray([blocks[b][r] for b, r in where])
        except (IndexError, TypeError):
            continue
    return out


def _box_from(mesh: meshio.Mesh, box, source: str) -> np.ndarray:
    if box is None:
        if "box" not in mesh.field_data:
            raise TilingError(
                f"{source}: no 'box' field data; pass the periodic box, e.g. box=(Lx, Ly)"
            )
        box = np.asarray(mesh.field_data["box"], dtype=float).reshape(-1)[:2]
    try:
        return validate_box(box)
    except ValueError as exc:
        raise TilingError(f"{source}: {exc}") from exc


def _merge_points(xy: np.ndarray, box: np.ndarray, tol: float) -> np.ndarray:
    """Label of each point after merging points that coincide in the periodic box."""
    w = wrap(xy, box)
    tree = cKDTree(w, boxsize=box * (1 + 1e-15))
    pairs = tree.query_pairs(r=tol, output_type="ndarray")
    m = len(w)
    if len(pairs):
        g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    else:
        g = coo_matrix((m, m))
    _, label = connected_components(g, directed=False)
    return label


def from_meshio(
    mesh: meshio.Mesh,
    *,
    box: ArrayLike | None = None,
    merge_tol: float = 1e-6,
    use_vertex_id: bool | None = None,
    orient: bool = True,
    validate: bool = True,
    source: str = "<memory>",
) -> Snapshot:
    """Rebuild the periodic tissue from a mesh of polygons.

    Parameters
    ----------
    mesh : meshio.Mesh
        Polygon cells (``triangle``, ``quad``, ``polygon`` blocks; ``vertex`` and ``line``
        blocks are ignored).
    box : array_like (2,), optional
        The periodic box; default the mesh's ``box`` field data.
    merge_tol : float, default 1e-6
        Without ``vertex_id`` point data, points closer than this (periodically, after
        wrapping into the box) are one vertex.
    use_vertex_id : bool, optional
        Use the ``vertex_id`` point data to rebuild the vertices (default: when present).
    orient : bool, default True
        Reverse clockwise polygons (another code's convention) so that every cell is
        counter-clockwise.
    validate : bool, default True
        Check the tiling (:meth:`Tissue.check`).

    Raises
    ------
    TilingError
        (a ValueError) naming ``source`` and the problem, for anything that is not a valid
        periodic tiling of the box.
    """
    box = _box_from(mesh, box, source)
    polys, where = _polygons(mesh, source)
    image = _gather_cell_data(mesh, where).get("image")
    if image is not None and len(image) == len(polys):  # a tiled file: the central copy only
        keep = np.flatnonzero(np.asarray(image).reshape(-1) == 0)
        polys, where = [polys[i] for i in keep], [where[i] for i in keep]
    pts = np.asarray(mesh.points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] < 2 or not np.all(np.isfinite(pts[:, :2])):
        raise TilingError(f"{source}: points must be finite 2-D or 3-D coordinates")
    xy = pts[:, :2]
    if "frame_origin" in mesh.field_data:  # drawn in a re-centred frame: back to periodic
        xy = xy + np.asarray(mesh.field_data["frame_origin"], dtype=float).reshape(-1)[:2]
    cell_data = _gather_cell_data(mesh, where)
    cell_data.pop("image", None)
    if "energy" in cell_data and "cell_energy" not in cell_data:  # files of older versions
        cell_data["cell_energy"] = cell_data["energy"]

    order = None
    if "cell_id" in cell_data:
        cid = np.asarray(cell_data["cell_id"]).reshape(-1)
        if (cid.dtype.kind in "iu" or np.all(cid == np.round(cid))) and np.array_equal(
            np.sort(cid.astype(np.int64)), np.arange(len(polys))
        ):
            order = np.argsort(cid.astype(np.int64), kind="stable")
    if order is not None:
        polys = [polys[i] for i in order]
        cell_data = {k: v[order] for k, v in cell_data.items()}

    vid = mesh.point_data.get("vertex_id")
    if use_vertex_id is None:
        use_vertex_id = vid is not None
    if use_vertex_id:
        if vid is None:
            raise TilingError(f"{source}: use_vertex_id=True but there is no 'vertex_id' array")
        label = np.asarray(vid).reshape(-1)
        if len(label) != len(xy) or np.any(label < 0) or np.any(label != np.round(label)):
            raise TilingError(f"{source}: 'vertex_id' must be one non-negative integer per point")
        label = label.astype(np.int64)
    else:
        label = _merge_points(xy, box, merge_tol)
    used = np.unique(np.concatenate(polys))
    nv = int(label.max()) + 1
    # periodic coordinate of each vertex: an in-box copy when there is one (exact)
    w = wrap(xy, box)
    inbox = np.all((xy[:, :2] >= 0) & (xy[:, :2] < box), axis=1)
    pts_used = used
    key = np.lexsort((~inbox[pts_used], label[pts_used]))
    ordered = pts_used[key]
    lab_o = label[ordered]
    first = ordered[np.concatenate([[True], lab_o[1:] != lab_o[:-1]])]
    present = np.zeros(nv, dtype=bool)
    present[label[first]] = True
    if not present.all():
        missing = np.flatnonzero(~present)
        raise TilingError(f"{source}: vertex ids {missing[:10].tolist()} are used by no cell")
    vx = np.empty((nv, 2))
    vx[label[first]] = np.where(inbox[first, None], xy[first], w[first])
    d = minimum_image(w[used] - vx[label[used]], box)
    err = float(np.max(np.abs(d))) if len(d) else 0.0
    limit = max(merge_tol, 1e-9 * float(box.max()))
    if use_vertex_id and err > limit:
        raise TilingError(
            f"{source}: copies of one 'vertex_id' are {err:.3g} apart; the points were moved "
            "apart or the ids are wrong (read with use_vertex_id=False to merge by position)"
        )
    exact = mesh.point_data.get("periodic_position")
    if exact is not None and use_vertex_id and len(exact) == len(xy):
        vx[label[first]] = np.asarray(exact, dtype=float)[first, :2]  # bit for bit
    cells = [label[p] for p in polys]

    try:
        t = Tissue(vx, cells, box, validate=False)
        if orient:
            a = t.areas()
            if np.any(a < 0):
                cells = [c[::-1].copy() if ai < 0 else c for c, ai in zip(cells, a, strict=True)]
                t = Tissue(vx, cells, box, validate=False)
        if validate:
            t.check()
    except (TopologyError, ValueError) as exc:
        raise TilingError(
            f"{source}: not a valid periodic tiling of the {box[0]:.6g} x {box[1]:.6g} box: {exc}"
        ) from exc

    point_data = {}
    for name, v in mesh.point_data.items():
        v = np.asarray(v)
        if len(v) == len(xy):
            out = np.zeros((nv,) + v.shape[1:], dtype=v.dtype)
            out[label[first]] = v[first]
            point_data[name] = out
    field_data = {}
    for k, v in mesh.field_data.items():
        v = np.asarray(v)
        field_data[k] = v.reshape(-1) if v.ndim == 2 and v.shape[1] == 1 else v
    return Snapshot(t, cell_data, point_data, field_data, source)


def source_name(path: str | os.PathLike[str]) -> str:
    """The name of a file in messages (``os.fspath(path)``)."""
    return os.fspath(path)

"""A tissue (or one snapshot of a T1 path) to a PNG, off-screen, with pyvista.

The picture is the periodic box seen from +z in parallel projection: every cell is drawn
whole and its periodic images are clipped to the box, so the box is tiled exactly; cells are
coloured by a cell quantity (any cell array of the file, or one computed from the tissue)
with a colour bar; edges are lines; the box is outlined; during a transition the four cells
are outlined (E1, E2 in ``role_colors["E"]``, S1, S2 in ``role_colors["S"]``) and labelled,
and the shrinking edge (E1|E2 before the flip, S1|S2 after, the four-fold vertex at the flip)
is drawn in the highlight colour.

What is drawn comes from an exported snapshot (a ``.vtu`` file, a
:class:`~intercalate.io.Snapshot`), so anything written by :mod:`intercalate.io` (or any
polygon tiling meshio reads, with its box) can be rendered again without simulating it.
A :class:`~intercalate.tissue.Tissue` passed in goes through the same export in memory.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import io as tio
from ..geometry import minimum_image
from .backend import ensure_offscreen

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..energy import VertexModel
    from ..tissue import Tissue

__all__ = [
    "Style",
    "TissueScene",
    "render_tissue",
    "load_snapshot",
    "clip_polygon",
    "clip_segments",
    "periodic_polygons",
    "periodic_segments",
    "shrinking_edge",
    "save_png",
    "QUANTITY_LABELS",
]

#: Colour-bar titles of the standard cell quantities.
QUANTITY_LABELS = {
    "shape_index": "shape index p",
    "area": "area a",
    "perimeter": "perimeter",
    "energy": "cell energy",
    "cell_energy": "cell energy",
    "neighbour_count": "sides Z",
    "preferred_area": "preferred area",
    "role": "role",
    "cell_id": "cell id",
}

ROLE_PALETTE = ["#d9d9d9", "#984ea3", "#f781bf", "#377eb8", "#4daf4a"]


@dataclass
class Style:
    """How a tissue is drawn (every field is also a keyword of :func:`render_tissue`).

    Attributes
    ----------
    color_by : str or None
        A cell quantity: ``shape_index`` (default), ``area``, ``perimeter``, ``energy``,
        ``neighbour_count``, ``preferred_area``, ``role``, ``cell_id`` or any cell array of
        the file; None for a plain fill.
    cmap : str
        A matplotlib colour map name.
    clim : (lo, hi) or None
        Colour limits (default: the data's range; integer data gets one colour per value).
    size : (width, height)
        Image size in pixels.
    periodic : bool
        Tile the box with clipped periodic images (default); False draws each cell once,
        whole, sticking out of the box.
    """

    color_by: str | None = "shape_index"
    cmap: str = "viridis"
    clim: tuple | None = None
    size: tuple = (800, 800)
    background: str = "white"
    fill_color: str = "#c6dbef"
    edge_color: str = "black"
    edge_width: float | None = None
    box_color: str = "black"
    role_colors: dict = field(default_factory=lambda: {"E": "white", "S": "black"})
    highlight_color: str = "#ff1f1f"
    show_roles: bool = True
    labels: bool = True
    show_edge: bool = True
    scalar_bar: bool = True
    periodic: bool = True
    margin: float = 0.03
    title: str | None = None
    font_size: int | None = None

    def scale(self) -> float:
        """Factor for line widths and marker sizes: the smaller image side / 600 px, at least
        0.5."""
        return max(0.5, min(self.size) / 600.0)


# ----------------------------------------------------------------------------- geometry
def clip_polygon(poly: np.ndarray, box: ArrayLike) -> np.ndarray:
    """Clip a polygon (n, 2) to the rectangle ``[0, Lx] x [0, Ly]`` (Sutherland-Hodgman)."""
    out = np.asarray(poly, dtype=float)
    for axis, bound, keep_below in (
        (0, 0.0, False),
        (0, box[0], True),
        (1, 0.0, False),
        (1, box[1], True),
    ):
        if len(out) == 0:
            break
        s = out[:, axis] - bound
        inside = s <= 0 if keep_below else s >= 0
        nxt = np.roll(out, -1, axis=0)
        s_n = np.roll(s, -1)
        in_n = np.roll(inside, -1)
        pts = []
        for k in range(len(out)):
            if inside[k]:
                pts.append(out[k])
            if inside[k] != in_n[k]:
                t = s[k] / (s[k] - s_n[k])
                pts.append(out[k] + t * (nxt[k] - out[k]))
        out = np.asarray(pts) if pts else np.zeros((0, 2))
    return out


def clip_segments(a: np.ndarray, b: np.ndarray, box: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Clip segments ``a[i] -> b[i]`` to the box (Liang-Barsky); returns the kept (a, b)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    d = b - a
    t0 = np.zeros(len(a))
    t1 = np.ones(len(a))
    keep = np.ones(len(a), dtype=bool)
    for axis in (0, 1):
        for p, q in ((-d[:, axis], a[:, axis]), (d[:, axis], box[axis] - a[:, axis])):
            par = p == 0
            keep &= ~(par & (q < 0))
            r = q / np.where(par, 1.0, p)
            t0 = np.where(p < 0, np.maximum(t0, r), t0)
            t1 = np.where(p > 0, np.minimum(t1, r), t1)
    keep &= t1 - t0 > 1e-12
    return a[keep] + t0[keep, None] * d[keep], a[keep] + t1[keep, None] * d[keep]


_SHIFTS = np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)], dtype=float)


def periodic_polygons(
    polygons: Sequence[np.ndarray], box: ArrayLike, periodic: bool = True
) -> tuple[list[np.ndarray], np.ndarray]:
    """Cells as drawable polygons: whole, or their periodic images clipped to the box.

    Returns
    -------
    pieces : list of (n, 2) arrays
    owner : ndarray of int, the cell of each piece
    """
    box = np.asarray(box, dtype=float)
    if not periodic:
        return [np.asarray(p) for p in polygons], np.arange(len(polygons))
    pieces, owner = [], []
    for c, p in enumerate(polygons):
        lo, hi = p.min(axis=0), p.max(axis=0)
        for s in _SHIFTS:
            off = s * box
            plo, phi = lo + off, hi + off
            if np.any(phi <= 0) or np.any(plo >= box):
                continue
            q = p + off
            if np.all(plo >= 0) and np.all(phi <= box):
                pieces.append(q)
            else:
                q = clip_polygon(q, box)
                if len(q) < 3:
                    continue
                pieces.append(q)
            owner.append(c)
    return pieces, np.asarray(owner, dtype=np.int64)


def periodic_segments(
    a: ArrayLike, b: ArrayLike, box: ArrayLike, periodic: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Segments and their periodic images clipped to the box, as ``(start, end)`` arrays."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    if not periodic:
        return a, b
    box = np.asarray(box, dtype=float)
    offs = _SHIFTS * box
    aa = (a[None, :, :] + offs[:, None, :]).reshape(-1, 2)
    bb = (b[None, :, :] + offs[:, None, :]).reshape(-1, 2)
    return clip_segments(aa, bb, box)


def _cell_segments(tissue, cells=None):
    """Edges (of ``cells`` only, or all) as minimum-image segments from the first vertex."""
    x, box = tissue.vertices, tissue.box
    if cells is None:
        e = tissue.edges
        u, v = e[:, 0], e[:, 1]
    else:
        u = np.concatenate([np.asarray(tissue.cells[c]) for c in cells])
        v = np.concatenate([np.roll(np.asarray(tissue.cells[c]), -1) for c in cells])
    a = x[u]
    return a, a + minimum_image(x[v] - x[u], box)


def shrinking_edge(
    tissue: Tissue, roles: Mapping[str, int], signed_length: float | None = None
) -> tuple[str, np.ndarray] | tuple[str, np.ndarray, np.ndarray] | None:
    """The transition's edge in this state: ``("edge", a, b)`` or ``("vertex", p)`` or None.

    Before the flip (``signed_length < 0``) the edge shared by E1 and E2, after it the edge
    shared by S1 and S2, at the flip the vertex shared by all four cells.
    """
    if not roles:
        return None
    pairs = [(roles["E1"], roles["E2"]), (roles["S1"], roles["S2"])]
    if signed_length is not None and signed_length > 0:
        pairs = pairs[::-1]
    if signed_length is None or signed_length != 0:
        for i, j in pairs:
            try:
                k = tissue.edge(i, j)
            except ValueError:
                continue
            u, v = tissue.edges[k]
            x = tissue.vertices
            return ("edge", x[u], x[u] + minimum_image(x[v] - x[u], tissue.box))
    common = None
    for c in roles.values():
        s = set(np.asarray(tissue.cells[c]).tolist())
        common = s if common is None else common & s
    if common:
        return ("vertex", tissue.vertices[min(common)])
    return None


# ----------------------------------------------------------------------------- sources
def load_snapshot(
    source: str | os.PathLike[str] | tio.Snapshot | Tissue,
    *,
    model: VertexModel | None = None,
    roles: Mapping[str, int] | None = None,
    **read_options: Any,
) -> tio.Snapshot:
    """A :class:`~intercalate.io.Snapshot` from a file, a Snapshot, or a Tissue."""
    from ..tissue import Tissue

    if isinstance(source, tio.Snapshot):
        return source
    if isinstance(source, Tissue):
        mesh = tio.to_meshio(source, model=model, roles=roles)
        return tio.from_meshio(mesh, source="<tissue>", validate=False)
    if isinstance(source, (str, os.PathLike)):
        return tio.read_snapshot(source, **read_options)
    raise TypeError(f"cannot render a {type(source).__name__}: give a file, Snapshot or Tissue")


def save_png(path: str | os.PathLike[str], image: np.ndarray) -> str:
    """Write an RGB(A) uint8 array to PNG (Pillow)."""
    from PIL import Image

    path = os.fspath(path)
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    Image.fromarray(np.ascontiguousarray(image)).save(path)
    return path


# ----------------------------------------------------------------------------- scene
class TissueScene:
    """An off-screen pyvista plotter kept open to draw many snapshots (e.g. movie frames).

    Parameters
    ----------
    size : (width, height)
    backend : str, optional
        Force a window backend (see :mod:`intercalate.render.backend`).
    """

    def __init__(self, size=(800, 800), *, backend: str | None = None):
        ensure_offscreen(backend)
        import pyvista as pv

        self.size = (int(size[0]), int(size[1]))
        if min(self.size) < 16:
            raise ValueError(f"image size must be at least 16 x 16 pixels, got {self.size}")
        self._pv = pv
        self.plotter = pv.Plotter(off_screen=True, window_size=list(self.size))

    def close(self) -> None:
        """Close the plotter (idempotent; also on leaving a ``with`` block)."""
        if self.plotter is not None:
            self.plotter.close()
            self.plotter = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------------
    def draw(
        self,
        snapshot: str | os.PathLike[str] | tio.Snapshot | Tissue,
        style: Style | None = None,
        **overrides: Any,
    ) -> np.ndarray:
        """Draw one snapshot; returns the RGB image, shape (height, width, 3), uint8."""
        pv = self._pv
        style = replace(style or Style(), **overrides) if overrides else (style or Style())
        if tuple(style.size) != self.size:
            style = replace(style, size=self.size)
        snap = load_snapshot(snapshot)
        t = snap.tissue
        box = t.box
        w, h = self.size
        k = style.scale()
        fs = style.font_size or max(8, int(round(h / 36)))
        bar = bool(style.scalar_bar and style.color_by)
        # lines and labels get smaller when the cells are small on screen (N = 1024)
        cell_px = np.sqrt(box.prod() / t.n_cells) / self._pixel_size(box, bar, style)
        if style.edge_width is not None:
            ew = float(style.edge_width)
        else:
            ew = max(1.0, min(1.4 * k, cell_px / 16.0))
        label_fs = max(7, min(fs, int(cell_px * 0.4)))
        pl = self.plotter
        self._reset()
        pl.set_background(style.background)

        polys = t.unwrapped_polygons()
        pieces, owner = periodic_polygons(polys, box, style.periodic)
        pts = np.zeros((sum(len(p) for p in pieces), 3))
        pts[:, :2] = np.concatenate(pieces)
        sizes = np.array([len(p) for p in pieces])
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        faces = np.concatenate(
            [np.concatenate([[n], s + np.arange(n)]) for n, s in zip(sizes, starts, strict=True)]
        )
        mesh = pv.PolyData(pts, faces=faces)
        if style.color_by:
            vals = np.asarray(snap.cell_values(style.color_by), dtype=float)
            if vals.ndim > 1:
                vals = np.linalg.norm(vals, axis=1)
            mesh.cell_data[style.color_by] = vals[owner]
            label = QUANTITY_LABELS.get(style.color_by, style.color_by)
            uniq = np.unique(vals)
            is_int = style.color_by != "cell_id" and (
                style.color_by in ("neighbour_count", "role")
                or (np.all(vals == np.round(vals)) and len(uniq) <= 12)
            )
            kw = {}
            clim = style.clim
            cmap = style.cmap
            sb = dict(
                title=label,
                vertical=True,
                position_x=0.84,
                position_y=0.12,
                width=0.1,
                height=0.76,
                color="black",
                fmt="%.3g",
                n_labels=5,
                title_font_size=fs,
                label_font_size=max(7, int(fs * 0.85)),
                font_family="arial",
            )
            if style.color_by == "role":
                cmap = ROLE_PALETTE
                clim = (-0.5, 4.5)
                kw["n_colors"] = 5
                kw["annotations"] = {float(v): n for v, n in tio.ROLE_NAMES.items()}
                sb["n_labels"] = 0
            elif is_int:
                lo, hi = clim if clim is not None else (float(uniq[0]), float(uniq[-1]))
                lo, hi = int(round(lo)), int(round(hi))
                clim = (lo - 0.5, hi + 0.5)
                kw["n_colors"] = hi - lo + 1
                kw["annotations"] = {float(v): str(v) for v in range(lo, hi + 1)}
                sb["n_labels"] = 0
            elif clim is None:
                lo, hi = float(vals.min()), float(vals.max())
                if hi - lo < 1e-12:
                    lo, hi = lo - 0.5, hi + 0.5
                clim = (lo, hi)
            cell_actor = pl.add_mesh(
                mesh,
                scalars=style.color_by,
                cmap=cmap,
                clim=clim,
                preference="cell",
                lighting=False,
                show_scalar_bar=False,
                render=False,
                **kw,
            )
        else:
            pl.add_mesh(mesh, color=style.fill_color, lighting=False, render=False)

        # edges, box, roles, the shrinking edge (lifted above the faces, drawn in order)
        a, b = _cell_segments(t)
        a, b = periodic_segments(a, b, box, style.periodic)
        self._lines(a, b, 0.01, style.edge_color, ew)
        corners = np.array([[0, 0], [box[0], 0], [box[0], box[1]], [0, box[1]]], dtype=float)
        self._lines(corners, np.roll(corners, -1, axis=0), 0.015, style.box_color, 1.6 * ew)
        roles = snap.roles
        if roles and style.show_roles:
            for kind in ("S", "E"):
                cells = [roles[kind + "1"], roles[kind + "2"]]
                a, b = _cell_segments(t, cells)
                a, b = periodic_segments(a, b, box, style.periodic)
                self._lines(a, b, 0.02, style.role_colors[kind], 2.4 * ew)
        if roles and style.show_edge:
            hl = shrinking_edge(t, roles, snap.signed_length)
            if hl is not None and hl[0] == "edge":
                a, b = periodic_segments(hl[1], hl[2], box, style.periodic)
                self._lines(a, b, 0.03, style.highlight_color, 4.0 * ew)
            elif hl is not None:
                p = np.array(hl[1], dtype=float)[None, :] + _SHIFTS * box
                if style.periodic:
                    p = p[np.all((p >= 0) & (p <= box), axis=1)]
                p3 = np.zeros((len(p), 3))
                p3[:, :2] = p
                p3[:, 2] = 0.03
                pl.add_points(
                    p3,
                    color=style.highlight_color,
                    point_size=9.0 * ew,
                    render_points_as_spheres=True,
                    lighting=False,
                    render=False,
                )
        if roles and style.labels:
            cen = t.centroids()
            names = ["E1", "E2", "S1", "S2"]
            lp = np.zeros((4, 3))
            lp[:, :2] = [cen[roles[n]] for n in names]
            lp[:, 2] = 0.04
            pl.add_point_labels(
                lp,
                names,
                font_size=label_fs,
                text_color="black",
                shape=None,
                show_points=False,
                always_visible=True,
                bold=True,
                justification_horizontal="center",
                justification_vertical="center",
                font_family="arial",
                render=False,
            )
        if style.title:
            tfs = max(6, int(fs * 0.6))
            pl.add_text(
                style.title,
                position=(int(0.02 * w), int(h - 2.2 * tfs * 1.6)),
                font_size=tfs,
                color="black",
                font="arial",
                render=False,
            )
        if bar:
            pl.add_scalar_bar(mapper=cell_actor.mapper, render=False, **sb)
        self._camera(box, pts[:, :2], bar, style)
        # actors were added with render=False: without this render, screenshot() of a
        # plotter that has rendered before returns the previous frame (pyvista 0.49)
        pl.render()
        img = pl.screenshot(return_img=True)
        return np.asarray(img)[:, :, :3].copy()

    def _reset(self) -> None:
        self.plotter.clear()

    def _lines(self, a, b, z, color, width):
        if len(a) == 0:
            return
        pv = self._pv
        p = np.zeros((2 * len(a), 3))
        p[0::2, :2] = a
        p[1::2, :2] = b
        p[:, 2] = z
        self.plotter.add_mesh(
            pv.line_segments_from_points(p),
            color=color,
            line_width=width,
            lighting=False,
            render=False,
        )

    def _frame(self, box, pts, bar: bool, style: Style):
        """World units per pixel, and the region to show (lo, hi)."""
        w, h = self.size
        frac = 0.2 if bar else 0.0
        if style.periodic or pts is None:
            lo, hi = np.zeros(2), np.asarray(box, dtype=float)
        else:
            lo, hi = pts.min(axis=0), pts.max(axis=0)
        ext = (hi - lo) * (1 + 2 * style.margin)
        wa = w * (1 - frac)
        return max(ext[0] / wa, ext[1] / h), lo, hi, wa

    def _pixel_size(self, box, bar: bool, style: Style) -> float:
        return self._frame(box, None, bar, style)[0]

    def _camera(self, box, pts, bar: bool, style: Style):
        w, h = self.size
        s, lo, hi, wa = self._frame(box, pts, bar, style)
        c = 0.5 * (lo + hi)
        fx = c[0] + (w / 2 - wa / 2) * s
        cam = self.plotter.camera
        cam.parallel_projection = True
        cam.focal_point = (fx, c[1], 0.0)
        cam.position = (fx, c[1], 10.0 * float(max(box)))
        cam.up = (0.0, 1.0, 0.0)
        cam.parallel_scale = s * h / 2
        self.plotter.renderer.ResetCameraClippingRange()


def render_tissue(
    source: str | os.PathLike[str] | tio.Snapshot | Tissue,
    path: str | os.PathLike[str] | None = None,
    *,
    backend: str | None = None,
    model: VertexModel | None = None,
    roles: Mapping[str, int] | None = None,
    **style: Any,
) -> np.ndarray:
    """Render a tissue to an RGB image (and to ``path`` as PNG when given).

    Parameters
    ----------
    source : str, PathLike, Snapshot or Tissue
        A ``.vtu`` (or any polygon mesh :func:`intercalate.io.read` takes), a snapshot, or a
        tissue (exported in memory first; ``model`` and ``roles`` are then used for the
        arrays).
    path : str or PathLike, optional
        Where to write the PNG.
    **style
        Fields of :class:`Style`: ``color_by``, ``cmap``, ``clim``, ``size``, ``periodic``,
        ``labels``, ``show_roles``, ``show_edge``, ``scalar_bar``, ``title`` ...

    Returns
    -------
    ndarray, shape (height, width, 3), uint8
    """
    st = Style(**style)
    snap = load_snapshot(source, model=model, roles=roles)
    with TissueScene(st.size, backend=backend) as scene:
        img = scene.draw(snap, st)
    if path is not None:
        save_png(path, img)
    return img

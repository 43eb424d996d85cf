"""T1 barriers on a local patch of the tissue, with a check of the far field.

A T1 barrier is mostly a local relaxation (``docs/guide/locality.md``: in 64-cell tissues,
holding every vertex outside the four cells and ``k`` rings of neighbours at A raises the
barrier by 13, 5 and 1% for ``k = 1, 2, 3``; in a 4096-cell tissue by 15, 8 and 5%: ring 3
of a 64-cell tissue reaches across most of its box). This module computes the barrier on a
*patch*, a subset of the tissue's cells, so that an energy evaluation costs the patch's size
and not the tissue's:

* :func:`edge_patch`: the cells within ``rings`` rings of the four T1 cells are *free* (all
  their vertices move); the cells that touch a free vertex but are not free form the *rim*,
  whose other vertices are *held* at their positions in A. The patch is the free cells and
  the rim, in the periodic box of the tissue (each cell is unwrapped by the minimum image, as
  everywhere). Cells outside the patch keep their vertices, hence their energies, so the
  patch energy is the tissue's energy less a constant, and its gradient on the free vertices
  is the tissue's (exactly): the patch barrier *is* the barrier of the whole tissue with the
  held vertices, and everything beyond them, held at A. A patch that reaches around the box
  onto itself (small tissue, many rings) is replaced by the whole tissue.
* :func:`patch_barrier`: the full protocol of :class:`~intercalate.transition.T1Path`
  (shrink, flip, grow, the saddle search and the Hessian certification) on a patch, the held
  vertices fixed throughout (``T1Path.run(..., held=...)``, through ``State.frozen``).
* :class:`FarField`: the far-field check. Holding the rim leaves a force on it at the
  barrier state; the linear response of the whole tissue at A to that force,
  ``f . H^-1 f / 2``, estimates the patch barrier's excess over the full barrier (measured
  within a few per cent of the true excess from 3 rings on, ``benchmarks/bench_patch.py``,
  while the excess itself falls only as about ``(rings + 1.5)**-2``, the elastic far field
  of a force dipole).
* :func:`local_barrier`: by default the patch barrier less that excess (the *corrected*
  barrier, an order of magnitude closer to the full barrier), from two patches of
  successive ring counts whose corrected barriers must agree within ``rtol``; or the patch
  barrier alone once its estimated excess is within ``rtol``. Rings grow up to
  ``max_rings``; then the whole tissue is used. :class:`TissueTables` holds what the
  patches of one tissue share (its cell graph and the far-field factorisation), so that a
  patch barrier costs the patch's size.

A patch path on which an edge between two rim cells closes (a topological event that may
move a held vertex) or a relaxation fails is never trusted: the whole tissue is used. So is a
patch whose far-field estimate is not small against its barrier (``far_field_limit``): a soft
tissue near its rigidity transition, which does not respond linearly from A, and where no
two patches agree (measured at 256 cells, ``p0 = 3.84``). A path
whose outcome hangs on a decision the held rim can tip (:func:`fragile_path`) is never
returned by itself either, but larger patches are tried before the whole tissue:

* the saddle side past the four-fold point (:func:`past_four_fold`): successive patches can
  agree with each other on another branch than the whole tissue's. Measured before the
  saddle test matched a patch's states by cells (its outer rim vertices share their cells,
  so releases were compared by vertex ids, which merges and splits renumber): barriers 60%
  above the whole tissue's at 1024 cells from 3 to 10 rings, up to 98% (median 18%) at 4096,
  while the whole tissue's saddle was at the four-fold point (or C unstable) on all 390 such
  edges. Such a patch is neither returned nor compared with; the rings grow up to
  ``fragile_rings``, and a barrier needs two successive patches that are not past the
  four-fold point;
* a closed edge reopened, the saddle at the four-fold point: as accurate as any other patch
  path, so it needs only, as any path with an event (:func:`delicate_path`), a second
  patch that agrees and ends the same way.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import breadth_first_order

from . import topology as topo
from .energy import VertexModel
from .geometry import minimum_image
from .hessian import hessian
from .newton import factor_with_inertia
from .tissue import Tissue
from .transition import T1Path, T1Result

__all__ = [
    "Patch",
    "edge_patch",
    "patch_model",
    "PatchBarrier",
    "patch_barrier",
    "FarField",
    "TissueTables",
    "delicate_path",
    "fragile_path",
    "past_four_fold",
    "LocalBarrier",
    "local_barrier",
]


@dataclass(frozen=True)
class Patch:
    """The cells around one edge of a tissue that a local barrier relaxes.

    Attributes
    ----------
    tissue : Tissue
        The patch as a tissue (an open tiling, built with ``validate=False``: its outer edges
        have one cell, so it has no edge table), in the tissue's box; the whole tissue when
        ``whole``.
    vertices : ndarray of int, shape (V_p,)
        Tissue vertex of each patch vertex (increasing, so the order of ids is kept).
    cells : ndarray of int, shape (F_p,)
        Tissue cell of each patch cell (increasing).
    held : ndarray of int
        Patch vertices held at their positions (the rim's vertices on no free cell).
    edge_cells : (int, int)
        Patch cells E1, E2 that share the T1 edge (the patch's name of the edge; pass it to
        ``T1Path.run``).
    ends : (int, int)
        Patch vertices of the T1 edge (lower id first, as in ``Tissue.edges``).
    rings : int
        Rings of free cells around the four T1 cells.
    n_free_cells : int
        Free cells (rings ``0..rings``); the rim is the rest of ``cells``.
    whole : bool
        The patch would have reached around the periodic box onto itself (or covered every
        cell): it is the whole tissue, with nothing held.
    """

    tissue: Tissue
    vertices: np.ndarray
    cells: np.ndarray
    held: np.ndarray
    edge_cells: tuple[int, int]
    ends: tuple[int, int]
    rings: int
    n_free_cells: int
    whole: bool

    @property
    def n_cells(self) -> int:
        """Cells of the patch (free and rim)."""
        return len(self.cells)


def _wraps(x: np.ndarray, cells: list[np.ndarray], box: np.ndarray, start: int) -> bool:
    """Whether the open tiling ``cells`` reaches around the periodic box onto itself.

    Vertices are unwrapped from ``start`` along a breadth-first tree of the edges by the
    minimum image; the tiling wraps when some edge disagrees with that unwrapping by a box
    vector (it holds a loop around the torus) or the unwrapped vertices span a whole box
    length.
    """
    cv, _, cn, _, _ = topo.corner_arrays(cells)
    u, w = cv, cv[cn]
    n = len(x)
    graph = sp.coo_matrix((np.ones(len(u)), (u, w)), shape=(n, n)).tocsr()
    order, pred = breadth_first_order(graph, start, directed=False)
    if len(order) != len(np.unique(u)):
        return True  # not connected: the patch met itself across the box
    rest = order[1:]
    step = np.zeros((n, 2))
    step[rest] = minimum_image(x[rest] - x[pred[rest]], box)
    pos = np.full((n, 2), np.nan)
    pos[start] = x[start]
    while len(rest):  # one level of the tree at a time
        ready = ~np.isnan(pos[pred[rest], 0])
        now = rest[ready]
        pos[now] = pos[pred[now]] + step[now]
        rest = rest[~ready]
    if np.any(np.abs(pos[w] - pos[u] - minimum_image(x[w] - x[u], box)) > 1e-9 * box.max()):
        return True
    every = pos[order]
    return bool(np.any(every.max(axis=0) - every.min(axis=0) >= box))


class TissueTables:
    """What every patch of one tissue shares, built once per tissue.

    The cell graph (neighbour lists, the cells at each vertex), so that a patch costs its own
    size, and, on first use, the far-field response :class:`FarField` (one sparse
    factorisation). Pass one to :func:`edge_patch`, :func:`patch_barrier` and
    :func:`local_barrier` when computing several edges of a tissue.

    Parameters
    ----------
    tissue : Tissue
        The relaxed state A.
    model : VertexModel, optional
        Needed for ``far_field``.
    """

    def __init__(self, tissue: Tissue, model: VertexModel | None = None):
        self.tissue = tissue
        self.model = model
        self.neighbours = topo.neighbour_lists(tissue.cells)
        self.vertex_cells = topo.vertex_cells(tissue.cells, tissue.n_vertices)
        self._far: FarField | None = None
        self._energy: float | None = None

    def energy(self) -> float:
        """The model's energy of the tissue (at A), computed once."""
        if self._energy is None:
            if self.model is None:
                raise ValueError("the energy needs the model: TissueTables(tissue, model)")
            self._energy = float(self.model.energy(self.tissue))
        return self._energy

    @property
    def far_field(self) -> FarField:
        """The tissue's :class:`FarField` (built on first use)."""
        if self._far is None:
            if self.model is None:
                raise ValueError("the far field needs the model: TissueTables(tissue, model)")
            self._far = FarField(self.tissue, self.model)
        return self._far

    def rings(self, seeds: list[int], n: int) -> dict[int, int]:
        """Ring of each cell within ``n`` rings of ``seeds`` (breadth-first, as
        :func:`~intercalate.locality.cell_rings`, over those cells only)."""
        ring = {int(c): 0 for c in seeds}
        front = list(ring)
        for k in range(1, n + 1):
            nxt = []
            for c in front:
                for m in self.neighbours[c]:
                    if m not in ring:
                        ring[m] = k
                        nxt.append(m)
            front = nxt
        return ring


def edge_patch(
    tissue: Tissue,
    edge: int | tuple[int, int],
    rings: int,
    *,
    tables: TissueTables | None = None,
) -> Patch:
    """The patch of ``rings`` free rings around the T1 of ``edge``, with its held rim.

    Parameters
    ----------
    tissue : Tissue
        The relaxed state A.
    edge : int or (int, int)
        An edge index or the pair of cells sharing it.
    rings : int
        Rings of free cells around the four cells (0: the four cells alone).
    tables : TissueTables, optional
        The tissue's cell graph (built here if not given: a cost of the tissue's size).

    Returns
    -------
    Patch

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> p = edge_patch(honeycomb(12, 12), 0, 1)
    >>> p.whole, p.n_free_cells, p.n_cells, len(p.held) > 0
    (False, 14, 30, True)
    >>> edge_patch(honeycomb(4, 4), 0, 2).whole
    True
    """
    if isinstance(rings, bool) or int(rings) != rings or rings < 0:
        raise ValueError(f"rings must be an integer >= 0, got {rings!r}")
    rings = int(rings)
    tables = tables or TissueTables(tissue)
    e = tissue.resolve_edge(edge)
    a, b = (int(v) for v in tissue.edges[e])
    cells = tissue.cells
    vc = tables.vertex_cells
    near = sorted(set(vc[a]) | set(vc[b]))
    sub = topo.t1_roles([cells[c] for c in near], a, b)
    roles = {k: near[v] for k, v in sub.items()}
    four = [roles[k] for k in ("E1", "E2", "S1", "S2")]
    free_c = sorted(tables.rings(four, rings))
    free_v = np.unique(np.concatenate([cells[c] for c in free_c]))
    touch = sorted({c for v in free_v.tolist() for c in vc[v]})
    n_outer = len(touch) - len(free_c)
    pcells = np.asarray(touch, dtype=np.int64)
    pverts = np.unique(np.concatenate([cells[c] for c in touch]))
    idx = np.full(tissue.n_vertices, -1, dtype=np.int64)
    idx[pverts] = np.arange(len(pverts))
    local = [idx[cells[c]] for c in touch]
    x = tissue.vertices
    whole = (
        n_outer == 0
        or len(touch) == tissue.n_cells
        or _wraps(x[pverts], local, tissue.box, int(idx[a]))
    )
    if whole:
        return Patch(
            tissue=tissue,
            vertices=np.arange(tissue.n_vertices),
            cells=np.arange(tissue.n_cells),
            held=np.zeros(0, dtype=np.int64),
            edge_cells=(roles["E1"], roles["E2"]),
            ends=(a, b),
            rings=rings,
            n_free_cells=tissue.n_cells,
            whole=True,
        )
    cmap = {int(c): i for i, c in enumerate(touch)}
    return Patch(
        tissue=Tissue(x[pverts], local, tissue.box, validate=False),
        vertices=pverts,
        cells=pcells,
        held=idx[np.setdiff1d(pverts, free_v)],
        edge_cells=(cmap[roles["E1"]], cmap[roles["E2"]]),
        ends=(int(idx[a]), int(idx[b])),
        rings=rings,
        n_free_cells=len(free_c),
        whole=False,
    )


def patch_model(model: VertexModel, cells: np.ndarray) -> VertexModel:
    """The model restricted to some cells (per-cell parameter arrays taken at ``cells``).

    Parameters
    ----------
    model : VertexModel
    cells : ndarray of int
        Tissue cell of each patch cell.

    Returns
    -------
    VertexModel
        ``model`` itself when no parameter is per cell.
    """
    terms, changed = [], False
    for t in model.terms:
        arrays = {k: v[cells] for k, v in vars(t).items() if isinstance(v, np.ndarray)}
        changed = changed or bool(arrays)
        terms.append(dataclasses.replace(t, **arrays) if arrays else t)
    return VertexModel(terms=terms) if changed else model


@dataclass
class PatchBarrier:
    """The T1 path on one patch (:func:`patch_barrier`).

    Attributes
    ----------
    patch : Patch
    result : T1Result
        The path on the patch (energies are the patch's: the tissue's less a constant).
    barrier : float
        ``result.barrier``.
    rim_event : bool
        An edge between two rim cells closed on the path (it may have moved a held vertex).
    rim_vertices : ndarray of int, shape (k,)
        Tissue vertices of the held rim (none for the whole tissue).
    rim_forces : ndarray, shape (k, 2)
        The tissue's force on them at the barrier state, ``g(barrier) - g(A)`` of the patch
        energy (energy per length): what holding them costs.
    cpu_seconds : float
        Process time of the path (``time.process_time``).
    """

    patch: Patch
    result: T1Result
    barrier: float
    rim_event: bool
    rim_vertices: np.ndarray
    rim_forces: np.ndarray
    cpu_seconds: float

    @property
    def rim_force(self) -> float:
        """Norm of ``rim_forces``."""
        return float(np.linalg.norm(self.rim_forces))

    @property
    def ok(self) -> bool:
        """Converged, and no rim event."""
        return bool(self.result.converged and not self.rim_event)


def _barrier_index(r: T1Result) -> int:
    """Index of the barrier state in the trace."""
    en = np.asarray(r.energies) - r.u_a
    return int(np.argmin(np.abs(en - r.barrier) + np.abs(np.asarray(r.lengths) - r.barrier_length)))


def patch_barrier(
    tissue: Tissue,
    edge: int | tuple[int, int],
    rings: int,
    path: T1Path,
    *,
    tables: TissueTables | None = None,
) -> PatchBarrier:
    """The barrier of ``edge`` on its patch of ``rings`` free rings, the rim held at A.

    Parameters
    ----------
    tissue : Tissue
        The relaxed state A.
    edge : int or (int, int)
    rings : int
    path : T1Path
        The protocol (its model is the tissue's; per-cell parameters are restricted to the
        patch's cells).
    tables : TissueTables, optional
        The tissue's cell graph (:func:`edge_patch`).

    Returns
    -------
    PatchBarrier
    """
    t0 = time.process_time()
    p = edge_patch(tissue, edge, rings, tables=tables)
    if p.whole:
        r = path.run(tissue, edge)
        none = np.zeros(0, dtype=np.int64)
        return PatchBarrier(
            p, r, r.barrier, False, none, np.zeros((0, 2)), time.process_time() - t0
        )
    model = patch_model(path.model, p.cells)
    if model is not path.model:
        path = copy.copy(path)
        path.model = model
        path.minimizer = copy.copy(path.minimizer)
        path.minimizer.model = model
    r = path.run(p.tissue, p.edge_cells, held=p.held)
    rim = _rim_cells(p)
    rim_event = any(ev.kind == "merge" and set(ev.cells) <= rim for ev in r.events)
    held = p.held
    forces = np.zeros((len(held), 2))
    if len(r.states) > 1:
        s_a, s_b = r.states[0], r.states[_barrier_index(r)]
        _, g_a = path.minimizer.evaluate(s_a.x, s_a)
        _, g_b = path.minimizer.evaluate(s_b.x, s_b)
        forces = g_b[held] - g_a[held]
    return PatchBarrier(
        p, r, r.barrier, rim_event, p.vertices[held], forces, time.process_time() - t0
    )


def _rim_cells(p: Patch) -> set[int]:
    """Patch ids of the rim cells (those with a held vertex)."""
    held = set(p.held.tolist())
    return {i for i, c in enumerate(p.tissue.cells) if held.intersection(c.tolist())}


class FarField:
    """The linear response of a relaxed tissue to forces on the held rim of a patch.

    Holding the rim at A leaves a force ``f`` on the held vertices at the barrier state (the
    tissue's gradient there, minus that at A: the cells beyond the rim keep their shapes).
    Releasing them would lower the energy by about ``f . H^-1 f / 2``, ``H`` the Hessian of
    the whole tissue at A (its translations projected out): the error of the patch barrier
    to second order in ``f``, if the tissue beyond the patch responds as it does at A. One
    sparse factorisation per tissue, one solve per patch barrier.

    Parameters
    ----------
    tissue : Tissue
        The relaxed state A.
    model : VertexModel
    """

    def __init__(self, tissue: Tissue, model: VertexModel):
        h = hessian(model, tissue.vertices, topo.corner_arrays(tissue.cells), tissue.box)
        n = h.shape[0]
        scale = float(np.abs(h.diagonal()).max()) if n else 1.0
        self.n_vertices = tissue.n_vertices
        shifted = (h + 1e-9 * scale * sp.identity(n)).tocsc()
        # symmetric ordering without pivoting: half the fill of the default COLAMD, so half
        # the factorisation and solve time (0.35 s and 6 ms at 4096 cells, against 0.80 s
        # and 12 ms); a general factor where that breaks down
        lu, _ = factor_with_inertia(shifted)
        self._lu = lu if lu is not None else spla.splu(shifted)

    def energy(self, vertices: np.ndarray, forces: np.ndarray) -> float:
        """``f . H^-1 f / 2`` for forces ``forces`` (shape (k, 2)) on tissue ``vertices``.

        Returns
        -------
        float
            Energy; ``inf`` where the solve is not finite (a floppy tissue's zero modes).
        """
        f = np.zeros((self.n_vertices, 2))
        np.add.at(f, np.asarray(vertices, dtype=np.int64), forces)
        f -= f.mean(axis=0)  # no net force: orthogonal to the translations
        u = self._lu.solve(f.ravel())
        out = 0.5 * float(f.ravel() @ u)
        return out if np.isfinite(out) and out >= 0 else float("inf")


@dataclass
class LocalBarrier:
    """A T1 barrier from patches, with its far-field check (:func:`local_barrier`).

    Attributes
    ----------
    barrier : float
        The barrier: the corrected barrier of the larger of the two patches compared
        (``correct=True``), the patch barrier (``correct=False``), or the whole tissue's
        (``whole``).
    error : float
        Its estimated error: ``|corrected(R) - corrected(R - 1)|`` (``correct=True``), the
        far-field excess (``correct=False``), 0 for the whole tissue.
    raw : float
        The patch barrier of ``rings`` (the rim held at A: above the full barrier by about
        ``raw - corrected``), or the whole tissue's.
    corrected : float
        ``raw`` less the far-field excess (:class:`FarField`).
    trusted : bool
        Converged, no rim event, ``error <= rtol * barrier`` (or below ``10 * ftol``), and the
        path's saddle side not past the four-fold point (or the whole tissue).
    rings : int
        Free rings of the patch that gave ``raw`` (the last one tried when ``whole``).
    whole : bool
        The barrier is that of the whole tissue (a patch wrapped, or no patch up to
        ``max_rings`` was trusted).
    converged : bool
    n_cells : int
        Cells of the patch (of the tissue when ``whole``).
    evaluations : int
        Energy evaluations of every path tried.
    cpu_seconds : float
        Process time of every path tried and of the far-field solves.
    attempts : int
        Paths run (patches and, when ``whole`` by fallback, the whole tissue).
    reason : str
    result : T1Result or None
        The path that gave ``raw`` (on the patch: its cell ids are the patch's, see
        ``cell_map``; its energies are the patch's, the tissue's less a constant).
    cell_map : ndarray of int or None
        Tissue cell of each cell of ``result`` (``None`` when ``whole``: the tissue's own).
    """

    barrier: float
    error: float
    raw: float
    corrected: float
    trusted: bool
    rings: int
    whole: bool
    converged: bool
    n_cells: int
    evaluations: int
    cpu_seconds: float
    attempts: int
    reason: str
    result: T1Result | None = dataclasses.field(default=None, repr=False)
    cell_map: np.ndarray | None = dataclasses.field(default=None, repr=False)

    def summary(self) -> dict:
        """The attributes as a dict of plain numbers (one survey row; not ``result`` and
        ``cell_map``)."""
        return {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name not in ("result", "cell_map")
        }


def delicate_path(r: T1Result) -> bool:
    """Whether a path's outcome hangs on a topological decision: another edge closed or
    opened on the way, C lost the new edge, or the saddle side runs past the four-fold
    point."""
    return bool(r.events) or not r.c_stable or r.saddle_step not in (None, r.flip_index)


def fragile_path(r: T1Result) -> bool:
    """Whether a patch path's barrier hangs on a decision a held rim can tip: an edge that
    closed reopened (a split), or the saddle side runs past the four-fold point
    (:func:`past_four_fold`: whether a release falls into C, a discrete test). Up to the
    four-fold point the barrier is a smooth function of the far field; past it, measured,
    every patch can agree with the next on another branch than the whole tissue's
    (``benchmarks/bench_patch.py``). A C that lost the new edge is not fragile by itself: the
    barrier is then the one up to the four-fold point, as when the saddle is there.
    :func:`local_barrier` grows the patch on either kind, and never returns a patch past the
    four-fold point."""
    split = any(ev.kind == "split" for ev in r.events)
    return split or past_four_fold(r)


def past_four_fold(r: T1Result) -> bool:
    """Whether a path's saddle side runs past the four-fold point (the saddle test found the
    first state falling into C after the flip): the fragile kind on which successive patches
    were seen to agree on another branch than the whole tissue's (:func:`local_barrier`)."""
    return r.saddle_step not in (None, r.flip_index)


def _fragile_kind(r: T1Result) -> str:
    return "the saddle past the four-fold point" if past_four_fold(r) else "a closed edge reopened"


def _signature(r: T1Result) -> tuple:
    return (r.c_stable, r.saddle_step == r.flip_index, tuple(ev.kind for ev in r.events))


def _next_rings(rings: int, ratio: float, max_rings: int) -> int:
    """Rings at which an excess ``ratio`` times the tolerance falls to it, were the excess to
    fall as ``(rings + 1.5)**-2`` (the elastic far field of a force dipole, as measured)."""
    if not np.isfinite(ratio):
        return max_rings
    want = int(np.ceil((rings + 1.5) * np.sqrt(max(ratio, 1.0)) - 1.5))
    return int(min(max(want, rings + 1), max_rings))


def local_barrier(
    tissue: Tissue,
    model: VertexModel,
    edge: int | tuple[int, int],
    *,
    rings: int = 3,
    rtol: float = 1e-2,
    max_rings: int = 12,
    fragile_rings: int = 6,
    far_field_limit: float = 0.5,
    correct: bool = True,
    tables: TissueTables | None = None,
    path: T1Path | None = None,
    **options: Any,
) -> LocalBarrier:
    """The T1 barrier of ``edge`` from patches, grown until the far-field error is within ``rtol``.

    With ``correct`` (default), each patch barrier is corrected by its far-field excess
    (:class:`FarField`), and the patches of ``R - 1`` and ``R`` rings are compared, from
    ``R = rings + 1`` on: when their corrected barriers agree within ``rtol`` (and the two
    paths end the same way), the corrected barrier of ``R`` is returned, with their
    difference as its error. Without, the patch barrier itself is returned once its
    far-field excess is within ``rtol``; the rings then grow to where the excess would fall
    within it were it to fall as ``(rings + 1.5)**-2`` (the measured decay; the corrected
    barrier converges much faster, ``benchmarks/bench_patch.py``).

    Past ``max_rings``, when a patch reaches around the box, and on a rim event or a
    relaxation that failed, the whole tissue is used (then the result is exact,
    ``error = 0``). A path with another edge closing or opening (:func:`delicate_path`)
    always needs the second patch to agree. A patch path whose saddle side runs past the
    four-fold point (:func:`past_four_fold`, one kind of :func:`fragile_path`) is never
    returned nor compared with: the rings grow, up to ``fragile_rings``, then the whole
    tissue is used (successive such patches were seen to agree on another branch than the
    whole tissue's). ``reason`` names the fragile patch paths on the way (``"ok after
    fragile patch paths at ..."`` when a larger patch gave the barrier).

    Parameters
    ----------
    tissue : Tissue
        The relaxed state A.
    model : VertexModel
    edge : int or (int, int)
    rings : int, default 3
        Free rings of the first patch.
    rtol : float, default 1e-2
        Relative tolerance of the far-field error.
    max_rings : int, default 12
        Largest patch tried before the whole tissue.
    fragile_rings : int, default 6
        Largest patch tried after a patch path past the four-fold point, before the whole
        tissue (beyond 6 rings the patches tried cost about as much as the whole tissue of
        4096 cells).
    far_field_limit : float, default 0.5
        A patch whose far-field estimate exceeds this fraction of its barrier sends the edge
        to the whole tissue at once: the linear response at A does not hold there (measured
        at 256 cells: at most 0.11 of the barrier from 2 rings at ``p0 = 3.722``, 0.33 to 10
        near the rigidity transition at 3.84, where successive patches never agree and only
        cost time).
    correct : bool, default True
        Return the corrected barrier (two patches) rather than the patch barrier.
    tables : TissueTables, optional
        The tissue's cell graph and far field, built once per tissue: pass it when
        computing several edges of one tissue (built here if not given).
    path : T1Path, optional
        The protocol (its model must be ``model``), e.g. a survey's
        (``SurveySettings.path``); instead of ``options``.
    **options
        :class:`~intercalate.transition.T1Path` options (default preset when left out).

    Returns
    -------
    LocalBarrier

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> m = VertexModel(p0=3.6)
    >>> r = local_barrier(honeycomb(12, 12), m, 0, rings=1, rtol=0.1, K=4)
    >>> r.trusted, r.whole, r.rings, 0 < r.barrier < r.raw
    (True, False, 2, True)
    """
    if not (np.isfinite(rtol) and rtol > 0):
        raise ValueError(f"rtol must be positive, got {rtol}")
    if int(max_rings) != max_rings or max_rings < rings:
        raise ValueError(f"max_rings must be an integer >= rings, got {max_rings}")
    if int(fragile_rings) != fragile_rings or fragile_rings < 0:
        raise ValueError(f"fragile_rings must be an integer >= 0, got {fragile_rings}")
    if not (np.isfinite(far_field_limit) and far_field_limit > 0):
        raise ValueError(f"far_field_limit must be positive, got {far_field_limit}")
    if path is not None and options:
        raise ValueError("give a path or T1Path options, not both")
    t0 = time.process_time()
    path = T1Path(model, **options) if path is None else path
    tables = tables or TissueTables(tissue, model)
    if tables.model is None:
        tables.model = model
    evals = attempts = 0
    zero = 10.0 * path.minimizer.ftol
    R = int(rings)
    prev = None  # (corrected, signature) of the last patch
    reason = ""
    notes: list[str] = []  # the fragile patch paths on the way
    while True:
        pb = patch_barrier(tissue, edge, R, path, tables=tables)
        evals += pb.result.evaluations
        attempts += 1
        r = pb.result
        if pb.patch.whole:  # the patch path was the whole tissue's
            reason = "the patch reaches around the box: whole tissue"
            break
        fragile = fragile_path(r)
        if fragile:
            notes.append(f"{R} rings: {_fragile_kind(r)}")
        past = fragile and past_four_fold(r)
        if pb.rim_event or not r.converged or (past and R >= min(fragile_rings, max_rings)):
            why = (
                "a rim event"
                if pb.rim_event
                else "not converged"
                if not r.converged
                else "a fragile topological decision on the patch path"
            )
            seen = f"; fragile patch paths at {', '.join(notes)}" if notes else ""
            reason = f"{why} ({R} rings{seen}): whole tissue"
            break
        excess = tables.far_field.energy(pb.rim_vertices, pb.rim_forces)
        if pb.barrier > zero and not excess <= far_field_limit * pb.barrier:
            # the second-order estimate is not small: the tissue does not respond linearly
            # from A (a soft tissue near its rigidity transition); no patch will be trusted
            reason = (
                f"the far-field estimate is {excess / pb.barrier:.3g} times the patch barrier "
                f"({R} rings): a soft tissue, whole tissue"
            )
            break
        if past:  # never trusted, nor compared with: a larger patch may settle at the flip
            prev = None
            R += 1
            continue
        corrected = pb.barrier - excess
        sig = _signature(r)
        if correct:
            value = corrected
            error = abs(corrected - prev[0]) if prev is not None and prev[1] == sig else np.inf
        else:
            value, error = pb.barrier, excess
        tol = max(rtol * max(value, 0.0), zero)
        agree = prev is not None and prev[1] == sig and abs(corrected - prev[0]) <= tol
        confirmed = correct or not delicate_path(r) or agree
        if error <= tol and confirmed:
            return LocalBarrier(
                barrier=float(value),
                error=float(error),
                raw=float(pb.barrier),
                corrected=float(corrected),
                trusted=True,
                rings=R,
                whole=False,
                converged=True,
                n_cells=pb.patch.n_cells,
                evaluations=evals,
                cpu_seconds=time.process_time() - t0,
                attempts=attempts,
                reason=f"ok after fragile patch paths at {', '.join(notes)}" if notes else "ok",
                result=r,
                cell_map=pb.patch.cells,
            )
        if R >= max_rings:
            seen = f"; fragile patch paths at {', '.join(notes)}" if notes else ""
            reason = (
                f"no patch up to {max_rings} rings within rtol (last error {error:.3g}{seen}): "
                "whole tissue"
            )
            break
        prev = (corrected, sig)
        if correct or error <= tol:
            R += 1
        else:
            R = _next_rings(R, error / tol, int(max_rings))
    if not pb.patch.whole:  # every other way out of the loop: the whole tissue, exact
        r = path.run(tissue, edge)
        evals += r.evaluations
        attempts += 1
    return LocalBarrier(
        barrier=float(r.barrier),
        error=0.0,
        raw=float(r.barrier),
        corrected=float(r.barrier),
        trusted=bool(r.converged),
        rings=R,
        whole=True,
        converged=bool(r.converged),
        n_cells=tissue.n_cells,
        evaluations=evals,
        cpu_seconds=time.process_time() - t0,
        attempts=attempts,
        reason=reason if r.converged else f"{reason}; not converged: {r.reason}",
        result=r,
    )

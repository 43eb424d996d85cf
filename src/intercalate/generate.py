"""Making tissues: random points (RSA, Poisson), periodic Voronoi tessellation, honeycomb.

Boxes have area ``N`` (mean cell area 1) and aspect ratio 1 unless asked otherwise.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import QhullError, Voronoi, cKDTree

from .geometry import HEXAGON_UNIT_EDGE, minimum_image, polygon_area, wrap
from .tissue import Tissue, validate_box

if TYPE_CHECKING:  # pragma: no cover
    from numpy.typing import ArrayLike

#: Random sequential addition of disks jams at this packing fraction (2D).
RSA_JAMMING = 0.547

#: Largest tissue the generators make unless told otherwise (``max_cells=``): relaxing it
#: already takes minutes, and a mistyped count (``100000000``) should fail at once.
MAX_CELLS = 100_000


def check_cell_count(
    n_cells: object, *, minimum: int = 1, max_cells: int | None = MAX_CELLS
) -> int:
    """``n_cells`` as an int, or a ValueError naming the problem.

    Refuses non-integers (``2.5``, ``True``, ``"64"``), counts below ``minimum`` and counts
    above ``max_cells`` (``None`` for no cap).

    Examples
    --------
    >>> check_cell_count(64)
    64
    >>> check_cell_count(2.5)
    Traceback (most recent call last):
    ...
    ValueError: the number of cells must be a whole number, got 2.5
    """
    if isinstance(n_cells, (bool, np.bool_)) or not isinstance(n_cells, (int, np.integer)):
        if isinstance(n_cells, (float, np.floating)) and float(n_cells).is_integer():
            n_cells = int(n_cells)
        else:
            raise ValueError(f"the number of cells must be a whole number, got {n_cells!r}")
    n = int(n_cells)
    if n < minimum:
        raise ValueError(f"the number of cells must be at least {minimum}, got {n}")
    if max_cells is not None and n > max_cells:
        raise ValueError(
            f"{n} cells is more than the {max_cells} this generator makes by default "
            "(a mistyped count? relaxing such a tissue would take hours); pass max_cells= "
            "to allow it"
        )
    return n


def square_box(n_cells: int, aspect: float = 1.0) -> np.ndarray:
    """Box of area ``n_cells`` with ``Lx / Ly = aspect``, shape (2,)."""
    n_cells = check_cell_count(n_cells, max_cells=None)
    if not aspect > 0:
        raise ValueError(f"aspect must be positive, got {aspect}")
    ly = np.sqrt(n_cells / aspect)
    return np.array([aspect * ly, ly])


def poisson_points(
    n: int, box: ArrayLike, seed: int | np.random.Generator | None = None
) -> np.ndarray:
    """``n`` independent uniform random points in the box, shape (n, 2)."""
    box = validate_box(box)
    rng = np.random.default_rng(seed)
    return rng.random((n, 2)) * box


@njit(cache=True)
def _rsa_place(cand, pts, k, n, box, d2, bins, head, nxt):
    """Add the candidates ``cand`` in turn to the ``k`` disks of ``pts`` where they overlap
    none (squared minimum-image distance ``>= d2`` to each, as in :func:`rsa_points`), with
    the cell list ``head`` / ``nxt`` (first disk of each bin, next disk of the same bin);
    stops at ``n`` disks. Returns ``(k, candidates used)``."""
    nb0, nb1 = bins[0], bins[1]
    used = 0
    for j in range(cand.shape[0]):
        used += 1
        cx, cy = cand[j, 0], cand[j, 1]
        bx = int(np.floor(cx / box[0] * nb0)) % nb0
        by = int(np.floor(cy / box[1] * nb1)) % nb1
        free = True
        for ddx in range(-1, 2):
            for ddy in range(-1, 2):
                i = head[((bx + ddx) % nb0) * nb1 + (by + ddy) % nb1]
                while free and i >= 0:
                    dx = pts[i, 0] - cx
                    dy = pts[i, 1] - cy
                    dx = dx - box[0] * np.round(dx / box[0])
                    dy = dy - box[1] * np.round(dy / box[1])
                    if dx * dx + dy * dy < d2:
                        free = False
                    i = nxt[i]
        if free:
            pts[k, 0] = cx
            pts[k, 1] = cy
            b = bx * nb1 + by
            nxt[k] = head[b]
            head[b] = k
            k += 1
            if k == n:
                break
    return k, used


def rsa_points(
    n: int,
    box: ArrayLike,
    packing_fraction: float = 0.5,
    seed: int | np.random.Generator | None = None,
    max_attempts: int | None = None,
) -> np.ndarray:
    """Random sequential addition of ``n`` hard disks in a periodic box.

    Disk centres are added one at a time at uniform random positions and kept only when the
    disk overlaps no earlier one. The disk radius follows from the packing fraction:
    ``n * pi * r**2 = packing_fraction * Lx * Ly``.

    Parameters
    ----------
    n : int
        Number of points.
    box : array_like, shape (2,)
    packing_fraction : float, default 0.5
        Between 0 and the RSA jamming limit 0.547.
    seed : int or Generator, optional
    max_attempts : int, optional
        Give up after this many trial positions (default ``2000 * n``).

    Returns
    -------
    ndarray, shape (n, 2)
    """
    box = validate_box(box)
    n = check_cell_count(n, max_cells=None)
    if not 0 <= packing_fraction < RSA_JAMMING:
        raise ValueError(
            f"packing_fraction must be in [0, {RSA_JAMMING}) (RSA jams at {RSA_JAMMING}), "
            f"got {packing_fraction}"
        )
    rng = np.random.default_rng(seed)
    r = np.sqrt(packing_fraction * box.prod() / (n * np.pi))
    d2 = (2 * r) ** 2
    pts = np.empty((n, 2))
    k = 0
    attempts = 0
    limit = max_attempts if max_attempts is not None else 2000 * n
    # a cell list of bins a little wider than a disk diameter (at least 3 a side): a disk
    # overlapping the candidate is in its bin or the 8 around it, so the test is the scan of
    # every disk's, in O(1) a candidate (compiled: _rsa_place)
    bins = np.floor(box / (2 * r * (1 + 1e-6))).astype(np.int64) if r > 0 else np.zeros(2, int)
    if np.all(bins >= 3):
        head = np.full(int(bins.prod()), -1, dtype=np.int64)
        nxt = np.full(n, -1, dtype=np.int64)
    while k < n:
        cand = rng.random((64, 2)) * box
        if np.all(bins >= 3):
            k, used = _rsa_place(cand, pts, k, n, box, d2, bins, head, nxt)
            attempts += used
        else:
            for c in cand:
                attempts += 1
                if k == 0 or np.min(np.sum(minimum_image(pts[:k] - c, box) ** 2, axis=1)) >= d2:
                    pts[k] = c
                    k += 1
                    if k == n:
                        break
        if attempts > limit and k < n:
            raise ValueError(
                f"random sequential addition placed only {k} of {n} disks in {attempts} "
                f"attempts at packing fraction {packing_fraction}; use a lower one"
            )
    return pts


def periodic_voronoi(points: ArrayLike, box: ArrayLike, *, merge_tol: float = 1e-9) -> Tissue:
    """Periodic Voronoi tessellation of points in a box, as a :class:`Tissue`.

    Cell ``i`` is the Voronoi cell of ``points[i]``. Periodic images of the points are added
    around the box so that every cell of the central copy is bounded; Voronoi vertices that
    coincide (to ``merge_tol`` times the mean cell size) are merged, so that co-circular
    points (a square lattice, say) give a four-fold vertex instead of a zero-length edge.

    Raises
    ------
    ValueError
        For fewer than 2 points, non-finite or coincident points.
    """
    box = validate_box(box)
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must have shape (N, 2), got {p.shape}")
    n = len(p)
    if n < 2:
        raise ValueError(f"a periodic Voronoi tissue needs at least 2 points, got {n}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite")
    p = wrap(p, box)
    scale = np.sqrt(box.prod() / n)
    tree = cKDTree(p, boxsize=box * (1 + 1e-15))
    close = tree.query_pairs(r=1e-9 * scale, output_type="ndarray")
    if len(close):
        i, j = close[0]
        raise ValueError(f"points {i} and {j} coincide: their Voronoi cell would be empty")
    reps = 1 if n >= 16 else 2
    shifts = np.array(
        [
            (i, j)
            for i in range(-reps, reps + 1)
            for j in range(-reps, reps + 1)
            if (i, j) != (0, 0)
        ],
        dtype=float,
    )
    allp = np.concatenate([p] + [p + s * box for s in shifts])
    try:
        vor = Voronoi(allp, qhull_options="Qbb Qc Qz")
    except QhullError as exc:  # pragma: no cover - qhull refuses only truly degenerate input
        raise ValueError(f"Voronoi tessellation failed on these points: {exc}") from exc
    regions, coords = [], []
    count = 0
    for i in range(n):
        reg = vor.regions[vor.point_region[i]]
        if -1 in reg or len(reg) < 3:
            raise ValueError(f"the Voronoi cell of point {i} is unbounded: too few images")
        xy = vor.vertices[reg]
        if polygon_area(xy) < 0:
            reg = reg[::-1]
            xy = xy[::-1]
        regions.append(count + np.arange(len(reg)))
        count += len(reg)
        coords.append(xy)
    flat = wrap(np.concatenate(coords), box)
    # cluster coincident vertices (periodic), union-find by connected components
    tree = cKDTree(flat, boxsize=box * (1 + 1e-15))
    pairs = tree.query_pairs(r=merge_tol * scale, output_type="ndarray")
    m = len(flat)
    graph = (
        coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
        if len(pairs)
        else coo_matrix((m, m))
    )
    _, label = connected_components(graph, directed=False)
    # representative coordinate: first member of each cluster
    first = np.full(label.max() + 1, -1)
    for k in range(m - 1, -1, -1):
        first[label[k]] = k
    verts = flat[first]
    cells = []
    for reg in regions:
        ids = label[reg]
        keep = ids != np.roll(ids, 1)
        ids = ids[keep]
        if len(ids) < 3:
            raise ValueError("a Voronoi cell degenerated to fewer than 3 vertices")
        if len(np.unique(ids)) != len(ids):
            raise ValueError(
                f"the Voronoi cell of point {len(cells)} touches its own periodic image at a "
                f"vertex: the box is too small for {n} cells (use at least 4 cells)"
            )
        cells.append(ids)
    try:
        return Tissue(verts, cells, box)
    except ValueError as exc:
        raise ValueError(
            f"the periodic Voronoi tessellation is not a valid tiling ({exc}); the box may be "
            "too small for minimum-image edges"
        ) from exc


def voronoi_tissue(
    n_cells: int,
    seed: int | np.random.Generator | None = None,
    method: str = "rsa",
    *,
    packing_fraction: float = 0.5,
    aspect: float = 1.0,
    max_cells: int | None = MAX_CELLS,
) -> Tissue:
    """A random periodic Voronoi tissue of ``n_cells`` cells with mean area 1.

    Parameters
    ----------
    n_cells : int
        Number of cells (at least 2).
    seed : int or Generator, optional
        Seed for the random points (the same seed gives the same tissue).
    method : {"rsa", "poisson"}
        Random sequential addition of hard disks, or uniform random points.
    packing_fraction : float, default 0.5
        Disk packing fraction for ``"rsa"``.
    aspect : float, default 1
        ``Lx / Ly`` of the box.
    max_cells : int or None, default :data:`MAX_CELLS`
        Refuse larger tissues (``None``: no cap).

    Raises
    ------
    ValueError
        For a count that is not a whole number >= 2 or is above ``max_cells``, an unknown
        method or a packing fraction outside ``[0, RSA_JAMMING)``.
    """
    n_cells = check_cell_count(n_cells, minimum=2, max_cells=max_cells)
    box = square_box(n_cells, aspect)
    if method == "rsa":
        pts = rsa_points(n_cells, box, packing_fraction, seed)
    elif method == "poisson":
        pts = poisson_points(n_cells, box, seed)
    else:
        raise ValueError(f"method must be 'rsa' or 'poisson', got {method!r}")
    return periodic_voronoi(pts, box)


def honeycomb(nx: int, ny: int, area: float = 1.0) -> Tissue:
    """A perfect honeycomb of ``nx * ny`` regular hexagons of the given area.

    Hexagons are pointy-topped: columns ``nx`` along x, rows ``ny`` along y (``ny`` even so
    that the lattice is periodic). Box ``(nx * sqrt(3) * l, ny * 1.5 * l)`` with ``l`` the
    hexagon edge (0.6204 for unit area).
    """
    nx = check_cell_count(nx, max_cells=None)
    ny = check_cell_count(ny, max_cells=None)
    if nx < 1 or ny < 2 or ny % 2:
        raise ValueError(f"honeycomb needs nx >= 1 and an even ny >= 2, got nx={nx}, ny={ny}")
    if not area > 0:
        raise ValueError(f"area must be positive, got {area}")
    edge = HEXAGON_UNIT_EDGE * np.sqrt(area)
    a = np.sqrt(3.0) * edge
    box = np.array([nx * a, ny * 1.5 * edge])
    j, i = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    pts = np.column_stack(
        [(a * (i + 0.5 * (j % 2) + 0.25)).ravel(), (1.5 * edge * (j + 0.5)).ravel()]
    )
    return periodic_voronoi(pts, box)


def honeycomb_shape(n_cells: int) -> tuple[int, int]:
    """The most nearly square ``(nx, ny)`` honeycomb of exactly ``n_cells`` cells.

    ``ny`` must be even for the lattice to be periodic, so odd counts (and a few others)
    have no honeycomb: a ValueError names the nearest counts that do.

    Examples
    --------
    >>> honeycomb_shape(64)
    (8, 8)
    >>> honeycomb_shape(15)
    Traceback (most recent call last):
    ...
    ValueError: no periodic honeycomb has 15 cells (nx * ny with an even ny); nearest: 14 or 16
    """
    n = check_cell_count(n_cells, minimum=2)

    def shape(m: int) -> tuple[int, int] | None:
        best = None
        for ny in range(2, m + 1, 2):
            if m % ny == 0:
                nx = m // ny
                if best is None or abs(nx - ny) < abs(best[0] - best[1]):
                    best = (nx, ny)
        return best

    nx = max(1, int(round(np.sqrt(n))))
    if n % nx == 0 and (n // nx) % 2 == 0:
        return nx, n // nx  # the rule surveys have always used, where it applies
    found = shape(n)
    if found is not None:
        return found
    below = next(m for m in range(n - 1, 1, -1) if shape(m))
    above = next(m for m in range(n + 1, 2 * n + 3) if shape(m))
    raise ValueError(
        f"no periodic honeycomb has {n} cells (nx * ny with an even ny); "
        f"nearest: {below} or {above}"
    )

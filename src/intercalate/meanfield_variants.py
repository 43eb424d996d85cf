"""Variants of the four-cell mean field, to see which (if any) gives the simulated barrier.

The paper's mean field (:mod:`intercalate.meanfield`) pins every vertex of the four cells
except the two of the T1 edge. The text leaves room for other readings; each is a function
of ``Q_S`` (even split on the end cells, the shared cells hexagons, as ``du_mf``) here:

``pinned``
    The paper's: :func:`intercalate.meanfield.du_mf`.
``pinned_unit_area``
    Pinned, each cell starting as the unit-area regular polygon (``start="unit_area"``).
``perimeter_only``
    Pinned, with the area terms dropped: the areas taken as relaxed to their preferred
    value, only the perimeters paying (:func:`perimeter_only_barrier`).
``outer_free``
    The four cells alone, every vertex free except that the T1 edge is held at each length
    (:func:`free_cluster_barrier`): the start is the relaxed cluster, the edge shrinks from
    its relaxed length to the four-fold vertex. Vertices where the starting polygons meet
    are one vertex (for four hexagons the cluster is connected; otherwise only the T1
    vertices are shared).
``hexagonal_environment``
    The four cells embedded in a relaxed honeycomb (``Q_S = 0`` only, :func:`honeycomb_barrier`):
    the full T1 path, and the restricted relaxations of :mod:`intercalate.locality`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import topology as topo
from .energy import VertexModel, energy_and_gradient
from .meanfield import DEFAULT_KAPPA, DEFAULT_P0, FourCellCluster, cluster_for_qs

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Iterable, Sequence

__all__ = [
    "cluster_mesh",
    "free_cluster_barrier",
    "perimeter_only_barrier",
    "honeycomb_barrier",
    "variant_table",
]

_BIG_BOX = np.array([1.0e4, 1.0e4])  # a box no cluster edge wraps in


def cluster_mesh(
    cluster: FourCellCluster, tol: float = 1e-9
) -> tuple[np.ndarray, list[np.ndarray], int, int]:
    """The starting cluster as shared vertices and cells.

    Returns
    -------
    x : ndarray, shape (V, 2)
        Vertex positions (coincident polygon corners merged).
    cells : list of int arrays
        ``shared1, shared2, end1, end2`` counter-clockwise.
    a, b : int
        The T1 edge's vertices (``(0, -L/2)`` and ``(0, +L/2)``).
    """
    polys = cluster.polygons(cluster.edge)
    pts: list[np.ndarray] = []
    cells = []
    for role in ("shared1", "shared2", "end1", "end2"):
        ids = []
        for p in polys[role]:
            hit = [i for i, q in enumerate(pts) if np.hypot(*(q - p)) < tol]
            if hit:
                ids.append(hit[0])
            else:
                pts.append(np.asarray(p, float))
                ids.append(len(pts) - 1)
        cells.append(np.asarray(ids, dtype=np.int64))
    x = np.asarray(pts)
    half = 0.5 * cluster.edge
    a = int(np.argmin(np.hypot(x[:, 0], x[:, 1] + half)))
    b = int(np.argmin(np.hypot(x[:, 0], x[:, 1] - half)))
    return x, cells, a, b


def _relax(model, x0, cells, held=(), gtol=1e-10):
    """Minimise the cluster's energy with the ``held`` vertices fixed (exact-Hessian Newton).

    The cluster alone is invariant under rigid motions, so holding the T1 edge's two
    vertices at ``(0, -+l/2)`` fixes only those and the edge's length.
    """
    from scipy.optimize import minimize

    from .hessian import hessian

    corners = topo.corner_arrays(cells)
    live = np.unique(np.concatenate(cells))
    free = np.array([v for v in live if v not in set(held)], dtype=np.int64)
    dof = np.column_stack([2 * free, 2 * free + 1]).ravel()

    def unpack(z):
        x = x0.copy()
        x[free] = z.reshape(-1, 2)
        return x

    def fg(z):
        e, g = energy_and_gradient(model, unpack(z), corners, _BIG_BOX)
        return e, g[free].ravel()

    def hess(z):
        return hessian(model, unpack(z), corners, _BIG_BOX).toarray()[np.ix_(dof, dof)]

    res = minimize(
        fg, x0[free].ravel(), jac=True, hess=hess, method="trust-exact", options={"gtol": gtol}
    )
    return float(res.fun), unpack(res.x), float(np.abs(res.jac).max())


def free_cluster_barrier(
    cluster: FourCellCluster,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    K: int = 40,
) -> tuple[float, np.ndarray, np.ndarray, float]:
    """Barrier of the four cells alone with every vertex but the T1 edge's free.

    Parameters
    ----------
    cluster : FourCellCluster
    kappa, p0 : float
    K : int, default 40
        Steps of the edge from its relaxed length to 0.

    Returns
    -------
    barrier : float
        ``max(E(l)) - E(A)`` over the shrink path, four-fold state included.
    lengths, energies : ndarray, shape (K + 1,)
    max_force : float
        Largest gradient component over the relaxations (convergence check).

    Examples
    --------
    >>> b, _, _, f = free_cluster_barrier(FourCellCluster(), K=8)
    >>> bool(0 < b < 0.1), bool(f < 1e-8)
    (True, True)
    """
    model = VertexModel(kappa, p0)
    x, cells, a, b = cluster_mesh(cluster)
    e_a, x, f_a = _relax(model, x, cells)
    d = x[b] - x[a]
    L = float(np.hypot(*d))
    # rigid motion: the relaxed edge back onto the y axis, centred on the origin
    c, s = d[1] / L, d[0] / L
    rot = np.array([[c, -s], [s, c]])
    x = (x - 0.5 * (x[a] + x[b])) @ rot.T
    lengths, energies, fmax = [L], [e_a], f_a
    for k in range(1, int(K)):
        lk = L * (1.0 - k / K)
        x = x.copy()
        x[a], x[b] = (0.0, -0.5 * lk), (0.0, 0.5 * lk)
        e, x, f = _relax(model, x, cells, held=(a, b))
        lengths.append(lk)
        energies.append(e)
        fmax = max(fmax, f)
    x = x.copy()
    x[a] = (0.0, 0.0)
    merged = topo.merge_edge(cells, a, b)
    e, _, f = _relax(model, x, merged, held=(a,))
    lengths.append(0.0)
    energies.append(e)
    fmax = max(fmax, f)
    en = np.asarray(energies)
    return float(en.max() - en[0]), np.asarray(lengths), en, fmax


def perimeter_only_barrier(
    cluster: FourCellCluster, kappa: float = DEFAULT_KAPPA, p0: float = DEFAULT_P0
) -> float:
    """Pinned barrier with only the perimeter terms: ``max kappa sum (p - p0)**2`` change.

    Examples
    --------
    >>> round(perimeter_only_barrier(FourCellCluster()), 4)
    0.4179
    """
    grid = np.linspace(0.0, cluster.edge, 1025)
    _, p = cluster.shapes(grid)
    u = (kappa * (p - p0) ** 2).sum(axis=-1)
    return float(u.max() - u[-1])


def honeycomb_barrier(
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    n: int = 8,
    accuracy: str = "default",
    levels: Sequence[str | int | None] = ("edge", 0, 1, 2, 3, None),
) -> dict:
    """T1 barrier of one edge of a relaxed ``n x n`` honeycomb (the hexagonal environment).

    Returns
    -------
    dict
        ``barrier`` (the full path's saddle barrier), ``shrink_barrier`` (its maximum up to
        the four-fold state), ``converged``, and ``barrier_<level>`` for the restricted
        relaxations (:func:`intercalate.locality.restricted_barrier`).
    """
    from .generate import honeycomb
    from .locality import edge_locality
    from .presets import PRESETS

    t = honeycomb(n, n)
    model = VertexModel(kappa, p0)
    acc = PRESETS[accuracy]
    return edge_locality(t, model, 0, acc.t1_path(model), levels=levels)


def variant_table(
    q_values: Iterable[int] = (-2, -1, 0, 1, 2),
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    K: int = 20,
) -> dict:
    """Every cluster variant's barrier for each ``Q_S``: ``{variant: {Q_S: barrier}}``.

    ``K``: steps of the free cluster's path (:func:`free_cluster_barrier`).
    """
    from .meanfield import du_mf

    out = {"pinned": {}, "pinned_unit_area": {}, "perimeter_only": {}, "outer_free": {}}
    for q in q_values:
        c = cluster_for_qs(int(q))
        out["pinned"][q] = float(du_mf(q, kappa, p0))
        out["pinned_unit_area"][q] = float(du_mf(q, kappa, p0, start="unit_area"))
        out["perimeter_only"][q] = perimeter_only_barrier(c, kappa, p0)
        out["outer_free"][q] = free_cluster_barrier(c, kappa, p0, K=K)[0]
    return out

"""The exact Hessian of the vertex-model energy, sparse, and its lowest eigenvalues.

Every energy term is a function of one cell's area ``A`` and perimeter ``P``,
``u = ka (A - a0)**2 + kp (P - p0)**2 + lam P`` (:meth:`VertexModel.quadratic_form`, per-cell
coefficients), so the Hessian with respect to the vertex positions is, cell by cell::

    d2u = 2 ka gA gA^T + 2 kp gP gP^T + u_A d2A + u_P d2P

with ``u_A = 2 ka (A - a0)``, ``u_P = 2 kp (P - p0) + lam``, ``gA``, ``gP`` the gradients of
the cell's area and perimeter. At a corner with incoming edge ``d_prev`` and outgoing ``d``,
``gA = (s_y, -s_x)/2`` with ``s = d_prev + d`` and ``gP = t_prev - t`` (unit tangents).
``d2A`` couples consecutive vertices ``i -> j`` with ``d(dA/dx_i)/dy_j = 1/2`` and
``d(dA/dy_i)/dx_j = -1/2``; each edge of length ``l`` adds ``M = (I - t t^T)/l`` to the
``(i, i)`` and ``(j, j)`` blocks of ``d2P`` and ``-M`` to ``(i, j)`` and ``(j, i)``. Edge
vectors are minimum images, so the periodic box needs nothing else, and a merged multi-fold
vertex is just a vertex that belongs to more cells.

Coordinates are ordered ``(x_0, y_0, x_1, y_1, ...)``: the matrix has shape ``(2V, 2V)``.

:func:`reduced_hessian` carries it into the minimiser's coordinates ``z`` (free vertices, the
midpoint ``m`` and ``h*phi`` of a constrained edge) by the chain rule,
``H_z = J^T H J + sum_i g_i d2x_i/dz2``; the second term is non-zero only for the angle
coordinate: ``d2x_{a,b}/ds2 = +-(l / 2 h**2) (cos phi, sin phi)``.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from .energy import VertexModel, cell_geometry

if TYPE_CHECKING:  # pragma: no cover
    from .workstate import Coordinates

__all__ = [
    "DENSE_EIGEN_BELOW",
    "HessianAssembler",
    "assembler_for",
    "hessian",
    "reduced_hessian",
    "translation_modes",
    "lowest_eigenvalues",
]


class HessianAssembler:
    """Sparsity pattern of the Hessian for fixed cells, reused for every evaluation.

    Parameters
    ----------
    corners : tuple
        ``(corner_vertex, corner_cell, corner_next, corner_prev, offsets)`` from
        :func:`intercalate.topology.corner_arrays`.
    n_vertices : int
        Number of vertex slots ``V`` (unused slots give empty rows).

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> t = honeycomb(2, 2)
    >>> h = HessianAssembler(t._corners, t.n_vertices)
    >>> h.matrix(VertexModel(), t.vertices, t.box).shape
    (16, 16)
    """

    def __init__(self, corners, n_vertices: int):
        cv, cc, cn, cp, off = corners
        self.corners = corners
        self.n = 2 * int(n_vertices)
        nc = len(cv)
        rep = np.diff(off)[cc]
        k = np.repeat(np.arange(nc), rep)
        starts = np.cumsum(rep) - rep
        pos = np.arange(len(k)) - np.repeat(starts, rep)
        lcorner = off[cc[k]] + pos
        self._k, self._l = k, lcorner
        vi, vl = cv[k], cv[lcorner]
        # (1) rank-one terms of each cell: every pair of its corners, 2x2 blocks
        r1 = np.concatenate([2 * vi + a for a in (0, 1) for b in (0, 1)])
        c1 = np.concatenate([2 * vl + b for a in (0, 1) for b in (0, 1)])
        # (2) each corner's outgoing edge i -> j: blocks (i,i), (j,j), (i,j), (j,i)
        i, j = cv, cv[cn]
        r2, c2 = [], []
        for p, q in ((i, i), (j, j), (i, j), (j, i)):
            for a in (0, 1):
                for b in (0, 1):
                    r2.append(2 * p + a)
                    c2.append(2 * q + b)
        rows = np.concatenate([r1, *r2])
        cols = np.concatenate([c1, *c2])
        keys = rows.astype(np.int64) * self.n + cols
        uniq, self._inv = _unique_inverse(keys, self.n * self.n)
        self._rows = uniq // self.n
        self._cols = uniq % self.n
        self.indptr = np.searchsorted(self._rows, np.arange(self.n + 1)).astype(np.int64)
        self.indices = self._cols.astype(np.int64)

    def matrix(
        self,
        model: VertexModel,
        x: np.ndarray,
        box: np.ndarray,
        coeffs: tuple[np.ndarray, ...] | None = None,
    ) -> sp.csr_matrix:
        """The Hessian at positions ``x``, a ``(2V, 2V)`` CSR matrix.

        ``coeffs``: ``model.quadratic_form(F)`` broadcast to per-cell arrays (computed if
        not given).
        """
        cv, cc, cn, cp, off = self.corners
        nf = len(off) - 1
        if coeffs is None:
            coeffs = tuple(np.asarray(q, float) * np.ones(nf) for q in model.quadratic_form(nf))
        ka, a0, kp, p0, lam = coeffs
        d, length, area, perim = cell_geometry(x, self.corners, box)
        ua = 2.0 * ka * (area - a0)
        up = 2.0 * kp * (perim - p0) + lam
        t = d / length[:, None]
        s = d[cp] + d
        ga = 0.5 * np.column_stack([s[:, 1], -s[:, 0]])
        gp = t[cp] - t
        k, lc = self._k, self._l
        wa = 2.0 * ka[cc[k]]
        wp = 2.0 * kp[cc[k]]
        v1 = [wa * ga[k, a] * ga[lc, b] + wp * gp[k, a] * gp[lc, b] for a in (0, 1) for b in (0, 1)]
        # edge blocks: perimeter M = up (I - t t^T)/l and the area's antisymmetric coupling
        w = up[cc] / length
        m = [[w * (1 - t[:, 0] ** 2), -w * t[:, 0] * t[:, 1]], [None, w * (1 - t[:, 1] ** 2)]]
        m[1][0] = m[0][1]
        half = 0.5 * ua[cc]
        zero = np.zeros_like(half)
        area_ij = [[zero, half], [-half, zero]]  # d(dA/dr_i)/dr_j for j after i
        v2 = []
        for blk in ("ii", "jj", "ij", "ji"):
            for a in (0, 1):
                for b in (0, 1):
                    if blk in ("ii", "jj"):
                        v2.append(m[a][b])
                    elif blk == "ij":
                        v2.append(-m[a][b] + area_ij[a][b])
                    else:
                        v2.append(-m[a][b] + area_ij[b][a])
        vals = np.concatenate([*v1, *v2])
        data = np.bincount(self._inv, vals, minlength=len(self._rows))
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))


#: Largest number of coordinate pairs ``(2V)**2`` for which :func:`_unique_inverse` marks
#: them in a table instead of sorting (a table of 1 MB of flags).
_TABLE_LIMIT = 1 << 20


def _unique_inverse(keys: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(keys, return_inverse=True)`` for int keys in ``[0, size)``.

    The same two arrays; for ``size`` up to :data:`_TABLE_LIMIT` by a table of the keys
    present (no sort: several times faster on the small tissues of a survey).
    """
    if size > _TABLE_LIMIT:
        return np.unique(keys, return_inverse=True)
    present = np.zeros(size, dtype=bool)
    present[keys] = True
    uniq = np.flatnonzero(present)
    where = np.empty(size, dtype=np.intp)
    where[uniq] = np.arange(len(uniq))
    return uniq, where[keys]


#: The patterns of the last few cell layouts (see :func:`assembler_for`).
_PATTERNS: OrderedDict = OrderedDict()
_PATTERN_CACHE_SIZE = 4


def assembler_for(corners: tuple[np.ndarray, ...], n_vertices: int) -> HessianAssembler:
    """The :class:`HessianAssembler` of these corner arrays, built once and reused.

    The pattern (a sort of every coupled pair of coordinates) costs as much as several
    assemblies; the minimisers relax many states with the same cells (every step of a T1
    path shares its corner arrays, and every path of a survey starts from the same relaxed
    tissue in new arrays), so the last few patterns are kept, keyed by the content of the
    corner arrays (a hash, then an exact comparison) and ``n_vertices``.

    Parameters
    ----------
    corners : tuple
        Corner arrays (:func:`intercalate.topology.corner_arrays`), e.g. ``State.corners``.
    n_vertices : int
        Number of vertex slots.

    Returns
    -------
    HessianAssembler
    """
    for c, asm in _PATTERNS.values():
        if c is corners and asm.n == 2 * int(n_vertices):
            return asm
    arrays = [np.ascontiguousarray(a) for a in corners]
    key = (int(n_vertices), hash(b"".join(a.tobytes() for a in arrays)))
    got = _PATTERNS.get(key)
    if got is not None and all(np.array_equal(a, b) for a, b in zip(got[0], corners, strict=True)):
        _PATTERNS.move_to_end(key)
        return got[1]
    asm = HessianAssembler(corners, n_vertices)
    _PATTERNS[key] = (corners, asm)
    while len(_PATTERNS) > _PATTERN_CACHE_SIZE:
        _PATTERNS.popitem(last=False)
    return asm


def hessian(
    model: VertexModel, x: np.ndarray, corners: tuple[np.ndarray, ...], box: np.ndarray
) -> sp.csr_matrix:
    """Exact Hessian of the total energy with respect to vertex positions.

    Parameters
    ----------
    model : VertexModel
    x : ndarray, shape (V, 2)
    corners : tuple
        Corner arrays of the cells (:func:`intercalate.topology.corner_arrays`).
    box : ndarray, shape (2,)

    Returns
    -------
    scipy.sparse.csr_matrix, shape (2V, 2V)
        Symmetric; coordinates ordered ``(x_0, y_0, x_1, ...)``; energy units per length**2.

    Examples
    --------
    >>> from intercalate.generate import voronoi_tissue
    >>> t = voronoi_tissue(16, seed=1)
    >>> h = hessian(VertexModel(), t.vertices, t._corners, t.box)
    >>> bool(abs(h - h.T).max() < 1e-12)
    True
    """
    return HessianAssembler(corners, len(x)).matrix(model, x, box)


def reduced_hessian(
    h: sp.spmatrix, g: np.ndarray, coords: Coordinates, z: np.ndarray
) -> sp.csr_matrix:
    """The Hessian in the minimiser's coordinates ``z`` (chain rule through the constraint).

    Parameters
    ----------
    h : sparse matrix, shape (2V, 2V)
        Hessian in vertex positions (:func:`hessian`).
    g : ndarray, shape (V, 2)
        Energy gradient in vertex positions (for the second-derivative term of the angle).
    coords
        The minimiser's coordinate map (``free``, ``nfree``, ``constraint``, ``h``).
    z : ndarray
        Current minimiser coordinates.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (len(z), len(z))
    """
    nz = len(z)
    nfree = coords.nfree
    free = coords.free
    c = coords.constraint
    if c is None or not c.length > 0:
        hz = _free_block(h, free, nz)
        if hz is not None:
            return hz
    rows = np.concatenate([2 * free, 2 * free + 1])
    cols = np.concatenate([2 * np.arange(nfree), 2 * np.arange(nfree) + 1])
    vals = np.ones(len(rows))
    extra = 0.0
    if c is not None and c.length > 0:
        n = 2 * nfree
        phi = z[n + 2] / coords.h
        u = np.array([np.cos(phi), np.sin(phi)])
        perp = np.array([-u[1], u[0]])
        q = 0.5 * c.length / coords.h
        r, cl, vl = [], [], []
        for vert, sgn in ((c.a, -1.0), (c.b, 1.0)):
            for a in (0, 1):
                r += [2 * vert + a, 2 * vert + a]
                cl += [n + a, n + 2]
                vl += [1.0, sgn * q * perp[a]]
        rows = np.concatenate([rows, r])
        cols = np.concatenate([cols, cl])
        vals = np.concatenate([vals, vl])
        # d2 x_a / ds2 = +(l/2h^2) u, d2 x_b / ds2 = -(l/2h^2) u
        extra = 0.5 * c.length / coords.h**2 * float(np.dot(g[c.a] - g[c.b], u))
    jac = sp.csr_matrix((vals, (rows, cols)), shape=(h.shape[0], nz))
    hz = (jac.T @ h @ jac).tocsr()
    if extra != 0.0:
        hz = hz + sp.csr_matrix(([extra], ([nz - 1], [nz - 1])), shape=(nz, nz))
    return hz


def _free_block(h: sp.spmatrix, free: np.ndarray, nz: int) -> sp.csr_matrix | None:
    """``J^T h J`` for coordinates that are the free vertices' positions alone, or None.

    Without a constraint ``J`` picks the coordinates of the free vertices, so ``J^T h J`` is
    the block of ``h`` on them, read off here instead of by two sparse products: the same
    matrix (the products multiply by 1 and drop the entries that are exactly zero; so does
    this). Only for free vertices in increasing order (None otherwise), where the block's
    entries keep their order.
    """
    free = np.asarray(free, dtype=np.int64)
    if nz != 2 * len(free) or not sp.isspmatrix_csr(h) or np.any(np.diff(free) <= 0):
        return None
    n = h.shape[0]
    where = np.full(n, -1, dtype=np.int64)
    where[2 * free] = np.arange(0, nz, 2)
    where[2 * free + 1] = np.arange(1, nz, 2)
    counts = np.diff(h.indptr)
    r = where[np.repeat(np.arange(n), counts)]
    c = where[h.indices]
    keep = (r >= 0) & (c >= 0) & (h.data != 0)
    r, c = r[keep], c[keep]
    if len(r) > 1 and np.any((r[1:] == r[:-1]) & (c[1:] <= c[:-1])):
        return None  # h's columns were not sorted within a row
    indptr = np.zeros(nz + 1, dtype=np.int64)
    np.cumsum(np.bincount(r, minlength=nz), out=indptr[1:])
    return sp.csr_matrix((h.data[keep], c, indptr), shape=(nz, nz))


def translation_modes(coords: Coordinates, nz: int) -> np.ndarray:
    """Orthonormal rigid translations in the minimiser's coordinates, shape (nz, 2).

    A translation moves every free vertex and the constrained edge's midpoint, not its angle.
    Frozen vertices break translation invariance; with any, no column is returned.
    """
    if getattr(coords, "frozen", None):
        return np.zeros((nz, 0))
    t = np.zeros((nz, 2))
    n = 2 * coords.nfree
    t[0:n:2, 0] = 1.0
    t[1:n:2, 1] = 1.0
    if coords.constraint is not None and coords.constraint.length > 0:
        t[n, 0] = 1.0
        t[n + 1, 1] = 1.0
    return t / np.linalg.norm(t, axis=0)


#: Unknowns up to which the lowest eigenvalues come from dense ``eigh``.
DENSE_EIGEN_BELOW = 64


def lowest_eigenvalues(
    hz: sp.spmatrix,
    modes: np.ndarray | None = None,
    k: int = 1,
    dense_below: int = DENSE_EIGEN_BELOW,
    sigma: float | None = None,
    tol: float = 1e-8,
    maxiter: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` lowest eigenvalues (and vectors) of ``hz`` with ``modes`` projected out.

    The projected operator is ``P hz P + s * modes modes^T`` with ``P = I - modes modes^T``
    and ``s`` (twice a bound on the spectrum) above every eigenvalue, so the removed modes
    (orthonormal columns) lie at the top. Dense ``eigh`` below ``dense_below`` unknowns.
    Above, with ``sigma`` (a number below the lowest eigenvalue, e.g. ``-tol`` when the
    inertia says no eigenvalue is below it): shift-invert ``eigsh`` around ``sigma``, with
    ``hz - sigma I`` factorised once and the projection applied by a Woodbury correction;
    without ``sigma``: Lanczos (``eigsh``, smallest algebraic) on the projected operator,
    at most ``maxiter`` restarts (default ``20 n``; slow where many eigenvalues crowd near
    the lowest: :func:`intercalate.stability.lowest_eigenpair` slices the spectrum instead).

    Returns
    -------
    values : ndarray, shape (k,)
    vectors : ndarray, shape (n, k)
    """
    n = hz.shape[0]
    if modes is None:
        modes = np.zeros((n, 0))
    scale = float(abs(hz).sum(axis=1).max()) if n else 1.0  # bound on |eigenvalues|
    top = 2.0 * scale + 1.0
    if n <= dense_below:
        a = hz.toarray()
        if modes.shape[1]:
            pm = np.eye(n) - modes @ modes.T
            a = pm @ a @ pm + top * (modes @ modes.T)
        w, v = np.linalg.eigh(a)
        return w[:k], v[:, :k]
    from scipy.sparse.linalg import LinearOperator, eigsh, splu

    mm = modes

    def mv(y):
        y = np.asarray(y).reshape(-1)
        if mm.shape[1]:
            yp = y - mm @ (mm.T @ y)
            out = hz @ yp
            out = out - mm @ (mm.T @ out)
            return out + top * (mm @ (mm.T @ y))
        return hz @ y

    op = LinearOperator((n, n), matvec=mv, dtype=float)
    if sigma is None:
        w, v = eigsh(op, k=k, which="SA", tol=tol, maxiter=maxiter or 20 * n)
        order = np.argsort(w)
        return w[order], v[:, order]
    lu = splu(
        (hz - sigma * sp.identity(n, format="csc")).tocsc(),
        permc_spec="MMD_AT_PLUS_A",
        diag_pivot_thresh=0.0,
        options={"SymmetricMode": True},
    )
    if mm.shape[1]:
        # B = P (H - sigma) P + (top - sigma) M M^T. On range(M): x_m = M M^T y / (top -
        # sigma). On range(P): A x_p = y_p + M c with M^T x_p = 0 (A = H - sigma I).
        lu_m = lu.solve(mm)
        small = mm.T @ lu_m

        def inv_b(y):
            y = np.asarray(y).reshape(-1)
            ym = mm.T @ y
            yp = y - mm @ ym
            w0 = lu.solve(yp)
            c = np.linalg.solve(small, -(mm.T @ w0))
            xp = w0 + lu_m @ c
            xp = xp - mm @ (mm.T @ xp)
            return xp + mm @ ym / (top - sigma)
    else:

        def inv_b(y):
            return lu.solve(np.asarray(y).reshape(-1))

    opinv = LinearOperator((n, n), matvec=inv_b, dtype=float)
    w, v = eigsh(op, k=k, sigma=sigma, which="LM", OPinv=opinv, tol=tol)
    order = np.argsort(w)
    return w[order], v[:, order]

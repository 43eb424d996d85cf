"""Preconditioned L-BFGS: the ``method="plbfgs"`` of :class:`~intercalate.minimize.Minimizer`.

Plain L-BFGS needs more iterations as the tissue grows: its first guess of the inverse
Hessian is a multiple of the identity, and the vertex model's stiffness spans the long
(tissue-scale) and short (edge-scale) wavelengths, a spread that grows with N. Here the first
guess ``H0`` of the two-loop recursion is the inverse of the exact Hessian
(:mod:`intercalate.hessian`) in the stretch's own coordinates, shifted to be positive
definite, so each iteration is a quasi-Newton step whose count does not grow with N.

Factorisation reuse
-------------------
The factor is of ``M``, the Hessian in the positions of the *movable* vertices (the free ones
and both ends of a constrained edge), without the constraint. The minimiser's coordinates ``z``
(free vertices, the constrained edge's midpoint and scaled angle) map to positions by
``J = dx/dz``, whose range is everything but the edge's stretch ``c``; so the Hessian in ``z`` is
``J^T M J`` and its inverse is ``M^-1`` projected off ``c``
(:meth:`intercalate.preconditioner.HessianPreconditioner.solve`), one solve with the factor per
iteration plus two per constrained edge. One factor therefore serves every constrained length
of an edge and the free relaxations of the same cells. It is kept in a small cache on the
minimiser, keyed by the cells (the very corner arrays of the state) and the movable vertices;
every T1 path starts without one (:func:`forget`), and its minimiser and the copy for its
steps each keep their own, so that a path's result never depends on the paths run before it
with the same minimiser. Along a T1 path the relaxations of one layout by one of the two
share a factor: the shrink steps one, the four-fold state one, the grow steps another
(factorisation reuse along a path). A factor is rebuilt at the current state when a stretch
has taken ``refresh_iterations`` iterations since it was built (it has become a poor model of
the current Hessian, e.g. in a relaxation that starts far from its minimum): the stretch
restarts its history there, and the next stretch of that layout rebuilds it as well.

The preconditioner changes the iterates, not the convergence test: a stretch ends on the
same criteria as the other methods' (``max |g_z| < ftol``, an edge closing, the iteration
cap), with the same step test (inverted cells, zero-length edges, edges turned through zero
refused), so the minima, merges and splits are those of L-BFGS.

Compiled loop
-------------
With the numba kernel the stretch is one compiled loop per factor
(:func:`plbfgs_stretch_compiled`, ``intercalate._lbfgs_numba.numba_plbfgs_segment``),
the solve done by compiled triangular solves with the factor's ``L`` and ``U``
(:meth:`HessianPreconditioner.factor_arrays`); the Python loop
(:func:`plbfgs_stretch_python`) is the reference, the same iterates to rounding error.

The shift
---------
``M + lam I`` with ``lam = rel_shift * scale`` (``scale``: the largest diagonal entry) raised
tenfold until the factorisation has no negative pivot
(:func:`intercalate.newton.factor_with_inertia`), at most to just above the Gershgorin bound
(where every symmetric matrix is positive definite). The two translations (exact zero modes)
and floppy modes make the unshifted Hessian singular; the gradient has no translation
component, so the shift only bounds the step along them. Away from a minimum (an indefinite
``M``) the larger shift makes the step more like steepest descent, as in a Levenberg-Marquardt
method.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from .descent import CountedTrial, backtrack
from .hessian import assembler_for
from .newton import factor_with_inertia
from .reduction import fixed_dot

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Collection

    from .minimize import Minimizer
    from .workstate import Coordinates, State

__all__ = [
    "PRECONDITIONER_OPTIONS",
    "strict_triangle",
    "HessianPreconditioner",
    "preconditioner_for",
    "forget",
    "plbfgs_stretch",
    "plbfgs_stretch_compiled",
    "plbfgs_stretch_python",
]

#: Fixed constants of the preconditioned stretch (documented in the module docstring).
PRECONDITIONER_OPTIONS = {
    "rel_shift": 1e-6,
    "refresh_iterations": 40,
    "cache_size": 8,
}


class HessianPreconditioner:
    """A factor of the shifted exact Hessian ``M = H + lam I`` of the movable vertices.

    The movable vertices are the free ones and the two ends of a constrained edge; ``M``
    is the Hessian in their positions (no constraint), so one factor serves every
    constrained length of that edge and the unconstrained relaxations of the same cells.

    Parameters
    ----------
    h : scipy.sparse matrix, shape (2 V, 2 V)
        The Hessian in vertex positions (:meth:`intercalate.hessian.HessianAssembler.matrix`).
    movable : ndarray of int, shape (m,)
        The movable vertices, increasing.

    Attributes
    ----------
    shift : float
        The ``lam`` that made the factor positive definite (energy per length**2).
    ok : bool
        False if the factorisation broke down even above the Gershgorin bound (the stretch
        is then plain L-BFGS).
    """

    def __init__(self, h: sp.spmatrix, movable: np.ndarray):
        sel = np.ravel(np.column_stack([2 * movable, 2 * movable + 1]))
        hm = h[sel][:, sel].tocsc()
        n = hm.shape[0]
        self.movable = movable
        diag = np.abs(hm.diagonal())
        scale = float(diag.max()) if n else 1.0
        scale = scale if scale > 0 else 1.0
        eye = sp.identity(n, format="csc")
        # a shift above the Gershgorin bound makes any symmetric matrix positive definite
        bound = float(abs(hm).sum(axis=1).max()) if n else 1.0
        lam = PRECONDITIONER_OPTIONS["rel_shift"] * scale
        self.lu, self.shift, self.ok = None, lam, False
        while True:
            lu, neg = factor_with_inertia(hm + lam * eye)
            if lu is not None and neg == 0:
                self.lu, self.shift, self.ok = lu, lam, True
                break
            if lam > bound:
                break
            lam = min(10.0 * lam, 1.01 * bound) if lam < bound else 10.0 * lam
        self._mc: dict = {}
        self._factor_arrays = None

    def factor_arrays(self) -> tuple:
        """The factor as plain arrays for the compiled solve (``A = Pr^T L U Pc^T``).

        The strict triangles of ``L`` and ``U`` in CSC form and their diagonals apart (the
        solve divides by those). Single-precision values and 32-bit indices were tried and
        solve no faster here (3.5 ms against 3.0 ms at N = 1024, 4,088 unknowns).

        Returns
        -------
        tuple
            ``(lp, li, lx, ld, up, ui, ux, ud, perm_r, perm_c)``: CSC index pointers, row
            indices and values of the strict triangles of ``L`` and ``U``, their diagonals,
            and SuperLU's permutations (empty arrays without a factor).
        """
        if self._factor_arrays is None:
            if self.lu is None:
                ei, e0 = np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64)
                ef = np.zeros(0)
                self._factor_arrays = (ei, e0, ef, ef, ei, e0, ef, ef, e0, e0)
            else:
                out = [*strict_triangle(self.lu.L, lower=True)]
                out += strict_triangle(self.lu.U, lower=False)
                perms = [
                    np.ascontiguousarray(q, dtype=np.int64)
                    for q in (self.lu.perm_r, self.lu.perm_c)
                ]
                self._factor_arrays = (*out, *perms)
        return self._factor_arrays

    def compiled_solver(self, coords: Coordinates) -> tuple:
        """What the compiled stretch needs to apply :meth:`solve` in ``coords``.

        Returns
        -------
        tuple
            ``(where, has_lu, factor_arrays, ia, ib, mc0, mc1)``: :meth:`layout`, whether
            there is a factor, :meth:`factor_arrays`, the constrained ends among the movable
            vertices and ``M^-1`` of the two components of their stretch (zeros without a
            constraint).
        """
        where = np.ascontiguousarray(self.layout(coords), dtype=np.int64)
        c = coords.constraint
        has_lu = self.lu is not None
        if has_lu and c is not None and c.length > 0:
            ia, ib, (mc0, mc1) = self._pair_solves((int(c.a), int(c.b)))
        else:
            ia, ib = 0, 0
            mc0 = mc1 = np.zeros(2 * len(self.movable) if has_lu else 0)
        return (
            where,
            has_lu,
            self.factor_arrays(),
            int(ia),
            int(ib),
            np.ascontiguousarray(mc0, dtype=np.float64),
            np.ascontiguousarray(mc1, dtype=np.float64),
        )

    def _pair_solves(self, pair):
        """``M^-1`` of the two components of the edge-length direction ``(-e_a, +e_b)``."""
        got = self._mc.get(pair)
        if got is None:
            ia, ib = (int(i) for i in np.searchsorted(self.movable, pair))
            n = 2 * len(self.movable)
            mc = []
            for comp in (0, 1):
                c = np.zeros(n)
                c[2 * ia + comp] = -1.0
                c[2 * ib + comp] = 1.0
                mc.append(self.lu.solve(c))
            got = self._mc[pair] = (ia, ib, mc)
        return got

    def layout(self, coords: Coordinates) -> np.ndarray:
        """Positions of ``coords.free`` among the movable vertices."""
        return np.searchsorted(self.movable, coords.free)

    def solve(
        self, r: np.ndarray, coords: Coordinates, z: np.ndarray, where: np.ndarray
    ) -> np.ndarray:
        """``(J^T M J)^-1 r`` in the minimiser's coordinates ``z`` (``r`` without a factor).

        ``J = dx/dz`` (free vertices, and the midpoint and scaled angle of the constrained
        edge). Its range is everything but the edge's stretch ``c = (-u, +u)`` on its two
        ends, so ``(J^T M J)^-1 = D^-1 J^T K J D^-1`` with ``D = J^T J`` (diagonal) and
        ``K = M^-1 - M^-1 c c^T M^-1 / (c^T M^-1 c)``: one solve with the factor.

        Parameters
        ----------
        r : ndarray, shape (len(z),)
        coords : Coordinates
        z : ndarray
            Current coordinates (the constrained edge's angle).
        where : ndarray of int
            :meth:`HessianPreconditioner.layout` of ``coords``.
        """
        if self.lu is None:
            return r.copy()
        n2 = 2 * len(where)
        w = np.zeros(2 * len(self.movable))
        w[2 * where] = r[0:n2:2]
        w[2 * where + 1] = r[1:n2:2]
        c = coords.constraint
        if c is None or c.length <= 0:
            y = self.lu.solve(w)
            out = np.empty_like(r)
            out[0:n2:2] = y[2 * where]
            out[1:n2:2] = y[2 * where + 1]
            return out
        ia, ib, mcs = self._pair_solves((int(c.a), int(c.b)))
        phi = z[n2 + 2] / coords.h
        u = np.array([np.cos(phi), np.sin(phi)])
        perp = np.array([-u[1], u[0]])
        k = 0.5 * c.length / coords.h  # |dx_b / ds|
        # w = J D^-1 r: the midpoint's force split between the ends, the angle's along perp
        rm = 0.5 * r[n2 : n2 + 2]
        rs = r[n2 + 2] / (2.0 * k * k) * k if k > 0 else 0.0
        w[2 * ia : 2 * ia + 2] = rm - rs * perp
        w[2 * ib : 2 * ib + 2] = rm + rs * perp
        y = self.lu.solve(w)
        mc = u[0] * mcs[0] + u[1] * mcs[1]
        cmc = float(np.dot(mc[2 * ib : 2 * ib + 2] - mc[2 * ia : 2 * ia + 2], u))
        cy = float(np.dot(y[2 * ib : 2 * ib + 2] - y[2 * ia : 2 * ia + 2], u))
        if cmc > 0:
            y = y - (cy / cmc) * mc
        out = np.empty_like(r)
        out[0:n2:2] = y[2 * where]
        out[1:n2:2] = y[2 * where + 1]
        ya, yb = y[2 * ia : 2 * ia + 2], y[2 * ib : 2 * ib + 2]
        out[n2 : n2 + 2] = 0.5 * (ya + yb)
        out[n2 + 2] = float(np.dot(yb - ya, perp)) / (2.0 * k) if k > 0 else 0.0
        return out


def strict_triangle(m: sp.spmatrix, lower: bool) -> tuple[np.ndarray, ...]:
    """The strict lower (or upper) triangle of a square CSC matrix, and its diagonal.

    Entries keep their order within each column (SuperLU's, not sorted): a column-oriented
    triangular solve updates distinct rows from one column, so the order does not change a
    single bit of it, and no sort is paid for (the sorted construction took 0.37 s against
    0.57 s for the factorisation itself at N = 4096, one relaxed tissue).

    Parameters
    ----------
    m : scipy.sparse matrix, shape (n, n)
        CSC (anything else is converted); no duplicate entries.
    lower : bool
        The strict lower triangle (rows below the diagonal), else the strict upper one.

    Returns
    -------
    indptr, indices, data, diagonal : ndarray
        The triangle in CSC form (int64 index pointers and row indices, float64 values) and
        the diagonal (zeros where a column stores none), shape (n,).

    Examples
    --------
    >>> a = sp.csc_matrix(np.array([[2.0, 1.0], [3.0, 4.0]]))
    >>> [x.tolist() for x in strict_triangle(a, lower=True)]
    [[0, 1, 1], [1], [3.0], [2.0, 4.0]]
    """
    if not (sp.issparse(m) and m.format == "csc"):
        m = sp.csc_matrix(m)
    n = m.shape[1]
    col = np.repeat(np.arange(n, dtype=np.int64), np.diff(m.indptr))
    rows = m.indices.astype(np.int64)
    keep = rows > col if lower else rows < col
    on = rows == col
    diagonal = np.zeros(n)
    diagonal[col[on]] = m.data[on]
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(col[keep], minlength=n), out=indptr[1:])
    return (
        indptr,
        np.ascontiguousarray(rows[keep]),
        np.ascontiguousarray(m.data[keep], dtype=np.float64),
        diagonal,
    )


class _Entry:
    """A cached preconditioner and what it was built for."""

    def __init__(self, corners, movable, model, pre):
        self.corners, self.movable = corners, movable
        self.model, self.pre = model, pre
        self.stale = False


def forget(mini: Minimizer) -> None:
    """Drop the preconditioners kept on ``mini`` (start the next T1 path without any).

    :class:`~intercalate.transition_run.T1Run` calls it before it copies the minimiser for
    the path's steps, so that every path starts the same way: the copies then keep caches of
    their own, whatever paths this minimiser ran before. (Before, the first path of a
    minimiser did, and the later ones shared one cache between the copies: another sequence
    of factors, so on a flat landscape another trajectory, and a barrier that depended on
    the edges computed before it.)

    Parameters
    ----------
    mini : Minimizer
    """
    mini.__dict__.pop("preconditioner_cache", None)


def _cache(mini) -> OrderedDict:
    cache = mini.__dict__.get("preconditioner_cache")
    if cache is None:
        cache = OrderedDict()
        mini.__dict__["preconditioner_cache"] = cache
    return cache


def _coefficients(mini, n_cells: int):
    return tuple(
        np.ascontiguousarray(q, dtype=np.float64) * np.ones(n_cells)
        for q in mini.model.quadratic_form(n_cells)
    )


def preconditioner_for(
    mini: Minimizer, state: State, coords: Coordinates, x: np.ndarray, rebuild: bool = False
) -> tuple[HessianPreconditioner, _Entry]:
    """The cached preconditioner of this layout, or a new one built at ``x``.

    Parameters
    ----------
    mini : Minimizer
    state : State
    coords : Coordinates
        The stretch's coordinate map.
    x : ndarray, shape (V, 2)
        Current positions (``coords.unpack(z, state.x)``).
    rebuild : bool
        Build a new one at ``x`` even if this layout has one.

    Returns
    -------
    (HessianPreconditioner, entry)
        ``entry.stale = True`` makes the next stretch of this layout rebuild it.
    """
    cache = _cache(mini)
    c = coords.constraint
    pair = None if c is None or c.length <= 0 else (int(c.a), int(c.b))
    movable = coords.free if pair is None else np.union1d(coords.free, pair)
    for key, ent in cache.items():
        if (
            ent.corners is state.corners
            and ent.model is mini.model
            and len(ent.movable) == len(movable)
            and np.array_equal(ent.movable, movable)
        ):
            if not (ent.stale or rebuild):
                cache.move_to_end(key)
                return ent.pre, ent
            del cache[key]
            break
    coeffs = _coefficients(mini, len(state.cells))
    h = assembler_for(state.corners, len(state.x)).matrix(mini.model, x, state.box, coeffs)
    pre = HessianPreconditioner(h, np.array(movable, dtype=np.int64))
    ent = _Entry(state.corners, pre.movable, mini.model, pre)
    cache[object()] = ent
    while len(cache) > PRECONDITIONER_OPTIONS["cache_size"]:
        cache.popitem(last=False)
    return pre, ent


def plbfgs_stretch(
    mini: Minimizer, state: State, coords: Coordinates, protect: Collection[tuple[int, int]]
) -> tuple[str, float, float, int, int, list[tuple[int, int]]]:
    """One preconditioned L-BFGS stretch: the compiled loop with the numba kernel
    (:func:`plbfgs_stretch_compiled`), else the Python loop (:func:`plbfgs_stretch_python`).

    Parameters and returns as :func:`plbfgs_stretch_python`.
    """
    if mini.kernel_name == "numba":
        return plbfgs_stretch_compiled(mini, state, coords, protect)
    return plbfgs_stretch_python(mini, state, coords, protect)


def plbfgs_stretch_compiled(
    mini: Minimizer, state: State, coords: Coordinates, protect: Collection[tuple[int, int]]
) -> tuple[str, float, float, int, int, list[tuple[int, int]]]:
    """The preconditioned L-BFGS stretch in one compiled loop per factor.

    The loop of :func:`plbfgs_stretch_python` in numba
    (``intercalate._lbfgs_numba.numba_plbfgs_segment``), the solve with the factor done
    by compiled triangular solves with SuperLU's ``L`` and ``U``: the same iterates to
    rounding error (the solves round differently from SuperLU's own), the same
    preconditioner cache and refresh rule. A segment returns when the factor is due to be
    rebuilt; the next one starts at its last point (one more evaluation there).

    Parameters and returns as :func:`plbfgs_stretch_python`.
    """
    from ._lbfgs_numba import numba_plbfgs_segment

    x0 = state.x
    z = coords.pack(state)
    f, g, x, _, _ = mini.trial(z, coords, x0, state)
    nev = 1
    if g is None:
        return "stalled", f, np.inf, 0, nev, []
    fmax = float(np.max(np.abs(coords.pull(g, z)), initial=0.0))
    if fmax < mini.ftol:
        state.x = x
        return "converged", f, fmax, 0, nev, []
    pre, entry = preconditioner_for(mini, state, coords, x)
    refresh = PRECONDITIONER_OPTIONS["refresh_iterations"]
    it = built_at = 0
    while True:
        solver = pre.compiled_solver(coords)
        status, xn, zn, fn, fmaxn, it, n_ev, closing = numba_plbfgs_segment(
            mini, state, coords, protect, z, solver, it, built_at + refresh
        )
        nev += n_ev
        if np.isfinite(fn):
            z, x, f, fmax = zn, xn, fn, fmaxn
        if status == "refresh":
            # a long stretch (a start far from the minimum): a new factor here, a new history
            pre, entry = preconditioner_for(mini, state, coords, x, rebuild=True)
            built_at = it
            continue
        if it - built_at > refresh:
            entry.stale = True
        state.x = x
        return status, f, fmax, it, nev, closing


def plbfgs_stretch_python(
    mini: Minimizer, state: State, coords: Coordinates, protect: Collection[tuple[int, int]]
) -> tuple[str, float, float, int, int, list[tuple[int, int]]]:
    """One preconditioned L-BFGS stretch of :class:`~intercalate.minimize.Minimizer` (the
    reference loop, in Python).

    The same contract as the L-BFGS stretch (``Minimizer._lbfgs_python``): the two-loop
    recursion with ``H0`` the inverse shifted Hessian (see the module docstring), a cap of
    ``max_step`` on the largest coordinate move, Armijo backtracking with the approximate
    Wolfe acceptance near the minimum, the step test of
    :meth:`~intercalate.minimize.Minimizer.trial`, refusal of steps that turn an unprotected
    edge through zero, and closing edges reported as events.

    Parameters
    ----------
    mini : Minimizer
    state : State
        Relaxed in place (positions only).
    coords : Coordinates
    protect : set of (int, int)
        Vertex pairs whose edge must not be merged.

    Returns
    -------
    tuple
        ``(status, energy, max_force, iterations, evaluations, closing)``, status one of
        ``"converged"``, ``"maxiter"``, ``"stalled"``, ``"event"``.
    """
    z = coords.pack(state)
    mask = mini.protect_mask(state, protect)

    fg = CountedTrial(mini, state, coords)

    f, g, x, d, length = fg(z)
    if g is None:
        return "stalled", f, np.inf, 0, fg.nev, []
    gz = coords.pull(g, z)
    fmax = float(np.max(np.abs(gz), initial=0.0))
    if fmax < mini.ftol:
        state.x = x
        return "converged", f, fmax, 0, fg.nev, []
    pre, entry = preconditioner_for(mini, state, coords, x)
    where = pre.layout(coords)
    s_hist, y_hist, rho = [], [], []
    it = 0
    refresh = PRECONDITIONER_OPTIONS["refresh_iterations"]

    built_at = 0

    def done(status, closing=()):
        if it - built_at > refresh:
            entry.stale = True
        state.x = x
        return status, f, fmax, it, fg.nev, list(closing)

    while True:
        if fmax < mini.ftol:
            return done("converged")
        if it >= mini.maxiter:
            return done("maxiter")
        if it - built_at >= refresh:
            # a long stretch (a start far from the minimum): a new factor here, a new history
            pre, entry = preconditioner_for(mini, state, coords, x, rebuild=True)
            s_hist, y_hist, rho = [], [], []
            built_at = it
        q = gz.copy()
        alphas = []
        for s_, y_, r_ in zip(reversed(s_hist), reversed(y_hist), reversed(rho), strict=True):
            a_ = r_ * fixed_dot(s_, q)
            alphas.append(a_)
            q -= a_ * y_
        q = pre.solve(q, coords, z, where)
        for (s_, y_, r_), a_ in zip(
            zip(s_hist, y_hist, rho, strict=True), reversed(alphas), strict=True
        ):
            b_ = r_ * fixed_dot(y_, q)
            q += (a_ - b_) * s_
        p = -q
        slope = float(fixed_dot(p, gz))
        if not slope < 0:
            s_hist, y_hist, rho = [], [], []
            p = -pre.solve(gz, coords, z, where)
            slope = float(fixed_dot(p, gz))
            if not slope < 0:
                p = -gz
                slope = -float(fixed_dot(gz, gz))
        pmax = float(np.max(np.abs(p)))
        step = min(1.0, mini.max_step / pmax) if pmax > 0 else 1.0
        accepted, zn, fn, gn, xn, dn, ln = backtrack(fg, coords, z, p, f, slope, step, d, mask)
        it += 1
        if not accepted:
            if s_hist:
                s_hist, y_hist, rho = [], [], []
                continue
            return done("stalled")
        gzn = coords.pull(gn, zn)
        sk = zn - z
        yk = gzn - gz
        sy = float(fixed_dot(sk, yk))
        if sy > 1e-16 * fixed_dot(sk, sk) ** 0.5 * fixed_dot(yk, yk) ** 0.5 and sy > 0:
            s_hist.append(sk)
            y_hist.append(yk)
            rho.append(1.0 / sy)
            if len(s_hist) > mini.memory:
                s_hist.pop(0)
                y_hist.pop(0)
                rho.pop(0)
        closing = mini.closing_edges(state, dn, ln, gn, mask)
        z, f, g, gz, x, d = zn, fn, gn, gzn, xn, dn
        fmax = float(np.max(np.abs(gz)))
        if closing:
            return done("event", closing)

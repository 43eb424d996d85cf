"""Compiled (numba) L-BFGS loop: a drop-in replacement for ``Minimizer._lbfgs``.

:func:`numba_lbfgs` runs the same algorithm as :meth:`intercalate.minimize.Minimizer._lbfgs`
in one ``@njit`` function, so that a whole minimisation stretch costs a single call from
Python: two-loop recursion over a circular history buffer, the ``max_step`` cap, the Armijo
and approximate-Wolfe acceptance, refusal of trial steps that invert a cell, make an edge
of zero length, give a non-finite energy, or turn an unprotected edge through zero
(``dot(d_old, d_new) <= 0``), the history resets, and the detection of closing edges
(unprotected, shorter than ``merge_length`` and pulled shut; each vertex pair once,
shortest first).

Agreement with the Python loop
------------------------------
The iterates are meant to be the same to rounding error, and on this machine they are
bitwise identical: every operation is done in the same order as in the Python loop, the
energy is the same compiled kernel (``intercalate._kernels.kernel``), and every vector
dot product of whole vectors is :func:`intercalate.reduction.fixed_dot`, compiled here
(BLAS ``ddot`` as ``np.dot`` does, in blocks short enough for one thread: numba's ``np.dot``
calls scipy's BLAS, numpy's its own OpenBLAS build, and the two use the same kernels). A plain
``a[0]*b[0] + a[1]*b[1]`` would not be bitwise the same: OpenBLAS's ``ddot`` rounds
differently (fused multiply-adds). Bitwise identity (not agreement to rounding error) can
be lost with a numpy and a scipy that link different BLAS kernels. The blocks make the
iterates of a large tissue the same under any number of BLAS threads.

The energy is always the compiled kernel, whatever ``minimizer.kernel_name`` says (it agrees
with the numpy kernel to about 1e-12, see ``_kernels.py``).

The preconditioned loop
-----------------------
:func:`numba_plbfgs_segment` is the same for the preconditioned L-BFGS of
:mod:`intercalate.preconditioner`: the two-loop recursion whose ``H0`` is a solve with a
SuperLU factor of the shifted Hessian, done here by triangular solves with its ``L`` and
``U`` (CSC) and permutations (``A = Pr^T L U Pc^T``). Those round differently from SuperLU's
own solve, so its iterates agree with the Python loop's to rounding error, not bitwise. A
segment runs until the factor is due to be rebuilt (status ``"refresh"``); the Python side
rebuilds it and starts the next segment.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _kernels, reduction
from ._kernels import kernel

__all__ = ["numba_lbfgs", "numba_plbfgs_segment", "STATUS"]

#: Status codes of :func:`_lbfgs_loop` and :func:`_plbfgs_loop`, by index. ``"stalled"`` at
#: code 4 is the case of an inverted (or otherwise non-finite) starting point, where
#: ``state.x`` is left untouched; ``"refresh"`` (the preconditioned loop only): the factor is
#: due to be rebuilt at the current point.
STATUS = ("converged", "maxiter", "stalled", "event", "stalled", "refresh")


#: Stamp of ``_kernels.py`` (:data:`intercalate._kernels.KERNEL_STAMP`) and of
#: ``reduction.py``, compiled into :func:`_lbfgs_loop` as a constant. numba's cache only
#: notices edits to the file of the cached function itself, not to ``_kernels.py`` whose
#: ``kernel`` it inlines or to ``reduction.py``; the loop returns the stamp it was built with
#: and the wrapper recompiles when it is stale.
_KERNEL_STAMP = _kernels.KERNEL_STAMP ^ _kernels.source_stamp(reduction.__file__)


# --------------------------------------------------------------------------- helpers
#: :func:`intercalate.reduction.fixed_dot`, compiled and inlined into the loops (the same
#: blocks, the same rounding, no call in the minimiser's hot loop).
fixed_dot = njit(cache=True, inline="always")(reduction.fixed_dot)


@njit(cache=True)
def _py_min(a, b):
    """``min(a, b)`` with Python's semantics (``a`` unless ``b < a``)."""
    return b if b < a else a


@njit(cache=True)
def _py_max(a, b):
    """``max(a, b)`` with Python's semantics (``a`` unless ``b > a``)."""
    return b if b > a else a


@njit(cache=True)
def _absmax(v):
    """``np.max(np.abs(v), initial=0.0)``, NaN propagating as in numpy."""
    m = 0.0
    for i in range(v.shape[0]):
        a = abs(v[i])
        if np.isnan(a):
            return a
        if a > m:
            m = a
    return m


@njit(cache=True)
def _unpack(z, x, free, has_con, ca, cb, clen, h):
    """``_Coords.unpack`` into ``x``, which already holds the fixed vertices."""
    nfree = free.shape[0]
    for i in range(nfree):
        v = free[i]
        x[v, 0] = z[2 * i]
        x[v, 1] = z[2 * i + 1]
    if has_con:
        n = 2 * nfree
        m0 = z[n]
        m1 = z[n + 1]
        phi = z[n + 2] / h
        hl = 0.5 * clen
        u0 = np.cos(phi)
        u1 = np.sin(phi)
        x[ca, 0] = m0 - hl * u0
        x[ca, 1] = m1 - hl * u1
        x[cb, 0] = m0 + hl * u0
        x[cb, 1] = m1 + hl * u1


@njit(cache=True)
def _pull(g, z, out, free, has_con, ca, cb, clen, h, w1, w2):
    """``_Coords.pull`` into ``out``; ``w1``, ``w2`` are 2-vectors of scratch space."""
    nfree = free.shape[0]
    for i in range(nfree):
        v = free[i]
        out[2 * i] = g[v, 0]
        out[2 * i + 1] = g[v, 1]
    if has_con:
        n = 2 * nfree
        phi = z[n + 2] / h
        w2[0] = -np.sin(phi)
        w2[1] = np.cos(phi)
        out[n] = g[ca, 0] + g[cb, 0]
        out[n + 1] = g[ca, 1] + g[cb, 1]
        w1[0] = g[cb, 0] - g[ca, 0]
        w1[1] = g[cb, 1] - g[ca, 1]
        out[n + 2] = 0.5 * clen * np.dot(w1, w2) / h


@njit(cache=True)
def _is_bad(e, length, area):
    """The inversion guard: a cell of area <= 0, an edge of length 0, or a non-finite energy."""
    for c in range(area.shape[0]):
        if area[c] <= 0:
            return True
    for k in range(length.shape[0]):
        if length[k] == 0:
            return True
    return not np.isfinite(e)


@njit(cache=True)
def _protect_mask(cv, cn, protect):
    """``Minimizer._protect_mask``: corners whose outgoing edge is a protected vertex pair."""
    nc = cv.shape[0]
    mask = np.zeros(nc, dtype=np.bool_)
    for k in range(nc):
        a = cv[k]
        b = cv[cn[k]]
        lo = a if a < b else b
        hi = b if a < b else a
        for j in range(protect.shape[0]):
            if protect[j, 0] == lo and protect[j, 1] == hi:
                mask[k] = True
    return mask


@njit(cache=True)
def _reverses(d_old, d_new, mask):
    """``Minimizer._reverses``: whether an unprotected edge turned through zero length."""
    for k in range(d_old.shape[0]):
        dot = d_old[k, 0] * d_new[k, 0] + d_old[k, 1] * d_new[k, 1]
        if dot <= 0 and not mask[k]:
            return True
    return False


@njit(cache=True)
def _closing(cv, cn, d_new, length_new, g, mask, merge_length, seen, w1, w2, out_len, out_pair):
    """``Minimizer._closing_edges`` before sorting; returns the number of edges found.

    Unprotected edges shorter than ``merge_length`` that their tension pulls shut, each
    vertex pair once, in corner order: (length, pair) go to ``out_len`` and ``out_pair``; the
    caller sorts them. ``seen`` is (C, 2) scratch space, ``w1`` and ``w2`` 2-vectors.
    """
    nseen = 0
    nout = 0
    for k in range(cv.shape[0]):
        if not (length_new[k] < merge_length) or mask[k]:
            continue
        a = cv[k]
        b = cv[cn[k]]
        lo = a if a < b else b
        hi = b if a < b else a
        skip = False
        for j in range(nseen):
            if seen[j, 0] == lo and seen[j, 1] == hi:
                skip = True
                break
        if skip:
            continue
        seen[nseen, 0] = lo
        seen[nseen, 1] = hi
        nseen += 1
        n = _py_max(length_new[k], 1e-300)
        w1[0] = g[b, 0] - g[a, 0]
        w1[1] = g[b, 1] - g[a, 1]
        w2[0] = d_new[k, 0] / n
        w2[1] = d_new[k, 1] / n
        pull = 0.5 * np.dot(w1, w2)
        if pull > 0:
            out_len[nout] = length_new[k]
            out_pair[nout, 0] = lo
            out_pair[nout, 1] = hi
            nout += 1
    return nout


# --------------------------------------------------------------------------- the loop
@njit(cache=True, inline="always")
def _two_loop_newest(q, alphas, s_hist, y_hist, rho, head, count, mem):
    """First loop of the L-BFGS two-loop recursion, newest pair first, on ``q`` in place
    (``alphas[j]`` kept for the second loop)."""
    n = q.shape[0]
    for j in range(count):
        idx = (head + count - 1 - j) % mem
        a_ = rho[idx] * fixed_dot(s_hist[idx], q)
        alphas[j] = a_
        for i in range(n):
            q[i] -= a_ * y_hist[idx, i]


@njit(cache=True, inline="always")
def _two_loop_oldest(q, alphas, s_hist, y_hist, rho, head, count, mem):
    """Second loop of the two-loop recursion, oldest pair first, on ``q`` in place."""
    n = q.shape[0]
    for j in range(count):
        idx = (head + j) % mem
        a_ = alphas[count - 1 - j]
        b_ = rho[idx] * fixed_dot(y_hist[idx], q)
        c_ = a_ - b_
        for i in range(n):
            q[i] += c_ * s_hist[idx, i]


@njit(cache=True)
def _line_search(
    z, p, step, slope, f, g, d, length, zn, xn, gzn, mask, free, has_con, ca, cb, clen, h, w1,
    w2, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam,
):  # fmt: skip
    """Backtracking from ``step`` along ``p``: Armijo, or near the minimum (a decrease below
    rounding) the approximate Wolfe conditions (Hager & Zhang 2005); at most 40 halvings.

    The trial point is left in ``zn`` / ``xn`` (and its reduced gradient in ``gzn`` when the
    Wolfe test ran). Returns ``(accepted, fn, gn, dn, ln, evaluations)``: the trial's energy,
    gradient, edge vectors and lengths (``g``, ``d``, ``length`` if nothing was evaluated).
    """
    n = z.shape[0]
    accepted = False
    fn = 0.0
    gn = g
    dn = d
    ln = length
    nev = 0
    for _ in range(40):
        for i in range(n):
            zn[i] = z[i] + step * p[i]
        nev += 1
        _unpack(zn, xn, free, has_con, ca, cb, clen, h)
        fn, gn, dn, ln, an, _ = kernel(xn, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam)
        if not _is_bad(fn, ln, an) and not _reverses(d, dn, mask):
            if fn <= f + 1e-4 * step * slope:
                accepted = True
                break
            if fn <= f + 1e-13 * (abs(f) + 1.0):
                _pull(gn, zn, gzn, free, has_con, ca, cb, clen, h, w1, w2)
                dphi = fixed_dot(gzn, p)
                if 0.9 * slope <= dphi and dphi <= -0.8 * slope:
                    accepted = True
                    break
        step *= 0.5
    return accepted, fn, gn, dn, ln, nev


@njit(cache=True, inline="always")
def _push_pair(z, zn, gz, gzn, sk, yk, s_hist, y_hist, rho, head, count, mem):
    """Store the step's pair ``(s, y)`` in the ring buffer if its curvature ``s . y`` is
    positive (beyond rounding); returns the new ``(head, count)``."""
    n = z.shape[0]
    for i in range(n):
        sk[i] = zn[i] - z[i]
        yk[i] = gzn[i] - gz[i]
    sy = fixed_dot(sk, yk)
    if sy > 1e-16 * fixed_dot(sk, sk) ** 0.5 * fixed_dot(yk, yk) ** 0.5 and sy > 0:
        if mem > 0:
            if count < mem:
                idx = (head + count) % mem
                count += 1
            else:
                idx = head
                head = (head + 1) % mem
            for i in range(n):
                s_hist[idx, i] = sk[i]
                y_hist[idx, i] = yk[i]
            rho[idx] = 1.0 / sy
    return head, count


@njit(cache=True)
def _lbfgs_loop(
    z0,
    x0,
    free,
    has_con,
    ca,
    cb,
    clen,
    h,
    cv,
    cc,
    cn,
    cp,
    off,
    box,
    ka,
    a0,
    kp,
    p0,
    lam,
    protect,
    ftol,
    maxiter,
    max_step,
    memory,
    merge_length,
):
    """One L-BFGS minimisation stretch, as ``Minimizer._lbfgs``, on plain arrays.

    Parameters
    ----------
    z0 : ndarray, shape (n,)
        Starting point in the minimiser's coordinates (``_Coords.pack``).
    x0 : ndarray, shape (V, 2)
        Full positions; vertices that are neither free nor constrained keep these.
    free : ndarray of int64, shape (nfree,)
    has_con : bool
        Whether the last three entries of ``z`` are the constrained edge's midpoint and
        scaled angle ``h * phi``.
    ca, cb : int
        Constrained vertices (ignored without a constraint).
    clen, h : float
        Constrained length and angle scale (ignored without a constraint).
    cv, cc, cn, cp, off : ndarray of int64
        Corner arrays (``State.corners``).
    box : ndarray, shape (2,)
    ka, a0, kp, p0, lam : ndarray, shape (F,)
        Per-cell coefficients of ``VertexModel.quadratic_form``.
    protect : ndarray of int64, shape (P, 2)
        Vertex pairs (smaller id first) whose edge is never merged and may turn through zero.
    ftol, maxiter, max_step, memory, merge_length
        As in :class:`intercalate.minimize.Minimizer`.

    Returns
    -------
    stamp : int
        :data:`_KERNEL_STAMP` as it was when this function was compiled.
    status : int
        Index into :data:`STATUS`.
    x : ndarray, shape (V, 2)
        Final positions (the last accepted point).
    f, fmax : float
    iterations, evaluations : int
    close_len : ndarray, shape (m,)
    close_pair : ndarray of int64, shape (m, 2)
        Closing edges found at the last step (status ``"event"``), unsorted.
    """
    n = z0.shape[0]
    nc = cv.shape[0]
    mem = memory if memory > 0 else 0
    rows = mem if mem > 0 else 1
    s_hist = np.empty((rows, n))
    y_hist = np.empty((rows, n))
    rho = np.empty(rows)
    alphas = np.empty(rows)
    head = 0  # oldest entry
    count = 0
    z = z0.copy()
    zn = np.empty(n)
    q = np.empty(n)
    p = np.empty(n)
    gz = np.empty(n)
    gzn = np.empty(n)
    sk = np.empty(n)
    yk = np.empty(n)
    w1 = np.empty(2)
    w2 = np.empty(2)
    seen = np.empty((nc, 2), dtype=np.int64)
    out_len = np.empty(nc)
    out_pair = np.empty((nc, 2), dtype=np.int64)
    x = x0.copy()
    xn = x0.copy()
    mask = _protect_mask(cv, cn, protect)
    nev = 0

    nev += 1
    _unpack(z, x, free, has_con, ca, cb, clen, h)
    f, g, d, length, area, _ = kernel(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam)
    if _is_bad(f, length, area):
        return _KERNEL_STAMP, 4, x, np.inf, np.inf, 0, nev, out_len[:0], out_pair[:0]
    _pull(g, z, gz, free, has_con, ca, cb, clen, h, w1, w2)
    it = 0
    fmax = _absmax(gz)
    while True:
        if fmax < ftol:
            return _KERNEL_STAMP, 0, x, f, fmax, it, nev, out_len[:0], out_pair[:0]
        if it >= maxiter:
            return _KERNEL_STAMP, 1, x, f, fmax, it, nev, out_len[:0], out_pair[:0]
        # two-loop recursion, newest pair first
        for i in range(n):
            q[i] = gz[i]
        _two_loop_newest(q, alphas, s_hist, y_hist, rho, head, count, mem)
        if count > 0:
            idx = (head + count - 1) % mem
            gamma = fixed_dot(s_hist[idx], y_hist[idx]) / fixed_dot(y_hist[idx], y_hist[idx])
            for i in range(n):
                q[i] *= gamma
        _two_loop_oldest(q, alphas, s_hist, y_hist, rho, head, count, mem)
        for i in range(n):
            p[i] = -q[i]
        slope = fixed_dot(p, gz)
        if not slope < 0:
            head = 0
            count = 0
            for i in range(n):
                p[i] = -gz[i]
            slope = -fixed_dot(gz, gz)
        pmax = _absmax(p)
        step = _py_min(1.0, max_step / pmax) if pmax > 0 else 1.0
        if count == 0:
            step = _py_min(step, max_step / _py_max(pmax, 1e-300))
        accepted, fn, gn, dn, ln, used = _line_search(
            z, p, step, slope, f, g, d, length, zn, xn, gzn, mask, free, has_con, ca, cb, clen,
            h, w1, w2, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam,
        )  # fmt: skip
        nev += used
        it += 1
        if not accepted:
            if count > 0:
                head = 0
                count = 0
                continue
            return _KERNEL_STAMP, 2, x, f, fmax, it, nev, out_len[:0], out_pair[:0]
        _pull(gn, zn, gzn, free, has_con, ca, cb, clen, h, w1, w2)
        head, count = _push_pair(z, zn, gz, gzn, sk, yk, s_hist, y_hist, rho, head, count, mem)
        nclose = _closing(cv, cn, dn, ln, gn, mask, merge_length, seen, w1, w2, out_len, out_pair)
        z, zn = zn, z
        gz, gzn = gzn, gz
        x, xn = xn, x
        f, g, d, length = fn, gn, dn, ln
        fmax = _absmax(gz)
        if nclose > 0:
            return (
                _KERNEL_STAMP,
                3,
                x,
                f,
                fmax,
                it,
                nev,
                out_len[:nclose].copy(),
                out_pair[:nclose].copy(),
            )


# --------------------------------------------------------------------------- the wrapper
def _coefficients(minimizer, nf: int):
    """Per-cell ``(ka, a0, kp, p0, lam)``, cached on the minimiser as ``Minimizer._full`` does."""
    c = minimizer._coeffs
    if c is None or c[0] is not minimizer.model or c[1] != nf:
        qf = tuple(
            np.ascontiguousarray(a, dtype=np.float64) * np.ones(nf)
            for a in minimizer.model.quadratic_form(nf)
        )
        minimizer._coeffs = c = (minimizer.model, nf, qf)
    return c[2]


def _loop_args(minimizer, state, coords, protect, z0) -> tuple:
    """The arguments of :func:`_lbfgs_loop` (the first 25 of :func:`_plbfgs_loop`)."""
    x0 = np.ascontiguousarray(state.x, dtype=np.float64)
    z0 = np.ascontiguousarray(z0, dtype=np.float64)
    free = np.ascontiguousarray(coords.free, dtype=np.int64)
    con = coords.constraint
    if con is not None and con.length > 0:
        has_con, ca, cb, clen, h = True, int(con.a), int(con.b), float(con.length), float(coords.h)
    else:
        has_con, ca, cb, clen, h = False, 0, 0, 0.0, 1.0
    cv, cc, cn, cp, off = state.corners
    ka, a0, kp, p0, lam = _coefficients(minimizer, len(state.cells))
    prot = np.array([(int(a), int(b)) for a, b in protect], dtype=np.int64).reshape(-1, 2)
    return (
        z0,
        x0,
        free,
        has_con,
        ca,
        cb,
        clen,
        h,
        cv,
        cc,
        cn,
        cp,
        off,
        np.ascontiguousarray(state.box, dtype=np.float64),
        ka,
        a0,
        kp,
        p0,
        lam,
        prot,
        float(minimizer.ftol),
        int(minimizer.maxiter),
        float(minimizer.max_step),
        int(minimizer.memory),
        float(minimizer.merge_length),
    )


def numba_lbfgs(minimizer, state, coords, protect):
    """Drop-in replacement for ``Minimizer._lbfgs(state, coords, protect)``.

    Parameters
    ----------
    minimizer : Minimizer
        Supplies the model and ``ftol``, ``maxiter``, ``max_step``, ``memory``,
        ``merge_length``.
    state : State
        ``state.x`` is set to the final positions (a new array), except when the starting
        point is already invalid (an inverted cell), where it is left as it was.
    coords : _Coords
    protect : iterable of (int, int)
        Vertex pairs (smaller id first, as ``Minimizer.minimize`` makes them) whose edge is
        never merged and may turn through zero length.

    Returns
    -------
    status : str
        ``"converged"``, ``"maxiter"``, ``"stalled"`` or ``"event"``.
    energy, fmax : float
    iterations, evaluations : int
    closing : list of (int, int)
        With ``"event"``: the vertex pairs of the edges that closed, shortest first.
    """
    args = _loop_args(minimizer, state, coords, protect, coords.pack(state))
    out = _lbfgs_loop(*args)
    if out[0] != _KERNEL_STAMP:
        # cached against an older _kernels.py: rebuild (this also rewrites the cache)
        _lbfgs_loop.recompile()
        out = _lbfgs_loop(*args)
    _, status, x, f, fmax, it, nev, close_len, close_pair = out
    if status != 4:
        state.x = x
    closing = []
    if status == 3:
        out = sorted(
            zip(close_len.tolist(), [(int(a), int(b)) for a, b in close_pair], strict=True)
        )
        closing = [k for _, k in out]
    return STATUS[status], float(f), float(fmax), int(it), int(nev), closing


# --------------------------------------------------------------------------- preconditioned
@njit(cache=True)
def _lu_solve(b, lp, li, lx, ld, up, ui, ux, ud, perm_r, perm_c, work, out):
    """``out = A^-1 b`` with SuperLU's factor ``A = Pr^T L U Pc^T``.

    ``lp, li, lx`` and ``up, ui, ux``: the strict triangles of ``L`` and ``U`` in CSC form;
    ``ld``, ``ud`` their diagonals; ``work`` is scratch of ``b``'s size.
    """
    n = b.shape[0]
    for i in range(n):
        work[perm_r[i]] = b[i]
    for j in range(n):  # L w = Pr b, column by column
        wj = work[j] / ld[j]
        work[j] = wj
        for k in range(lp[j], lp[j + 1]):
            work[li[k]] -= lx[k] * wj
    for j in range(n - 1, -1, -1):  # U v = w
        vj = work[j] / ud[j]
        work[j] = vj
        for k in range(up[j], up[j + 1]):
            work[ui[k]] -= ux[k] * vj
    for i in range(n):
        out[i] = work[perm_c[i]]


@njit(cache=True)
def _pre_solve(r, z, out, where, has_con, clen, h, has_lu, fac, ia, ib, mc0, mc1, w, y, work):
    """``HessianPreconditioner.solve``: ``(J^T M J)^-1 r`` in the minimiser's coordinates.

    ``fac`` is the factor's arrays (:func:`_lu_solve`); ``ia``, ``ib`` the constrained ends
    among the movable vertices and ``mc0``, ``mc1`` the solves of the edge-stretch
    components; ``w``, ``y``, ``work`` scratch of the factor's size.
    """
    lp, li, lx, ld, up, ui, ux, ud, perm_r, perm_c = fac
    n = r.shape[0]
    if not has_lu:
        for i in range(n):
            out[i] = r[i]
        return
    nw = where.shape[0]
    n2 = 2 * nw
    for i in range(w.shape[0]):
        w[i] = 0.0
    for i in range(nw):
        w[2 * where[i]] = r[2 * i]
        w[2 * where[i] + 1] = r[2 * i + 1]
    if not has_con:
        _lu_solve(w, lp, li, lx, ld, up, ui, ux, ud, perm_r, perm_c, work, y)
        for i in range(nw):
            out[2 * i] = y[2 * where[i]]
            out[2 * i + 1] = y[2 * where[i] + 1]
        return
    phi = z[n2 + 2] / h
    u0 = np.cos(phi)
    u1 = np.sin(phi)
    p0 = -u1
    p1 = u0
    k = 0.5 * clen / h
    rm0 = 0.5 * r[n2]
    rm1 = 0.5 * r[n2 + 1]
    rs = r[n2 + 2] / (2.0 * k * k) * k if k > 0 else 0.0
    w[2 * ia] = rm0 - rs * p0
    w[2 * ia + 1] = rm1 - rs * p1
    w[2 * ib] = rm0 + rs * p0
    w[2 * ib + 1] = rm1 + rs * p1
    _lu_solve(w, lp, li, lx, ld, up, ui, ux, ud, perm_r, perm_c, work, y)
    cmc = 0.0
    cy = 0.0
    for c in range(2):
        uc = u0 if c == 0 else u1
        mb = u0 * mc0[2 * ib + c] + u1 * mc1[2 * ib + c]
        ma = u0 * mc0[2 * ia + c] + u1 * mc1[2 * ia + c]
        cmc += (mb - ma) * uc
        cy += (y[2 * ib + c] - y[2 * ia + c]) * uc
    if cmc > 0:
        f = cy / cmc
        for i in range(y.shape[0]):
            y[i] -= f * (u0 * mc0[i] + u1 * mc1[i])
    for i in range(nw):
        out[2 * i] = y[2 * where[i]]
        out[2 * i + 1] = y[2 * where[i] + 1]
    out[n2] = 0.5 * (y[2 * ia] + y[2 * ib])
    out[n2 + 1] = 0.5 * (y[2 * ia + 1] + y[2 * ib + 1])
    if k > 0:
        out[n2 + 2] = ((y[2 * ib] - y[2 * ia]) * p0 + (y[2 * ib + 1] - y[2 * ia + 1]) * p1) / (
            2.0 * k
        )
    else:
        out[n2 + 2] = 0.0


@njit(cache=True)
def _plbfgs_loop(
    z0,
    x0,
    free,
    has_con,
    ca,
    cb,
    clen,
    h,
    cv,
    cc,
    cn,
    cp,
    off,
    box,
    ka,
    a0,
    kp,
    p0,
    lam,
    protect,
    ftol,
    maxiter,
    max_step,
    memory,
    merge_length,
    where,
    has_lu,
    fac,
    ia,
    ib,
    mc0,
    mc1,
    it0,
    stop_at,
):
    """One preconditioned L-BFGS segment, as the Python loop of
    :func:`intercalate.preconditioner.plbfgs_stretch_python`, on plain arrays.

    The arguments up to ``merge_length`` are those of :func:`_lbfgs_loop`; then the
    preconditioner (see :func:`_pre_solve`), the iteration count ``it0`` at ``z0`` and the
    count ``stop_at`` at which the segment returns for a new factor (status 5, "refresh",
    with the current point and an empty history).

    Returns
    -------
    As :func:`_lbfgs_loop` (status 5 added), then the final ``z``.
    """
    n = z0.shape[0]
    nc = cv.shape[0]
    mem = memory if memory > 0 else 0
    rows = mem if mem > 0 else 1
    s_hist = np.empty((rows, n))
    y_hist = np.empty((rows, n))
    rho = np.empty(rows)
    alphas = np.empty(rows)
    head = 0
    count = 0
    z = z0.copy()
    zn = np.empty(n)
    q = np.empty(n)
    p = np.empty(n)
    gz = np.empty(n)
    gzn = np.empty(n)
    sk = np.empty(n)
    yk = np.empty(n)
    w1 = np.empty(2)
    w2 = np.empty(2)
    nm = fac[3].shape[0]
    pw = np.empty(nm)
    py = np.empty(nm)
    pwork = np.empty(nm)
    seen = np.empty((nc, 2), dtype=np.int64)
    out_len = np.empty(nc)
    out_pair = np.empty((nc, 2), dtype=np.int64)
    x = x0.copy()
    xn = x0.copy()
    mask = _protect_mask(cv, cn, protect)
    nev = 0

    nev += 1
    _unpack(z, x, free, has_con, ca, cb, clen, h)
    f, g, d, length, area, _ = kernel(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam)
    if _is_bad(f, length, area):
        return _KERNEL_STAMP, 4, x, np.inf, np.inf, it0, nev, out_len[:0], out_pair[:0], z
    _pull(g, z, gz, free, has_con, ca, cb, clen, h, w1, w2)
    it = it0
    fmax = _absmax(gz)
    while True:
        if fmax < ftol:
            return _KERNEL_STAMP, 0, x, f, fmax, it, nev, out_len[:0], out_pair[:0], z
        if it >= maxiter:
            return _KERNEL_STAMP, 1, x, f, fmax, it, nev, out_len[:0], out_pair[:0], z
        if it >= stop_at:
            return _KERNEL_STAMP, 5, x, f, fmax, it, nev, out_len[:0], out_pair[:0], z
        for i in range(n):
            q[i] = gz[i]
        _two_loop_newest(q, alphas, s_hist, y_hist, rho, head, count, mem)
        for i in range(n):
            sk[i] = q[i]
        _pre_solve(sk, z, q, where, has_con, clen, h, has_lu, fac, ia, ib, mc0, mc1, pw, py, pwork)
        _two_loop_oldest(q, alphas, s_hist, y_hist, rho, head, count, mem)
        for i in range(n):
            p[i] = -q[i]
        slope = fixed_dot(p, gz)
        if not slope < 0:
            head = 0
            count = 0
            _pre_solve(
                gz, z, q, where, has_con, clen, h, has_lu, fac, ia, ib, mc0, mc1, pw, py, pwork
            )
            for i in range(n):
                p[i] = -q[i]
            slope = fixed_dot(p, gz)
            if not slope < 0:
                for i in range(n):
                    p[i] = -gz[i]
                slope = -fixed_dot(gz, gz)
        pmax = _absmax(p)
        step = _py_min(1.0, max_step / pmax) if pmax > 0 else 1.0
        accepted, fn, gn, dn, ln, used = _line_search(
            z, p, step, slope, f, g, d, length, zn, xn, gzn, mask, free, has_con, ca, cb, clen,
            h, w1, w2, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam,
        )  # fmt: skip
        nev += used
        it += 1
        if not accepted:
            if count > 0:
                head = 0
                count = 0
                continue
            return _KERNEL_STAMP, 2, x, f, fmax, it, nev, out_len[:0], out_pair[:0], z
        _pull(gn, zn, gzn, free, has_con, ca, cb, clen, h, w1, w2)
        head, count = _push_pair(z, zn, gz, gzn, sk, yk, s_hist, y_hist, rho, head, count, mem)
        nclose = _closing(cv, cn, dn, ln, gn, mask, merge_length, seen, w1, w2, out_len, out_pair)
        z, zn = zn, z
        gz, gzn = gzn, gz
        x, xn = xn, x
        f, g, d, length = fn, gn, dn, ln
        fmax = _absmax(gz)
        if nclose > 0:
            return (
                _KERNEL_STAMP,
                3,
                x,
                f,
                fmax,
                it,
                nev,
                out_len[:nclose].copy(),
                out_pair[:nclose].copy(),
                z,
            )


def numba_plbfgs_segment(
    minimizer, state, coords, protect, z0, solver, it0: int, stop_at: int
) -> tuple:
    """One compiled segment of the preconditioned L-BFGS stretch (:func:`_plbfgs_loop`).

    Parameters
    ----------
    minimizer : Minimizer
    state : State
        ``state.x`` gives the vertices that do not move (it is not changed here).
    coords : Coordinates
    protect : iterable of (int, int)
    z0 : ndarray, shape (n,)
        Starting point in the minimiser's coordinates.
    solver : tuple
        ``(where, has_lu, factor_arrays, ia, ib, mc0, mc1)``:
        :meth:`intercalate.preconditioner.HessianPreconditioner.compiled_solver`.
    it0, stop_at : int
        Iterations before this segment, and the count at which it returns ``"refresh"``.

    Returns
    -------
    status : str
        ``"converged"``, ``"maxiter"``, ``"stalled"``, ``"event"`` or ``"refresh"``.
    x : ndarray, shape (V, 2)
        The last accepted positions.
    z : ndarray, shape (n,)
    energy, fmax : float
    iterations, evaluations : int
        Iterations in total (from ``it0``), evaluations in this segment.
    closing : list of (int, int)
        With ``"event"``: the closing edges, shortest first.
    """
    args = (
        _loop_args(minimizer, state, coords, protect, z0)
        + tuple(solver)
        + (
            int(it0),
            int(stop_at),
        )
    )
    out = _plbfgs_loop(*args)
    if out[0] != _KERNEL_STAMP:
        _plbfgs_loop.recompile()
        out = _plbfgs_loop(*args)
    _, status, x, f, fmax, it, nev, close_len, close_pair, z = out
    closing = []
    if status == 3:
        pairs = sorted(
            zip(close_len.tolist(), [(int(a), int(b)) for a, b in close_pair], strict=True)
        )
        closing = [k for _, k in pairs]
    return STATUS[status], x, z, float(f), float(fmax), int(it), int(nev), closing

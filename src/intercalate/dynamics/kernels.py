"""Compiled (numba) integrator kernel: many overdamped steps per call.

One call advances the vertex positions (and the cell polarities) by up to ``n_steps``
Euler-Maruyama steps of::

    dx_v = dt * (-mu * grad_v U + v0 * nbar_v) + sqrt(2 * mu * T * dt) * xi_v
    dtheta_c = sqrt(2 * Dr * dt) * eta_c

where ``nbar_v`` is the mean of ``(cos theta_c, sin theta_c)`` over the cells ``c`` that meet
at vertex ``v``. The energy and gradient are computed with the same formulas and the same
order of operations per corner as the minimiser's: they are the functions of
``intercalate._kernels`` (``corner_geometry``,
``energy_gradient_into``), compiled into these loops. numba's cache
does not notice edits to that file, so each compiled function here returns the
``KERNEL_STAMP`` it was built with, and its wrapper recompiles it
when the stamp is stale (as ``intercalate._lbfgs_numba`` does).

The kernel returns early, with a status code, when a step

* makes an edge shorter than ``merge_length`` or turns it through zero length
  (``EVENT``: the step is kept; the caller merges the edge), or
* inverts a cell, gives a non-finite energy, or moves a vertex by more than ``max_drift``
  through its drift alone (``UNSTABLE``: the step is undone; the caller halves it or stops).

Noise is read from caller-supplied arrays (``noise_x``, ``noise_th``) with cursors, so the
stream is independent of how the run is cut into calls (the basis of bitwise resumption).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from .._kernels import KERNEL_STAMP, corner_geometry, energy_gradient_into, kernel

OK = 0
EVENT = 1
UNSTABLE = 2
NOISE = 3

__all__ = ["OK", "EVENT", "UNSTABLE", "NOISE", "run_steps", "energy_gradient", "centres_shapes"]


@njit(cache=True, fastmath=False, error_model="numpy")
def _energy_gradient(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam):
    e, g, _, _, _, _ = kernel(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam)
    return KERNEL_STAMP, e, g


def _fresh(fn, args):
    """``fn(*args)`` without its stamp, recompiled first if it was built against an older
    ``_kernels.py`` (the stamp it returns is not the current one)."""
    out = fn(*args)
    if out[0] != KERNEL_STAMP:
        fn.recompile()
        out = fn(*args)
    return out[1:]


def energy_gradient(
    x: np.ndarray,
    cv: np.ndarray,
    cc: np.ndarray,
    cn: np.ndarray,
    cp: np.ndarray,
    off: np.ndarray,
    box: np.ndarray,
    ka: np.ndarray,
    a0: np.ndarray,
    kp: np.ndarray,
    p0: np.ndarray,
    lam: np.ndarray,
) -> tuple[float, np.ndarray]:
    """Energy and gradient (V, 2) of positions ``x`` (the integrator's own evaluation).

    Parameters
    ----------
    x : ndarray of shape (V, 2)
        Vertex positions.
    cv, cc, cn, cp, off : ndarray of int
        The corner arrays of the tissue (vertex, cell, next and previous corner, cell
        offsets).
    box : ndarray of shape (2,)
    ka, a0, kp, p0, lam : ndarray of shape (F,)
        The per-cell quadratic form (:meth:`intercalate.energy.VertexModel.quadratic_form`).

    Returns
    -------
    energy : float
    gradient : ndarray of shape (V, 2)
    """
    return _fresh(_energy_gradient, (x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam))


@njit(cache=True, fastmath=False, error_model="numpy")
def _run_steps(
    x,
    theta,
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
    inv_deg,
    mu,
    dt,
    amp_x,
    v0,
    amp_th,
    noise_x,
    pos_x,
    noise_th,
    pos_th,
    n_steps,
    merge_length,
    max_drift,
    flags,
):
    """The compiled loop of :func:`run_steps`; its stamp first (see ``_fresh``)."""
    nc = cv.shape[0]
    nf = off.shape[0] - 1
    nv = x.shape[0]
    d = np.empty((nc, 2))
    length = np.empty(nc)
    area = np.empty(nf)
    perim = np.empty(nf)
    d2 = np.empty((nc, 2))
    length2 = np.empty(nc)
    area2 = np.empty(nf)
    perim2 = np.empty(nf)
    ua = np.empty(nf)
    up = np.empty(nf)
    g = np.empty((nv, 2))
    xold = np.empty((nv, 2))
    nx = np.empty(nf)
    ny = np.empty(nf)
    corner_geometry(x, cv, cn, off, box, d, length, area, perim)
    e = energy_gradient_into(cv, cc, cp, d, length, area, perim, ka, a0, kp, p0, lam, ua, up, g)
    active = v0 != 0.0
    for step in range(n_steps):
        if pos_x + 2 * nv > noise_x.shape[0] or pos_th + nf > noise_th.shape[0]:
            return KERNEL_STAMP, NOISE, step, pos_x, pos_th, e, 0
        for v in range(nv):
            xold[v, 0] = x[v, 0]
            xold[v, 1] = x[v, 1]
        # drift: -mu * grad U (+ v0 * mean polarity of the cells at the vertex)
        worst = 0.0
        wv = 0
        for v in range(nv):
            gx = -mu * g[v, 0]
            gy = -mu * g[v, 1]
            s = (gx * gx + gy * gy) * dt * dt
            if s > worst:
                worst = s
                wv = v
        if np.sqrt(worst) > max_drift:
            return KERNEL_STAMP, UNSTABLE, step, pos_x, pos_th, e, -2 - wv
        if active:
            for c in range(nf):
                nx[c] = np.cos(theta[c])
                ny[c] = np.sin(theta[c])
            for v in range(nv):
                g[v, 0] = -mu * g[v, 0]
                g[v, 1] = -mu * g[v, 1]
            for k in range(nc):
                v = cv[k]
                c = cc[k]
                g[v, 0] += v0 * inv_deg[v] * nx[c]
                g[v, 1] += v0 * inv_deg[v] * ny[c]
            for v in range(nv):
                x[v, 0] += dt * g[v, 0] + amp_x * noise_x[pos_x + 2 * v]
                x[v, 1] += dt * g[v, 1] + amp_x * noise_x[pos_x + 2 * v + 1]
        else:
            for v in range(nv):
                x[v, 0] += dt * (-mu * g[v, 0]) + amp_x * noise_x[pos_x + 2 * v]
                x[v, 1] += dt * (-mu * g[v, 1]) + amp_x * noise_x[pos_x + 2 * v + 1]
        corner_geometry(x, cv, cn, off, box, d2, length2, area2, perim2)
        e2 = energy_gradient_into(
            cv, cc, cp, d2, length2, area2, perim2, ka, a0, kp, p0, lam, ua, up, g
        )
        bad = -3
        for c in range(nf):
            if not area2[c] > 0.0:
                bad = c
                break
        if bad == -3 and not np.isfinite(e2):
            bad = -1
        if bad != -3:
            for v in range(nv):
                x[v, 0] = xold[v, 0]
                x[v, 1] = xold[v, 1]
            return KERNEL_STAMP, UNSTABLE, step, pos_x, pos_th, e, bad
        # the step is kept
        pos_x += 2 * nv
        for c in range(nf):
            theta[c] += amp_th * noise_th[pos_th + c]
        pos_th += nf
        e = e2
        closing = -1
        shortest = np.inf
        for k in range(nc):
            dot = d[k, 0] * d2[k, 0] + d[k, 1] * d2[k, 1]
            if length2[k] < merge_length or dot <= 0.0:
                flags[k] = 1
                if length2[k] < shortest:
                    shortest = length2[k]
                    closing = k
        d, d2 = d2, d
        length, length2 = length2, length
        area, area2 = area2, area
        perim, perim2 = perim2, perim
        if closing >= 0:
            return KERNEL_STAMP, EVENT, step + 1, pos_x, pos_th, e, closing
    return KERNEL_STAMP, OK, n_steps, pos_x, pos_th, e, 0


def run_steps(*args: Any) -> tuple:
    """Advance ``x`` (V, 2) and ``theta`` (F,) in place by up to ``n_steps`` steps.

    The arguments, in order: ``x, theta, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam,
    inv_deg, mu, dt, amp_x, v0, amp_th, noise_x, pos_x, noise_th, pos_th, n_steps,
    merge_length, max_drift, flags`` (as ``Dynamics`` passes them).
    ``flags`` (C,) int8 is set to 1 at the corners of every edge that closed in the last
    step (status ``EVENT``); the caller zeroes it.

    Returns
    -------
    status : int
        ``OK`` (all steps done), ``EVENT`` (an edge closed in the last step, kept),
        ``UNSTABLE`` (the last attempted step was undone) or ``NOISE`` (the noise arrays ran
        out before the step; nothing done for it).
    steps : int
        Steps taken (kept).
    pos_x, pos_th : int
        Noise cursors after the kept steps.
    energy : float
        Energy of the final positions.
    bad : int
        ``EVENT``: the corner of the shortest closing edge; ``UNSTABLE``: the inverted cell,
        or ``-1`` for a non-finite energy, ``-2 - v`` for a too-large drift of vertex ``v``.
    """
    return _fresh(_run_steps, args)


@njit(cache=True, fastmath=False, error_model="numpy")
def centres_shapes(
    x: np.ndarray, cv: np.ndarray, cn: np.ndarray, off: np.ndarray, box: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell centroids wrapped into the box (F, 2), areas (F,) and perimeters (F,)."""
    nf = off.shape[0] - 1
    lx, ly = box[0], box[1]
    centres = np.empty((nf, 2))
    area = np.empty(nf)
    perim = np.empty(nf)
    for c in range(nf):
        o = cv[off[c]]
        rx = 0.0
        ry = 0.0
        a = 0.0
        p = 0.0
        sx = 0.0
        sy = 0.0
        for k in range(off[c], off[c + 1]):
            i = cv[k]
            j = cv[cn[k]]
            dx = x[j, 0] - x[i, 0]
            dy = x[j, 1] - x[i, 1]
            dx -= lx * np.round(dx / lx)
            dy -= ly * np.round(dy / ly)
            r2x = rx + dx
            r2y = ry + dy
            cr = rx * r2y - r2x * ry
            a += cr
            sx += (rx + r2x) * cr
            sy += (ry + r2y) * cr
            p += np.sqrt(dx * dx + dy * dy)
            rx = r2x
            ry = r2y
        a *= 0.5
        area[c] = a
        perim[c] = p
        cx = x[o, 0] + sx / (6.0 * a)
        cy = x[o, 1] + sy / (6.0 * a)
        centres[c, 0] = cx - lx * np.floor(cx / lx)
        centres[c, 1] = cy - ly * np.floor(cy / ly)
    return centres, area, perim

"""Compiled (numba) energy-and-gradient kernel, written once for every compiled caller.

Same formulas, same order of operations per corner as
:func:`intercalate.energy.energy_and_gradient`; results agree with the numpy kernel to
rounding error (tested to 1e-12). Imported only when numba is installed.

The two pieces, :func:`corner_geometry` (edge vectors, lengths, areas, perimeters) and
:func:`energy_gradient_into` (energy and gradient from them), write into arrays the caller
owns, so the minimiser's kernel (:func:`kernel`, inlined by the compiled L-BFGS loop of
:mod:`intercalate._lbfgs_numba`) and the integrator's step loop
(:mod:`intercalate.dynamics.kernels`) run the same code.

numba's on-disk cache (``cache=True``) notices edits to the file of a cached function only,
not to this file whose functions it calls: a compiled caller elsewhere returns
:data:`KERNEL_STAMP` as it was when it was compiled, and its Python wrapper recompiles it
when the stamp is stale (:func:`source_stamp`).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
from numba import njit

__all__ = [
    "KERNEL_STAMP",
    "corner_geometry",
    "energy_gradient_into",
    "kernel",
    "numba_energy_gradient_geometry",
    "source_stamp",
]


def source_stamp(path: str | Path) -> int:
    """First 60 bits of the SHA-256 of a file's bytes (0 if it cannot be read).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    int
    """
    try:
        return int(hashlib.sha256(Path(path).read_bytes()).hexdigest()[:15], 16)
    except OSError:
        return 0


#: :func:`source_stamp` of this file: compiled callers elsewhere build it in as a constant.
KERNEL_STAMP = source_stamp(__file__)


@njit(cache=True, fastmath=False, error_model="numpy")
def _cell_geometry(c, x, cv, cn, off, box, d, length, area, perim):
    """Cell ``c``: the edge vector and length of each of its corners (minimum image), then
    its area and perimeter, written in place."""
    lx, ly = box[0], box[1]
    hx, hy = 0.5 * lx, 0.5 * ly
    rx = 0.0
    ry = 0.0
    a = 0.0
    p = 0.0
    for k in range(off[c], off[c + 1]):
        i = cv[k]
        j = cv[cn[k]]
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        # the minimum image d - L round(d / L); a nonzero |d| < L/2 is its own image (round
        # gives +-0 there), which skips the rounding for all but the edges across the box
        if not (abs(dx) < hx and dx != 0.0):
            dx -= lx * np.round(dx / lx)
        if not (abs(dy) < hy and dy != 0.0):
            dy -= ly * np.round(dy / ly)
        d[k, 0] = dx
        d[k, 1] = dy
        length[k] = np.sqrt(dx * dx + dy * dy)
        a += rx * d[k, 1] - ry * d[k, 0]
        rx += d[k, 0]
        ry += d[k, 1]
        p += length[k]
    area[c] = 0.5 * a
    perim[c] = p


@njit(cache=True, fastmath=False, error_model="numpy")
def _cell_energy(c, area, perim, ka, a0, kp, p0, lam, ua, up):
    """Cell ``c``'s energy, returned; ``dU/dA`` and ``dU/dP`` into ``ua[c]``, ``up[c]``."""
    da = area[c] - a0[c]
    dp = perim[c] - p0[c]
    ua[c] = 2.0 * ka[c] * da
    up[c] = 2.0 * kp[c] * dp + lam[c]
    return ka[c] * da * da + kp[c] * dp * dp + lam[c] * perim[c]


@njit(cache=True, fastmath=False, error_model="numpy")
def _corner_gradient(k, c, cv, cp, d, length, ua, up, g):
    """Add corner ``k``'s (of cell ``c``) part of the gradient to its vertex's row of ``g``."""
    q = cp[k]
    sx = d[q, 0] + d[k, 0]
    sy = d[q, 1] + d[k, 1]
    wa = 0.5 * ua[c]
    wp = up[c]
    tqx = d[q, 0] / length[q]
    tqy = d[q, 1] / length[q]
    tkx = d[k, 0] / length[k]
    tky = d[k, 1] / length[k]
    v = cv[k]
    g[v, 0] += wa * sy + wp * (tqx - tkx)
    g[v, 1] += -wa * sx + wp * (tqy - tky)


@njit(cache=True, fastmath=False, error_model="numpy")
def corner_geometry(x, cv, cn, off, box, d, length, area, perim):
    """Edge vectors ``d`` (C, 2) and lengths (C,) of every corner's outgoing edge (minimum
    image in the periodic ``box``), and cell areas and perimeters (F,), written in place."""
    for c in range(off.shape[0] - 1):
        _cell_geometry(c, x, cv, cn, off, box, d, length, area, perim)


@njit(cache=True, fastmath=False, error_model="numpy")
def energy_gradient_into(cv, cc, cp, d, length, area, perim, ka, a0, kp, p0, lam, ua, up, g):
    """The energy of the quadratic form ``(ka, a0, kp, p0, lam)`` (per cell), returned, and
    its gradient, written into ``g`` (V, 2); ``ua``, ``up`` (F,) are scratch space."""
    e = 0.0
    for c in range(area.shape[0]):
        e += _cell_energy(c, area, perim, ka, a0, kp, p0, lam, ua, up)
    g[:, :] = 0.0
    for k in range(cv.shape[0]):
        _corner_gradient(k, cc[k], cv, cp, d, length, ua, up, g)
    return e


@njit(cache=True, fastmath=False, error_model="numpy")
def kernel(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam):
    """Energy, gradient (V, 2), edge vectors (C, 2), lengths (C,), areas and perimeters (F,)
    of positions ``x``, for the quadratic form ``(ka, a0, kp, p0, lam)`` (per cell).

    :func:`corner_geometry` and :func:`energy_gradient_into` in one pass over the cells
    (each cell's corners are contiguous, and a corner's previous corner is of its own cell):
    the same operations in the same order (energy summed cell by cell, the gradient corner
    by corner), so bitwise the same results, with each cell's data read once.
    """
    nc = cv.shape[0]
    nf = off.shape[0] - 1
    d = np.empty((nc, 2))
    length = np.empty(nc)
    area = np.empty(nf)
    perim = np.empty(nf)
    ua = np.empty(nf)
    up = np.empty(nf)
    g = np.zeros((x.shape[0], 2))
    e = 0.0
    for c in range(nf):
        _cell_geometry(c, x, cv, cn, off, box, d, length, area, perim)
        e += _cell_energy(c, area, perim, ka, a0, kp, p0, lam, ua, up)
        for k in range(off[c], off[c + 1]):
            _corner_gradient(k, c, cv, cp, d, length, ua, up, g)
    return e, g, d, length, area, perim


def numba_energy_gradient_geometry(coeffs, x, corners, box):
    """Energy, gradient (V, 2), edge vectors (C, 2), lengths (C,), areas and perimeters (F,).

    ``coeffs`` is the tuple ``(ka, a0, kp, p0, lam)`` of
    :meth:`intercalate.energy.VertexModel.quadratic_form`.
    """
    cv, cc, cn, cp, off = corners
    ka, a0, kp, p0, lam = coeffs
    return kernel(
        np.ascontiguousarray(x, dtype=np.float64),
        cv,
        cc,
        cn,
        cp,
        off,
        np.asarray(box, dtype=np.float64),
        ka,
        a0,
        kp,
        p0,
        lam,
    )

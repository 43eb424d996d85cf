"""Compiled (numba) energy-and-gradient kernel.

Same formulas, same order of operations per corner as
:func:`intercalate.energy.energy_and_gradient`; results agree with the numpy kernel to
rounding error (tested to 1e-12). Imported only when numba is installed.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, error_model="numpy")
def _kernel(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam):
    nc = cv.shape[0]
    nf = off.shape[0] - 1
    nv = x.shape[0]
    d = np.empty((nc, 2))
    length = np.empty(nc)
    lx, ly = box[0], box[1]
    for k in range(nc):
        i = cv[k]
        j = cv[cn[k]]
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        dx -= lx * np.round(dx / lx)
        dy -= ly * np.round(dy / ly)
        d[k, 0] = dx
        d[k, 1] = dy
        length[k] = np.sqrt(dx * dx + dy * dy)
    area = np.zeros(nf)
    perim = np.zeros(nf)
    for c in range(nf):
        rx = 0.0
        ry = 0.0
        a = 0.0
        p = 0.0
        for k in range(off[c], off[c + 1]):
            a += rx * d[k, 1] - ry * d[k, 0]
            rx += d[k, 0]
            ry += d[k, 1]
            p += length[k]
        area[c] = 0.5 * a
        perim[c] = p
    e = 0.0
    ua = np.empty(nf)
    up = np.empty(nf)
    for c in range(nf):
        da = area[c] - a0[c]
        dp = perim[c] - p0[c]
        e += ka[c] * da * da + kp[c] * dp * dp + lam[c] * perim[c]
        ua[c] = 2.0 * ka[c] * da
        up[c] = 2.0 * kp[c] * dp + lam[c]
    g = np.zeros((nv, 2))
    for k in range(nc):
        c = cc[k]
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
    return e, g, d, length, area, perim


def numba_energy_gradient_geometry(coeffs, x, corners, box):
    """Energy, gradient (V, 2), edge vectors (C, 2), lengths (C,), areas and perimeters (F,).

    ``coeffs`` is the tuple ``(ka, a0, kp, p0, lam)`` of
    :meth:`intercalate.energy.VertexModel.quadratic_form`.
    """
    cv, cc, cn, cp, off = corners
    ka, a0, kp, p0, lam = coeffs
    return _kernel(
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

"""Dot products whose rounding does not depend on how many threads BLAS may use.

OpenBLAS's ``ddot`` (numpy's ``np.dot`` of two vectors, and numba's, which calls scipy's
OpenBLAS build with the same kernels) runs on one thread up to 10,000 elements and above that
splits the sum over the threads it may use. Each thread count rounds the sum differently, so a
minimisation of a tissue of more than about 2,500 cells (four coordinates a cell) took other
iterates under other thread counts: the same 4,096-cell spec relaxed to different minima
(other energies, other passive T1s) on one BLAS thread and on two, that is, the survey's
workers (one thread each) and a scene's own process (every thread) built different tissues
under the same key.

:func:`fixed_dot` is ``np.dot`` up to :data:`BLAS_ONE_THREAD` elements, bitwise (every
tissue of up to 2,500 cells is computed exactly as before), and above that the sum, in order,
of ``np.dot`` over blocks of :data:`DOT_BLOCK` elements, each short enough to run on one
thread. The minimisers' loops (the Python ones and their compiled twins,
``intercalate._lbfgs_numba``) take every dot product of whole vectors through it.

Other BLAS builds (MKL, BLIS) may thread at other lengths; ``tests/test_reduction.py`` checks
the one this project installs, by running a relaxation under one and two BLAS threads.
"""

from __future__ import annotations

import numpy as np

__all__ = ["BLAS_ONE_THREAD", "DOT_BLOCK", "fixed_dot"]

#: Longest vectors whose ``ddot`` OpenBLAS computes on one thread (interface ``ddot``: the
#: thread count is 1 for ``n <= 10000``).
BLAS_ONE_THREAD = 10_000

#: Block length of a longer dot product (a power of two below :data:`BLAS_ONE_THREAD`).
DOT_BLOCK = 8192


def fixed_dot(a: np.ndarray, b: np.ndarray) -> float:
    """The dot product of two 1-D float arrays, rounded the same under any number of BLAS threads.

    Parameters
    ----------
    a, b : ndarray, shape (n,)
        Contiguous float64 vectors of one length.

    Returns
    -------
    float
        ``np.dot(a, b)`` for ``n <= BLAS_ONE_THREAD``; above, the block sums of
        ``DOT_BLOCK`` elements added in order.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.arange(20_000.0) % 7
    >>> blocks = [float(np.dot(a[i : i + 8192], a[i : i + 8192])) for i in (0, 8192, 16384)]
    >>> fixed_dot(a, a) == blocks[0] + blocks[1] + blocks[2]
    True
    >>> fixed_dot(a[:100], a[:100]) == float(np.dot(a[:100], a[:100]))
    True
    """
    n = a.shape[0]
    if n <= BLAS_ONE_THREAD:
        return float(np.dot(a, b))
    s = 0.0
    for i in range(0, n, DOT_BLOCK):
        s += np.dot(a[i : i + DOT_BLOCK], b[i : i + DOT_BLOCK])
    return float(s)

"""Certified stationary points: is a converged state a minimum, a saddle, or degenerate?

After a minimisation converges (force below ``ftol``, every multi-fold vertex tested for
splitting), :func:`certify` looks at the second derivative in the minimiser's coordinates
(free vertices, and the midpoint and angle of a constrained edge; :mod:`intercalate.hessian`):

``index``
    the number of eigenvalues below ``-tol`` (the inertia of a factorisation of
    ``H + tol I``, Sylvester's law), with ``tol`` the zero-eigenvalue rule below;
``min_eigenvalue``
    the lowest eigenvalue with the two rigid translations projected out (exact zero modes of
    the periodic energy), by dense ``eigh`` for small systems and shift-invert ``eigsh``
    below the spectrum for large ones. At a saddle the shift comes from spectrum slicing
    (:func:`lowest_eigenpair`): the inertia of ``H - s I`` for ``s = -2 tol, -4 tol, ...``
    finds a shift within a factor 2 of the lowest eigenvalue, which shift-invert then
    resolves in a few iterations. (Lanczos for the smallest eigenvalue, which this replaces,
    took minutes a call on the flat landscapes near ``p0*``: a 1024-cell T1 path at
    ``p0 = 3.86`` with hundreds of eigenvalues within ``1e-8`` of zero.)

What is certified (``kind``):

``"minimum"``
    ``index == 0`` and ``min_eigenvalue > tol``: a strict local minimum (isolated up to
    translation).
``"degenerate minimum"``
    ``index == 0`` but eigenvalues within ``tol`` of zero besides the translations (floppy
    modes): no direction of negative curvature; second order cannot tell a flat minimum from
    a higher-order saddle. Counted as certified (the second-order necessary condition holds).
``"global minimum"``
    the model is a sum of squares (no line tension: the energy is non-negative) and
    ``energy <= ftol**2``: a global minimum to within ``ftol**2`` whatever the zero modes
    (the floppy tissues above the rigidity transition). No eigenvalue is computed.
``"saddle"``
    ``index > 0``: not a minimum. By default the minimiser steps down the lowest eigenvector
    and goes on (:func:`escape_saddle`); it reports ``converged`` only at a certified state.

**The zero-eigenvalue rule** (one rule for the whole package: the relaxation's certificate
here and the moduli of :mod:`intercalate.elasticity`): an eigenvalue ``lambda`` of a Hessian
is *zero* when ``|lambda| <= tol``, *negative* when ``lambda < -tol``, with
:func:`zero_eigenvalue_tol`, ``tol = ZERO_EIGENVALUE_RTOL * scale + ftol``,
``ZERO_EIGENVALUE_RTOL = 1e-8``, ``scale`` the largest diagonal entry of the Hessian
(:func:`hessian_scale`; energy per length squared) and ``ftol`` the force tolerance the
state was converged to. A state converged to ``ftol`` sits up to about
``ftol / stiffness`` from the stationary point, and the Hessian's eigenvalues move by about
that much: below ``tol`` the sign of an eigenvalue is not resolved. So a state the
relaxation certified (no eigenvalue below ``-tol``) is never "not a minimum" for the
modulus, and a mode the relaxation counts as floppy is a zero mode of the modulus
(``tests/test_stability.py`` and ``tests/test_elasticity.py`` check both).

Multi-fold vertices are kinks of the energy. The minimiser works on the manifold where they
stay merged, where the energy is smooth; the certificate is then that of a minimum **on the
merged manifold**, and together with the split test (every way of opening each unpinned
multi-fold vertex raises the energy to first order) of a minimum of the full energy. A
vertex pinned four-fold (the T1 point) is never opened: the state is certified only on the
merged manifold, and ``note`` says so.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import ArpackNoConvergence

from .hessian import (
    DENSE_EIGEN_BELOW,
    assembler_for,
    lowest_eigenvalues,
    reduced_hessian,
    translation_modes,
)
from .newton import factor_with_inertia, is_sum_of_squares

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Collection

    from .minimize import Minimizer
    from .workstate import Coordinates, EdgeLength, State

__all__ = [
    "LANCZOS_MAXITER",
    "ZERO_EIGENVALUE_RTOL",
    "Certificate",
    "certify",
    "escape_saddle",
    "hessian_index",
    "hessian_scale",
    "lowest_eigenpair",
    "reduced_hessian_of",
    "shifted",
    "zero_eigenvalue_tol",
]

#: Restarts of the Lanczos run of :func:`lowest_eigenpair` where the inertia is unknown
#: (dense ``eigh`` after them).
LANCZOS_MAXITER = 300

#: Relative part of the zero-eigenvalue rule (times :func:`hessian_scale`).
ZERO_EIGENVALUE_RTOL = 1e-8


def hessian_scale(h: sp.spmatrix | np.ndarray, index: np.ndarray | None = None) -> float:
    """The scale of a Hessian in the zero-eigenvalue rule: its largest ``|diagonal entry|``.

    Parameters
    ----------
    h : sparse matrix or ndarray, shape (n, n)
    index : array of int, optional
        Only these rows (the degrees of freedom in use, e.g. the live vertices').

    Returns
    -------
    float
        Energy per length squared (0 for an empty matrix).
    """
    d = np.abs(np.asarray(h.diagonal(), dtype=float))
    if index is not None:
        d = d[np.asarray(index, dtype=int)]
    return float(d.max()) if d.size else 0.0


def zero_eigenvalue_tol(scale: float, ftol: float) -> float:
    """The zero-eigenvalue rule: ``|lambda| <= ZERO_EIGENVALUE_RTOL * scale + ftol`` is zero.

    Parameters
    ----------
    scale : float
        :func:`hessian_scale` of the Hessian (energy per length squared).
    ftol : float
        The force tolerance the state was converged to (largest gradient component).

    Returns
    -------
    float
        ``tol``: eigenvalues in ``[-tol, tol]`` are zero modes, below ``-tol`` negative.

    Examples
    --------
    >>> round(zero_eigenvalue_tol(10.0, 1e-9), 12)
    1.01e-07
    """
    return ZERO_EIGENVALUE_RTOL * max(float(scale), 1e-300) + float(ftol)


@dataclass(frozen=True)
class Certificate:
    """Second-order verdict on a converged state (see the module docstring).

    Attributes
    ----------
    kind : str
        ``"minimum"``, ``"degenerate minimum"``, ``"global minimum"`` or ``"saddle"``.
    index : int
        Eigenvalues below ``-tol`` (-1: not computed, for a global minimum).
    min_eigenvalue : float
        Lowest eigenvalue without the translations (NaN if not computed).
    tol : float
        The eigenvalue tolerance used.
    note : str
        What is certified (merged manifold, pinned vertices).
    """

    kind: str
    index: int
    min_eigenvalue: float
    tol: float
    note: str = ""
    vector: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def certified(self) -> bool:
        """Whether the state is certified as a (local or global) minimum."""
        return self.kind != "saddle"


def reduced_hessian_of(
    mini: Minimizer, state: State, coords: Coordinates
) -> tuple[sp.csr_matrix, np.ndarray, tuple[np.ndarray, ...]]:
    """``(H_z, z, coeffs)``: the exact Hessian at ``state`` in the coordinates ``coords``, the
    packed coordinates, and the per-cell coefficients of the model's quadratic form."""
    nf = len(state.cells)
    coeffs = tuple(np.asarray(q, dtype=float) * np.ones(nf) for q in mini.model.quadratic_form(nf))
    z = coords.pack(state)
    x = coords.unpack(z, state.x)
    _, g, *_ = mini.full_evaluation(x, state)
    h = assembler_for(state.corners, len(state.x)).matrix(mini.model, x, state.box, coeffs)
    return reduced_hessian(h, g, coords, z), z, coeffs


#: The last few certificates, by everything they depend on (see :func:`certify`).
_CERTIFICATES: OrderedDict = OrderedDict()
_CERTIFICATE_CACHE_SIZE = 8


def _certificate_key(mini, state, coords, energy, pinned, eigenvalue) -> tuple:
    """Everything a certificate depends on, exactly (bytes of the arrays, not a digest)."""
    c = coords.constraint
    con = None if c is None else (int(c.a), int(c.b), float(c.length))
    return (
        id(mini.model),
        mini.kernel_name,
        float(mini.ftol),
        bool(eigenvalue),
        float(energy),
        tuple(sorted(int(v) for v in pinned)),
        con,
        np.ascontiguousarray(coords.free).tobytes(),
        np.ascontiguousarray(state.x).tobytes(),
        np.ascontiguousarray(state.box).tobytes(),
        *(np.ascontiguousarray(a).tobytes() for a in state.corners),
    )


def certify(
    mini: Minimizer,
    state: State,
    coords: Coordinates,
    energy: float,
    pinned: Collection[int] = (),
    eigenvalue: bool = True,
) -> Certificate:
    """The :class:`Certificate` of a converged state.

    The last few certificates are kept, keyed by every input they depend on (the model,
    ``ftol``, the positions, cells, box, coordinates, constraint, pinned vertices, energy):
    every T1 path of a survey starts by relaxing the same tissue, already at its minimum,
    and certifies it once, not once per edge.

    Parameters
    ----------
    mini : Minimizer
    state : State
    coords
        The minimiser's coordinates of the state (constraint included).
    energy : float
        The state's energy.
    pinned : iterable of int
        Vertices kept merged (certified on the merged manifold only).
    eigenvalue : bool, default True
        Compute ``min_eigenvalue``. Without it the kind comes from inertia alone, which is
        cheaper: a factorisation of ``H - tol I`` whose only negative pivots are the
        translations' certifies a minimum by itself; otherwise that of ``H + tol I`` tells a
        saddle (negative pivots) from a degenerate minimum (eigenvalues within ``tol`` of
        zero besides the translations); a
        saddle's eigenvector (for :func:`escape_saddle`) is then computed only when needed.
    """
    key = _certificate_key(mini, state, coords, energy, pinned, eigenvalue)
    got = _CERTIFICATES.get(key)
    if got is not None and got[0] is mini.model:
        _CERTIFICATES.move_to_end(key)
        return got[1]
    cert = _certify(mini, state, coords, energy, pinned, eigenvalue)
    _CERTIFICATES[key] = (mini.model, cert)
    while len(_CERTIFICATES) > _CERTIFICATE_CACHE_SIZE:
        _CERTIFICATES.popitem(last=False)
    return cert


def _certify(mini, state, coords, energy, pinned, eigenvalue) -> Certificate:
    """:func:`certify` without the cache."""
    deg = state.degrees()
    pinned = [v for v in pinned if 0 <= v < len(deg) and deg[v] > 3]
    free_multi = int(np.count_nonzero(deg > 3)) - len(pinned)
    notes = []
    if pinned:
        notes.append(
            f"{len(pinned)} pinned multi-fold vertex(es): a minimum on the merged manifold only"
        )
    if free_multi:
        notes.append(
            f"{free_multi} multi-fold vertex(es) (kinks): a minimum on the merged manifold, "
            "and every split raises the energy to first order"
        )
    if coords.constraint is not None:
        notes.append("with the edge-length constraint")
    note = "; ".join(notes)
    hz, z, coeffs = reduced_hessian_of(mini, state, coords)
    n = hz.shape[0]
    scale = hessian_scale(hz) if n else 1.0
    tol = zero_eigenvalue_tol(scale, mini.ftol)
    if is_sum_of_squares(coeffs) and energy <= mini.ftol**2:
        return Certificate("global minimum", -1, float("nan"), tol, note)
    if n == 0:
        return Certificate("minimum", 0, float("nan"), tol, note)
    modes = translation_modes(coords, n)
    low = -1
    if not eigenvalue:
        # One factorisation settles the common case: if only the translations (exact zero
        # modes) lie below +tol, no eigenvalue is below -tol and the rest are above +tol.
        _, low = factor_with_inertia(shifted(hz, -tol))
        if 0 <= low <= modes.shape[1]:
            return Certificate("minimum", 0, float("nan"), tol, note)
    _, neg = factor_with_inertia(shifted(hz, tol))
    if not eigenvalue and neg >= 0:
        if neg > 0:
            return Certificate("saddle", neg, float("nan"), tol, note)
        if low >= 0:
            return Certificate("degenerate minimum", 0, float("nan"), tol, note)
    mu, vec = lowest_eigenpair(hz, modes, tol, scale, negatives=neg)
    if neg < 0:  # pivoting was not symmetric: fall back on the eigenvalue alone
        neg = int(mu < -tol)
    if neg > 0 or mu < -tol:
        return Certificate("saddle", max(neg, 1), mu, tol, note, vec)
    kind = "minimum" if mu > tol else "degenerate minimum"
    return Certificate(kind, 0, mu, tol, note)


def lowest_eigenpair(
    hz: sp.spmatrix,
    modes: np.ndarray,
    tol: float,
    scale: float,
    negatives: int | None = None,
) -> tuple[float, np.ndarray | None]:
    """The lowest eigenvalue of ``hz`` (``modes`` projected out) and its eigenvector.

    Up to :data:`~intercalate.hessian.DENSE_EIGEN_BELOW` unknowns by dense ``eigh``. Above, by
    shift-invert ``eigsh`` around a shift ``s`` below the whole spectrum, found by the inertia
    of factorisations of ``hz - s I`` (Sylvester's law: the number of negative pivots is the
    number of eigenvalues below ``s``): ``s = -(tol + 1e-3 scale)`` when no eigenvalue is below
    ``-tol``; otherwise ``s = -2 tol, -4 tol, ...`` until none is below ``s``, so the lowest
    eigenvalue lies in ``[s, s/2)`` and shift-invert separates it from the rest in a few
    iterations however many eigenvalues crowd near zero. Where a factorisation cannot count
    (non-symmetric pivoting, a zero pivot): Lanczos of at most :data:`LANCZOS_MAXITER` restarts.
    Where ARPACK does not converge: dense ``eigh``.

    Parameters
    ----------
    hz : sparse matrix, shape (n, n)
        A reduced Hessian (symmetric), energy per length squared.
    modes : ndarray, shape (n, m)
        Orthonormal columns projected out (the translations; ``m`` may be 0).
    tol : float
        The zero-eigenvalue rule's tolerance (:func:`zero_eigenvalue_tol`).
    scale : float
        :func:`hessian_scale` of ``hz``.
    negatives : int, optional
        The number of eigenvalues below ``-tol`` if already known (a certificate's inertia;
        negative if unknown).

    Returns
    -------
    value : float
        ``nan`` for an empty matrix.
    vector : ndarray, shape (n,), or None
        Unit eigenvector (``None`` for an empty matrix).

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> h = sp.diags(np.r_[-2e-7, np.full(99, 1e-9), np.linspace(1.0, 2.0, 100)]).tocsr()
    >>> value, vector = lowest_eigenpair(h, np.zeros((200, 0)), tol=1e-8, scale=2.0)
    >>> round(value / -2e-7, 6), int(np.argmax(abs(vector)))
    (1.0, 0)
    """
    n = hz.shape[0]
    if n == 0:
        return float("nan"), None
    if n > DENSE_EIGEN_BELOW:
        if negatives is None:
            _, negatives = factor_with_inertia(shifted(hz, tol))
        sigma = None
        if negatives == 0:
            sigma = -(tol + 1e-3 * scale)
        elif negatives > 0:
            s, bound = -2.0 * tol, -(2.0 * scale + 1.0)
            while s >= bound:
                _, below = factor_with_inertia(shifted(hz, -s))
                if below < 0:
                    break
                if below == 0:
                    sigma = s
                    break
                s *= 2.0
        try:
            if sigma is not None:
                w, v = lowest_eigenvalues(hz, modes, k=1, sigma=sigma, tol=1e-6)
            else:  # the inertia is unknown: a short Lanczos run
                w, v = lowest_eigenvalues(hz, modes, k=1, tol=1e-6, maxiter=LANCZOS_MAXITER)
            return float(w[0]), v[:, 0]
        except ArpackNoConvergence:
            pass
    w, v = lowest_eigenvalues(hz, modes, k=1, dense_below=n)
    return float(w[0]), v[:, 0]


def shifted(h: sp.spmatrix, s: float) -> sp.csr_matrix:
    """``h + s I`` of a square sparse matrix: bitwise ``h + s * identity``, cheaper.

    For a CSR matrix in canonical form with every diagonal entry stored (a Hessian's) the
    diagonal is shifted in a copy of the data, which is what the sparse sum computes entry
    by entry; otherwise (or where a shifted entry would be exactly zero, which the sum
    drops) the sparse sum itself.

    Parameters
    ----------
    h : sparse matrix, shape (n, n)
    s : float

    Returns
    -------
    scipy.sparse.csr_matrix
    """
    n = h.shape[0]
    if sp.isspmatrix_csr(h) and h.has_canonical_format:
        rows = np.repeat(np.arange(n), np.diff(h.indptr))
        diag = np.flatnonzero(h.indices == rows)
        if len(diag) == n:
            data = h.data.copy()
            data[diag] = data[diag] + s
            if np.all(data[diag] != 0):
                return sp.csr_matrix((data, h.indices, h.indptr), shape=h.shape)
    if s < 0:
        return h - (-s) * sp.identity(n, format="csc")
    return h + s * sp.identity(n, format="csc")


def escape_saddle(
    mini: Minimizer,
    state: State,
    coords: Coordinates,
    protect: Collection[tuple[int, int]] = (),
    vector: np.ndarray | None = None,
) -> bool:
    """Step ``state`` down the lowest eigenvector of the reduced Hessian (in place).

    ``vector``: that eigenvector if known (a saddle's :class:`Certificate` carries it).
    Both signs are tried, from a largest vertex move of ``max_step`` halving down to
    ``1e-9 * max_step``; a step is taken only if it lowers the energy and keeps every cell
    positive and every unprotected edge from turning through zero.

    Returns
    -------
    bool
        Whether a step was taken.
    """
    z = coords.pack(state)
    if vector is None:
        hz, z, _ = reduced_hessian_of(mini, state, coords)
        modes = translation_modes(coords, hz.shape[0])
        scale = hessian_scale(hz) if hz.shape[0] else 1.0
        mu, vector = lowest_eigenpair(hz, modes, zero_eigenvalue_tol(scale, mini.ftol), scale)
        if not mu < 0:
            return False
    v = vector / max(np.max(np.abs(vector)), 1e-300)
    x0 = state.x
    e0, _, d0, *_ = mini.full_evaluation(x0, state)
    mask = mini.protect_mask(state, protect)
    step = mini.max_step
    while step > 1e-9 * mini.max_step:
        best = None
        for sign in (1.0, -1.0):
            en, gn, xn, dn, _ = mini.trial(z + sign * step * v, coords, x0, state)
            if (
                gn is not None
                and not mini.reverses(d0, dn, mask)
                and en < e0
                and (best is None or en < best[0])
            ):
                best = (en, xn)
        if best is not None:
            state.x = best[1]
            return True
        step *= 0.5
    return False


def hessian_index(mini: Minimizer, state: State, constraint: EdgeLength | None = None) -> int:
    """Number of Hessian eigenvalues below ``-tol`` at ``state`` (the certificate's rule).

    Without a constraint this is the Morse index of the free energy: 1 at a simple saddle
    (the T1 barrier state, where the energy is smooth there), 0 at a minimum. -1 if the
    inertia could not be read off the factorisation.
    """
    from .minimize import Coordinates

    coords = Coordinates(state, constraint)
    hz, _, _ = reduced_hessian_of(mini, state, coords)
    n = hz.shape[0]
    if n == 0:
        return 0
    tol = zero_eigenvalue_tol(hessian_scale(hz), mini.ftol)
    _, neg = factor_with_inertia(shifted(hz, tol))
    return neg

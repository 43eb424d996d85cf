"""Newton minimisation stretch: the ``method="newton"`` of :class:`~intercalate.minimize.Minimizer`.

One stretch relaxes a state with fixed cells (between merges and splits), with the same
contract as the L-BFGS and FIRE stretches: it returns ``(status, energy, max_force,
iterations, evaluations, closing_edges)``, refuses trial steps that invert a cell, make an
edge of zero length or turn an unprotected edge through zero, and stops with ``"event"`` as
soon as edges close (shorter than ``merge_length`` and pulled shut), so merges and the split
tests are exactly those of the other methods.

Each iteration
--------------
1. The exact Hessian ``H`` in the minimiser's coordinates (:mod:`intercalate.hessian`).
2. ``H + lam I`` is factorised by SuperLU with symmetric ordering and no pivoting, so the
   signs of the pivots are the inertia (Sylvester): the number of eigenvalues below
   ``-lam``. ``lam = 1e-10 * scale + min(fmax, 1e-2 * scale)`` (``scale``: the largest
   diagonal entry) regularises the two translations and the floppy modes, whose eigenvalues
   are zero, and vanishes as the force does (Levenberg-Marquardt-like; quadratic
   convergence at an isolated minimum, no blow-up along degenerate directions).
3. Positive definite: the Newton step ``p = -(H + lam I)^-1 g``. Indefinite: ``lam`` grows
   tenfold from ``1e-4 * scale`` until the factor is positive definite, the lowest
   eigenpair ``(mu, v)`` of ``H`` is found by shift-invert with that factor, ``H`` is
   factorised again shifted just past it, by ``-mu + lam`` (kept if positive definite), and
   the step is that shifted Newton step plus a move down ``v`` (sign against the gradient,
   largest component ``max_step``): a saddle is left even where the force vanishes. The
   tight shift matters on flat landscapes near the rigidity transition, where ``|mu|`` is
   far below the ladder's first rung (``-1e-5`` against ``6e-3`` on a 64-cell tissue at
   ``p0 = 3.90``) and the ladder's step is a short gradient step: more than 10 minutes
   there with the ladder, 178 iterations and 2 s with the tight shift.
4. Backtracking line search (halving, at most 40 times), largest vertex move capped at
   ``max_step``: accepted on Armijo's condition with the curvature term of negative
   directions, or -- where the energy change is below rounding -- when the largest force
   decreases.  If the Newton direction fails, a steepest-descent step is tried; if that
   fails too the stretch reports ``"stalled"`` (the minimiser then merges a closing edge,
   as for L-BFGS).

Convergence
-----------
* ``max |g_z| < ftol`` (the force criterion of every method);
* for a model that is a sum of squares (no line tension: every term is ``k (X - X0)**2``
  with ``k >= 0``) the energy is non-negative, so a state with ``energy <= ftol**2`` is a
  global minimum to within ``ftol**2``: the stretch stops there. This is what ends
  relaxations of floppy tissues (``p0`` above the rigidity transition), whose zero-energy
  manifold is flat in many directions and where the force criterion alone converges slowly.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import LinearOperator, eigsh, splu

from .descent import CountedTrial
from .hessian import assembler_for, reduced_hessian
from .reduction import fixed_dot

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Collection, Sequence

    from scipy.sparse.linalg import SuperLU

    from .minimize import Minimizer
    from .workstate import Coordinates, State

__all__ = ["newton_stretch", "factor_with_inertia", "is_sum_of_squares", "NEWTON_OPTIONS"]

#: Fixed numerical constants of the Newton stretch (documented in the module docstring).
NEWTON_OPTIONS = {"rel_reg": 1e-10, "first_shift": 1e-4, "armijo": 1e-4, "backtracks": 40}


def factor_with_inertia(a: sp.spmatrix) -> tuple[SuperLU | None, int]:
    """SuperLU factor of symmetric ``a`` with symmetric ordering and no pivoting.

    Returns
    -------
    lu : scipy.sparse.linalg.SuperLU or None
        None if the factorisation broke down (a zero pivot).
    negatives : int
        Number of negative pivots, i.e. of negative eigenvalues of ``a`` (Sylvester's law
        of inertia), or -1 if the pivoting was not symmetric (the count is then unknown).
    """
    try:
        lu = splu(
            a.tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
    except RuntimeError:
        return None, -1
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return lu, -1
    diag = lu.U.diagonal()
    if not np.all(np.isfinite(diag)):
        return None, -1
    return lu, int(np.count_nonzero(diag < 0))


def is_sum_of_squares(coeffs: Sequence[np.ndarray]) -> bool:
    """Whether per-cell ``(ka, a0, kp, p0, lam)`` make a non-negative energy (no tension)."""
    ka, _, kp, _, lam = coeffs
    return bool(np.all(lam == 0) and np.all(ka >= 0) and np.all(kp >= 0))


def _coefficients(mini, n_cells: int):
    return tuple(
        np.ascontiguousarray(q, dtype=np.float64) * np.ones(n_cells)
        for q in mini.model.quadratic_form(n_cells)
    )


def _shifted_factor(hz, lam, bound):
    """Factor ``hz + lam I`` with ``lam`` raised (x10 from ``1e-4 * bound``) until it is
    positive definite. Returns ``(lu, lam, indefinite)``; ``lu`` None if no shift works."""
    n = hz.shape[0]
    eye = sp.identity(n, format="csc")
    lu, neg = factor_with_inertia(hz + lam * eye)
    if lu is not None and neg == 0:
        return lu, lam, False
    shift = NEWTON_OPTIONS["first_shift"] * bound
    while lam + shift <= 4.0 * bound:
        lu, neg = factor_with_inertia(hz + (lam + shift) * eye)
        if lu is not None and neg == 0:
            return lu, lam + shift, True
        shift *= 10.0
    return None, lam, True


#: Relative accuracy of the negative-curvature eigenvalue: a direction of negative curvature
#: and the tight shift need no more (the shifted factor's inertia is checked anyway).
NEGATIVE_TOL = 1e-5

#: Largest number of Arnoldi restarts of the negative-curvature eigenpair (``eigsh``).
NEGATIVE_MAXITER = 50


def _negative_direction(hz, lu, lam):
    """Lowest eigenpair of ``hz`` by shift-invert with the factor of ``hz + lam I``."""
    n = hz.shape[0]
    try:
        opinv = LinearOperator((n, n), matvec=lambda y: lu.solve(np.asarray(y).ravel()))
        # capped: near a cluster of (nearly) zero modes ARPACK can iterate for minutes
        # (a floppy 64-cell tissue at p0 = 3.90 did); no convergence = no curvature step
        mu, v = eigsh(
            hz, k=1, sigma=-lam, which="LM", OPinv=opinv, tol=NEGATIVE_TOL, maxiter=NEGATIVE_MAXITER
        )
    except Exception:  # noqa: BLE001 -- ARPACK non-convergence: no curvature step
        return None
    return float(mu[0]), v[:, 0]


def newton_stretch(
    mini: Minimizer, state: State, coords: Coordinates, protect: Collection[tuple[int, int]]
) -> tuple[str, float, float, int, int, list[tuple[int, int]]]:
    """One Newton stretch of :class:`~intercalate.minimize.Minimizer` (see the module doc).

    Parameters
    ----------
    mini : Minimizer
        Supplies the model, the kernel and the tolerances.
    state : State
        Relaxed in place (positions only).
    coords
        The minimiser's coordinate map for this stretch.
    protect : set of (int, int)
        Vertex pairs whose edge must not be merged.

    Returns
    -------
    tuple
        ``(status, energy, max_force, iterations, evaluations, closing)`` with status one of
        ``"converged"``, ``"maxiter"``, ``"stalled"``, ``"event"``.
    """
    x0 = state.x
    mask = mini.protect_mask(state, protect)
    z = coords.pack(state)
    nf = len(state.cells)
    coeffs = _coefficients(mini, nf)
    sos = is_sum_of_squares(coeffs)
    asm = assembler_for(state.corners, len(x0))
    opts = NEWTON_OPTIONS

    fg = CountedTrial(mini, state, coords)

    f, g, x, d, length = fg(z)
    if g is None:
        return "stalled", f, np.inf, 0, fg.nev, []
    gz = coords.pull(g, z)
    fmax = float(np.max(np.abs(gz), initial=0.0))
    it = 0
    lam = None
    while True:
        if fmax < mini.ftol or (sos and f <= mini.ftol**2):
            state.x = x
            return "converged", f, fmax, it, fg.nev, []
        if it >= mini.maxiter:
            state.x = x
            return "maxiter", f, fmax, it, fg.nev, []
        it += 1
        hz = reduced_hessian(asm.matrix(mini.model, x, state.box, coeffs), g, coords, z)
        diag = np.abs(hz.diagonal())
        scale = float(diag.max()) if len(diag) else 1.0
        scale = scale if scale > 0 else 1.0
        bound = float(abs(hz).sum(axis=1).max())
        lam_min = opts["rel_reg"] * scale
        lam = min(fmax, 1e-2 * scale) if lam is None else max(lam, lam_min)
        accepted = False
        n = hz.shape[0]
        neg, neg_done = None, False  # the lowest eigenpair of hz: once per iteration
        for _ in range(opts["backtracks"]):
            lu, lam_pd, indefinite = _shifted_factor(hz, lam, bound)
            if lu is None:
                break
            if indefinite:
                if not neg_done:
                    neg, neg_done = _negative_direction(hz, lu, lam_pd), True
                if neg is not None and neg[0] < 0:
                    # the tight shift: just past the lowest eigenvalue, not the tenfold
                    # ladder's (on a flat landscape |mu| is far below the ladder's first
                    # rung, and the ladder's step would be a short gradient step)
                    tight = -neg[0] * (1.0 + 1e-3) + lam
                    if tight < lam_pd:
                        lu_t, neg_t = factor_with_inertia(hz + tight * sp.identity(n, format="csc"))
                        if lu_t is not None and neg_t == 0:
                            lu, lam_pd = lu_t, tight
            p = -lu.solve(gz)
            if indefinite:
                if neg is not None and neg[0] < 0:
                    v = neg[1] if fixed_dot(neg[1], gz) <= 0 else -neg[1]
                    # a move down the negative direction, as long as the Newton step (at
                    # least 1e-3 max_step): a saddle is left even where the force vanishes
                    size = max(float(np.max(np.abs(p))), 1e-3 * mini.max_step)
                    p = p + v * (min(size, mini.max_step) / max(np.max(np.abs(v)), 1e-300))
            pmax = float(np.max(np.abs(p)))
            if pmax > mini.max_step:
                p = p * (mini.max_step / pmax)
            pred = float(fixed_dot(gz, p) + 0.5 * fixed_dot(p, hz @ p))
            zn = z + p
            fn, gn, xn, dn, ln = fg(zn)
            if gn is not None and not mini.reverses(d, dn, mask):
                if pred < 0 and fn - f <= 0.25 * pred:
                    accepted = True
                    if fn - f <= 0.75 * pred and pmax <= mini.max_step:
                        lam = max(lam / 4.0, lam_min)
                    break
                if fn <= f + 1e-13 * (abs(f) + 1.0):
                    gzn = coords.pull(gn, zn)
                    if np.max(np.abs(gzn)) < fmax:
                        accepted = True
                        break
            lam = max(4.0 * lam_pd, 1e-12 * scale)
        if not accepted:
            # steepest descent, backtracking, as the other methods' first step
            slope = -float(fixed_dot(gz, gz))
            gmax = float(np.max(np.abs(gz)))
            step = mini.max_step / gmax if gmax > 0 else 0.0
            for _ in range(opts["backtracks"]):
                zn = z - step * gz
                fn, gn, xn, dn, ln = fg(zn)
                if (
                    gn is not None
                    and not mini.reverses(d, dn, mask)
                    and fn <= f + opts["armijo"] * step * slope
                ):
                    accepted = True
                    break
                step *= 0.5
        if not accepted:
            state.x = x
            return "stalled", f, fmax, it, fg.nev, []
        gzn = coords.pull(gn, zn)
        closing = mini.closing_edges(state, dn, ln, gn, mask)
        z, f, g, gz, x, d = zn, fn, gn, gzn, xn, dn
        fmax = float(np.max(np.abs(gz)))
        if closing:
            state.x = x
            return "event", f, fmax, it, fg.nev, closing

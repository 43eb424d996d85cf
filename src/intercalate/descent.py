"""The first-order minimisation stretches of :class:`~intercalate.minimize.Minimizer`.

A stretch relaxes a :class:`~intercalate.workstate.State` with fixed cells (between merges
and splits) and returns ``(status, energy, max_force, iterations, evaluations,
closing_edges)``, ``status`` one of ``"converged"``, ``"event"`` (edges closed: merge them),
``"stalled"`` (no admissible step) and ``"maxiter"``:

* :func:`lbfgs_stretch`: limited-memory BFGS with a backtracking Armijo line search and a cap
  on the largest vertex displacement per step (the reference loop; the compiled one is
  :mod:`intercalate._lbfgs_numba`, bitwise the same iterates);
* :func:`fire_stretch`: the FIRE damped-dynamics minimiser (Bitzek et al., PRL 97, 170201,
  2006).

The Newton stretch is :mod:`intercalate.newton`. Every stretch refuses a trial step that
inverts a cell, makes an edge of zero length (:meth:`Minimizer.trial`) or turns an
unprotected edge through zero (:func:`reverses`), and stops as soon as edges close
(:func:`closing_edges`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .reduction import fixed_dot

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Callable, Collection

    from .minimize import Minimizer
    from .workstate import Coordinates, State

__all__ = [
    "CountedTrial",
    "protect_mask",
    "reverses",
    "closing_edges",
    "lbfgs_stretch",
    "fire_stretch",
]


def protect_mask(state: State, protect: Collection[tuple[int, int]]) -> np.ndarray:
    """Corners whose outgoing edge is protected (never merged, may turn freely).

    Parameters
    ----------
    state : State
    protect : collection of (int, int)
        Vertex pairs, lower id first.

    Returns
    -------
    ndarray of bool, shape (corners,)
    """
    cv, _, cn, _, _ = state.corners
    mask = np.zeros(len(cv), dtype=bool)
    if protect:
        a, b = cv, cv[cn]
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        for p, q in protect:
            mask |= (lo == p) & (hi == q)
    return mask


def reverses(d_old: np.ndarray, d_new: np.ndarray, mask: np.ndarray) -> bool:
    """Whether an unprotected edge turned through zero length during a step.

    Such a step is refused (the line search backs off), so an edge approaches its kink
    continuously and closes only by :func:`closing_edges`.

    Parameters
    ----------
    d_old, d_new : ndarray, shape (corners, 2)
        Edge vectors before and after the step.
    mask : ndarray of bool, shape (corners,)
        Protected corners (:func:`protect_mask`).
    """
    dot = np.einsum("ij,ij->i", d_old, d_new)
    return bool(np.any((dot <= 0) & ~mask))


def closing_edges(
    state: State,
    d_new: np.ndarray,
    length_new: np.ndarray,
    g: np.ndarray,
    mask: np.ndarray,
    merge_length: float,
) -> list[tuple[int, int]]:
    """Edges shorter than ``merge_length`` that their tension pulls shut, shortest first.

    Parameters
    ----------
    state : State
    d_new, length_new : ndarray, shapes (corners, 2) and (corners,)
        Edge vectors and lengths.
    g : ndarray, shape (V, 2)
        Energy gradient.
    mask : ndarray of bool, shape (corners,)
        Protected corners, never merged.
    merge_length : float
        Length below which a closing edge is merged.

    Returns
    -------
    list of (int, int)
        Vertex pairs, lower id first.
    """
    cv, _, cn, _, _ = state.corners
    cand = np.flatnonzero((length_new < merge_length) & ~mask)
    out = []
    seen = set()
    for k in cand:
        a, b = int(cv[k]), int(cv[cn[k]])
        key = (min(a, b), max(a, b))
        if key in seen:
            continue
        seen.add(key)
        t = d_new[k] / max(length_new[k], 1e-300)
        pull = 0.5 * np.dot(g[b] - g[a], t)
        if pull > 0:
            out.append((length_new[k], key))
    out.sort()
    return [k for _, k in out]


def backtrack(
    fg: Callable[[np.ndarray], tuple],
    coords: Coordinates,
    z: np.ndarray,
    p: np.ndarray,
    f: float,
    slope: float,
    step: float,
    d: np.ndarray,
    mask: np.ndarray,
) -> tuple:
    """The line search of the L-BFGS stretches: halve ``step`` (at most 40 times) until the
    Armijo condition holds, or, where the energy change is below rounding, the approximate
    Wolfe conditions (Hager & Zhang 2005); refused steps (``fg`` gives no gradient, or an
    unprotected edge turns through zero) are halved too.

    Parameters
    ----------
    fg : callable
        ``fg(z) -> (f, g, x, d, lengths)``, :meth:`~intercalate.minimize.Minimizer.trial` bound
        to the stretch's coordinates; ``g`` is None for a refused state.
    coords : Coordinates
        The stretch's coordinates (``pull`` maps the gradient into them).
    z, p : ndarray, shape (n,)
        The current point and the search direction, in ``coords``.
    f, slope : float
        The energy at ``z`` and its directional derivative along ``p`` (negative).
    step : float
        The first step length.
    d, mask : ndarray
        The edge vectors at ``z`` and the unprotected-edge mask (:func:`reverses`).

    Returns
    -------
    tuple
        ``(accepted, zn, fn, gn, xn, dn, ln)``: the last point tried and ``fg``'s values there.
    """
    for _ in range(40):
        zn = z + step * p
        fn, gn, xn, dn, ln = fg(zn)
        if gn is not None and not reverses(d, dn, mask):
            if fn <= f + 1e-4 * step * slope:
                return True, zn, fn, gn, xn, dn, ln
            # Near the minimum the energy change drops below rounding error:
            # accept on the approximate Wolfe conditions (Hager & Zhang 2005).
            if fn <= f + 1e-13 * (abs(f) + 1.0):
                dphi = fixed_dot(coords.pull(gn, zn), p)
                if 0.9 * slope <= dphi <= -0.8 * slope:
                    return True, zn, fn, gn, xn, dn, ln
        step *= 0.5
    return False, zn, fn, gn, xn, dn, ln


class CountedTrial:
    """``mini.trial`` at fixed ``coords`` from the stretch's start, counting its calls.

    ``fg(z)`` returns what :meth:`Minimizer.trial` does; ``fg.nev`` is the number of
    evaluations so far. The one set-up of the L-BFGS, preconditioned L-BFGS and Newton
    stretches.
    """

    def __init__(self, mini, state, coords):
        self.mini, self.state, self.coords = mini, state, coords
        self.x0 = state.x
        self.nev = 0

    def __call__(self, zz):
        self.nev += 1
        return self.mini.trial(zz, self.coords, self.x0, self.state)


def lbfgs_stretch(
    mini: Minimizer, state: State, coords: Coordinates, protect: Collection[tuple[int, int]]
) -> tuple[str, float, float, int, int, list[tuple[int, int]]]:
    """The reference L-BFGS stretch (numpy kernel) of minimiser ``mini``.

    Parameters
    ----------
    mini : Minimizer
        Gives ``ftol``, ``maxiter``, ``max_step``, ``memory``, ``merge_length`` and the trial
        evaluation.
    state : State
        Relaxed in place (``state.x`` is the last accepted point).
    coords : Coordinates
    protect : collection of (int, int)

    Returns
    -------
    status, energy, max_force, iterations, evaluations, closing
    """
    z = coords.pack(state)
    mask = protect_mask(state, protect)

    fg = CountedTrial(mini, state, coords)

    f, g, x, d, length = fg(z)
    if g is None:
        return "stalled", f, np.inf, 0, fg.nev, []
    gz = coords.pull(g, z)
    s_hist, y_hist, rho = [], [], []
    it = 0
    fmax = float(np.max(np.abs(gz), initial=0.0))
    while True:
        if fmax < mini.ftol:
            state.x = x
            return "converged", f, fmax, it, fg.nev, []
        if it >= mini.maxiter:
            state.x = x
            return "maxiter", f, fmax, it, fg.nev, []
        q = gz.copy()
        alphas = []
        for s_, y_, r_ in zip(reversed(s_hist), reversed(y_hist), reversed(rho), strict=True):
            a_ = r_ * fixed_dot(s_, q)
            alphas.append(a_)
            q -= a_ * y_
        if s_hist:
            q *= fixed_dot(s_hist[-1], y_hist[-1]) / fixed_dot(y_hist[-1], y_hist[-1])
        for (s_, y_, r_), a_ in zip(
            zip(s_hist, y_hist, rho, strict=True), reversed(alphas), strict=True
        ):
            b_ = r_ * fixed_dot(y_, q)
            q += (a_ - b_) * s_
        p = -q
        slope = fixed_dot(p, gz)
        if not slope < 0:
            s_hist, y_hist, rho = [], [], []
            p = -gz
            slope = -fixed_dot(gz, gz)
        pmax = np.max(np.abs(p))
        step = min(1.0, mini.max_step / pmax) if pmax > 0 else 1.0
        if not s_hist:
            step = min(step, mini.max_step / max(pmax, 1e-300))
        accepted, zn, fn, gn, xn, dn, ln = backtrack(fg, coords, z, p, f, slope, step, d, mask)
        it += 1
        if not accepted:
            if s_hist:
                s_hist, y_hist, rho = [], [], []
                continue
            state.x = x
            return "stalled", f, fmax, it, fg.nev, []
        gzn = coords.pull(gn, zn)
        sk = zn - z
        yk = gzn - gz
        sy = fixed_dot(sk, yk)
        if sy > 1e-16 * fixed_dot(sk, sk) ** 0.5 * fixed_dot(yk, yk) ** 0.5 and sy > 0:
            s_hist.append(sk)
            y_hist.append(yk)
            rho.append(1.0 / sy)
            if len(s_hist) > mini.memory:
                s_hist.pop(0)
                y_hist.pop(0)
                rho.pop(0)
        closing = closing_edges(state, dn, ln, gn, mask, mini.merge_length)
        z, f, g, gz, x, d = zn, fn, gn, gzn, xn, dn
        fmax = float(np.max(np.abs(gz)))
        if closing:
            state.x = x
            return "event", f, fmax, it, fg.nev, closing


def fire_stretch(
    mini: Minimizer, state: State, coords: Coordinates, protect: Collection[tuple[int, int]]
) -> tuple[str, float, float, int, int, list[tuple[int, int]]]:
    """The FIRE stretch of minimiser ``mini`` (parameters and returns as :func:`lbfgs_stretch`)."""
    x0 = state.x
    mask = protect_mask(state, protect)
    z = coords.pack(state)
    v = np.zeros_like(z)
    dt, dt_max = 0.02, 0.2
    alpha, n_pos = 0.1, 0
    nev = 0
    xx = coords.unpack(z, x0)
    f, g, d, _, _, _ = mini.full_evaluation(xx, state)
    nev += 1
    gz = coords.pull(g, z)
    fmax = float(np.max(np.abs(gz), initial=0.0))
    for it in range(mini.maxiter):
        if fmax < mini.ftol:
            state.x = xx
            return "converged", f, fmax, it, nev, []
        force = -gz
        power = fixed_dot(force, v)
        if power > 0:
            fn = float(np.sqrt(fixed_dot(force, force)))
            vn = float(np.sqrt(fixed_dot(v, v)))
            v = (1 - alpha) * v + alpha * vn * force / max(fn, 1e-300)
            n_pos += 1
            if n_pos > 5:
                dt = min(dt * 1.1, dt_max)
                alpha *= 0.99
        else:
            n_pos = 0
            dt *= 0.5
            alpha = 0.1
            z = z - 0.5 * dt * v
            v[:] = 0
        v = v + dt * force
        dz = dt * v
        dmax = np.max(np.abs(dz))
        if dmax > mini.max_step:
            dz *= mini.max_step / dmax
        zn = z + dz
        fn_, gn, xn, dn, ln = mini.trial(zn, coords, x0, state)
        nev += 1
        if gn is None or reverses(d, dn, mask):
            v[:] = 0
            dt *= 0.5
            if dt < 1e-12:
                state.x = xx
                return "stalled", f, fmax, it, nev, []
            continue
        gzn = coords.pull(gn, zn)
        closing = closing_edges(state, dn, ln, gn, mask, mini.merge_length)
        z, xx, f, g, gz, d = zn, xn, fn_, gn, gzn, dn
        fmax = float(np.max(np.abs(gz)))
        if closing:
            state.x = xx
            return "event", f, fmax, it + 1, nev, closing
    state.x = xx
    return "maxiter", f, fmax, mini.maxiter, nev, []

"""SGR-like trap model with directed motion (an energy ramp ``b`` inside each trap).

While in a trap of depth ``du`` a cell raises its energy at the constant rate ``b`` (directed
motion, active driving), so its escape rate at time ``s`` after entering the trap is

    h(s) = omega0 * exp(-(du - b s) / eps),

and on escape it draws a new trap from the barrier density. Defaults match
:class:`~intercalate.analysis.trap.TrapModel` (``omega0 = 1``, ``eps0 = 1``), and ``b`` is in
units of ``omega0 * eps0`` in the paper's figures.

Closed forms. With ``kappa = omega0 eps / b``, ``w = exp(-du/eps)`` and
``q(t) = exp(b t / eps)``, the hazard integrates to ``kappa w (q - 1)``, so a trap of depth
``du`` survives to ``t`` with probability ``exp(-kappa w (q(t) - 1))``:

* fresh-trap survival ``S(t) = S_trap(t_eff)``: the trap model's survival at the stretched
  time ``t_eff = (eps/b) (exp(b t/eps) - 1)`` (for exponential barriers ``phi_x(omega0
  t_eff)``, an incomplete-gamma closed form), with the exponential tail
  ``S ~ Gamma(x+1) (b/(omega0 eps))**x exp(-x b t/eps)`` -- hence a steady state for every
  ``x > 0`` once ``b > 0``;
* per-trap integrated survival ``int_t^inf exp(-kappa w (q(s)-1)) ds
  = (eps/b) exp(kappa w) E1(kappa w q(t))`` (``E1`` the exponential integral);
* mean lifetime ``<T> = (eps/b) E[exp(kappa w) E1(kappa w)]`` and stationary correlation
  ``C(t) = E[exp(kappa w) E1(kappa w q(t))] / E[exp(kappa w) E1(kappa w)]``.

The remaining one-dimensional expectation over the trap depth is exact for an empirical
sample (a sample mean), and for a density is done by adaptive quadrature split where the
integrand changes character (``u = du/eps`` at ``ln(kappa (q - 1))`` and ``ln(kappa q)``), with
the far tail ``u > ln(kappa q) + 40/x`` added in closed form (relative error below
``exp(-40/x)``), so heavy tails are integrated, never cut off.

As ``b -> 0`` the model reduces to the trap model (for ``x > 1``), but slowly: the ramp caps
trap lifetimes at about ``(eps/b) ln(omega0 eps/b)``, removing the occupation-weighted tail
``f(tau) ~ tau**(-x)`` beyond it, so ``tau`` approaches the trap value with a relative deviation
``~ (b/(omega0 eps0))**(x-1)``. Measured (exponential barriers): the deviation is 1% (0.1%) at
``b/(omega0 eps0)`` = 1.4e-3 (1e-4) for x = 2, 6.6e-6 (6.5e-8) for x = 1.5, 3.3e-9 (2.4e-12)
for x = 1.32 and 7e-33 (7e-43) for x = 1.1 -- near x = 1 the limit is out of reach of any
physical ``b``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy import special

from .trap import (
    BarrierDensity,
    EmpiricalBarriers,
    ExponentialBarriers,
    NoSteadyStateError,
    TrapModel,
    as_generator,
    merge_points,
    quad_segments,
    solve_caging_time,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["SGRModel", "exp1_scaled", "sgr_caging_time"]

# Continued fraction depth for exp(y) E1(y) at y > _CF_SWITCH (converges to 1e-16 there).
_CF_SWITCH = 30.0
_CF_TERMS = 60


def exp1_scaled(y: ArrayLike) -> float | np.ndarray:
    """``exp(y) E1(y)`` for ``y > 0`` without overflow or underflow.

    Direct ``exp(y) * exp1(y)`` up to ``y = 30``; beyond, the continued fraction
    ``1/(y+1 - 1/(y+3 - 4/(y+5 - ...)))``. It behaves as ``1/y`` for large ``y`` and as
    ``-gamma_E - ln y`` for small ``y``.

    Examples
    --------
    >>> from intercalate.analysis.sgr import exp1_scaled
    >>> bool(abs(exp1_scaled(1e6) * 1e6 - 1) < 1e-5)
    True
    """
    y = np.asarray(y, dtype=float)
    if np.any(y <= 0):
        raise ValueError("exp1_scaled needs y > 0")
    out = np.empty_like(y)
    small = y <= _CF_SWITCH
    out[small] = np.exp(y[small]) * special.exp1(y[small])
    yl = y[~small]
    if yl.size:
        f = yl + (2 * _CF_TERMS + 1)
        for k in range(_CF_TERMS, 0, -1):
            f = yl + (2 * k - 1) - (k * k) / f
        out[~small] = 1.0 / f
    return float(out) if out.ndim == 0 else out


class SGRModel:
    """Trap model with an energy ramp ``b`` inside each trap ("SGR-like with directed motion").

    Parameters
    ----------
    eps : float
        Effective temperature.
    b : float
        Ramp rate (energy per time, >= 0). ``b = 0`` is the trap model.
    barriers : BarrierDensity, optional
        Default ``ExponentialBarriers(eps0=1)``.
    omega0 : float
        Attempt rate, default 1.

    Examples
    --------
    >>> m = SGRModel(eps=1.1, b=0.01)
    >>> bool(m.correlation(0.0) == 1.0)
    True
    >>> tau = m.caging_time()
    >>> bool(abs(m.correlation(tau) - np.exp(-1)) < 1e-9)
    True
    >>> SGRModel(eps=0.5, b=0.1).caging_time() > 0  # steady state for x < 1 too
    True
    """

    def __init__(
        self,
        eps: float,
        b: float,
        barriers: BarrierDensity | None = None,
        omega0: float = 1.0,
    ):
        if not eps > 0:
            raise ValueError("eps must be positive")
        if not b >= 0:
            raise ValueError("b must be >= 0")
        self.eps = float(eps)
        self.b = float(b)
        self.barriers = barriers if barriers is not None else ExponentialBarriers(1.0)
        self.omega0 = float(omega0)
        self.trap = TrapModel(self.eps, self.barriers, self.omega0)
        self._mean_cache = None

    def __repr__(self) -> str:
        return (
            f"SGRModel(eps={self.eps!r}, b={self.b!r}, barriers={self.barriers!r}, "
            f"omega0={self.omega0!r})"
        )

    @property
    def x(self) -> float:
        """Reduced temperature ``eps / eps0``."""
        return self.eps / self.barriers.eps0

    @property
    def kappa(self) -> float:
        """``omega0 eps / b``: the number of attempts during the time ``eps/b`` of the ramp."""
        return math.inf if self.b == 0 else self.omega0 * self.eps / self.b

    @property
    def has_steady_state(self) -> bool:
        """Whether a steady state exists: always for ``b > 0``, else the trap model's answer."""
        return True if self.b > 0 else self.trap.has_steady_state

    # -- single trap --------------------------------------------------------------------------
    def hazard(self, s: ArrayLike, du: ArrayLike) -> float | np.ndarray:
        """Escape rate ``omega0 exp(-(du - b s)/eps)`` at time ``s`` in a trap of depth ``du``."""
        s, du = np.asarray(s, dtype=float), np.asarray(du, dtype=float)
        return self.omega0 * np.exp(-(du - self.b * s) / self.eps)

    def cumulative_hazard(self, s: ArrayLike, du: ArrayLike) -> float | np.ndarray:
        """``int_0^s hazard = (omega0 eps/b) exp(-du/eps) (exp(b s/eps) - 1)``."""
        s, du = np.asarray(s, dtype=float), np.asarray(du, dtype=float)
        if self.b == 0:
            return self.omega0 * np.exp(-du / self.eps) * s
        return self.kappa * np.exp(-du / self.eps) * np.expm1(self.b * s / self.eps)

    def sample_lifetimes(
        self, du: ArrayLike, rng: int | np.random.Generator | None = None
    ) -> np.ndarray:
        """Exact escape times from fresh traps of depths ``du`` (inverse cumulative hazard).

        With ``E ~ Exp(1)``, ``T = (eps/b) ln(1 + E exp(du/eps)/kappa)`` (computed in logs).
        """
        du = np.asarray(du, dtype=float)
        if self.b == 0:
            return self.trap.sample_lifetimes(du, rng)
        e = as_generator(rng).exponential(1.0, du.shape)
        with np.errstate(divide="ignore"):
            logz = np.log(e) + du / self.eps - math.log(self.kappa)
        return (self.eps / self.b) * np.logaddexp(0.0, logz)

    def effective_time(self, t: ArrayLike) -> float | np.ndarray:
        """``t_eff = (eps/b)(exp(b t/eps) - 1)``: ``S_sgr(t) = S_trap(t_eff)``."""
        t = np.asarray(t, dtype=float)
        if self.b == 0:
            return t
        with np.errstate(over="ignore"):
            return (self.eps / self.b) * np.expm1(self.b * t / self.eps)

    def survival(self, t: ArrayLike) -> float | np.ndarray:
        """Survival ``S(t)`` of a freshly entered trap (closed form through the trap model)."""
        t = np.asarray(t, dtype=float)
        if np.any(t < 0):
            raise ValueError("t must be >= 0")
        return self.trap.survival(self.effective_time(t))

    # -- steady state -------------------------------------------------------------------------
    def _log_kq(self, t: float) -> float:
        return math.log(self.kappa) + self.b * t / self.eps

    def _front(self, t: float) -> tuple[float, float]:
        """``(u1, lkq)``: ``ln(kappa (q-1))`` (where ``exp(-kappa w (q-1))`` cuts shallow
        traps off; ``-inf`` at ``t = 0``) and ``ln(kappa q)`` (where ``E1`` turns logarithmic),
        in ``u = du/eps``."""
        a_t = self.b * t / self.eps
        lk = math.log(self.kappa)
        if t <= 0:
            return -math.inf, lk
        u1 = lk + (math.log(math.expm1(a_t)) if a_t < 700.0 else a_t)
        return u1, lk + a_t

    def _per_trap_G(self, t: float):
        """``g(du) = exp(kappa w) E1(kappa w q)`` (so ``int_t^inf S = (eps/b) E[g]``)."""
        u1, lkq = self._front(t)

        def g(du):
            u = np.asarray(du, dtype=float) / self.eps
            with np.errstate(over="ignore"):
                y = np.exp(lkq - u)  # kappa w q
                damp = np.exp(-np.exp(u1 - u))  # exp(-kappa w (q - 1)); 1 at t = 0
            with np.errstate(invalid="ignore", over="ignore"):
                return np.where(damp == 0, 0.0, damp * exp1_scaled(np.maximum(y, 1e-300)))

        return g

    def _integrated(self, t: float) -> float:
        """``E[g_t(du)]`` with ``g_t = exp(kappa w) E1(kappa w q(t))``."""
        g = self._per_trap_G(t)
        if isinstance(self.barriers, EmpiricalBarriers):
            return float(np.mean(g(self.barriers.values)))
        u1, lkq = self._front(t)
        if isinstance(self.barriers, ExponentialBarriers):
            return self._integrated_exponential(g, u1, lkq)
        # general density: quadrature in du with the same breakpoints
        bps = [self.eps * v for v in (u1 - 8.0, u1, lkq, lkq + 40.0) if np.isfinite(v) and v > 0]
        return self.barriers.expect(
            lambda du: float(g(du)), breakpoints=bps, what=f"SGR E[g](t={t:g})"
        )

    def _integrated_exponential(self, g, u1: float, lkq: float) -> float:
        """``x int_0^inf exp(-x u) g(eps u) du`` by split quadrature plus closed-form tail.

        Below ``u1 - 8`` the factor ``exp(-exp(u1-u))`` is < ``exp(-2980)``: skipped (bound
        stated, not silent). Above ``U = ln(kappa q) + 40/x`` the integrand equals
        ``x exp(-x u) (u - ln(kappa q) - gamma_E)`` to relative accuracy ``exp(-40/x)``,
        integrated exactly. The integral is scaled by ``exp(-x u_lo)`` to avoid underflow.
        """
        x = self.x
        u_lo = max(0.0, u1 - 8.0) if np.isfinite(u1) else 0.0
        big_u = max(lkq, u_lo) + 40.0 / x
        cand = (u1, lkq, lkq + 2.0 / x)
        pts = [p for p in merge_points(cand, 0.25) if u_lo + 0.25 < p < big_u - 0.25]
        edges = [u_lo, *pts, big_u]

        def f(s):  # s = u - u_lo
            u = u_lo + s
            return x * math.exp(-x * s) * float(g(self.eps * u))

        val, _ = quad_segments(f, [e - u_lo for e in edges], what="SGR integrated survival")
        c = big_u - lkq - np.euler_gamma
        tail = math.exp(-x * (big_u - u_lo)) * (c + 1.0 / x)
        return (val + tail) * math.exp(-x * u_lo)

    @property
    def mean_lifetime(self) -> float:
        """``<T> = int_0^inf S = (eps/b) E[exp(kappa w) E1(kappa w)]``, finite for ``b > 0``."""
        if self.b == 0:
            return self.trap.mean_lifetime
        if self._mean_cache is None:
            self._mean_cache = (self.eps / self.b) * self._integrated(0.0)
        return self._mean_cache

    def integrated_survival(self, t: ArrayLike) -> float | np.ndarray:
        """``int_t^inf S(s) ds`` (so that ``C = integrated_survival / <T>``)."""
        if self.b == 0:
            return self.trap.correlation(t) * self.trap.mean_lifetime
        t = np.asarray(t, dtype=float)
        if np.any(t < 0):
            raise ValueError("t must be >= 0")
        vals = np.array([(self.eps / self.b) * self._integrated(float(ti)) for ti in t.ravel()])
        vals = vals.reshape(t.shape)
        return float(vals) if vals.ndim == 0 else vals

    def correlation(self, t: ArrayLike) -> float | np.ndarray:
        """Stationary ``C(t) = (1/<T>) int_t^inf S(s) ds`` of the renewal process.

        Exists for every ``x > 0`` when ``b > 0``; for ``b = 0`` it is the trap model's.
        """
        if self.b == 0:
            return self.trap.correlation(t)
        t = np.asarray(t, dtype=float)
        if isinstance(self.barriers, EmpiricalBarriers):
            # the same exact sample average, vectorised over t
            vals = np.array([self._integrated(float(ti)) for ti in t.ravel()]).reshape(t.shape)
        else:
            vals = np.asarray(self.integrated_survival(t)) * (self.b / self.eps)
        out = vals / self._integrated_zero()
        out = np.where(t == 0, 1.0, out)
        return float(out) if out.ndim == 0 else out

    def _integrated_zero(self) -> float:
        return self.mean_lifetime * self.b / self.eps

    def caging_time(self) -> float:
        """Caging time ``tau(eps, b)``: ``C(tau) = 1/e``."""
        if self.b == 0:
            return self.trap.caging_time()
        return solve_caging_time(self.correlation, min(1.0, self.mean_lifetime) / self.omega0)

    def relaxation_time(self, tol: float = 1e-9) -> float:
        """Time after which a fresh trap survives with probability below ``tol``.

        Sets the burn-in a simulation from fresh traps needs to reach the steady state.
        """
        if self.b == 0:
            raise NoSteadyStateError("a trap model has power-law lifetimes: no finite bound")
        return solve_caging_time(self.survival, 1.0 / self.omega0, level=tol)


def sgr_caging_time(
    x: ArrayLike, b: ArrayLike, *, eps0: float = 1.0, omega0: float = 1.0
) -> float | np.ndarray:
    """Caging time of the SGR-like model for exponential barriers, vectorised over ``x``, ``b``.

    ``b = 0`` entries give the trap model's (which raise for ``x <= 1``).
    """
    xs, bs = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(b, dtype=float))
    out = np.empty(xs.shape)
    for idx in np.ndindex(xs.shape):
        m = SGRModel(xs[idx] * eps0, bs[idx], ExponentialBarriers(eps0), omega0)
        out[idx] = m.caging_time()
    return float(out) if out.ndim == 0 else out

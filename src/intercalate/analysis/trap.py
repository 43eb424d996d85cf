"""Barrier densities and the trap model of Monthus and Bouchaud.

A region of tissue sits in a trap of depth ``du`` (an energy barrier to a T1 rearrangement)
drawn from a barrier density ``rho``. It escapes at the Arrhenius rate

    R(du) = omega0 * exp(-du / eps)

and, on escape, draws a fresh trap from ``rho``. ``eps`` is the effective temperature (cell
activity). For the exponential density ``rho(du) = exp(-du/eps0)/eps0`` the only parameter
is ``x = eps / eps0``, and the model has a glass transition at ``x = 1``: below it the mean
trap lifetime diverges and no steady state exists.

The barrier density is an object shared by the trap and SGR models
(:mod:`intercalate.analysis.sgr`):

* :class:`ExponentialBarriers` -- the paper's ``rho``, with closed forms throughout;
* :class:`EmpiricalBarriers` -- a sample of barriers (e.g. from a T1 survey); expectations are
  exact sample means, so the models are those of the empirical distribution;
* :class:`CallableBarriers` -- any density given as a function, integrated numerically.

Closed forms used here (exponential density, ``z = omega0 * t``). All quantities are written
with one function, ``phi_a(z) = a * int_0^1 s**(a-1) exp(-z s) ds = exp(-z) M(1, a+1, z)
= Gamma(a+1) P(a, z) z**(-a)`` (``M`` Kummer's function, ``P`` the regularised lower
incomplete gamma function): ``phi_a(0) = 1``, it decreases, ``phi_a(z) ~ Gamma(a+1) z**(-a)``.

* fresh-trap survival ``S(t) = E[exp(-R t)] = phi_x(z)``;
* escape-time density of a fresh trap ``psi(t) = -S'(t) = omega0 x/(x+1) phi_{x+1}(z)``,
  tail ``~ t**(-1-x)``;
* mean lifetime ``<T> = E[1/R] = x / (omega0 (x - 1))`` (x > 1);
* stationary correlation ``C(t) = (1/<T>) int_t^inf S = phi_{x-1}(z)`` (x > 1);
* caging time ``C(tau) = 1/e``; for ``omega0*tau >> 1`` (i.e. x near 1)
  ``omega0 tau = (e Gamma(x))**(1/(x-1)) -> exp(1/(x-1) - gamma_E)`` as ``x -> 1+``
  (exponentially accurate in ``tau``: the neglected term is ``Q(x-1, omega0 tau)``).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy import integrate, optimize, special

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "AccuracyWarning",
    "NoSteadyStateError",
    "BarrierDensity",
    "ExponentialBarriers",
    "EmpiricalBarriers",
    "CallableBarriers",
    "TrapModel",
    "phi",
    "trap_correlation",
    "trap_caging_time",
    "trap_caging_time_asymptotic",
]

#: ``C(tau) = 1/e`` defines the caging time.
CAGE_LEVEL = math.exp(-1.0)

#: Largest ``x`` (or ``a`` in :func:`phi`) for which the closed forms are kept accurate.
X_MAX_ACCURATE = 500.0


class NoSteadyStateError(ValueError):
    """The requested stationary quantity does not exist (e.g. trap model with x <= 1)."""


class AccuracyWarning(UserWarning):
    """A result is outside the range where it is computed to full accuracy."""


def as_generator(rng: int | np.random.Generator | None) -> np.random.Generator:
    """``rng`` if it is a numpy Generator, else ``np.random.default_rng(rng)``."""
    return rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)


# --------------------------------------------------------------------------------------------
# phi_a(z): the one special function behind all exponential-density closed forms
# --------------------------------------------------------------------------------------------
def phi(a: ArrayLike, z: ArrayLike) -> float | np.ndarray:
    """``phi_a(z) = a int_0^1 s**(a-1) exp(-z s) ds``, the Laplace transform of Beta(a, 1).

    Equals ``exp(-z) M(1, a+1, z) = Gamma(a+1) P(a, z) z**(-a)``. It is 1 at ``z = 0``,
    decreases monotonically, tends to ``Gamma(a+1) z**(-a)`` for large ``z`` and to 1 at fixed
    ``z`` as ``a -> 0+``.

    Parameters
    ----------
    a : float or array_like
        Positive order (``a = x`` for the survival, ``x - 1`` for the correlation).
    z : float or array_like
        Non-negative argument (``omega0 * t``); ``inf`` gives 0.

    Returns
    -------
    ndarray or float
        Relative accuracy about 1e-14 for ``0 < a <= 500``, any ``z >= 0``.

    Examples
    --------
    >>> import math
    >>> from intercalate.analysis.trap import phi
    >>> abs(phi(1.0, 2.0) - (1 - math.exp(-2.0)) / 2.0) < 1e-14  # phi_1(z) = (1 - e^-z)/z
    True
    """
    a_arr, z_arr = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(z, dtype=float))
    if np.any(a_arr <= 0):
        raise ValueError("phi_a(z) needs a > 0")
    if np.any(z_arr < 0) or np.any(np.isnan(z_arr)):
        raise ValueError("phi_a(z) needs z >= 0")
    if np.any(a_arr > X_MAX_ACCURATE):
        warnings.warn(
            f"phi_a(z) with a > {X_MAX_ACCURATE:g} is outside the tested range",
            AccuracyWarning,
            stacklevel=2,
        )
    out = np.empty(a_arr.shape, dtype=float)
    zero = z_arr == 0
    small = (~zero) & (z_arr < np.maximum(1.0, a_arr + 1.0))
    large = ~(zero | small)
    out[zero] = 1.0
    if np.any(small):
        aa, zz = a_arr[small], z_arr[small]
        # Series of M(1, a+1, z) has ratio z/(a+1+k) < 1: fast and exact-ish.
        out[small] = np.exp(-zz) * special.hyp1f1(1.0, aa + 1.0, zz)
    if np.any(large):
        aa, zz = a_arr[large], z_arr[large]
        with np.errstate(divide="ignore"):
            # z >= a + 1 keeps P(a, z) >= ~0.5, so its logarithm is safe.
            p = special.gammainc(aa, np.where(np.isinf(zz), 1.0, zz))
            logv = special.gammaln(aa + 1.0) + np.log(p) - aa * np.log(zz)
        out[large] = np.where(np.isinf(zz), 0.0, np.exp(logv))
    if out.ndim == 0:
        return float(out)
    return out


def _log_phi_large(a: float, logz: float) -> float:
    """``log phi_a(exp(logz))`` for any ``logz`` (also beyond the double range of ``z``)."""
    if logz < math.log(max(1.0, a + 1.0)):
        return math.log(phi(a, math.exp(logz)))
    z = math.exp(logz) if logz < 700.0 else math.inf
    p = 1.0 if math.isinf(z) else float(special.gammainc(a, z))
    return float(special.gammaln(a + 1.0)) + math.log(p) - a * logz


# --------------------------------------------------------------------------------------------
# Barrier densities
# --------------------------------------------------------------------------------------------
def quad_segments(
    f: Callable[[float], float],
    edges: Sequence[float],
    *,
    rtol: float = 1e-10,
    what: str = "integral",
) -> tuple[float, float]:
    """Integrate ``f`` over consecutive segments ``edges[i]..edges[i+1]`` (last may be inf).

    Each piece goes to QUADPACK with ``epsrel=rtol``. An :class:`AccuracyWarning` naming the
    integral is raised when the summed error estimate exceeds ``100 * rtol`` of the result or
    QUADPACK suspects divergence -- nothing is truncated silently. (QUADPACK's roundoff flags
    on pieces whose error estimate is nonetheless tiny are not reported.)
    """
    total, err = 0.0, 0.0
    problems = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        if not hi > lo:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", integrate.IntegrationWarning)
            res = integrate.quad(f, lo, hi, epsabs=0.0, epsrel=rtol, limit=400, full_output=1)
        val, e = res[0], res[1]
        if len(res) > 3:  # QUADPACK reports a problem
            msg = res[3].splitlines()[0]
            problems.append(f"[{lo:.6g}, {hi:.6g}]: {msg}")
            if "diverg" in msg:
                err = math.inf
        total += val
        err += e
    if not np.isfinite(total):
        raise FloatingPointError(f"{what} is not finite (does it converge?)")
    if err > 100 * rtol * abs(total):
        warnings.warn(
            f"{what}: quadrature error estimate {err:.2e} of {total:.6e}; " + "; ".join(problems),
            AccuracyWarning,
            stacklevel=3,
        )
    return total, err


def merge_points(points: Iterable[float], min_gap: float) -> list[float]:
    """Sorted finite points with neighbours closer than ``min_gap`` merged (QUADPACK dislikes
    slivers)."""
    out = []
    for p in sorted(p for p in points if np.isfinite(p)):
        if not out or p - out[-1] >= min_gap:
            out.append(p)
    return out


class BarrierDensity:
    """Distribution of trap depths (energy barriers) ``du >= 0``, shared by both models.

    Subclasses provide :meth:`sample`, :meth:`expect` and a scale ``eps0`` that defines the
    reduced temperature ``x = eps / eps0``.
    """

    #: Asymptotic decay rate ``lam`` of the density, ``rho(du) ~ exp(-lam du)``; ``inf`` for a
    #: bounded support, ``None`` if unknown.
    tail_rate: float | None = None

    @property
    def eps0(self) -> float:
        """Energy scale used for ``x = eps / eps0`` (the exponential's mean; else the mean)."""
        return self.mean

    @property
    def mean(self) -> float:
        """Mean barrier ``<du>`` (energy units)."""
        raise NotImplementedError

    def pdf(self, du: ArrayLike) -> np.ndarray:
        """The normalised density ``rho(du)``.

        Parameters
        ----------
        du : array_like
            Barrier heights (energy units).

        Returns
        -------
        ndarray
            ``rho(du)``, of the shape of ``du`` (inverse energy units).
        """
        raise NotImplementedError

    def sample(
        self, size: int | tuple[int, ...], rng: int | np.random.Generator | None = None
    ) -> np.ndarray:
        """Draw ``size`` barriers (``rng`` a Generator or a seed)."""
        raise NotImplementedError

    def expect(
        self,
        g: Callable[[np.ndarray], np.ndarray],
        *,
        breakpoints: Iterable[float] = (),
        what: str = "E[g]",
    ) -> float:
        """``E[g(du)]`` over the density, with ``breakpoints`` (in ``du``) for quadrature."""
        raise NotImplementedError


class ExponentialBarriers(BarrierDensity):
    """``rho(du) = exp(-du/eps0)/eps0`` on ``du >= 0``: the paper's barrier density.

    Examples
    --------
    >>> rho = ExponentialBarriers(eps0=2.0)
    >>> rho.mean, rho.tail_rate
    (2.0, 0.5)
    """

    def __init__(self, eps0: float = 1.0):
        if not eps0 > 0:
            raise ValueError("eps0 must be positive")
        self._eps0 = float(eps0)
        self.tail_rate = 1.0 / self._eps0

    def __repr__(self) -> str:
        return f"ExponentialBarriers(eps0={self._eps0!r})"

    @property
    def eps0(self) -> float:
        """The mean ``eps0`` of the exponential (energy units)."""
        return self._eps0

    @property
    def mean(self) -> float:
        """Mean barrier, ``eps0``."""
        return self._eps0

    def pdf(self, du: ArrayLike) -> np.ndarray:
        """``exp(-du/eps0)/eps0`` for ``du >= 0``, else 0; of the shape of ``du``."""
        du = np.asarray(du, dtype=float)
        return np.where(du >= 0, np.exp(-np.maximum(du, 0) / self._eps0) / self._eps0, 0.0)

    def sample(
        self, size: int | tuple[int, ...], rng: int | np.random.Generator | None = None
    ) -> np.ndarray:
        """Draw ``size`` exponential barriers (``rng`` a Generator or a seed)."""
        return as_generator(rng).exponential(self._eps0, size)

    def expect(
        self,
        g: Callable[[np.ndarray], np.ndarray],
        *,
        breakpoints: Iterable[float] = (),
        what: str = "E[g]",
    ) -> float:
        """Quadrature in ``s = du/eps0`` with weight ``exp(-s)``, split at ``breakpoints``."""
        pts = sorted(p / self._eps0 for p in breakpoints if np.isfinite(p) and p > 0)
        edges = [0.0, *pts, math.inf]

        def f(s):
            return math.exp(-s) * float(g(self._eps0 * s))

        return quad_segments(f, edges, what=what)[0]


class EmpiricalBarriers(BarrierDensity):
    """Barriers given as a sample (e.g. the barriers measured in a T1 survey).

    Every expectation is the exact sample mean, so the models built on it are exactly those
    of the empirical distribution; in particular the trap model has a steady state at every
    ``eps`` (its deepest trap is finite) but it is dominated by the few deepest barriers when
    ``eps`` is small: :class:`TrapModel` warns when the effective number of traps carrying the
    stationary occupation falls below ``min_effective``.

    Parameters
    ----------
    sample : array_like or BarrierSample
        Barrier heights ``du >= 0`` (at least two); anything with a ``values`` array, such as
        :class:`intercalate.analysis.barriers.BarrierSample`, is accepted.
    eps0 : float, optional
        Energy scale defining ``x = eps/eps0``; default the sample mean (the exponential MLE).
        Pass the tail scale of :func:`intercalate.analysis.barriers.fit_exponential_tail` to
        quote ``x`` as the paper does when the body is not exponential (``c != 1``). It only
        labels results: expectations always use the sample itself.
    min_effective : float
        Warn when fewer sample traps than this carry the stationary occupation.

    Examples
    --------
    >>> rho = EmpiricalBarriers([0.5, 1.0, 1.5])
    >>> rho.mean, rho.eps0
    (1.0, 1.0)
    """

    tail_rate = math.inf

    def __init__(
        self,
        sample: Sequence[float] | np.ndarray,
        *,
        eps0: float | None = None,
        min_effective: float = 20.0,
    ):
        arr = np.asarray(getattr(sample, "values", sample), dtype=float).ravel()
        if arr.size < 2:
            raise ValueError("need at least two barriers")
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise ValueError("barriers must be finite and non-negative")
        self.values = np.sort(arr)
        self.min_effective = float(min_effective)
        if eps0 is not None and not eps0 > 0:
            raise ValueError("eps0 must be positive")
        self._eps0 = float(eps0) if eps0 is not None else float(self.values.mean())

    def __repr__(self) -> str:
        return f"EmpiricalBarriers(n={self.values.size}, mean={self.mean:.4g})"

    @property
    def mean(self) -> float:
        """Mean of the sample."""
        return float(self.values.mean())

    @property
    def eps0(self) -> float:
        """Energy scale for ``x`` (default: the sample mean, the exponential MLE)."""
        return self._eps0

    def pdf(self, du: ArrayLike) -> np.ndarray:
        """Not defined: always raises ``TypeError`` (a sample is a sum of deltas)."""
        raise TypeError("an empirical barrier distribution is a sum of deltas: it has no pdf")

    def sample(
        self, size: int | tuple[int, ...], rng: int | np.random.Generator | None = None
    ) -> np.ndarray:
        """Draw ``size`` barriers from the sample, with replacement."""
        return as_generator(rng).choice(self.values, size=size, replace=True)

    def expect(
        self,
        g: Callable[[np.ndarray], np.ndarray],
        *,
        breakpoints: Iterable[float] = (),
        what: str = "E[g]",
    ) -> float:
        """The exact sample mean of ``g(values)`` (``breakpoints`` and ``what`` are unused)."""
        return float(np.mean(g(self.values)))

    def exponential_fit(self) -> ExponentialBarriers:
        """The maximum-likelihood exponential density (``eps0`` = sample mean)."""
        return ExponentialBarriers(self.mean)


class CallableBarriers(BarrierDensity):
    """Any barrier density given as a (vectorised) function on ``[lo, hi]``.

    The density is normalised numerically. Expectations use adaptive quadrature with
    breakpoints and warn when they do not converge. Give ``tail_rate`` (the ``lam`` of an
    ``exp(-lam du)`` tail) when the support is unbounded: the trap model then knows its
    steady-state condition ``eps * lam > 1`` exactly instead of detecting divergence.
    Sampling inverts a tabulated CDF (``n_table`` points), accurate to the table spacing.

    Examples
    --------
    >>> rho = CallableBarriers(lambda u: u * np.exp(-u), tail_rate=1.0)  # Gamma(2, 1)
    >>> round(rho.mean, 8)
    2.0
    """

    def __init__(
        self,
        pdf: Callable[[np.ndarray], np.ndarray],
        support: tuple[float, float] = (0.0, math.inf),
        *,
        tail_rate: float | None = None,
        n_table: int = 4097,
    ):
        lo, hi = float(support[0]), float(support[1])
        if not (lo >= 0 and hi > lo):
            raise ValueError("support must be 0 <= lo < hi")
        self._f = pdf
        self.support = (lo, hi)
        self.tail_rate = math.inf if np.isfinite(hi) else tail_rate
        self._norm = 1.0
        norm = self._quad(lambda u: float(pdf(u)), what="normalisation")
        if not norm > 0:
            raise ValueError("density integrates to zero")
        self._norm = norm
        self._mean = self._quad(lambda u: u * float(pdf(u)) / norm, what="mean")
        self._n_table = int(n_table)
        self._table = None

    def __repr__(self) -> str:
        return f"CallableBarriers(support={self.support}, tail_rate={self.tail_rate})"

    def _quad(self, f, breakpoints=(), what="integral"):
        lo, hi = self.support
        pts = sorted(p for p in breakpoints if np.isfinite(p) and lo < p < hi)
        if not np.isfinite(hi):
            # a break at a few mean-like scales helps QUADPACK's infinite-range map
            pts = sorted({*pts, lo + 1.0})
        return quad_segments(f, [lo, *pts, hi], what=what)[0]

    @property
    def mean(self) -> float:
        """Mean barrier of the normalised density (by quadrature)."""
        return self._mean

    @property
    def eps0(self) -> float:
        """Energy scale for ``x``: ``1/tail_rate`` for a finite positive tail rate, else the
        mean."""
        if self.tail_rate is not None and np.isfinite(self.tail_rate) and self.tail_rate > 0:
            return 1.0 / self.tail_rate
        return self._mean

    def pdf(self, du: ArrayLike) -> np.ndarray:
        """The normalised density at ``du`` (0 outside the support); of the shape of ``du``."""
        du = np.asarray(du, dtype=float)
        lo, hi = self.support
        inside = (du >= lo) & (du <= hi)
        val = np.asarray(self._f(np.clip(du, lo, hi if np.isfinite(hi) else None)), dtype=float)
        return np.where(inside, val / self._norm, 0.0)

    def expect(
        self,
        g: Callable[[np.ndarray], np.ndarray],
        *,
        breakpoints: Iterable[float] = (),
        what: str = "E[g]",
    ) -> float:
        """``E[g(du)]`` by adaptive quadrature over the support, split at ``breakpoints``.

        ``g`` is not evaluated where the density is 0; ``what`` names the integral in an
        :class:`AccuracyWarning`.
        """

        def f(u):
            p = float(self._f(u))
            if p == 0.0:  # beyond the density's reach: skip g (which may overflow there)
                return 0.0
            with np.errstate(over="ignore"):
                return p / self._norm * float(g(u))

        return self._quad(f, breakpoints, what=what)

    def _cdf_table(self):
        if self._table is None:
            lo, hi = self.support
            if np.isfinite(hi):
                grid = np.linspace(lo, hi, self._n_table)
            else:
                # reach far into the tail: 60 means or 60/tail_rate beyond lo
                scale = max(self._mean - lo, 1.0 / self.tail_rate if self.tail_rate else 0.0)
                grid = lo + np.expm1(np.linspace(0, np.log1p(60 * scale), self._n_table))
            dens = self.pdf(grid)
            cdf = np.concatenate([[0.0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(grid))])
            self._table = (grid, cdf / cdf[-1])
        return self._table

    def sample(
        self, size: int | tuple[int, ...], rng: int | np.random.Generator | None = None
    ) -> np.ndarray:
        """Draw ``size`` barriers by inverting the tabulated CDF (``rng`` a Generator or a
        seed)."""
        grid, cdf = self._cdf_table()
        return np.interp(as_generator(rng).random(size), cdf, grid)


# --------------------------------------------------------------------------------------------
# Trap model
# --------------------------------------------------------------------------------------------
def _check_x_steady(x: float) -> None:
    if not x > 1.0:
        raise NoSteadyStateError(
            f"trap model with x = eps/eps0 = {x:g} <= 1 has no steady state: the mean trap "
            "lifetime x/(omega0 (x-1)) diverges (glass phase, the system ages); stationary "
            "C(t), tau and f(tau) exist only for x > 1"
        )


def trap_correlation(t: ArrayLike, x: float, omega0: float = 1.0) -> float | np.ndarray:
    """Stationary ``C(t) = phi_{x-1}(omega0 t)`` of the trap model, exponential barriers.

    Raises :class:`NoSteadyStateError` for ``x <= 1``.

    Examples
    --------
    >>> float(trap_correlation(0.0, 2.0))
    1.0
    """
    _check_x_steady(float(x))
    t = np.asarray(t, dtype=float)
    if np.any(t < 0):
        raise ValueError("t must be >= 0")
    return phi(float(x) - 1.0, omega0 * t)


def trap_caging_time_asymptotic(
    x: ArrayLike, omega0: float = 1.0, *, leading: bool = False
) -> float | np.ndarray:
    """Asymptotic caging time as ``x -> 1+``.

    ``omega0 tau ~ (e Gamma(x))**(1/(x-1))`` (the large-``tau`` form of ``C = 1/e``, with a
    relative error ``O(Q(x-1, omega0 tau))``, exponentially small), which tends to the
    essential singularity ``exp(1/(x-1) - gamma_E)``, returned with ``leading=True``.
    """
    x = np.asarray(x, dtype=float)
    if np.any(x <= 1):
        raise NoSteadyStateError("the caging time exists only for x > 1")
    a = x - 1.0
    with np.errstate(over="ignore"):
        if leading:
            return np.exp(1.0 / a - np.euler_gamma) / omega0
        return np.exp((1.0 + special.gammaln(x)) / a) / omega0


def _trap_log_caging_time(x: float) -> float:
    """``log(omega0 tau)`` for the exponential trap model, any ``x > 1`` (no overflow)."""
    _check_x_steady(x)
    a = x - 1.0

    def h(logz):
        return _log_phi_large(a, logz) + 1.0

    guess = (1.0 + float(special.gammaln(x))) / a
    lo, hi = min(-5.0, guess - 10.0), max(5.0, guess + 10.0)
    while h(lo) < 0:
        lo -= 10.0
    while h(hi) > 0:
        hi += 10.0 + abs(hi)
    return optimize.brentq(h, lo, hi, xtol=1e-13, rtol=1e-14, maxiter=200)


def trap_caging_time(x: ArrayLike, omega0: float = 1.0) -> float | np.ndarray:
    """Caging time ``tau`` with ``C(tau) = 1/e`` (trap model, exponential barriers).

    Vectorised over ``x``. Returns ``inf`` with an :class:`AccuracyWarning` where ``tau``
    exceeds the double range (``x - 1`` below about 1/710); use
    :meth:`TrapModel.log_caging_time` there.

    Examples
    --------
    >>> round(float(trap_caging_time(2.0)), 6)  # (1 - exp(-z))/z = 1/e
    2.493754
    """
    xs = np.atleast_1d(np.asarray(x, dtype=float))
    out = np.empty_like(xs)
    for i, xi in enumerate(xs):
        lt = _trap_log_caging_time(float(xi))
        if lt > 709.0:
            warnings.warn(
                f"tau(x={xi:g}) = exp({lt:.1f})/omega0 overflows a double; returning inf",
                AccuracyWarning,
                stacklevel=2,
            )
            out[i] = math.inf
        else:
            out[i] = math.exp(lt) / omega0
    return float(out[0]) if np.ndim(x) == 0 else out


class TrapModel:
    """The trap model: Arrhenius escape ``R = omega0 exp(-du/eps)`` from traps drawn from rho.

    Parameters
    ----------
    eps : float
        Effective temperature (same units as the barriers).
    barriers : BarrierDensity, optional
        Trap-depth density; default ``ExponentialBarriers(eps0=1)``.
    omega0 : float
        Attempt rate (default 1: times are in units of ``1/omega0``).

    Notes
    -----
    With exponential barriers every quantity is a closed form (see the module docstring).
    With any other density the same renewal formulas are evaluated as expectations over the
    trap depth, ``S(t) = E[exp(-R t)]``, ``<T> = E[1/R]`` and
    ``C(t) = E[exp(-R t)/R] / E[1/R]`` (exact sample means for :class:`EmpiricalBarriers`).

    Examples
    --------
    >>> m = TrapModel(eps=2.0)
    >>> m.x, m.mean_lifetime
    (2.0, 2.0)
    >>> round(m.caging_time(), 6)
    2.493754
    >>> TrapModel(eps=0.9).correlation(1.0)
    Traceback (most recent call last):
    ...
    intercalate.analysis.trap.NoSteadyStateError: trap model with x = eps/eps0 = 0.9 <= 1 ...
    """

    def __init__(self, eps: float, barriers: BarrierDensity | None = None, omega0: float = 1.0):
        if not eps > 0:
            raise ValueError("eps must be positive")
        if not omega0 > 0:
            raise ValueError("omega0 must be positive")
        self.eps = float(eps)
        self.barriers = barriers if barriers is not None else ExponentialBarriers(1.0)
        self.omega0 = float(omega0)
        self._exp = isinstance(self.barriers, ExponentialBarriers)
        self._mean_cache = None

    def __repr__(self) -> str:
        return f"TrapModel(eps={self.eps!r}, barriers={self.barriers!r}, omega0={self.omega0!r})"

    # -- parameters ---------------------------------------------------------------------------
    @property
    def x(self) -> float:
        """Reduced temperature ``eps / eps0``."""
        return self.eps / self.barriers.eps0

    @property
    def has_steady_state(self) -> bool:
        """Whether the mean trap lifetime is finite (``x > 1`` for exponential barriers)."""
        lam = self.barriers.tail_rate
        if lam is not None:
            return bool(self.eps * lam > 1.0)
        try:
            self.mean_lifetime  # noqa: B018
        except (NoSteadyStateError, FloatingPointError):
            return False
        return True

    def require_steady_state(self) -> None:
        """Raise :class:`NoSteadyStateError` unless a steady state exists."""
        if self._exp:
            _check_x_steady(self.x)
            return
        lam = self.barriers.tail_rate
        if lam is not None and not self.eps * lam > 1.0:
            raise NoSteadyStateError(
                f"barrier tail exp(-{lam:g} du) with eps = {self.eps:g}: eps*lam <= 1, the mean "
                "trap lifetime diverges and no steady state exists"
            )

    def rate(self, du: ArrayLike) -> float | np.ndarray:
        """Escape rate ``omega0 exp(-du/eps)`` of a trap of depth ``du``."""
        return self.omega0 * np.exp(-np.asarray(du, dtype=float) / self.eps)

    def sample_lifetimes(
        self, du: ArrayLike, rng: int | np.random.Generator | None = None
    ) -> np.ndarray:
        """Escape times of fresh traps of depths ``du``: exponential with rate ``R(du)``."""
        du = np.asarray(du, dtype=float)
        return as_generator(rng).exponential(1.0, du.shape) * np.exp(du / self.eps) / self.omega0

    # -- fresh trap ---------------------------------------------------------------------------
    def lifetime_pdf(self, tau: ArrayLike) -> np.ndarray:
        """Density of the mean lifetime ``tau = 1/R`` of a freshly entered trap.

        Exponential barriers: ``x omega0**(-x) tau**(-1-x)`` for ``omega0 tau >= 1``. For a
        callable density ``rho(eps ln(omega0 tau)) eps / tau``. An empirical sample has no
        density (its lifetimes are the discrete values ``exp(du_i/eps)/omega0``).
        """
        tau = np.asarray(tau, dtype=float)
        if self._exp:
            x = self.x
            with np.errstate(divide="ignore", invalid="ignore"):
                val = x * self.omega0 ** (-x) * tau ** (-1.0 - x)
            return np.where(self.omega0 * tau >= 1.0, val, 0.0)
        if isinstance(self.barriers, EmpiricalBarriers):
            raise TypeError("empirical barriers give discrete lifetimes exp(du_i/eps)/omega0")
        with np.errstate(divide="ignore", invalid="ignore"):
            du = self.eps * np.log(self.omega0 * tau)
            val = self.barriers.pdf(du) * self.eps / tau
        return np.where(self.omega0 * tau >= 1.0, val, 0.0)

    def survival(self, t: ArrayLike) -> float | np.ndarray:
        """``S(t) = E[exp(-R t)]``: probability that a fresh trap is not left by time ``t``.

        Defined for every ``x > 0`` (tail ``Gamma(x+1) (omega0 t)**(-x)``).
        """
        t = np.asarray(t, dtype=float)
        if np.any(t < 0):
            raise ValueError("t must be >= 0")
        if self._exp:
            return phi(self.x, self.omega0 * t)
        return self._vector(
            lambda ti: self._expect_t(ti, lambda du: np.exp(-self.rate(du) * ti)), t
        )

    def escape_time_pdf(self, t: ArrayLike) -> float | np.ndarray:
        """Density ``psi(t) = -S'(t) = E[R exp(-R t)]`` of the escape time of a fresh trap.

        For exponential barriers ``omega0 x/(x+1) phi_{x+1}(omega0 t)``, tail ``~ t**(-1-x)``.
        """
        t = np.asarray(t, dtype=float)
        if np.any(t < 0):
            raise ValueError("t must be >= 0")
        if self._exp:
            x = self.x
            return self.omega0 * x / (x + 1.0) * phi(x + 1.0, self.omega0 * t)

        def g(ti):
            return self._expect_t(ti, lambda du: self.rate(du) * np.exp(-self.rate(du) * ti))

        return self._vector(g, t)

    # -- steady state -------------------------------------------------------------------------
    @property
    def mean_lifetime(self) -> float:
        """``<T> = E[1/R]``, the mean escape time of a fresh trap (``x/(omega0(x-1))``)."""
        if self._mean_cache is None:
            self.require_steady_state()
            if self._exp:
                x = self.x
                self._mean_cache = x / (self.omega0 * (x - 1.0))
            elif isinstance(self.barriers, EmpiricalBarriers):
                v = self.barriers.values / self.eps
                m = v.max()
                self._mean_cache = math.exp(m) * float(np.mean(np.exp(v - m))) / self.omega0
            else:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", AccuracyWarning)
                    try:
                        self._mean_cache = self.barriers.expect(
                            lambda du: np.exp(du / self.eps) / self.omega0, what="<T> = E[1/R]"
                        )
                    except (FloatingPointError, AccuracyWarning) as err:
                        raise NoSteadyStateError(
                            f"the mean trap lifetime E[exp(du/eps)]/omega0 does not converge at "
                            f"eps = {self.eps:g} ({err}): no steady state"
                        ) from None
        return self._mean_cache

    def occupation_pdf(self, tau: ArrayLike) -> float | np.ndarray:
        """Occupation-weighted lifetime density ``f(tau) = tau p(tau) / <tau>`` (paper Eq. 5).

        The probability density that a region seen at a random moment of the steady state
        sits in a trap of mean lifetime ``tau``; ``(x-1) omega0**(1-x) tau**(-x)`` for
        exponential barriers, normalisable only for ``x > 1``.
        """
        self.require_steady_state()
        return (
            np.asarray(self.lifetime_pdf(tau)) * np.asarray(tau, dtype=float) / self.mean_lifetime
        )

    def stationary_weights(self) -> np.ndarray:
        """Empirical barriers: probability that the steady state occupies each sample trap.

        ``w_i`` proportional to the mean lifetime ``exp(du_i/eps)``. Its effective number
        ``1/sum(w**2)`` measures how many traps carry the steady state.
        """
        if not isinstance(self.barriers, EmpiricalBarriers):
            raise TypeError("stationary weights are defined for empirical barriers")
        v = self.barriers.values / self.eps
        w = np.exp(v - v.max())
        return w / w.sum()

    def _check_empirical_range(self):
        w = self.stationary_weights()
        n_eff = 1.0 / float(np.sum(w * w))
        if n_eff < self.barriers.min_effective:
            warnings.warn(
                f"only {n_eff:.1f} sample traps carry the stationary occupation at eps = "
                f"{self.eps:g}: C(t) and tau are set by the deepest few barriers of the sample "
                "and are not representative of the underlying distribution",
                AccuracyWarning,
                stacklevel=3,
            )
        return w

    def correlation(self, t: ArrayLike) -> float | np.ndarray:
        """Stationary ``C(t)``: a region seen at a random moment does not escape within ``t``.

        ``C(t) = (1/<T>) int_t^inf S(s) ds``; ``phi_{x-1}(omega0 t)`` for exponential barriers.
        Raises :class:`NoSteadyStateError` where no steady state exists.
        """
        self.require_steady_state()
        t = np.asarray(t, dtype=float)
        if np.any(t < 0):
            raise ValueError("t must be >= 0")
        if self._exp:
            return phi(self.x - 1.0, self.omega0 * t)
        if isinstance(self.barriers, EmpiricalBarriers):
            w = self._check_empirical_range()
            rates = self.rate(self.barriers.values)
            val = np.exp(-np.multiply.outer(t, rates)) @ w
            return float(val) if val.ndim == 0 else val
        mean = self.mean_lifetime

        def g(ti):
            return self._expect_t(ti, lambda du: np.exp(du / self.eps - self.rate(du) * ti))

        return self._vector(lambda ti: g(ti) / self.omega0 / mean, t)

    def caging_time(self) -> float:
        """Caging time ``tau``: ``C(tau) = 1/e``."""
        self.require_steady_state()
        if self._exp:
            return trap_caging_time(self.x, self.omega0)
        if isinstance(self.barriers, EmpiricalBarriers):
            self._check_empirical_range()
        return solve_caging_time(self.correlation, 1.0 / self.omega0)

    def log_caging_time(self) -> float:
        """``log(tau)``; for exponential barriers valid even where ``tau`` overflows."""
        if self._exp:
            return _trap_log_caging_time(self.x) - math.log(self.omega0)
        return math.log(self.caging_time())

    def caging_time_asymptotic(self, leading: bool = False) -> float:
        """Asymptotic ``tau`` as ``x -> 1+`` (exponential barriers); see
        :func:`trap_caging_time_asymptotic`."""
        return float(trap_caging_time_asymptotic(self.x, self.omega0, leading=leading))

    # -- helpers ------------------------------------------------------------------------------
    def _expect_t(self, t, g):
        """``E[g(du)]`` with a breakpoint where ``R(du) t = 1`` (the survival front)."""
        bp = (self.eps * math.log(self.omega0 * t),) if t > 0 else ()
        if isinstance(self.barriers, EmpiricalBarriers):
            return float(np.mean(g(self.barriers.values)))
        return self.barriers.expect(lambda du: float(g(du)), breakpoints=bp, what=f"E[.](t={t:g})")

    @staticmethod
    def _vector(fun, t):
        t = np.asarray(t, dtype=float)
        out = np.array([fun(float(ti)) for ti in t.ravel()]).reshape(t.shape)
        return float(out) if out.ndim == 0 else out


def solve_caging_time(
    corr: Callable[[float], float | np.ndarray], t0: float, level: float = CAGE_LEVEL
) -> float:
    """Solve ``corr(t) = level`` for a decreasing ``corr`` with ``corr(0) = 1``, in ``log t``."""

    def h(logt):
        return float(corr(math.exp(logt))) - level

    lo = hi = math.log(t0)
    for _ in range(300):
        if h(hi) < 0:
            break
        lo, hi = hi, hi + math.log(10.0)
    else:
        raise FloatingPointError("C(t) stays above 1/e up to t = 1e300 t0: tau out of range")
    for _ in range(300):
        if h(lo) > 0:
            break
        hi, lo = lo, lo - math.log(10.0)
    else:
        raise FloatingPointError("C(t) below 1/e at arbitrarily small t")
    return math.exp(optimize.brentq(h, lo, hi, xtol=1e-12, rtol=1e-12, maxiter=200))

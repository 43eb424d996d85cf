"""Kinetic Monte Carlo of the trap and SGR-like models: many independent regions, event-driven.

Each region is a renewal process: it enters a trap of depth ``du`` drawn from the barrier
density, leaves it after an exact random lifetime (exponential with rate
``omega0 exp(-du/eps)`` in the trap model; the inverse of the ramped cumulative hazard in the
SGR model, see :meth:`SGRModel.sample_lifetimes`), and enters a fresh trap. No time step is
involved: the simulation jumps from escape to escape, vectorised over regions.

Two ways to reach the steady state:

* ``start="fresh"``: every region enters a fresh trap at time 0 (a quench) and is run to the
  waiting time ``t_wait``. This is the physical, ageing process; the regions are stationary
  only once ``t_wait`` is much longer than the slowest lifetime. For the SGR model
  (exponential lifetime tails) the default ``t_wait`` is three times the time at which a fresh
  trap survives with probability 1e-9. For the trap model at ``x`` near 1 this is hopeless
  (it ages for ever at ``x <= 1``), hence
* ``start="stationary"`` (trap model only): regions are drawn exactly from the steady state.
  A region seen at a random moment sits in a trap chosen with probability proportional to its
  mean lifetime ``exp(du/eps)/omega0`` (size-biased), and by memorylessness its remaining time
  is exponential with the trap's rate. For exponential barriers the size-biased depth is again
  exponential, with mean ``eps0 x/(x-1)``; for an empirical sample it is a weighted choice.

The measured quantity is the residual time ``r`` of each region after ``t_wait`` (time to its
next escape). ``C(t)`` is estimated by the fraction of regions with ``r > t``, a binomial
proportion with standard error ``sqrt(C(1-C)/n)``; ``tau`` by the ``1 - 1/e`` quantile of
``r``, with a distribution-free standard error from binomial order statistics.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .sgr import SGRModel
from .trap import (
    CAGE_LEVEL,
    EmpiricalBarriers,
    ExponentialBarriers,
    NoSteadyStateError,
    TrapModel,
    as_generator,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from numpy.typing import ArrayLike

__all__ = ["RegionsKMC", "sample_stationary_residuals", "default_wait", "advance_regions"]


def trap_of(model: TrapModel | SGRModel) -> TrapModel | None:
    """The trap model behind ``model`` (itself, or an SGR model with ``b = 0``), else None."""
    if isinstance(model, TrapModel):
        return model
    if isinstance(model, SGRModel) and model.b == 0:
        return model.trap
    return None


def sample_stationary_residuals(
    model: TrapModel | SGRModel, n: int, rng: int | np.random.Generator | None = None
) -> np.ndarray:
    """Exact draws of the time to the next escape of regions in the steady state (trap model).

    Raises :class:`NoSteadyStateError` where none exists and ``NotImplementedError`` for
    models or densities without an exact sampler (use ``start="fresh"`` with a burn-in).
    """
    rng = as_generator(rng)
    trap = trap_of(model)
    if trap is None:
        raise NotImplementedError(
            "exact stationary sampling is implemented for the trap model; "
            "the SGR model reaches its steady state from fresh traps (start='fresh')"
        )
    trap.require_steady_state()
    rho = trap.barriers
    if isinstance(rho, ExponentialBarriers):
        x = trap.x
        du = rng.exponential(rho.eps0 * x / (x - 1.0), n)
    elif isinstance(rho, EmpiricalBarriers):
        du = rng.choice(rho.values, size=n, p=trap.stationary_weights())
    else:
        raise NotImplementedError(
            "exact stationary sampling needs exponential or empirical barriers"
        )
    return trap.sample_lifetimes(du, rng)


def default_wait(model: TrapModel | SGRModel) -> float:
    """Default burn-in from fresh traps: ``3 x`` the time a fresh trap survives with p = 1e-9.

    Only meaningful for lifetime distributions with light (exponential) tails, i.e. the SGR
    model with ``b > 0``; the trap model has none (use the exact stationary start).
    """
    if isinstance(model, SGRModel) and model.b > 0:
        return 3.0 * model.relaxation_time(1e-9)
    raise NoSteadyStateError(
        "the trap model's power-law lifetimes give no finite burn-in; use start='stationary'"
    )


def advance_regions(
    model: TrapModel | SGRModel,
    t_next: np.ndarray,
    t_until: float,
    rng: np.random.Generator,
    *,
    max_events: int | None = None,
    on_event: Callable[[np.ndarray, np.ndarray], Any] | None = None,
) -> np.ndarray:
    """Advance regions whose next escape is at or before ``t_until`` through all their escapes.

    ``t_next`` (modified in place) holds each region's next escape time; on return every entry
    exceeds ``t_until``. ``on_event(indices, times)`` is called with the regions that escape and
    their escape times, once per sweep. Returns the number of escapes per region.
    """
    n = t_next.size
    counts = np.zeros(n, dtype=np.int64)
    active = np.flatnonzero(t_next <= t_until)
    total = 0
    while active.size:
        if on_event is not None:
            on_event(active, t_next[active])
        counts[active] += 1
        total += active.size
        if max_events is not None and total > max_events:
            raise RuntimeError(
                f"more than {max_events} escapes: lower t_wait or n, or use start='stationary'"
            )
        du = model.barriers.sample(active.size, rng)
        t_next[active] += model.sample_lifetimes(du, rng)
        active = active[t_next[active] <= t_until]
    return counts


class RegionsKMC:
    """Event-driven KMC of ``n_regions`` independent regions; estimates ``C(t)`` and ``tau``.

    Parameters
    ----------
    model : TrapModel or SGRModel
    n_regions : int
    start : {"fresh", "stationary"}, optional
        Default: ``"stationary"`` for the trap model, ``"fresh"`` otherwise.
    t_wait : float, optional
        Time from the start at which the regions are observed. Default 0 for a stationary
        start and :func:`default_wait` for a fresh one.
    seed : int or Generator, optional
    max_events : int
        Guard against runaway simulations (default 5e8 escapes).

    Examples
    --------
    >>> from intercalate.analysis.trap import TrapModel
    >>> kmc = RegionsKMC(TrapModel(eps=2.0), 20000, seed=1).compute()
    >>> c, err = kmc.correlation(1.0)
    >>> bool(abs(c - TrapModel(eps=2.0).correlation(1.0)) < 4 * err)
    True
    """

    def __init__(
        self,
        model,
        n_regions: int = 100_000,
        *,
        start: str | None = None,
        t_wait: float | None = None,
        seed=None,
        max_events: int = 500_000_000,
    ):
        self.model = model
        self.n_regions = int(n_regions)
        if start is None:
            start = "stationary" if trap_of(model) is not None else "fresh"
        if start not in ("fresh", "stationary"):
            raise ValueError("start must be 'fresh' or 'stationary'")
        self.start = start
        if t_wait is None:
            t_wait = 0.0 if start == "stationary" else default_wait(model)
        self.t_wait = float(t_wait)
        self.seed = seed
        self.max_events = int(max_events)
        self._residuals = None
        self._events = None

    def compute(self) -> RegionsKMC:
        """Run the simulation (returns ``self``)."""
        rng = as_generator(self.seed)
        n = self.n_regions
        if self.start == "stationary":
            t_next = sample_stationary_residuals(self.model, n, rng)
        else:
            du = self.model.barriers.sample(n, rng)
            t_next = self.model.sample_lifetimes(du, rng)
        self._events = advance_regions(
            self.model, t_next, self.t_wait, rng, max_events=self.max_events
        )
        self._residuals = np.sort(t_next - self.t_wait)
        return self

    def _need(self):
        if self._residuals is None:
            raise RuntimeError("call compute() first")

    @property
    def residuals(self) -> np.ndarray:
        """Sorted times from ``t_wait`` to each region's next escape."""
        self._need()
        return self._residuals

    @property
    def events(self) -> np.ndarray:
        """Escapes of each region before ``t_wait``."""
        self._need()
        return self._events

    def correlation(self, t: ArrayLike) -> tuple[float, float] | tuple[np.ndarray, np.ndarray]:
        """Estimate ``C(t)`` = fraction of residuals exceeding ``t``; returns ``(C, stderr)``.

        ``stderr = sqrt(C (1 - C) / n)`` (binomial); at ``C`` = 0 or 1 it uses ``1/n`` as a
        floor so that a tolerance built from it is never zero.
        """
        self._need()
        t = np.asarray(t, dtype=float)
        n = self.n_regions
        c = 1.0 - np.searchsorted(self._residuals, t, side="right") / n
        err = np.sqrt(np.maximum(c * (1.0 - c), 1.0 / n) / n)
        if c.ndim == 0:
            return float(c), float(err)
        return c, err

    def caging_time(self, level: float = CAGE_LEVEL) -> tuple[float, float]:
        """Estimate ``tau`` (``C(tau) = level``) as a quantile; returns ``(tau, stderr)``.

        The standard error is half the distance between the order statistics at ranks
        ``n p +- sqrt(n p (1-p))``, ``p = 1 - level``: distribution-free, valid for large n.
        """
        self._need()
        r = self._residuals
        n = r.size
        p = 1.0 - level
        k = n * p
        s = math.sqrt(n * p * (1.0 - p))
        tau = float(np.quantile(r, p))
        lo = r[max(0, int(math.floor(k - s)))]
        hi = r[min(n - 1, int(math.ceil(k + s)))]
        return tau, 0.5 * float(hi - lo)

    def plot(self, t: ArrayLike | None = None, ax: Axes | None = None, **kwargs: Any) -> Axes:
        """Plot the estimated ``C(t)`` with one-sigma band: the figure code is
        :func:`intercalate.render.figures.migration.plot_kmc_correlation` (imported here on
        first use, so that this module never needs matplotlib)."""
        from ..render.figures.migration import plot_kmc_correlation

        self._need()
        return plot_kmc_correlation(self, t, ax, **kwargs)

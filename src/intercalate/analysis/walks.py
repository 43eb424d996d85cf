"""Caged random walks driven by the trap / SGR renewal process, and their displacement statistics.

The walk (a real cage)
----------------------
Each track is one region of the trap or SGR model, simulated exactly by the event-driven
renewal process of :mod:`intercalate.analysis.kmc` and observed at frames ``t_k = k dt``.

* While the region stays in a trap the cell is **caged**: its position is the cage centre plus
  a rattling displacement ``eta``, drawn afresh at every frame (the cage relaxes faster than a
  frame) from an isotropic 2D Gaussian of standard deviation ``cage_size`` per component, so
  the caged step magnitude obeys ``|eta|**2 / cage_size**2 ~ chi-squared(2)``. Caged
  positions therefore stay within a few ``cage_size`` of the centre: they do not diffuse.
* Every escape from a trap is a **migration**: the cage centre moves by an isotropic Gaussian
  hop of standard deviation ``hop_size`` per component and the cell is caged again in the next
  trap. ``n`` escapes within one frame move the centre by a Gaussian of variance
  ``n hop_size**2`` (exact: a sum of Gaussian hops).

How ``C(t)`` drives it: a track seen from a random frame of the steady state stays in its cage
for a further time ``t`` with probability exactly the model's ``C(t)`` (this *is* the renewal
process that defines ``C``), so the paper's "caged with probability ``C(t)``" holds for every
time origin, and time-origin averages are legitimate.

Exact mean squared displacement. In the steady state the mean number of escapes in a window of
length ``t`` is ``t/<T>`` (renewal theory), whatever the lifetime distribution, hence

    MSD(t) = 4 cage_size**2 + 2 hop_size**2 t / <T>      (t > 0; 0 at t = 0).

The MSD is a plateau ``4 cage_size**2`` (sub-diffusive) until the crossover
``t_x = 2 cage_size**2 <T> / hop_size**2`` and diffusive (slope 1) after. The non-Gaussian
parameter ``alpha2 = hop_size**4 Var N(t) / (2 cage_size**2 + hop_size**2 t/<T>)**2`` peaks
near ``t_x``: at short times the rare regions in shallow traps hop repeatedly while most are
caged. **The alpha2 peak sits at the caging time tau when the scales are matched,**
``hop_size**2 = 2 cage_size**2 <T> / tau`` (``t_x = tau``); this is the default
(``hop_size=None``). With larger hops the plateau, and the peak, end earlier than ``tau``.

Estimators
----------
:func:`displacement_moments` gives ``<r**2>`` and ``<r**4>`` over all tracks and all time
origins, by FFT in ``O(N log N)`` per track (MSD and fourth moment both: ``|r(i+m)-r(i)|**4``
expands into auto- and cross-correlations of ``r``, ``|r|**2 r`` and ``r_a r_b``). Positions are
centred per track first, and any lag whose FFT value could be spoilt by cancellation
(``|r|**4`` of the centred track large against ``<dr**4>``) is recomputed directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .kmc import advance_regions, default_wait, sample_stationary_residuals, trap_of
from .trap import as_generator

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from numpy.typing import ArrayLike

__all__ = [
    "CagedWalk",
    "WalkTracks",
    "DisplacementMoments",
    "displacement_moments",
    "brute_force_moments",
    "non_gaussian_parameter",
]


def non_gaussian_parameter(r2: ArrayLike, r4: ArrayLike) -> np.ndarray:
    """2D non-Gaussian parameter ``alpha2 = <r**4> / (2 <r**2>**2) - 1`` (0 for a Gaussian)."""
    r2, r4 = np.asarray(r2, dtype=float), np.asarray(r4, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return r4 / (2.0 * r2 * r2) - 1.0


@dataclass
class DisplacementMoments:
    """Time-origin-averaged displacement moments at integer frame lags.

    Attributes
    ----------
    lags : ndarray of int
    time : ndarray
        ``lags * dt``.
    msd : ndarray
        ``<|r(t0 + t) - r(t0)|**2>`` over tracks and origins.
    r4 : ndarray
        ``<|r(t0 + t) - r(t0)|**4>``.
    pairs : ndarray of int
        Number of (track, origin) pairs averaged at each lag.
    """

    lags: np.ndarray
    time: np.ndarray
    msd: np.ndarray
    r4: np.ndarray
    pairs: np.ndarray

    @property
    def alpha2(self) -> np.ndarray:
        """Non-Gaussian parameter at each lag."""
        return non_gaussian_parameter(self.msd, self.r4)

    def merge(self, other: DisplacementMoments) -> DisplacementMoments:
        """Pool two estimates on the same lags (weights = numbers of pairs)."""
        if not np.array_equal(self.lags, other.lags):
            raise ValueError("lags differ")
        n = self.pairs + other.pairs
        w1, w2 = self.pairs / n, other.pairs / n
        return DisplacementMoments(
            self.lags, self.time, w1 * self.msd + w2 * other.msd, w1 * self.r4 + w2 * other.r4, n
        )

    def plot(self, ax: Axes | None = None, which: str = "msd", **kwargs: Any) -> Axes:
        """Log-log plot of ``msd`` or semilog-x plot of ``alpha2``: the figure code is
        :func:`intercalate.render.figures.migration.plot_moments` (imported on first use)."""
        from ..render.figures.migration import plot_moments

        return plot_moments(self, ax, which, **kwargs)


def default_lags(n_frames: int, n: int = 120) -> np.ndarray:
    """About ``n`` log-spaced integer lags from 1 to ``n_frames - 1``."""
    if n_frames < 2:
        raise ValueError("need at least two frames")
    return np.unique(np.geomspace(1, n_frames - 1, n).round().astype(np.int64))


def brute_force_moments(
    positions: ArrayLike, lags: ArrayLike, dt: float = 1.0
) -> DisplacementMoments:
    """Reference estimator: explicit loops over tracks, lags and origins (small inputs only)."""
    pos = np.asarray(positions, dtype=float)
    lags = np.asarray(lags, dtype=np.int64)
    msd, r4, pairs = [], [], []
    for m in lags:
        s2 = s4 = 0.0
        cnt = 0
        for tr in pos:
            for i in range(tr.shape[0] - m):
                d2 = float(np.sum((tr[i + m] - tr[i]) ** 2))
                s2 += d2
                s4 += d2 * d2
                cnt += 1
        msd.append(s2 / cnt)
        r4.append(s4 / cnt)
        pairs.append(cnt)
    return DisplacementMoments(lags, lags * dt, np.array(msd), np.array(r4), np.array(pairs))


def _direct(pos, m, stride=1):
    n = pos.shape[1]
    d = pos[:, m::stride] - pos[:, : n - m : stride]  # origins 0, stride, ... < n - m
    d2 = np.einsum("tij,tij->ti", d, d)
    return float(d2.sum()), float((d2 * d2).sum()), d2.size


def _fft_sums(pos):
    """Sums over origins of ``|dr|**2`` and ``|dr|**4`` at every lag 0..N-1 (per batch, summed).

    ``pos`` is centred, shape (tracks, N, 2). Returns (s2, s4), each shape (N,).
    """
    n_tr, n, _ = pos.shape
    nfft = 1 << int(math.ceil(math.log2(2 * n)))
    x, y = pos[..., 0], pos[..., 1]
    a = x * x + y * y  # |r|^2

    def f(v):
        return np.fft.rfft(v, nfft, axis=-1)

    def corr(spec):  # irfft of a spectrum -> correlation at lags 0..n-1, summed over tracks
        return np.fft.irfft(spec, nfft, axis=-1)[..., :n].sum(axis=0)

    fx, fy, fa = f(x), f(y), f(a)
    fux, fuy = f(a * x), f(a * y)
    fxx, fyy, fxy = f(x * x), f(y * y), f(x * y)
    # sum_i r(i+m).r(i)
    c_rr = corr(fx * fx.conj() + fy * fy.conj())
    # sum_i A(i+m) A(i)
    c_aa = corr(fa * fa.conj())
    # sum_i [A(i+m) + A(i)] P(i) with P = r(i+m).r(i)
    c_ap = corr(fux * fx.conj() + fx * fux.conj() + fuy * fy.conj() + fy * fuy.conj())
    # sum_i P(i)^2
    c_pp = corr(fxx * fxx.conj() + fyy * fyy.conj() + 2.0 * fxy * fxy.conj())
    # prefix sums for sum_{i<n-m} g(i) + sum_{i>=m} g(i)
    m = np.arange(n)

    def ends(g):
        cs = np.concatenate([np.zeros((n_tr, 1)), np.cumsum(g, axis=1)], axis=1)
        head = cs[:, n - m]  # sum_{i < n-m}
        tail = cs[:, n : n + 1] - cs[:, m]  # sum_{i >= m}
        return (head + tail).sum(axis=0)

    s2 = ends(a) - 2.0 * c_rr
    s4 = ends(a * a) + 2.0 * c_aa - 4.0 * c_ap + 4.0 * c_pp
    scale4 = (a * a).sum(axis=0).sum()  # magnitude of the terms that cancel
    return s2, s4, scale4


def displacement_moments(
    positions: ArrayLike,
    lags: ArrayLike | None = None,
    *,
    dt: float = 1.0,
    method: str = "fft",
    origin_stride: int = 1,
    batch: int = 64,
    rtol: float = 1e-9,
) -> DisplacementMoments:
    """MSD and fourth moment of displacements, averaged over tracks and time origins.

    Parameters
    ----------
    positions : array_like, shape (n_tracks, n_frames, 2)
    lags : array_like of int, optional
        Frame lags (default: ~120 log-spaced lags).
    dt : float
        Frame interval.
    method : {"fft", "direct"}
        ``"fft"``: all origins, ``O(N log N)`` per track for all lags at once, with lags that
        could suffer cancellation (relative error bound above ``rtol``) recomputed directly.
        ``"direct"``: explicit differences per lag, ``O(N)`` per lag, with an optional
        ``origin_stride`` (every ``origin_stride``-th origin; 1 = all).
    batch : int
        Tracks per FFT batch (bounds memory).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> pos = np.cumsum(rng.normal(size=(200, 2000, 2)), axis=1)  # Brownian: MSD = 2 t
    >>> d = displacement_moments(pos, [1, 10, 100])
    >>> bool(np.allclose(d.msd / (2 * d.lags), 1, atol=0.05)), bool(np.all(abs(d.alpha2) < 0.1))
    (True, True)
    """
    pos = np.asarray(positions, dtype=float)
    if pos.ndim != 3 or pos.shape[2] != 2:
        raise ValueError("positions must have shape (n_tracks, n_frames, 2)")
    n_tr, n, _ = pos.shape
    lags = default_lags(n) if lags is None else np.asarray(lags, dtype=np.int64)
    if np.any(lags < 1) or np.any(lags >= n):
        raise ValueError(f"lags must lie in 1..{n - 1}")
    if method == "direct":
        out2, out4, cnt = [], [], []
        for m in lags:
            s2 = s4 = 0.0
            c = 0
            for b0 in range(0, n_tr, batch):
                a2, a4, k = _direct(pos[b0 : b0 + batch], int(m), origin_stride)
                s2, s4, c = s2 + a2, s4 + a4, c + k
            out2.append(s2 / c)
            out4.append(s4 / c)
            cnt.append(c)
        return DisplacementMoments(lags, lags * dt, np.array(out2), np.array(out4), np.array(cnt))
    if method != "fft":
        raise ValueError("method must be 'fft' or 'direct'")
    s2 = np.zeros(n)
    s4 = np.zeros(n)
    scale = 0.0
    for b0 in range(0, n_tr, batch):
        chunk = pos[b0 : b0 + batch]
        chunk = chunk - chunk.mean(axis=1, keepdims=True)
        a2, a4, sc = _fft_sums(chunk)
        s2 += a2
        s4 += a4
        scale += sc
    counts = n_tr * (n - lags)
    msd = s2[lags] / counts
    r4 = s4[lags] / counts
    # rounding error of the FFT sums is ~ eps * log2(nfft) * (terms of size |r|^4); compare
    bound = 64 * np.finfo(float).eps * math.log2(2 * n) * scale
    bad = np.flatnonzero(bound > rtol * np.abs(s4[lags]))
    if bad.size:
        for j in bad:
            m = int(lags[j])
            t2 = t4 = 0.0
            for b0 in range(0, n_tr, batch):
                a2, a4, _ = _direct(pos[b0 : b0 + batch], m)
                t2, t4 = t2 + a2, t4 + a4
            msd[j], r4[j] = t2 / counts[j], t4 / counts[j]
    return DisplacementMoments(lags, lags * dt, msd, r4, counts)


@dataclass
class WalkTracks:
    """Simulated caged walks.

    ``positions`` and ``centres`` have shape (n_tracks, n_frames, 2); ``escapes[i, k]`` counts the
    trap escapes (hops) of track ``i`` in the frame interval ``((k-1) dt, k dt]``.
    """

    times: np.ndarray
    positions: np.ndarray
    centres: np.ndarray
    escapes: np.ndarray

    def moments(self, lags: ArrayLike | None = None, **kwargs: Any) -> DisplacementMoments:
        """Displacement moments of the tracks (:func:`displacement_moments`).

        Parameters
        ----------
        lags : array_like of int, optional
            Frame lags (default: about 120 log-spaced ones).
        **kwargs
            Passed on to :func:`displacement_moments` (``method``, ``origin_stride``, ...).

        Returns
        -------
        DisplacementMoments
        """
        dt = float(self.times[1] - self.times[0])
        return displacement_moments(self.positions, lags, dt=dt, **kwargs)


class CagedWalk:
    """A cell that rattles in a cage while its region sits in a trap and hops on escape.

    Parameters
    ----------
    model : TrapModel or SGRModel
        The renewal process (must have a steady state).
    cage_size : float
        Rattling amplitude (standard deviation per component) about the cage centre.
    hop_size : float, optional
        Standard deviation per component of the cage-centre hop at each escape. Default:
        matched so that the MSD crossover sits at the caging time,
        ``hop_size = cage_size sqrt(2 <T> / tau)``.
    dt : float
        Frame interval.

    Examples
    --------
    >>> from intercalate.analysis.sgr import SGRModel
    >>> w = CagedWalk(SGRModel(eps=1.005, b=0.01), cage_size=0.1)
    >>> bool(abs(w.crossover_time - w.model.caging_time()) < 1e-9)
    True
    >>> tracks = w.simulate(8, 200, seed=0)
    >>> tracks.positions.shape
    (8, 200, 2)
    """

    def __init__(self, model, *, cage_size: float = 0.1, hop_size: float | None = None, dt=1.0):
        if not cage_size > 0:
            raise ValueError("cage_size must be positive")
        self.model = model
        self.cage_size = float(cage_size)
        self.mean_lifetime = float(model.mean_lifetime)  # raises if no steady state
        self.tau = float(model.caging_time())
        if hop_size is None:
            hop_size = self.cage_size * math.sqrt(2.0 * self.mean_lifetime / self.tau)
        if not hop_size > 0:
            raise ValueError("hop_size must be positive")
        self.hop_size = float(hop_size)
        self.dt = float(dt)

    def __repr__(self) -> str:
        return (
            f"CagedWalk({self.model!r}, cage_size={self.cage_size:g}, "
            f"hop_size={self.hop_size:g}, dt={self.dt:g})"
        )

    @property
    def crossover_time(self) -> float:
        """``t_x = 2 cage_size**2 <T> / hop_size**2``: end of the MSD plateau."""
        return 2.0 * self.cage_size**2 * self.mean_lifetime / self.hop_size**2

    @property
    def diffusion_coefficient(self) -> float:
        """Long-time ``D`` with ``MSD = 4 D t``: ``hop_size**2 / (2 <T>)``."""
        return self.hop_size**2 / (2.0 * self.mean_lifetime)

    def msd_exact(self, t: ArrayLike) -> np.ndarray:
        """Exact steady-state MSD ``4 cage_size**2 + 2 hop_size**2 t/<T>`` (0 at ``t = 0``)."""
        t = np.asarray(t, dtype=float)
        val = 4.0 * self.cage_size**2 + 2.0 * self.hop_size**2 * t / self.mean_lifetime
        return np.where(t == 0, 0.0, val)

    def _start(self, n, rng, start, t_wait):
        if start is None:
            start = "stationary" if trap_of(self.model) is not None else "fresh"
        if start == "stationary":
            t_next = sample_stationary_residuals(self.model, n, rng)
            t0 = 0.0 if t_wait is None else float(t_wait)
            if t0 > 0:
                advance_regions(self.model, t_next, t0, rng)
        elif start == "fresh":
            du = self.model.barriers.sample(n, rng)
            t_next = self.model.sample_lifetimes(du, rng)
            t0 = default_wait(self.model) if t_wait is None else float(t_wait)
            advance_regions(self.model, t_next, t0, rng)
        else:
            raise ValueError("start must be 'fresh' or 'stationary'")
        return t_next - t0

    def escape_counts(
        self,
        n_tracks: int,
        n_frames: int,
        rng: int | np.random.Generator | None = None,
        *,
        start: str | None = None,
        t_wait: float | None = None,
    ) -> np.ndarray:
        """Escapes per frame interval, shape (n_tracks, n_frames), from the steady state."""
        rng = as_generator(rng)
        t_next = self._start(n_tracks, rng, start, t_wait)
        t_end = (n_frames - 1) * self.dt
        counts = np.zeros((n_tracks, n_frames), dtype=np.int32)

        def record(idx, times):
            k = np.ceil(times / self.dt).astype(np.int64)
            np.add.at(counts, (idx, np.maximum(k, 1)), 1)

        advance_regions(self.model, t_next, t_end, rng, on_event=record)
        return counts

    def simulate(
        self,
        n_tracks: int,
        n_frames: int,
        seed: int | np.random.Generator | None = None,
        *,
        start: str | None = None,
        t_wait: float | None = None,
    ) -> WalkTracks:
        """Simulate ``n_tracks`` walks of ``n_frames`` frames in the steady state.

        ``start``/``t_wait`` as in :class:`~intercalate.analysis.kmc.RegionsKMC` (exact
        stationary start for the trap model, burn-in from fresh traps for SGR).
        """
        rng = as_generator(seed)
        counts = self.escape_counts(n_tracks, n_frames, rng, start=start, t_wait=t_wait)
        hops = (
            rng.normal(size=(n_tracks, n_frames, 2)) * (self.hop_size * np.sqrt(counts))[..., None]
        )
        centres = np.cumsum(hops, axis=1)
        positions = centres + self.cage_size * rng.normal(size=centres.shape)
        times = np.arange(n_frames) * self.dt
        return WalkTracks(times, positions, centres, counts)

    def moments(
        self,
        n_tracks: int,
        n_frames: int,
        lags: ArrayLike | None = None,
        seed: int | np.random.Generator | None = None,
        *,
        batch: int = 128,
        **kwargs: Any,
    ) -> DisplacementMoments:
        """Displacement moments of ``n_tracks`` simulated tracks, in batches (bounded memory)."""
        rng = as_generator(seed)
        lags = default_lags(n_frames) if lags is None else np.asarray(lags, dtype=np.int64)
        out = None
        for b0 in range(0, n_tracks, batch):
            nb = min(batch, n_tracks - b0)
            tr = self.simulate(nb, n_frames, rng, **kwargs)
            d = displacement_moments(tr.positions, lags, dt=self.dt)
            out = d if out is None else out.merge(d)
        return out

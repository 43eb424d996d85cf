"""The rigidity transition from the shear modulus: fraction of rigid tissues and ``p0*``.

Input: a grid of ``p0`` values and, per tissue, the shear modulus ``G`` at each (from
:func:`intercalate.elasticity.shear_modulus_scan`). A tissue is rigid at ``p0`` when
``G > floppy_tol``. Two estimates of where ``G`` vanishes:

* **fraction rigid**: ``f(p0)`` over tissues, and ``p0*`` where ``f`` falls through 1/2
  (linear interpolation between the grid points that bracket it);
* **per tissue**: the ``p0`` at which each tissue's ``G`` reaches zero, by a straight line
  through its last two rigid points before the first floppy one (``G`` vanishes linearly
  at the transition), clipped to that bracket; ``p0*`` is their median.

Intervals: percentile bootstrap over tissues.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["RigidityEstimate", "fraction_rigid", "tissue_transitions", "rigidity_estimate"]


def _check(p0, G):
    p0 = np.asarray(p0, float)
    G = np.atleast_2d(np.asarray(G, float))
    if p0.ndim != 1 or G.shape[1] != len(p0):
        raise ValueError(f"G must have shape (tissues, {len(p0)}), got {G.shape}")
    if np.any(np.diff(p0) <= 0):
        raise ValueError("p0 values must increase")
    return p0, G


def fraction_rigid(G: ArrayLike, floppy_tol: float = 1e-8) -> np.ndarray:
    """Fraction of tissues with ``G > floppy_tol`` at each ``p0``; NaN values are left out.

    Examples
    --------
    >>> fraction_rigid([[0.1, 0.0], [0.2, 0.1]]).tolist()
    [1.0, 0.5]
    """
    G = np.atleast_2d(np.asarray(G, float))
    ok = np.isfinite(G)
    return np.sum((G > floppy_tol) & ok, axis=0) / np.maximum(ok.sum(axis=0), 1)


def _half_crossing(p0, f) -> float:
    below = np.flatnonzero(f < 0.5)
    if len(below) == 0:
        return np.nan
    i = int(below[0])
    if i == 0:
        return float(p0[0])
    f1, f2 = f[i - 1], f[i]
    return float(p0[i - 1] + (f1 - 0.5) / (f1 - f2) * (p0[i] - p0[i - 1]))


def tissue_transitions(p0: ArrayLike, G: ArrayLike, floppy_tol: float = 1e-8) -> np.ndarray:
    """Per tissue, the ``p0`` where ``G`` reaches zero (NaN if it never does on the grid).

    NaN entries of ``G`` (uncertified states) are skipped.

    Examples
    --------
    >>> tissue_transitions([3.7, 3.8, 3.9], [[0.2, 0.1, 0.0]]).round(6).tolist()
    [3.9]
    """
    p0_all, G = _check(p0, G)
    out = np.full(len(G), np.nan)
    for k, g_all in enumerate(G):
        keep = np.isfinite(g_all)  # NaN (an uncertified state) is missing, not floppy
        p0, g = p0_all[keep], g_all[keep]
        floppy = np.flatnonzero(~(g > floppy_tol))
        if len(floppy) == 0:
            continue
        j = int(floppy[0])
        if j == 0:
            out[k] = p0[0]
            continue
        lo, hi = p0[j - 1], p0[j]
        if j >= 2 and g[j - 2] > g[j - 1]:
            slope = (g[j - 1] - g[j - 2]) / (p0[j - 1] - p0[j - 2])
            x = p0[j - 1] - g[j - 1] / slope
            out[k] = float(np.clip(x, lo, hi))
        else:
            out[k] = 0.5 * (lo + hi)
    return out


@dataclass(frozen=True)
class RigidityEstimate:
    """``p0*`` from the shear modulus, two ways, with bootstrap intervals over tissues."""

    n_tissues: int
    p0: np.ndarray
    fraction: np.ndarray
    mean_G: np.ndarray
    se_G: np.ndarray
    p0_half: float
    p0_half_ci: tuple[float, float]
    transitions: np.ndarray
    p0_median: float
    p0_median_ci: tuple[float, float]

    def __str__(self) -> str:
        return (
            f"{self.n_tissues} tissues: p0* (half rigid) = {self.p0_half:.4f} "
            f"[{self.p0_half_ci[0]:.4f}, {self.p0_half_ci[1]:.4f}], median of per-tissue "
            f"G -> 0 = {self.p0_median:.4f} [{self.p0_median_ci[0]:.4f}, "
            f"{self.p0_median_ci[1]:.4f}]"
        )


def rigidity_estimate(
    p0: ArrayLike,
    G: ArrayLike,
    *,
    floppy_tol: float = 1e-8,
    n_boot: int = 2000,
    seed: int | np.random.Generator | None = 1,
) -> RigidityEstimate:
    """Fraction rigid, mean ``G`` and both ``p0*`` estimates with 95% bootstrap intervals.

    Examples
    --------
    >>> p0 = np.linspace(3.7, 3.9, 5)
    >>> G = np.maximum(0.0, 3.8 + 0.02 * np.arange(4)[:, None] - p0) * 0.5
    >>> round(rigidity_estimate(p0, G, n_boot=50).p0_median, 4)
    3.83
    """
    p0, G = _check(p0, G)
    rng = np.random.default_rng(seed)
    frac = fraction_rigid(G, floppy_tol)
    trans = tissue_transitions(p0, G, floppy_tol)
    n = len(G)
    half_b, med_b = [], []
    for _ in range(int(n_boot)):
        idx = rng.integers(0, n, n)
        half_b.append(_half_crossing(p0, fraction_rigid(G[idx], floppy_tol)))
        med_b.append(np.nanmedian(trans[idx]) if np.any(np.isfinite(trans[idx])) else np.nan)

    def ci(v):
        v = np.asarray(v, float)
        v = v[np.isfinite(v)]
        return (
            (float(np.percentile(v, 2.5)), float(np.percentile(v, 97.5)))
            if len(v)
            else (
                np.nan,
                np.nan,
            )
        )

    return RigidityEstimate(
        n_tissues=n,
        p0=p0,
        fraction=frac,
        mean_G=np.nanmean(G, axis=0),
        se_G=np.nanstd(G, axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.zeros(len(p0)),
        p0_half=_half_crossing(p0, frac),
        p0_half_ci=ci(half_b),
        transitions=trans,
        p0_median=float(np.nanmedian(trans)) if np.any(np.isfinite(trans)) else np.nan,
        p0_median_ci=ci(med_b),
    )

"""Thermal and active overdamped dynamics of the vertex model, its observables and checks.

* :mod:`~intercalate.dynamics.integrator`: :class:`Dynamics` (Brownian and active), with the
  minimiser's merges and splits as its topology changes and T1 events recorded;
* :mod:`~intercalate.dynamics.kernels`: the compiled (numba) step kernel;
* :mod:`~intercalate.dynamics.store`: streaming to disk and bitwise resumable checkpoints;
* :mod:`~intercalate.dynamics.observables`: MSD, alpha2, F_s(q, t), tau_alpha, T1 rate, shape;
* :mod:`~intercalate.dynamics.kramers`: per-edge escape rates against the edges' barriers;
* :mod:`~intercalate.dynamics.caging`: neighbour persistence and the trap-model predictions.
"""

from __future__ import annotations

from .integrator import Dynamics, DynamicsError, DynamicsSettings, T1Event

__all__ = ["Dynamics", "DynamicsError", "DynamicsSettings", "T1Event"]

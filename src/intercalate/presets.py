"""Accuracy presets of the T1-barrier computation: ``fast``, ``default``, ``precise``.

A preset fixes what sets the cost and the error of a barrier:

``K``
    steps of the T1 path from the edge's length ``L`` to 0 (and back), see
    :class:`intercalate.transition.T1Path`;
``tolerance``
    the minimiser's force tolerance (largest force component at convergence), used for the
    relaxed start A, the four-fold state, C, the saddle tests and every state that can be
    the maximum;
``method``, ``warm_start``, ``path_ftol``, ``refine_saddle``, ``match_by_cells``
    the minimiser (``"lbfgs"``, ``"fire"`` or ``"newton"``, the exact-Hessian Newton of
    :mod:`intercalate.newton`) and the path options of ``T1Path`` (linear warm starts; path steps
    relaxed to ``path_ftol`` with the maxima polished to ``tolerance``; bisections of a
    post-flip saddle; the saddle test matching C by the cells around each vertex).

Chosen from the Pareto front of ``benchmarks/bench_accuracy.py`` (30 barriers of three
relaxed 64-cell tissues, kappa 1, p0 3.722, against a reference at ``K = 160``,
``ftol = 1e-10``, 24 saddle bisections, which agrees with ``K = 80``, ``K = 320`` and
``ftol = 1e-11`` to 4e-15), on an Intel Xeon, 2 cores (CPU time per barrier, one process
per core):

========  ===  =====  ===========  ==============  =========  ============  ==================
preset    K    ftol   bisections   largest error   CPU ms     evaluations   six-tissue survey
========  ===  =====  ===========  ==============  =========  ============  ==================
fast      5    1e-7   0            4e-13           21         1,243         12 s (2 processes)
default   10   1e-9   8            2e-15           24         1,773         17 s
precise   20   1e-10  16           3e-15           32         2,268         22 s
========  ===  =====  ===========  ==============  =========  ============  ==================

On the AMD EPYC of 2026-12-18 the six-tissue survey took 14.2 / 20.8 / 27.4 s at the three
presets (``benchmarks/bench_limit.py --survey``, docs/guide/survey_times_output.txt).

(The reference protocol, ``K = 20``, ``1e-9``, every step at full tolerance, the saddle test
by vertex ids: 8,902 evaluations, 101 ms, largest error 2e-2, from the saddle test.) Over all
11,520 barriers of 60 tissues, fast and default agree with precise to 7e-13 and 5e-15
(``benchmarks/bench_presets_survey.py``: ``<du>`` = 0.10216 and ``c`` = 1.666 at all three).
On this set every point with ``match_by_cells`` lies within 1e-10 of the reference whatever
``K`` (down to 2) and ``ftol`` (down to 1e-6): the maximum is the four-fold state, relaxed
directly; the presets keep some ``K`` and bisections as a margin for paths where it is not
(another edge closing on the way, other parameters). Changing a preset changes the cache
keys of every stage that uses it, so nothing stale is ever reused.

The presets keep L-BFGS at every N: at p0 = 3.722 its paths converge and cost the least CPU
per barrier of the three methods at 64, 256 and 1024 cells (``benchmarks/bench_core.py
--scaling 64,256,1024,4096``, one run, in docs/guide/performance.md). The preconditioned
L-BFGS (``"plbfgs"``, :mod:`intercalate.preconditioner`, its loop compiled like L-BFGS's) needs
5-10 times fewer evaluations, and their number does not grow with N, but each iteration
solves with a sparse factor of the Hessian whose fill (SuperLU, MMD ordering: 94 entries per
row of L + U at N = 64, 224 at N = 1024) makes each iteration several times dearer than an
energy evaluation, and a path builds 7-10 factors: it stays 1.2-1.7 times slower per barrier
than L-BFGS there (0.105 s against 0.072 s at N = 64, 2.98 s against 1.80 s at N = 1024, in
that run). On the fixed set of ``benchmarks/bench_accuracy.py`` its 36 grid points are all
within 3e-11 of the reference but cost 0.094-0.18 s per barrier against the presets'
0.055-0.097 s in the same run (docs/guide/accuracy.md): none is on the front. Newton
factorises at every iteration and costs more still. Where L-BFGS does not converge (the flat
landscapes near the rigidity transition) the ``T1Path`` of every preset computes the path
again with the preconditioned L-BFGS, then Newton (``T1Path(fallback=("plbfgs", "newton"))``,
the default), so the method is chosen per path by need.

>>> PRESETS["default"].K, PRESETS["default"].tolerance
(10, 1e-09)
>>> a = resolve_accuracy({"preset": "fast", "K": 12})
>>> a.K, a.tolerance, a.name
(12, 1e-07, 'fast+custom')
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from .energy import VertexModel
    from .minimize import Minimizer
    from .transition import T1Path

#: The minimiser methods an accuracy may name (those of :data:`intercalate.minimize.METHODS`).
METHODS = ("lbfgs", "fire", "newton", "plbfgs")

__all__ = [
    "METHODS",
    "Accuracy",
    "PRESETS",
    "DEFAULT_PRESET",
    "FLOPPY_ENERGY_TOL",
    "FALLBACK_METHODS",
    "TWO_STAGE_CELLS",
    "TWO_STAGE_FORCE",
    "resolve_accuracy",
]


@dataclass(frozen=True)
class Accuracy:
    """Path resolution and force tolerance of a barrier computation.

    Parameters
    ----------
    K : int
        Path steps from ``L`` to 0 (positive).
    tolerance : float
        Force tolerance of the minimiser (positive).
    name : str
        The preset's name, or ``"custom"``.
    method, warm_start, path_ftol, refine_saddle, match_by_cells
        The minimiser and the path options (keyword only). Their defaults are those of the
        default preset, so an accuracy that names only ``K`` and ``tolerance`` (here, in
        :func:`resolve_accuracy`, a scene's ``accuracy = { K = ..., tolerance = ... }``, a
        survey's settings) runs the default preset's protocol at that resolution: one default
        everywhere (``tests/test_presets.py`` keeps them in step).
    """

    K: int
    tolerance: float
    name: str = "custom"
    method: str = field(default="lbfgs", kw_only=True)
    warm_start: str = field(default="linear", kw_only=True)
    path_ftol: float | None = field(default=1e-5, kw_only=True)
    refine_saddle: int = field(default=8, kw_only=True)
    match_by_cells: bool = field(default=True, kw_only=True)

    def __post_init__(self):
        if isinstance(self.K, bool) or int(self.K) != self.K or self.K < 1:
            raise ValueError(f"K must be a positive integer, got {self.K!r}")
        if not (math.isfinite(float(self.tolerance)) and self.tolerance > 0):
            raise ValueError(f"tolerance must be a positive number, got {self.tolerance!r}")
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.warm_start not in ("previous", "linear"):
            raise ValueError(f"warm_start must be 'previous' or 'linear', got {self.warm_start!r}")
        if self.path_ftol is not None and not (
            math.isfinite(float(self.path_ftol)) and self.path_ftol > 0
        ):
            raise ValueError(f"path_ftol must be a positive number or None, got {self.path_ftol!r}")
        r = self.refine_saddle
        if isinstance(r, bool) or int(r) != r or r < 0:
            raise ValueError(f"refine_saddle must be an integer >= 0, got {r!r}")
        object.__setattr__(self, "K", int(self.K))
        object.__setattr__(self, "tolerance", float(self.tolerance))
        object.__setattr__(self, "refine_saddle", int(r))
        object.__setattr__(self, "match_by_cells", bool(self.match_by_cells))
        if self.path_ftol is not None:
            object.__setattr__(self, "path_ftol", float(self.path_ftol))

    def to_dict(self) -> dict:
        """What changes results (the name does not): K, tolerance and the path options."""
        return {
            "K": self.K,
            "tolerance": self.tolerance,
            "method": self.method,
            "warm_start": self.warm_start,
            "path_ftol": self.path_ftol,
            "refine_saddle": self.refine_saddle,
            "match_by_cells": self.match_by_cells,
        }

    def minimizer(self, model: VertexModel, **kwargs: Any) -> Minimizer:
        """The :class:`~intercalate.minimize.Minimizer` of this accuracy (fixed topology)."""
        from .minimize import Minimizer

        kwargs.setdefault("topology", "fixed")
        return Minimizer(model, self.method, ftol=self.tolerance, **kwargs)

    def t1_path(self, model: VertexModel, **kwargs: Any) -> T1Path:
        """The :class:`~intercalate.transition.T1Path` of this accuracy.

        Keyword arguments go to ``T1Path`` (e.g. ``passive_t1=True``).
        """
        from .transition import T1Path

        return T1Path.from_accuracy(model, self, **kwargs)


#: The presets (measured error and cost: see the module docstring).
PRESETS: dict[str, Accuracy] = {
    "fast": Accuracy(5, 1e-7, "fast", refine_saddle=0),
    "default": Accuracy(10, 1e-9, "default", refine_saddle=8),
    "precise": Accuracy(20, 1e-10, "precise", refine_saddle=16),
}

#: The preset used when a scene names none.
DEFAULT_PRESET = "default"

#: A relaxed tissue with energy per cell at or below this is floppy (a zero-energy ground
#: state): its barriers are zero, not converged noise. One tolerance for the T1 path, the
#: sweeps and the rigidity analysis.
FLOPPY_ENERGY_TOL = 1e-10

#: The minimisers tried in turn, at the same tolerance, where the accuracy's own does not
#: converge: by a T1 path (``T1Path(fallback=...)``) and by the relaxation of a tissue
#: (:func:`intercalate.recipe.relax`). The preconditioned L-BFGS first (about 5 times faster
#: than Newton on the flat landscapes of floppy tissues, ``benchmarks/bench_flat.py``), then
#: Newton, which follows negative curvature.
FALLBACK_METHODS: tuple[str, ...] = ("plbfgs", "newton")

#: Tissues of more cells than this are relaxed (:func:`intercalate.recipe.relax`, with the
#: L-BFGS of the presets) in two stages: L-BFGS while it is cheap, down to a largest force of
#: :data:`TWO_STAGE_FORCE`, where the passive T1s of a fresh Voronoi tiling are done, then the
#: preconditioned L-BFGS, which needs a handful of iterations from there where L-BFGS needs
#: tens of thousands (its count grows with N): ``benchmarks/bench_relax.py``, its output in
#: docs/guide/relax_output.txt. At 1024 cells and below L-BFGS alone is about as fast, and
#: the stores of those sizes hold its tissues. A glassy landscape has many minima: the two
#: ways may end in different ones, both minima.
TWO_STAGE_CELLS = 1024

#: The largest force at which the two-stage relaxation of :data:`TWO_STAGE_CELLS` hands
#: over from L-BFGS to the preconditioned L-BFGS (force units).
TWO_STAGE_FORCE = 1e-2


def resolve_accuracy(spec: str | Mapping | Accuracy | None = None) -> Accuracy:
    """An :class:`Accuracy` from a preset name, a mapping, or ``None`` (the default preset).

    A mapping may name a ``preset`` and override any of ``K``, ``tolerance``, ``method``,
    ``warm_start``, ``path_ftol``, ``refine_saddle``, ``match_by_cells``; without a preset it
    must give ``K`` and ``tolerance`` (the others then take the default preset's values, the
    defaults of :class:`Accuracy`).

    Raises
    ------
    ValueError
        For an unknown preset, a missing or bad number, or an unknown key.
    """
    if spec is None:
        return PRESETS[DEFAULT_PRESET]
    if isinstance(spec, Accuracy):
        return spec
    if isinstance(spec, str):
        if spec not in PRESETS:
            raise ValueError(f"unknown accuracy preset {spec!r}: use one of {sorted(PRESETS)}")
        return PRESETS[spec]
    if not isinstance(spec, Mapping):
        raise ValueError(f"accuracy must be a preset name or a table, got {spec!r}")
    options = ("method", "warm_start", "path_ftol", "refine_saddle", "match_by_cells")
    known = {"preset", "K", "tolerance", *options}
    from .keys import check_keys

    check_keys(spec, ["preset", "K", "tolerance", *options], "accuracy")
    preset = spec.get("preset")
    if preset is not None:
        base = resolve_accuracy(str(preset))
        changes = {k: spec[k] for k in known - {"preset"} if k in spec}
        if not changes:
            return base
        return replace(base, name=f"{base.name}+custom", **changes)
    missing = [k for k in ("K", "tolerance") if k not in spec]
    if missing:
        raise ValueError(
            f"an explicit accuracy needs K and tolerance (missing {missing}), "
            f"or a preset: {sorted(PRESETS)}"
        )
    return Accuracy(
        spec["K"], spec["tolerance"], "custom", **{k: spec[k] for k in options if k in spec}
    )

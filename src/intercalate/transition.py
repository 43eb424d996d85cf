"""`T1Path`: the energy barrier of a T1 transition, computed as Bi et al. (2014) did.

Protocol, from the relaxed state A:

1. shrink the chosen edge (shared by cells E1 and E2, ends in S1 and S2) from its length
   ``L`` to 0 in ``K`` equal steps, relaxing every other degree of freedom at each step
   under the exact constraint ``|edge| = l``;
2. at ``l = 0`` the two vertices are merged into one four-fold vertex (no zero-length edge
   is ever evaluated) and the tissue is relaxed with that vertex kept four-fold;
3. the four-fold vertex is split the other way, so that S1 and S2 share a new edge, which
   is grown back to ``L`` in ``K`` steps;
4. the constraint is released and the tissue relaxes freely into state C.

The trace is recorded against the signed length: ``-l`` before the flip, ``+l`` after.

Which maximum is the barrier
----------------------------
The paper defines the barrier as the least energy needed to leave A for C. Forcing the new
edge all the way to ``L`` can raise the energy above the four-fold value whenever the new
edge's relaxed length is shorter than ``L``: that excess belongs to the protocol, not to the
landscape. So two numbers are reported:

* ``barrier`` (default): the highest energy from A up to the first post-flip state from which
  a free relaxation falls into C (the saddle side of the path), minus ``U_A``;
* ``protocol_barrier``: the highest energy over the whole forced path, minus ``U_A``.

In a floppy tissue (zero-energy ground states) C is not one state but a manifold: a release
that reaches zero energy with the new neighbours S1, S2 counts as having fallen into C.

Other edges that close on the way are handled exactly by the minimiser (merged while their
tension holds them shut, split along the force when it does not) and recorded in
``T1Result.events``; a path with any is ``flagged``.
"""

from __future__ import annotations

import copy
from collections.abc import Collection, Sequence
from typing import Any

import numpy as np

from .energy import VertexModel
from .minimize import Minimizer
from .presets import (
    DEFAULT_PRESET,
    FALLBACK_METHODS,
    FLOPPY_ENERGY_TOL,
    METHODS,
    PRESETS,
    Accuracy,
    resolve_accuracy,
)
from .tissue import Tissue
from .transition_run import PathEvent, T1Result, T1Run, check_relaxed, floppy_zero

__all__ = [
    "FLOPPY_ENERGY_TOL",
    "PathEvent",
    "T1Path",
    "T1Result",
    "T1Run",
    "check_relaxed",
    "floppy_zero",
]


class T1Path:
    """Compute T1 energy barriers by the shrink-flip-grow protocol.

    Every option left out (``None``) takes the value of the ``default`` accuracy preset
    (:data:`intercalate.presets.PRESETS`): ``T1Path(model)`` is
    ``T1Path.from_accuracy(model)``. The reference protocol of the paper is ``K=20,
    warm_start="previous", path_ftol=None, refine_saddle=0``.

    Parameters
    ----------
    model : VertexModel
    K : int, optional
        Number of steps from ``L`` to 0 (and from 0 back to ``L``).
    minimizer : Minimizer, optional
        Default: the default preset's (L-BFGS with ``ftol=1e-9``) at fixed topology.
    passive_t1 : bool, default False
        Allow other edges that close on the way to reopen the other way (passive T1s).
        By default they may only reopen as they were (they stay merged while their tension
        holds them shut).
    relax_start : bool, default True
        Relax the starting tissue first (at fixed topology) so that A is a minimum.
    find_saddle : bool, default True
        Release post-flip states to find the saddle side (the default ``barrier``); without
        it, ``barrier`` is the maximum up to and including the four-fold state.
    warm_start : {"previous", "linear"}, optional
        Where each path step's relaxation starts: the previous step's relaxed state (with
        the constrained edge set to the new length), or the linear extrapolation of the two
        previous relaxed states, ``x_k + (x_k - x_{k-1})`` (refused, falling back to the
        previous state, if it would invert a cell or turn or halve an edge). Same minima,
        fewer evaluations (``benchmarks/bench_accuracy.py``).
    path_ftol : float, optional
        Force tolerance of the constrained path steps, if looser than the minimiser's own.
        The relaxed start A, the four-fold state, C and the saddle tests keep the minimiser's
        tolerance, and after the path every state that is the highest (of the saddle side,
        and of the whole path) is relaxed on to the minimiser's tolerance until the highest
        one is such a polished state: a loosely converged state lies above its own
        minimum, so the barriers are those of the tight path, while the other recorded
        energies are off by about ``path_ftol**2 / stiffness`` (1e-5 gives below 1e-8).
    refine_saddle : int, optional
        When the first post-flip state that falls into C is not the four-fold point, bisect
        this many times between it and the previous state (the hair-opened four-fold state
        just after the flip) for the length at which a release starts to fall into C; the
        bisection states join the trace. The discrete saddle side overestimates the barrier
        by up to ``dE/dl * L / K`` there; each bisection halves that (K -> infinity limit).
    match_by_cells : bool, optional
        In the saddle test, also accept a released state as C when it is C with other vertex
        ids (vertices matched by the cells around them). Without it a state that is C but
        whose vertices were renumbered by merges and splits on the way (another edge closing
        and reopening) is taken for another minimum, and the saddle side runs on.
    certify : bool, default True
        Certify A and C by the Hessian (:mod:`intercalate.stability`): a saddle is left down
        its negative direction, so ``u_a`` and ``u_c`` are those of minima. The saddle test
        of a loose minimiser (``ftol > 1e-7``) relaxes its released states and C on by a
        tight certified Newton before it compares them, whatever this option.
    fallback : method name, sequence of them, or None, default ("plbfgs", "newton")
        (:data:`~intercalate.presets.FALLBACK_METHODS`, shared with the relaxation of a
        tissue). A path on which a relaxation fails is computed again with these minimisers in turn
        (same tolerance and options; a method equal to the path's own is skipped) until one
        converges, before the reference-protocol retry of the speed options; the
        evaluations and time of every attempt count. The preconditioned L-BFGS comes first:
        on the flat landscapes of floppy tissues (``p0 = 3.90``) it converges where L-BFGS
        crawls, about 5 times faster than Newton, whose steps there are held short by a
        curved valley of near-zero modes; Newton, which follows negative curvature, is last.

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> from intercalate.energy import VertexModel
    >>> res = T1Path(VertexModel(p0=3.6), K=8).run(honeycomb(4, 4), 0)
    >>> res.barrier > 0, res.converged
    (True, True)
    """

    def __init__(
        self,
        model: VertexModel,
        K: int | None = None,
        minimizer: Minimizer | None = None,
        *,
        passive_t1: bool = False,
        relax_start: bool = True,
        find_saddle: bool = True,
        warm_start: str | None = None,
        path_ftol: float | None | str = "preset",
        refine_saddle: int | None = None,
        match_by_cells: bool | None = None,
        certify: bool = True,
        fallback: str | Sequence[str] | None = FALLBACK_METHODS,
    ):
        if not isinstance(model, VertexModel):
            raise ValueError(f"model must be a VertexModel, got {type(model).__name__}")
        preset = PRESETS[DEFAULT_PRESET]
        K = preset.K if K is None else K
        warm_start = preset.warm_start if warm_start is None else warm_start
        path_ftol = preset.path_ftol if path_ftol == "preset" else path_ftol
        refine_saddle = preset.refine_saddle if refine_saddle is None else refine_saddle
        match_by_cells = preset.match_by_cells if match_by_cells is None else match_by_cells
        if minimizer is None:
            minimizer = preset.minimizer(model)
        if int(K) != K or K < 1:
            raise ValueError(f"K must be a positive integer, got {K}")
        if warm_start not in ("previous", "linear"):
            raise ValueError(f"warm_start must be 'previous' or 'linear', got {warm_start!r}")
        if path_ftol is not None and not (np.isfinite(path_ftol) and path_ftol > 0):
            raise ValueError(f"path_ftol must be positive or None, got {path_ftol}")
        if (
            isinstance(refine_saddle, bool)
            or int(refine_saddle) != refine_saddle
            or (refine_saddle < 0)
        ):
            raise ValueError(f"refine_saddle must be an integer >= 0, got {refine_saddle}")
        self.model = model
        self.K = int(K)
        self.minimizer = minimizer
        if self.minimizer.model is not model:
            self.minimizer.model = model
        self.passive_t1 = bool(passive_t1)
        self.relax_start = bool(relax_start)
        self.find_saddle = bool(find_saddle)
        self.warm_start = warm_start
        self.path_ftol = None if path_ftol is None else float(path_ftol)
        self.refine_saddle = int(refine_saddle)
        self.match_by_cells = bool(match_by_cells)
        self.certify = bool(certify)
        chain = () if fallback is None else (fallback,) if isinstance(fallback, str) else fallback
        for m in chain:
            if m not in METHODS:
                raise ValueError(
                    f"fallback must be minimiser methods ({', '.join(METHODS)}) or None, "
                    f"got {fallback!r}"
                )
        self.fallback = tuple(chain) or None

    @classmethod
    def from_accuracy(
        cls,
        model: VertexModel,
        accuracy: Accuracy | str | None = None,
        *,
        threshold: float = 1e-6,
        max_iterations: int = 20_000,
        **kwargs: Any,
    ) -> T1Path:
        """The T1 path of an accuracy (``None``: the default preset).

        Parameters
        ----------
        model : VertexModel
        accuracy : Accuracy, preset name or None
        threshold : float
            Length below which another edge closes (the minimiser's ``merge_length``).
        max_iterations : int
            Iteration cap of one minimisation stretch.
        **kwargs
            Further ``T1Path`` options (``passive_t1``, ``relax_start``, ``find_saddle``).

        Returns
        -------
        T1Path

        Examples
        --------
        >>> p = T1Path.from_accuracy(VertexModel(), "fast")
        >>> p.K, p.minimizer.ftol
        (5, 1e-07)
        """
        acc = resolve_accuracy(accuracy)
        mini = acc.minimizer(model, maxiter=int(max_iterations), merge_length=float(threshold))
        return cls(
            model,
            K=acc.K,
            minimizer=mini,
            warm_start=acc.warm_start,
            path_ftol=acc.path_ftol,
            refine_saddle=acc.refine_saddle,
            match_by_cells=acc.match_by_cells,
            **kwargs,
        )

    def settings(self) -> dict:
        """The options that change results (for cache keys and reports); speed options only when not
        the reference behaviour.
        """
        out = {
            "K": self.K,
            "passive_t1": self.passive_t1,
            "relax_start": self.relax_start,
            "find_saddle": self.find_saddle,
            **self.minimizer.settings(),
        }
        # the speed and refinement options appear only when they are not the reference
        # behaviour, so that the settings of a reference path are what they always were
        if self.warm_start != "previous":
            out["warm_start"] = self.warm_start
        if self.path_ftol is not None:
            out["path_ftol"] = self.path_ftol
        if self.refine_saddle:
            out["refine_saddle"] = self.refine_saddle
        if self.match_by_cells:
            out["match_by_cells"] = True
        if self.certify:
            out["certify"] = True
        if self.fallback is not None:
            out["fallback"] = list(self.fallback)
        return out

    # ---------------------------------------------------------------------------------
    def run(
        self, tissue: Tissue, edge: int | tuple[int, int], *, held: Collection[int] = ()
    ) -> T1Result:
        """Run the protocol on one edge (an index or the pair of cells sharing it).

        ``held``: vertices every relaxation of the path holds where they are in ``tissue``
        (the rim of a patch, :func:`intercalate.patch.local_barrier`); with any, ``tissue``
        may be an open patch and ``edge`` must be the pair of cells sharing it. An edge at a
        held vertex that closes is merged as any other (which moves that vertex by half the
        merge length); :mod:`intercalate.patch` does not trust such a path.

        A path on which a relaxation fails is computed again with the ``fallback`` minimisers
        in turn; with the speed options (``warm_start="linear"``, ``path_ftol``), one that
        still fails is computed again by the reference protocol (warm start from the
        previous state, every step at the minimiser's tolerance); the evaluations and time of
        both count.

        Raises
        ------
        ValueError
            If the edge is not in the tissue.
        TopologyError
            If the T1 is not allowed: an end vertex is not three-fold, E1 or E2 is a triangle,
            or S1 and S2 already share an edge.
        """
        fast = self.warm_start == "linear" or self.step_minimizer() is not None
        res = self._run(tissue, edge, self.warm_start == "linear", self.path_ftol, held)
        tried = [res]
        for method in self.fallback or ():
            if res.converged:
                break
            if method == self.minimizer.method:
                continue
            # the same path with a fallback minimiser (the preconditioned L-BFGS and Newton
            # converge on the flat landscapes near the rigidity transition where L-BFGS crawls)
            keep = self.minimizer
            self.minimizer = copy.copy(keep)
            self.minimizer.method = method
            try:
                res = self._run(tissue, edge, self.warm_start == "linear", self.path_ftol, held)
            finally:
                self.minimizer = keep
            tried.append(res)
        if not res.converged and fast:
            res = self._run(tissue, edge, False, None, held)
            tried.append(res)
        for other in tried[:-1]:
            res.iterations += other.iterations
            res.evaluations += other.evaluations
            res.seconds += other.seconds
        return res

    @property
    def certificate(self) -> str | bool:
        """What the relaxations of A and C certify: ``"inertia"`` (the Hessian's inertia, the
        eigenvalue only where that does not settle it) with ``certify``, else False."""
        return "inertia" if self.certify else False

    def step_minimizer(self, path_ftol: float | None = None) -> Minimizer | None:
        """A copy of the minimiser at the path tolerance if that is looser, else None.

        Parameters
        ----------
        path_ftol : float, optional
            The constrained steps' force tolerance; default the path's ``path_ftol``.

        Returns
        -------
        Minimizer or None
        """
        f = self.path_ftol if path_ftol is None else path_ftol
        if f is None or f <= self.minimizer.ftol:
            return None
        out = copy.copy(self.minimizer)
        out.ftol = f
        return out

    def _run(self, tissue: Tissue, edge, linear: bool, path_ftol, held=()) -> T1Result:
        """One attempt of the protocol, step by step (:class:`T1Run`)."""
        run = T1Run(self, tissue, edge, linear, path_ftol, held)
        run.relax_start()
        run.flip()
        run.grow()
        run.release()
        upto = run.saddle_side()
        return run.result(upto)

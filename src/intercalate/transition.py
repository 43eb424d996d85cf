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
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import pathsteps as steps
from . import topology as topo
from .energy import VertexModel
from .minimize import EdgeLength, Minimizer, MinimizeResult, State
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

__all__ = ["FLOPPY_ENERGY_TOL", "T1Path", "T1Result", "check_relaxed", "floppy_zero"]


@dataclass
class PathEvent:
    """An edge other than the chosen one closing (merge) or opening (split) on the path."""

    step: int
    length: float
    kind: str
    cells: tuple
    passive_t1: bool


@dataclass
class T1Result:
    """Everything a T1 path produced.

    Attributes
    ----------
    lengths : ndarray, shape (S,)
        Signed edge length at each recorded state (negative before the flip).
    energies : ndarray, shape (S,)
        Total energy of each state.
    states : list of State
        Every state along the path (``tissue(i)`` gives a :class:`Tissue`).
    roles : dict
        ``E1, E2, S1, S2``: cell ids.
    z : dict
        Number of sides of each of the four cells before the flip.
    q_s : int
        ``(6 - Z_S1) + (6 - Z_S2)``.
    L : float
        Initial length of the edge (the length the new edge is grown to).
    u_a, u_c : float
        Energies of the starting minimum A and the final relaxed state C.
    barrier, barrier_length : float
        Saddle barrier ``max(E) - U_A`` from A up to the saddle, and where it sits.
    protocol_barrier, protocol_length : float
        Maximum over the whole forced protocol.
    saddle_step : int or None
        Index of the first state whose free relaxation falls into C: ``flip_index`` when the
        four-fold state opened the new way by a hair (``1e-4 L``) already falls into C (the
        saddle is the four-fold point), else the first post-flip state that does.
    c_stable : bool
        Whether C keeps the new edge (False: the new edge collapsed back).
    converged : bool
        Every constrained relaxation converged.
    reason : str
    events : list of PathEvent
    iterations, evaluations : int
    seconds : float
    barrier_index : int or None
        Morse index (negative Hessian eigenvalues, :func:`intercalate.stability.hessian_index`)
        of the free energy at the barrier state where the energy is smooth there (1 at a
        simple saddle); None at the four-fold state, a kink (``barrier_note`` says what is
        certified there), or when the saddle was not searched.
    barrier_note : str
    floppy : bool
        Whether A is a zero-energy state (``U_A`` per cell <= :data:`FLOPPY_ENERGY_TOL`): a
        floppy tissue. Its barriers below ``10 * ftol`` are noise of the zero-energy
        manifold and are reported as exactly 0 (as sweeps report them).
    """

    lengths: np.ndarray
    energies: np.ndarray
    states: list
    roles: dict
    z: dict
    q_s: int
    L: float
    u_a: float
    u_c: float
    barrier: float
    barrier_length: float
    protocol_barrier: float
    protocol_length: float
    saddle_step: int | None
    c_stable: bool
    converged: bool
    reason: str
    events: list = field(default_factory=list)
    iterations: int = 0
    evaluations: int = 0
    seconds: float = 0.0
    flip_index: int = 0
    final_state: State | None = None
    edge_start_length: float = 0.0
    barrier_index: int | None = None
    barrier_note: str = ""
    floppy: bool = False

    @property
    def flagged(self) -> bool:
        """Whether another edge reached zero length somewhere along the path."""
        return any(e.kind == "merge" for e in self.events)

    @property
    def passive_t1(self) -> int:
        """Number of splits on the way that made two cells neighbours that were not before."""
        return sum(1 for e in self.events if e.passive_t1)

    @property
    def collapsed(self) -> list[tuple]:
        """Cell pairs of other edges that reached zero length, with the signed length."""
        return [(e.cells, e.length) for e in self.events if e.kind == "merge"]

    def tissue(self, i: int) -> Tissue:
        """State ``i`` of the path as a :class:`Tissue`."""
        return self.states[i].to_tissue(validate=False)[0]

    @property
    def final(self) -> Tissue:
        """State C as a :class:`Tissue`."""
        return self.final_state.to_tissue(validate=False)[0]

    def summary(self) -> dict:
        """Scalar results (one survey row)."""
        r = self.roles
        return {
            "E1": r["E1"],
            "E2": r["E2"],
            "S1": r["S1"],
            "S2": r["S2"],
            "Z_E1": self.z["E1"],
            "Z_E2": self.z["E2"],
            "Z_S1": self.z["S1"],
            "Z_S2": self.z["S2"],
            "Q_S": self.q_s,
            "L": self.L,
            "barrier": self.barrier,
            "barrier_length": self.barrier_length,
            "protocol_barrier": self.protocol_barrier,
            "protocol_length": self.protocol_length,
            "U_A": self.u_a,
            "U_C": self.u_c,
            "c_stable": self.c_stable,
            "converged": self.converged,
            "flagged": self.flagged,
            "floppy": self.floppy,
            "passive_t1": self.passive_t1,
            "n_collapsed": len(self.collapsed),
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "seconds": self.seconds,
            "reason": self.reason,
        }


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
        self._cert = "inertia" if self.certify else False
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
    def run(self, tissue: Tissue, edge: int | tuple[int, int]) -> T1Result:
        """Run the protocol on one edge (an index or the pair of cells sharing it).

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
        fast = self.warm_start == "linear" or self._step_minimizer() is not None
        res = self._run(tissue, edge, self.warm_start == "linear", self.path_ftol)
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
                res = self._run(tissue, edge, self.warm_start == "linear", self.path_ftol)
            finally:
                self.minimizer = keep
            tried.append(res)
        if not res.converged and fast:
            res = self._run(tissue, edge, False, None)
            tried.append(res)
        for other in tried[:-1]:
            res.iterations += other.iterations
            res.evaluations += other.evaluations
            res.seconds += other.seconds
        return res

    def _step_minimizer(self, path_ftol=None):
        """A copy of the minimiser at the path tolerance if that is looser, else None."""
        f = self.path_ftol if path_ftol is None else path_ftol
        if f is None or f <= self.minimizer.ftol:
            return None
        out = copy.copy(self.minimizer)
        out.ftol = f
        return out

    def _run(self, tissue: Tissue, edge, linear: bool, path_ftol) -> T1Result:
        """One attempt of the protocol, step by step (:class:`T1Run`)."""
        run = T1Run(self, tissue, edge, linear, path_ftol)
        run.relax_start()
        run.flip()
        run.grow()
        run.release()
        upto = run.saddle_side()
        return run.result(upto)


class T1Run:
    """One run of a :class:`T1Path` on one edge: its named steps and the trace they record.

    ``_run`` calls, in order, :meth:`relax_start` (A, then the shrink to the four-fold state,
    :func:`~intercalate.pathsteps.shrink_edge` and :func:`~intercalate.pathsteps.close_edge`,
    the steps :class:`~intercalate.pathways.RosettePath` shares), :meth:`flip`, :meth:`grow`,
    :meth:`release` (into C), :meth:`saddle_side` (with :meth:`refine_saddle`) and
    :meth:`result` (the barriers).

    Parameters
    ----------
    path : T1Path
    tissue : Tissue
    edge : int or (int, int)
    linear : bool
        Linear warm starts.
    path_ftol : float or None
        Tolerance of the constrained steps, if looser than the minimiser's.
    """

    def __init__(self, path: T1Path, tissue: Tissue, edge, linear: bool, path_ftol):
        self.t_start = time.perf_counter()
        self.path = path
        path.model.check_cells(tissue.n_cells)
        e = tissue.resolve_edge(edge)
        self.a, self.b = (int(v) for v in tissue.edges[e])
        cells = tissue.cells
        self.roles = roles = topo.t1_allowed(cells, self.a, self.b)
        self.e1, self.e2, self.s1, self.s2 = roles["E1"], roles["E2"], roles["S1"], roles["S2"]
        self.z = {k: len(cells[v]) for k, v in roles.items()}
        self.q_s = (6 - self.z["S1"]) + (6 - self.z["S2"])
        self.mini = mini = path.minimizer
        e1, e2, s1, s2 = self.e1, self.e2, self.s1, self.s2
        self.pair_e, self.pair_s = (min(e1, e2), max(e1, e2)), (min(s1, s2), max(s1, s2))
        self.ref = topo.adjacency_pairs(cells)
        self.ref_after = (self.ref - {self.pair_e}) | {self.pair_s}
        self.allowed = None if path.passive_t1 else self.ref
        self.allowed_after = None if path.passive_t1 else self.ref_after
        self.state = State.from_tissue(tissue)
        self.L_in = float(np.linalg.norm(self.state.edge_vector(self.a, self.b)))
        self.lengths, self.energies, self.states = [], [], []
        # how each recorded state was relaxed (constraint, pinned vertex, topology), and
        # whether with the looser path tolerance, so that it can be polished later
        self.how: list = []
        self.events: list[PathEvent] = []
        self.iters = self.evals = 0
        self.ok = True
        self.reason = "ok"
        self.step_mini = (None if path_ftol is None else path._step_minimizer(path_ftol)) or mini
        self.loose = self.step_mini is not mini
        self.stepper = steps.EdgeStepper(
            mini, self.state, step_minimizer=self.step_mini, linear=linear
        )

    # ----------------------------------------------------------------- the trace
    def count(self, res: MinimizeResult) -> None:
        """Add a minimisation's iterations and evaluations to the run's."""
        self.iters += res.iterations
        self.evals += res.evaluations

    def fail(self, where: str, res: MinimizeResult) -> None:
        """Note the first minimisation that did not converge."""
        if not res.converged and self.ok:
            self.ok = False
            self.reason = f"{where}: {res.reason}"

    def record(
        self,
        res: MinimizeResult,
        signed: float,
        step: int,
        relax: tuple | None = None,
        is_loose: bool = False,
    ) -> None:
        """Append a relaxed state to the trace at signed length ``signed``."""
        self.count(res)
        for ev in res.events:
            self.events.append(PathEvent(step, signed, ev.kind, ev.cells, ev.passive_t1))
        self.fail(f"step {step} (l = {signed:+.4g})", res)
        self.lengths.append(signed)
        self.energies.append(res.energy)
        self.states.append(steps.snapshot(res.state))
        self.how.append((relax, is_loose))

    def polish(self, i: int) -> None:
        """Relax state ``i`` again at the minimiser's own (tighter) tolerance."""
        con, pinned, allow, refp = self.how[i][0]
        st = self.states[i].copy()
        r = self.mini.minimize(
            st, constraint=con, allowed_pairs=allow, reference_pairs=refp, pinned=pinned
        )
        self.count(r)
        for ev in r.events:
            self.events.append(PathEvent(i, self.lengths[i], ev.kind, ev.cells, ev.passive_t1))
        self.fail(f"polish (l = {self.lengths[i]:+.4g})", r)
        self.states[i] = steps.snapshot(st)
        self.energies[i] = r.energy
        self.how[i] = (self.how[i][0], False)

    # ----------------------------------------------------------------- the steps
    def relax_start(self) -> None:
        """A, then the shrink of the edge to the four-fold state (or A is that state)."""
        path, mini, state = self.path, self.mini, self.state
        a, b = self.a, self.b
        allowed, ref = self.allowed, self.ref
        closed_at_start = False
        if path.relax_start:
            res = mini.minimize(
                state, allowed_pairs=allowed, reference_pairs=ref, certify=path._cert
            )
            if any(
                ev.kind == "merge" and tuple(sorted(ev.cells)) == self.pair_e for ev in res.events
            ):
                closed_at_start = True
            elif not steps.shares_edge(state.cells, a, b):
                closed_at_start = True
        else:
            res = _evaluate(mini, state)
            check_relaxed(mini, state, 1e3 * mini.ftol)
        if closed_at_start:
            # the edge closed while relaxing A: A is the four-fold state itself
            v = steps.merged_vertex(state, self.e1, self.e2, self.s1, self.s2)
            self.L = 0.0
            res = mini.minimize(state, allowed_pairs=allowed, reference_pairs=ref, pinned={v})
            self.record(res, 0.0, 0)
            self.a = v
        else:
            self.L = L = float(np.linalg.norm(state.edge_vector(a, b)))
            self.record(res, -L, 0)

            def on_step(k, lk, res, con):
                self.record(res, -lk, k, (con, (), allowed, ref), self.loose)

            steps.shrink_edge(self.stepper, a, b, L, path.K, allowed, ref, on_step)
            res = steps.close_edge(self.stepper, a, b, allowed, ref)
            self.record(res, 0.0, path.K)
        self.u_a = self.energies[0]
        self.flip_index = len(self.energies) - 1

    def flip(self) -> None:
        """Split the four-fold vertex so that S1 and S2 share the new edge.

        Also keeps the four-fold state opened the new way by a hair (``1e-4 L``), the first
        candidate of the saddle test.
        """
        mini, state = self.mini, self.state
        self.v = v = self.a
        self.grow_to = self.L if self.L > 0 else self.L_in
        hair = state.copy()
        self.hair_length = 1e-4 * max(self.grow_to, 1e-3)
        try:
            steps.split_for(mini, hair, v, self.pair_s, self.hair_length, (self.s1, self.s2))
        except topo.TopologyError:
            hair = None
        self.hair = hair
        step0 = self.grow_to / self.path.K
        x_four = state.x.copy()
        self.b = steps.split_for(mini, state, v, self.pair_s, step0, (self.s1, self.s2))
        # the four-fold state in the split state's vertex ids (both ends at the merged point)
        self.four = (np.vstack([x_four, x_four[v]]), state.cells)

    def grow(self) -> None:
        """Grow the new edge from the flip to ``L`` in ``K`` constrained steps."""
        K = self.path.K
        allowed_after, ref_after = self.allowed_after, self.ref_after
        self.stepper.last = None
        for k in range(1, K + 1):
            lk = self.grow_to * k / K
            res, con = self.stepper.step(self.v, self.b, lk, allowed_after, ref_after)
            relax = (con, (), allowed_after, ref_after)
            self.record(res, lk, self.flip_index + k, relax, self.loose)
            if k == 1:
                self.stepper.last = self.four

    def release(self) -> None:
        """Release the constraint at the end of the path: the tissue relaxes into C."""
        self.release_allowed = (
            None if self.allowed_after is None else self.allowed_after | {self.pair_e}
        )
        state = self.state
        if self.how[-1][1]:
            # release from the fully relaxed end of the path, as the reference protocol does
            self.polish(len(self.states) - 1)
            state = self.states[-1]
        self.cstate = cstate = state.copy()
        res_c = self.mini.minimize(
            cstate,
            allowed_pairs=self.release_allowed,
            reference_pairs=self.ref_after,
            certify=self.path._cert,
        )
        self.count(res_c)
        self.fail("release", res_c)
        self.u_c = res_c.energy
        self.c_stable = steps.has_pair(cstate.cells, self.s1, self.s2)
        self.judge = _judge_minimizer(self.mini)
        self.c_tight = None  # C relaxed by the judge (tight Newton, certified), when needed
        self.zero_energy = FLOPPY_ENERGY_TOL * len(state.cells)

    def same_as(self, trial: State, e_trial: float, target: State, u_target: float) -> bool:
        """Whether a released state is the minimum ``target`` (C)."""
        s1, s2 = self.s1, self.s2
        # A floppy tissue's minima form a zero-energy manifold, not one state C: a release
        # that reaches zero energy with S1 and S2 neighbours has completed the T1 (it is a
        # global minimum of the new topology), wherever on that manifold it lands.
        if u_target <= self.zero_energy and e_trial <= self.zero_energy:
            return steps.has_pair(trial.cells, s1, s2)
        return (
            steps.has_pair(trial.cells, s1, s2)
            and abs(e_trial - u_target) <= 1e-7 * max(1.0, abs(u_target))
            and (
                steps.same_positions(trial, target, target.x)
                or (self.path.match_by_cells and steps.same_by_cells(trial, target))
            )
        )

    def falls_into_c(self, trial: State) -> bool:
        """Relax ``trial`` freely (in place); whether it lands in C.

        A loosely converged release (the minimiser's ``ftol`` above 1e-7) can miss C by
        more than the comparison's tolerances; such a release, and C, are then relaxed on
        by a tight, certified Newton minimisation before they are compared, so a state is
        never taken for another minimum only because both are loosely converged.
        """
        allow, refp = self.release_allowed, self.ref_after
        r = self.mini.minimize(trial, allowed_pairs=allow, reference_pairs=refp)
        self.count(r)
        if not r.converged:
            return False
        if self.same_as(trial, r.energy, self.cstate, self.u_c):
            return True
        judge = self.judge
        if judge is None:
            return False
        if self.c_tight is None:
            c_tight = self.cstate.copy()
            rc = judge.minimize(c_tight, allowed_pairs=allow, reference_pairs=refp, certify=True)
            self.count(rc)
            self.c_tight = (c_tight, rc.energy if rc.converged else np.nan)
        r = judge.minimize(trial, allowed_pairs=allow, reference_pairs=refp, certify=True)
        self.count(r)
        return r.converged and self.same_as(trial, r.energy, self.c_tight[0], self.c_tight[1])

    def saddle_side(self) -> int:
        """Find the first state whose release falls into C; the last index of the saddle side.

        Sets ``saddle_step`` (None without a saddle search or a stable C).
        """
        self.saddle_step = None
        flip_index, states, how = self.flip_index, self.states, self.how
        if not (self.c_stable and self.path.find_saddle):
            # no saddle search (or no new stable state): up to and including the T1 point
            return flip_index
        candidates = [(flip_index, self.hair)] if self.hair is not None else []
        candidates += [(k, None) for k in range(flip_index + 1, len(states))]
        saddle_step = None
        for k, trial in candidates:
            if trial is None and how[k][1]:
                self.polish(k)  # test the fully relaxed state, as the reference protocol does
            trial = states[k].copy() if trial is None else trial
            if self.falls_into_c(trial):
                saddle_step = k
                break
        if saddle_step is None:
            saddle_step = len(states) - 1
        elif self.path.refine_saddle and saddle_step > flip_index:
            saddle_step = self.refine_saddle(saddle_step)
        self.saddle_step = saddle_step
        return saddle_step

    def refine_saddle(self, saddle_step: int) -> int:
        """Bisect the length at which a release starts to fall into C.

        Between the last state that does not (the hair-opened four-fold state just after the
        flip) and the first that does; the refined states join the trace. Returns the index
        of the first state (refined) that falls into C.
        """
        lengths, energies, states, how = self.lengths, self.energies, self.states, self.how
        v, b = self.v, self.b
        first = saddle_step == self.flip_index + 1
        lo = self.hair_length if first else lengths[saddle_step - 1]
        hi = lengths[saddle_step]
        upper = saddle_step
        relax = how[saddle_step][0]
        for _ in range(self.path.refine_saddle):
            mid = 0.5 * (lo + hi)
            trial = states[upper].copy()
            steps.set_length(trial, v, b, mid)
            con = EdgeLength(v, b, mid)
            res = self.step_mini.minimize(
                trial, constraint=con, allowed_pairs=relax[2], reference_pairs=relax[3]
            )
            # insert before the current upper state, keeping the trace in order
            i = upper
            lengths.insert(i, mid)
            energies.insert(i, res.energy)
            states.insert(i, steps.snapshot(trial))
            how.insert(i, ((con, (), relax[2], relax[3]), self.loose))
            self.count(res)
            for ev in res.events:
                self.events.append(PathEvent(i, mid, ev.kind, ev.cells, ev.passive_t1))
            self.fail(f"refined step (l = {mid:+.4g})", res)
            if self.falls_into_c(trial):
                hi = mid
                upper = i
            else:
                lo = mid
                upper = i + 1
        return upper

    def argmax_polished(self, n: int) -> int:
        """Index of the highest of the first ``n`` states, polishing loose ones first.

        A loosely converged state lies above its own constrained minimum, so once the
        highest state is a polished one, no loose state can be higher after polishing.
        """
        while True:
            i = int(np.argmax(self.energies[:n]))
            if not self.how[i][1]:
                return i
            self.polish(i)

    def result(self, upto: int) -> T1Result:
        """The barriers (highest state up to ``upto``, and of the whole path) and the trace."""
        mini, flip_index = self.mini, self.flip_index
        i_b = self.argmax_polished(upto + 1)
        i_p = self.argmax_polished(len(self.energies))
        b_index, b_note = None, ""
        if i_b == flip_index:
            b_note = (
                "barrier at the four-fold vertex (a kink): a minimum on the manifold where it "
                "stays merged; the energy is not smooth there, so it has no Morse index"
            )
        elif i_b > flip_index and self.path.find_saddle:
            from .stability import hessian_index

            b_index = hessian_index(mini, self.states[i_b])
            b_note = f"smooth barrier state, Morse index {b_index} (1: a simple saddle)"
        energies_a = np.asarray(self.energies)
        lengths_a = np.asarray(self.lengths)
        u_a = self.u_a
        floppy = bool(u_a <= FLOPPY_ENERGY_TOL * len(self.states[0].cells))
        zero_tol = 10.0 * mini.ftol
        ok, reason = self.ok, self.reason
        return T1Result(
            lengths=lengths_a,
            energies=energies_a,
            states=self.states,
            roles=self.roles,
            z=self.z,
            q_s=self.q_s,
            L=float(self.grow_to),
            u_a=float(u_a),
            u_c=float(self.u_c),
            barrier=floppy_zero(energies_a[i_b] - u_a, floppy, zero_tol),
            barrier_length=float(lengths_a[i_b]),
            protocol_barrier=floppy_zero(energies_a[i_p] - u_a, floppy, zero_tol),
            protocol_length=float(lengths_a[i_p]),
            saddle_step=self.saddle_step,
            c_stable=self.c_stable,
            converged=ok,
            reason=reason if ok or reason != "ok" else "ok",
            events=self.events,
            iterations=self.iters,
            evaluations=self.evals,
            seconds=time.perf_counter() - self.t_start,
            flip_index=flip_index,
            final_state=self.cstate,
            edge_start_length=self.L_in,
            barrier_index=b_index,
            barrier_note=b_note,
            floppy=floppy,
        )


# --------------------------------------------------------------------------- helpers


def floppy_zero(du: float, floppy: bool, zero_tol: float) -> float:
    """A barrier as reported: ``max(du, 0)``, and exactly 0 for noise in a floppy tissue."""
    du = float(max(du, 0.0))
    return 0.0 if floppy and du <= zero_tol else du


def check_relaxed(mini: Minimizer, state: State, fmax_tol: float) -> None:
    """Refuse a start that is not relaxed (``relax_start=False`` needs a minimum as A).

    Raises
    ------
    ValueError
        When the largest force component exceeds ``fmax_tol``.
    """
    fmax = float(np.max(np.abs(mini.evaluate(state.x, state)[1])))
    if not fmax <= fmax_tol:
        raise ValueError(
            f"relax_start=False needs a relaxed tissue, but its largest force is {fmax:.3g} "
            f"(> {fmax_tol:.3g}): the path would fall below U_A; relax it first or use "
            "relax_start=True"
        )


def _judge_minimizer(mini: Minimizer) -> Minimizer | None:
    """Tight certified Newton for the saddle test of a loose minimiser (None if not loose)."""
    if mini.ftol <= 1e-7:
        return None
    out = copy.copy(mini)
    out.method = "newton"
    out.ftol = 1e-10
    return out


def _evaluate(mini: Minimizer, state: State):
    e, _ = mini.evaluate(state.x, state)
    return MinimizeResult(state, float(e), np.nan, 0, 1, True, "not relaxed")


# the historical private names (importers outside the package may use them)
_set_length = steps.set_length
_same_positions = steps.same_positions
_same_by_cells = steps.same_by_cells
_shares = steps.shares_edge

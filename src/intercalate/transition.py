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
from dataclasses import dataclass, field

import numpy as np

from . import topology as topo
from .energy import VertexModel
from .geometry import minimum_image
from .minimize import EdgeLength, Minimizer, State, _cells_at
from .presets import DEFAULT_PRESET, FLOPPY_ENERGY_TOL, PRESETS, Accuracy, resolve_accuracy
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
    fallback : {"newton", "lbfgs", "fire"} or None, default "newton"
        A path on which a relaxation fails is computed again with this minimiser (same
        tolerance and options), before the reference-protocol retry of the speed options;
        the evaluations and time of every attempt count.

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
        fallback: str | None = "newton",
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
        if fallback is not None and fallback not in ("lbfgs", "fire", "newton", "plbfgs"):
            raise ValueError(f"fallback must be a minimiser method or None, got {fallback!r}")
        self.fallback = fallback

    @classmethod
    def from_accuracy(
        cls,
        model: VertexModel,
        accuracy: Accuracy | str | None = None,
        *,
        threshold: float = 1e-6,
        max_iterations: int = 20_000,
        **kwargs,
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
            out["fallback"] = self.fallback
        return out

    # ---------------------------------------------------------------------------------
    def run(self, tissue: Tissue, edge) -> T1Result:
        """Run the protocol on one edge (an index or the pair of cells sharing it).

        A path on which a relaxation fails is computed again with the ``fallback`` minimiser;
        with the speed options (``warm_start="linear"``, ``path_ftol``), one that still fails
        is computed again by the reference protocol (warm start from the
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
        if not res.converged and self.fallback is not None:
            if self.fallback != self.minimizer.method:
                # the same path with the fallback minimiser (Newton converges on the flat
                # landscapes near the rigidity transition where L-BFGS crawls)
                keep = self.minimizer
                self.minimizer = copy.copy(keep)
                self.minimizer.method = self.fallback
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
        t_start = time.perf_counter()
        self.model.check_cells(tissue.n_cells)
        e = tissue.resolve_edge(edge)
        a, b = (int(v) for v in tissue.edges[e])
        cells = tissue.cells
        roles = topo.t1_allowed(cells, a, b)
        e1, e2, s1, s2 = roles["E1"], roles["E2"], roles["S1"], roles["S2"]
        z = {k: len(cells[v]) for k, v in roles.items()}
        q_s = (6 - z["S1"]) + (6 - z["S2"])
        mini = self.minimizer
        pair_e, pair_s = (min(e1, e2), max(e1, e2)), (min(s1, s2), max(s1, s2))
        ref = topo.adjacency_pairs(cells)
        ref_after = (ref - {pair_e}) | {pair_s}
        allowed = None if self.passive_t1 else ref
        allowed_after = None if self.passive_t1 else ref_after
        state = State.from_tissue(tissue)
        L_in = float(np.linalg.norm(state.edge_vector(a, b)))

        lengths, energies, states = [], [], []
        # how each recorded state was relaxed (constraint, pinned vertex, topology), and
        # whether with the looser path tolerance, so that it can be polished later
        how: list = []
        events: list[PathEvent] = []
        iters = evals = 0
        ok = True
        reason = "ok"
        step_mini = (None if path_ftol is None else self._step_minimizer(path_ftol)) or mini
        loose = step_mini is not mini

        def record(res, signed, step, relax=None, is_loose=False):
            nonlocal iters, evals, ok, reason
            iters += res.iterations
            evals += res.evaluations
            for ev in res.events:
                events.append(PathEvent(step, signed, ev.kind, ev.cells, ev.passive_t1))
            if not res.converged and ok:
                ok = False
                reason = f"step {step} (l = {signed:+.4g}): {res.reason}"
            lengths.append(signed)
            energies.append(res.energy)
            states.append(_snapshot(res.state))
            how.append((relax, is_loose))

        last = None  # (positions, cells) of the relaxed state before the current one

        def path_step(p, q, lk, allow, refp):
            """One constrained path step, |p - q| = lk: (result, constraint, loose)."""
            nonlocal last
            before = (state.x.copy(), state.cells)
            if linear and last is not None and last[1] is state.cells:
                _extrapolate(mini, state, last[0], (p, q))
            _set_length(state, p, q, lk)
            con = EdgeLength(p, q, lk)
            res = step_mini.minimize(
                state, constraint=con, allowed_pairs=allow, reference_pairs=refp
            )
            last = before
            return res, con, loose

        # --- A -----------------------------------------------------------------------
        closed_at_start = False
        if self.relax_start:
            res = mini.minimize(
                state, allowed_pairs=allowed, reference_pairs=ref, certify=self._cert
            )
            if any(ev.kind == "merge" and tuple(sorted(ev.cells)) == pair_e for ev in res.events):
                closed_at_start = True
            elif not _shares(state.cells, a, b):
                closed_at_start = True
        else:
            res = _evaluate(mini, state)
            check_relaxed(mini, state, 1e3 * mini.ftol)
        if closed_at_start:
            # the edge closed while relaxing A: A is the four-fold state itself
            v = _merged_vertex(state, e1, e2, s1, s2)
            L = 0.0
            res = mini.minimize(state, allowed_pairs=allowed, reference_pairs=ref, pinned={v})
            record(res, 0.0, 0)
            a = v
        else:
            L = float(np.linalg.norm(state.edge_vector(a, b)))
            record(res, -L, 0)
            # --- shrink --------------------------------------------------------------
            for k in range(1, self.K):
                lk = L * (1.0 - k / self.K)
                res, con, was_loose = path_step(a, b, lk, allowed, ref)
                record(res, -lk, k, (con, (), allowed, ref), was_loose)
            # --- the four-fold vertex --------------------------------------------------
            if linear and last is not None and last[1] is state.cells:
                _extrapolate(mini, state, last[0], (a, b))
            state.x[a] = state.x[a] + 0.5 * state.edge_vector(a, b)
            state.set_cells(topo.merge_edge(state.cells, a, b))
            res = mini.minimize(state, allowed_pairs=allowed, reference_pairs=ref, pinned={a})
            record(res, 0.0, self.K)
        u_a = energies[0]
        flip_index = len(energies) - 1
        v = a
        grow_to = L if L > 0 else L_in
        # the four-fold state opened the new way by a hair, for the saddle test below
        hair = state.copy()
        hair_length = 1e-4 * max(grow_to, 1e-3)
        try:
            _split_for(mini, hair, v, pair_s, hair_length, (s1, s2))
        except topo.TopologyError:
            hair = None
        # --- flip: split the four-fold vertex so that S1 and S2 share the new edge ---------
        step0 = grow_to / self.K
        x_four = state.x.copy()
        b = _split_for(mini, state, v, pair_s, step0, (s1, s2))
        # the four-fold state in the split state's vertex ids (both ends at the merged point)
        four = (np.vstack([x_four, x_four[v]]), state.cells)
        # --- grow -----------------------------------------------------------------------
        last = None
        for k in range(1, self.K + 1):
            lk = grow_to * k / self.K
            res, con, was_loose = path_step(v, b, lk, allowed_after, ref_after)
            record(res, lk, flip_index + k, (con, (), allowed_after, ref_after), was_loose)
            if k == 1:
                last = four

        def polish(i):
            """Relax state ``i`` again at the minimiser's own (tighter) tolerance."""
            nonlocal iters, evals, ok, reason
            con, pinned, allow, refp = how[i][0]
            st = states[i].copy()
            r = mini.minimize(
                st, constraint=con, allowed_pairs=allow, reference_pairs=refp, pinned=pinned
            )
            iters += r.iterations
            evals += r.evaluations
            for ev in r.events:
                events.append(PathEvent(i, lengths[i], ev.kind, ev.cells, ev.passive_t1))
            if not r.converged and ok:
                ok = False
                reason = f"polish (l = {lengths[i]:+.4g}): {r.reason}"
            states[i] = _snapshot(st)
            energies[i] = r.energy
            how[i] = (how[i][0], False)

        # --- release into C --------------------------------------------------------------
        release_allowed = None if allowed_after is None else allowed_after | {pair_e}
        if how[-1][1]:
            # release from the fully relaxed end of the path, as the reference protocol does
            polish(len(states) - 1)
            state = states[-1]
        cstate = state.copy()
        res_c = mini.minimize(
            cstate, allowed_pairs=release_allowed, reference_pairs=ref_after, certify=self._cert
        )
        iters += res_c.iterations
        evals += res_c.evaluations
        if not res_c.converged and ok:
            ok = False
            reason = f"release: {res_c.reason}"
        u_c = res_c.energy
        c_stable = _has_pair(cstate.cells, s1, s2)

        judge = _judge_minimizer(mini)
        c_tight = None  # C relaxed by the judge (tight Newton, certified), when needed

        zero_energy = FLOPPY_ENERGY_TOL * len(state.cells)

        def same_as(trial, e_trial, target, u_target):
            # A floppy tissue's minima form a zero-energy manifold, not one state C: a release
            # that reaches zero energy with S1 and S2 neighbours has completed the T1 (it is a
            # global minimum of the new topology), wherever on that manifold it lands.
            if u_target <= zero_energy and e_trial <= zero_energy:
                return _has_pair(trial.cells, s1, s2)
            return (
                _has_pair(trial.cells, s1, s2)
                and abs(e_trial - u_target) <= 1e-7 * max(1.0, abs(u_target))
                and (
                    _same_positions(trial, target, target.x)
                    or (self.match_by_cells and _same_by_cells(trial, target))
                )
            )

        def falls_into_c(trial):
            """Relax ``trial`` freely (in place); whether it lands in C.

            A loosely converged release (the minimiser's ``ftol`` above 1e-7) can miss C by
            more than the comparison's tolerances; such a release, and C, are then relaxed on
            by a tight, certified Newton minimisation before they are compared, so a state is
            never taken for another minimum only because both are loosely converged.
            """
            nonlocal iters, evals, c_tight
            r = mini.minimize(trial, allowed_pairs=release_allowed, reference_pairs=ref_after)
            iters += r.iterations
            evals += r.evaluations
            if not r.converged:
                return False
            if same_as(trial, r.energy, cstate, u_c):
                return True
            if judge is None:
                return False
            if c_tight is None:
                c_tight = cstate.copy()
                rc = judge.minimize(
                    c_tight, allowed_pairs=release_allowed, reference_pairs=ref_after, certify=True
                )
                iters += rc.iterations
                evals += rc.evaluations
                c_tight = (c_tight, rc.energy if rc.converged else np.nan)
            r = judge.minimize(
                trial, allowed_pairs=release_allowed, reference_pairs=ref_after, certify=True
            )
            iters += r.iterations
            evals += r.evaluations
            return r.converged and same_as(trial, r.energy, c_tight[0], c_tight[1])

        # --- the saddle side --------------------------------------------------------------
        saddle_step = None
        if c_stable and self.find_saddle:
            candidates = [(flip_index, hair)] if hair is not None else []
            candidates += [(k, None) for k in range(flip_index + 1, len(states))]
            for k, trial in candidates:
                if trial is None and how[k][1]:
                    polish(k)  # test the fully relaxed state, as the reference protocol does
                trial = states[k].copy() if trial is None else trial
                if falls_into_c(trial):
                    saddle_step = k
                    break
            if saddle_step is None:
                saddle_step = len(states) - 1
            elif self.refine_saddle and saddle_step > flip_index:
                # bisect the length at which a release starts to fall into C, between the
                # last state that does not (the hair-opened four-fold state just after the
                # flip) and the first that does; the refined states join the trace
                lo = hair_length if saddle_step == flip_index + 1 else lengths[saddle_step - 1]
                hi = lengths[saddle_step]
                upper = saddle_step
                relax = how[saddle_step][0]
                for _ in range(self.refine_saddle):
                    mid = 0.5 * (lo + hi)
                    trial = states[upper].copy()
                    _set_length(trial, v, b, mid)
                    con = EdgeLength(v, b, mid)
                    res = step_mini.minimize(
                        trial, constraint=con, allowed_pairs=relax[2], reference_pairs=relax[3]
                    )
                    # insert before the current upper state, keeping the trace in order
                    i = upper
                    lengths.insert(i, mid)
                    energies.insert(i, res.energy)
                    states.insert(i, _snapshot(trial))
                    how.insert(i, ((con, (), relax[2], relax[3]), loose))
                    iters += res.iterations
                    evals += res.evaluations
                    for ev in res.events:
                        events.append(PathEvent(i, mid, ev.kind, ev.cells, ev.passive_t1))
                    if not res.converged and ok:
                        ok = False
                        reason = f"refined step (l = {mid:+.4g}): {res.reason}"
                    if falls_into_c(trial):
                        hi = mid
                        upper = i
                    else:
                        lo = mid
                        upper = i + 1
                saddle_step = upper
            upto = saddle_step
        else:
            # no saddle search (or no new stable state): up to and including the T1 point
            upto = flip_index

        def argmax_polished(n):
            """Index of the highest of the first ``n`` states, polishing loose ones first.

            A loosely converged state lies above its own constrained minimum, so once the
            highest state is a polished one, no loose state can be higher after polishing.
            """
            while True:
                i = int(np.argmax(energies[:n]))
                if not how[i][1]:
                    return i
                polish(i)

        i_b = argmax_polished(upto + 1)
        i_p = argmax_polished(len(energies))
        b_index, b_note = None, ""
        if i_b == flip_index:
            b_note = (
                "barrier at the four-fold vertex (a kink): a minimum on the manifold where it "
                "stays merged; the energy is not smooth there, so it has no Morse index"
            )
        elif i_b > flip_index and self.find_saddle:
            from .stability import hessian_index

            b_index = hessian_index(mini, states[i_b])
            b_note = f"smooth barrier state, Morse index {b_index} (1: a simple saddle)"
        energies_a = np.asarray(energies)
        lengths_a = np.asarray(lengths)
        floppy = bool(u_a <= FLOPPY_ENERGY_TOL * len(states[0].cells))
        zero_tol = 10.0 * mini.ftol
        return T1Result(
            lengths=lengths_a,
            energies=energies_a,
            states=states,
            roles=roles,
            z=z,
            q_s=q_s,
            L=float(grow_to),
            u_a=float(u_a),
            u_c=float(u_c),
            barrier=floppy_zero(energies_a[i_b] - u_a, floppy, zero_tol),
            barrier_length=float(lengths_a[i_b]),
            protocol_barrier=floppy_zero(energies_a[i_p] - u_a, floppy, zero_tol),
            protocol_length=float(lengths_a[i_p]),
            saddle_step=saddle_step,
            c_stable=c_stable,
            converged=ok,
            reason=reason if ok or reason != "ok" else "ok",
            events=events,
            iterations=iters,
            evaluations=evals,
            seconds=time.perf_counter() - t_start,
            flip_index=flip_index,
            final_state=cstate,
            edge_start_length=L_in,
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
    fmax = float(np.max(np.abs(mini._eval(state.x, state)[1])))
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
    from .minimize import MinimizeResult

    e, _ = mini._eval(state.x, state)
    return MinimizeResult(state, float(e), np.nan, 0, 1, True, "not relaxed")


def _snapshot(state: State) -> State:
    """A recorded copy of a state: its own positions, the same (never modified) cell arrays."""
    out = State(state.x.copy(), list(state.cells), state.box)
    out._corners, out._live = state._corners, state._live
    return out


def _shares(cells, a, b) -> bool:
    n = 0
    for verts in cells:
        if a in verts and b in verts:
            n += 1
    return n == 2


def _has_pair(cells, c1, c2) -> bool:
    return topo.cells_share_edge(cells, c1, c2)


def _same_positions(s1: State, s2: State, x2, tol: float = 1e-4) -> bool:
    live1, live2 = s1.live(), s2.live()
    if len(live1) != len(live2) or np.any(live1 != live2):
        return False
    d = s1.x[live1] - x2[live2]
    d -= s1.box * np.round(d / s1.box)
    # allow a rigid translation (the energy's zero mode)
    d -= d.mean(axis=0)
    return bool(np.max(np.abs(d)) < tol)


def _vertex_keys(state: State) -> dict | None:
    """Each live vertex by the cells around it (sorted tuple); None if two share a key."""
    cv, cc, _, _, _ = state.corners
    order = np.lexsort((cc, cv))
    v, c = cv[order], cc[order]
    starts = np.flatnonzero(np.r_[True, v[1:] != v[:-1]])
    keys = {}
    for s0, s1 in zip(starts, np.r_[starts[1:], len(v)], strict=True):
        k = tuple(c[s0:s1].tolist())
        if k in keys:
            return None
        keys[k] = int(v[s0])
    return keys


def _same_by_cells(s1: State, s2: State, tol: float = 1e-4) -> bool:
    """``_same_positions`` with vertices matched by the cells around them, not by id.

    Merges and splits on the way renumber vertices, so the same configuration can carry other
    vertex ids (a state released from another point of the path, say). Same cells around
    every vertex, and the same positions up to a rigid translation, within ``tol``.
    """
    k1, k2 = _vertex_keys(s1), _vertex_keys(s2)
    if k1 is None or k2 is None or k1.keys() != k2.keys():
        return False
    keys = list(k1)
    d = s1.x[[k1[k] for k in keys]] - s2.x[[k2[k] for k in keys]]
    d -= s1.box * np.round(d / s1.box)
    d -= d.mean(axis=0)
    return bool(np.max(np.abs(d)) < tol)


def _extrapolate(mini: Minimizer, state: State, x_prev: np.ndarray, pair) -> bool:
    """Move ``state`` on by its last step, ``x + (x - x_prev)``: a linear warm start.

    Refused (``state`` left as it is, returns False) if the vertex sets differ or if the
    extrapolated state inverts a cell, turns an edge round or halves an edge's length (the
    edge between the two vertices of ``pair``, whose length is set next, excepted).
    """
    x = state.x
    if x_prev.shape != x.shape:
        return False
    xn = x + minimum_image(x - x_prev, state.box)
    d0, l0 = mini._full(x, state)[2:4]
    d1, l1, a1 = mini._full(xn, state)[2:5]
    if np.any(a1 <= 0):
        return False
    bad = (np.einsum("ij,ij->i", d0, d1) <= 0) | (l1 < 0.5 * l0)
    if np.any(bad):
        cv, _, cn, _, _ = state.corners
        ends = np.minimum(cv, cv[cn]), np.maximum(cv, cv[cn])
        lo, hi = min(pair), max(pair)
        if np.any(bad & ~((ends[0] == lo) & (ends[1] == hi))):
            return False
    state.x = xn
    return True


def _set_length(state: State, a: int, b: int, length: float) -> None:
    """Move ``a`` and ``b`` symmetrically about their midpoint to the given separation."""
    d = state.edge_vector(a, b)
    n = np.linalg.norm(d)
    m = state.x[a] + 0.5 * d
    u = d / n
    state.x[a] = m - 0.5 * length * u
    state.x[b] = m + 0.5 * length * u


def _merged_vertex(state: State, e1, e2, s1, s2) -> int:
    """The vertex shared by all four cells (the four-fold point)."""
    common = set(state.cells[e1].tolist()) & set(state.cells[e2].tolist())
    common &= set(state.cells[s1].tolist()) & set(state.cells[s2].tolist())
    if len(common) != 1:
        raise topo.TopologyError("the edge closed but its four cells do not meet at one vertex")
    return int(common.pop())


def _split_for(mini: Minimizer, state: State, v: int, pair, delta: float, cells_s) -> int:
    """Split the four-fold vertex so that ``pair`` share a new edge of length ``delta``."""
    options = mini._split_rates(state, v)
    tried = []
    for _rate, p, u in options:
        if (min(p), max(p)) == pair and u is not None:
            tried.append(u)
    # fall back to the two directions perpendicular to the line joining the S-cells' centres
    for sign in (1.0, -1.0):
        for base in tried[:1]:
            tried.append(sign * np.array([-base[1], base[0]]))
    tried += [
        np.array([1.0, 0.0]),
        np.array([0.0, 1.0]),
        np.array([-1.0, 0.0]),
        np.array([0.0, -1.0]),
    ]
    p_order = None
    for c, _, _ in topo.ring(state.cells, v, _cells_at(state, v)):
        if c in pair:
            p_order = c if p_order is None else p_order
    for u in tried:
        for d in (delta, delta * 1e-2, delta * 1e-4):
            try:
                return mini.split(state, v, (p_order, pair[0] + pair[1] - p_order), u, d)
            except topo.TopologyError:
                continue
    raise topo.TopologyError(f"could not split the four-fold vertex {v} towards cells {cells_s}")

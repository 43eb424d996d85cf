"""One run of a :class:`~intercalate.transition.T1Path` on one edge, and what it returns.

:class:`T1Run` is the protocol of :mod:`intercalate.transition` step by step (A and the
shrink, the flip, the grow, the release into C, the saddle test and its bisections, the
barriers); :class:`T1Result` is its result and :class:`PathEvent` an event on the way (another
edge closing or opening). ``T1Path.run`` makes one ``T1Run`` per attempt (its fallback
minimisers, then the reference protocol, where an attempt does not converge).
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import pathsteps as steps
from . import topology as topo
from .minimize import (
    EdgeLength,
    Minimizer,
    MinimizeResult,
    State,
    in_two_stages,
    two_stage_minimize,
)
from .preconditioner import forget as forget_preconditioners
from .presets import FLOPPY_ENERGY_TOL
from .tissue import Tissue

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Collection

    from .transition import T1Path

__all__ = ["PathEvent", "T1Result", "T1Run", "check_relaxed", "floppy_zero"]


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
    held : collection of int, optional
        Vertices held where they are by every relaxation of the run (``State.frozen``). With
        any, ``tissue`` may be an open tiling (a patch, :mod:`intercalate.patch`) and
        ``edge`` must then be the pair of cells that share it (resolved without an edge
        table).
    """

    def __init__(
        self, path: T1Path, tissue: Tissue, edge, linear: bool, path_ftol, held: Collection = ()
    ):
        self.t_start = time.perf_counter()
        self.path = path
        path.model.check_cells(tissue.n_cells)
        cells = tissue.cells
        held = frozenset(int(v) for v in held)
        if held:
            if not (isinstance(edge, (tuple, list, np.ndarray)) and len(edge) == 2):
                raise ValueError("with held vertices the edge must be a pair of cells")
            self.a, self.b = topo.shared_edge(cells, int(edge[0]), int(edge[1]))
        else:
            e = tissue.resolve_edge(edge)
            self.a, self.b = (int(v) for v in tissue.edges[e])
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
        self.state.frozen = held
        self.L_in = float(np.linalg.norm(self.state.edge_vector(self.a, self.b)))
        self.lengths, self.energies, self.states = [], [], []
        # how each recorded state was relaxed (constraint, pinned vertex, topology), and
        # whether with the looser path tolerance, so that it can be polished later
        self.how: list = []
        self.events: list[PathEvent] = []
        self.iters = self.evals = 0
        self.ok = True
        self.reason = "ok"
        # every path starts without preconditioners, its minimiser and step copy keeping
        # their own (not those of the paths run before with this minimiser)
        forget_preconditioners(mini)
        self.step_mini = (None if path_ftol is None else path.step_minimizer(path_ftol)) or mini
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

    def free_minimize(self, state: State, **kwargs: Any) -> MinimizeResult:
        """A free relaxation (the release into C, the saddle test's) by the path's minimiser:
        in two stages in a large tissue (L-BFGS, then the preconditioned L-BFGS;
        :func:`~intercalate.minimize.in_two_stages`)."""
        if in_two_stages(self.mini, len(state.cells)):
            return two_stage_minimize(self.mini, state, **kwargs)
        return self.mini.minimize(state, **kwargs)

    # ----------------------------------------------------------------- the steps
    def relax_start(self) -> None:
        """A, then the shrink of the edge to the four-fold state (or A is that state)."""
        path, mini, state = self.path, self.mini, self.state
        a, b = self.a, self.b
        allowed, ref = self.allowed, self.ref
        closed_at_start = False
        if path.relax_start:
            res = mini.minimize(
                state, allowed_pairs=allowed, reference_pairs=ref, certify=path.certificate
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
        res_c = self.free_minimize(
            cstate,
            allowed_pairs=self.release_allowed,
            reference_pairs=self.ref_after,
            certify=self.path.certificate,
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
        r = self.free_minimize(trial, allowed_pairs=allow, reference_pairs=refp)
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

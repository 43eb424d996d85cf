"""Alternative rearrangement pathways: the rosette (two edges into one five-fold vertex).

Bi et al. (Soft Matter 2014) compute barriers along the simple T1 path and note that other
pathways cost more. :class:`RosettePath` computes one of them: two edges that meet at a vertex
collapse one after the other into a single five-fold vertex (a rosette):

1. **stage 1**, the first edge ``e1`` (vertices ``a, b``) is shrunk from its length to 0 in
   ``K`` steps, every other degree of freedom relaxed under the exact constraint
   ``|e1| = l``; at ``l = 0`` its ends merge into a four-fold vertex ``v``, relaxed with ``v``
   kept four-fold (``pinned``). This is exactly the first half of
   :class:`intercalate.transition.T1Path` (same steps, same minimiser calls);
2. **stage 2**, a second edge ``e2`` that ran from ``a`` or ``b`` to a three-fold vertex
   ``w`` now runs from ``v``; it is shrunk to 0 in ``K`` steps under ``|v - w| = l`` with
   ``v`` kept four-fold, and at ``l = 0`` merged into a five-fold vertex, relaxed pinned.

The rosette barrier is the highest energy along both stages minus ``U_A``: the least energy,
along this path, to bring five cells to one point.

What can be said in general
---------------------------
* Stage 1 is the simple T1 path of ``e1`` up to its four-fold point, so
  ``rosette barrier >= stage-1 barrier = t1_fourfold_barrier(T1Path(...).run(tissue, e1))``
  (the T1's highest energy up to and including its four-fold state). When the T1's saddle
  is the four-fold state (``saddle_step == flip_index``), that is the T1 barrier of ``e1``.
* Nothing general bounds the rosette barrier by the T1 barrier of ``e2``: the rosette
  collapses ``e2`` after ``e1`` from another state. :func:`compare_rosette` reports both.
* On a honeycomb, the four-fold state of an edge parallel to a box side has the mirror
  symmetries of that edge, which map the four edges at the four-fold vertex onto each other:
  the four rosettes of such an edge have equal barriers.

Cells: if ``e2`` ran from ``a``, it is shared by two of the four cells around ``v`` (each
loses a side; neither may be a triangle), and the third cell at ``w`` joins them at the
five-fold vertex (it must not already touch ``v``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from . import topology as topo
from .energy import VertexModel
from .minimize import Minimizer, State
from .pathsteps import EdgeStepper, close_edge, shares_edge, shrink_edge
from .tissue import Tissue

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Iterable

    from .transition import T1Result

__all__ = [
    "RosettePath",
    "RosetteResult",
    "compare_rosette",
    "rosette_partners",
    "rosette_table",
    "t1_fourfold_barrier",
]


@dataclass
class RosetteResult:
    """The energy along a rosette path.

    Attributes
    ----------
    e1, e2 : int
        Edge ids in the input tissue.
    cells : tuple of int
        The five cells that meet at the rosette (counter-clockwise).
    lengths, energies : ndarray
        Trace: ``stage`` 1 states at signed lengths ``-l1`` (``l1`` from ``L1`` to 0), then
        stage 2 states at ``+(L2 - l2)`` (0 at the four-fold state, ``L2`` at the five-fold
        one), so the abscissa grows monotonically along the path.
    stage : ndarray of int
        1 or 2 for each state.
    u_a, u_four, u_five : float
        Energies of the start, of the pinned four-fold and five-fold states.
    L1, L2 : float
        Length of ``e1`` in A, and of ``e2`` in the four-fold state.
    barrier : float
        ``max(energies) - u_a``.
    stage1_barrier : float
        ``max(stage-1 energies) - u_a``: the T1 barrier of ``e1`` up to its four-fold state.
    barrier_stage : int
        Stage at which the maximum lies.
    converged : bool
    reason : str
    events : list
        Merges and splits of other edges on the way (``(stage, step, kind, cells)``).
    """

    e1: int
    e2: int
    cells: tuple
    lengths: np.ndarray
    energies: np.ndarray
    stage: np.ndarray
    u_a: float
    u_four: float
    u_five: float
    L1: float
    L2: float
    barrier: float
    stage1_barrier: float
    barrier_stage: int
    converged: bool
    reason: str
    events: list = field(default_factory=list)
    iterations: int = 0
    seconds: float = 0.0
    final_state: State | None = None

    @property
    def flagged(self) -> bool:
        """Whether another edge closed on the way."""
        return any(ev[2] == "merge" for ev in self.events)

    @property
    def final(self) -> Tissue:
        """The five-fold state as a :class:`Tissue`."""
        return self.final_state.to_tissue(validate=False)[0]

    def summary(self) -> dict:
        """The scalar results (barriers, energies, lengths, convergence) as a dict."""
        return {
            "e1": self.e1,
            "e2": self.e2,
            "cells": list(self.cells),
            "barrier": self.barrier,
            "stage1_barrier": self.stage1_barrier,
            "barrier_stage": self.barrier_stage,
            "u_a": self.u_a,
            "u_four": self.u_four,
            "u_five": self.u_five,
            "L1": self.L1,
            "L2": self.L2,
            "converged": self.converged,
            "reason": self.reason,
            "flagged": self.flagged,
            "seconds": self.seconds,
        }


def rosette_partners(tissue: Tissue, e1: int | tuple[int, int]) -> list[int]:
    """The edges that share an end with ``e1`` (two at each end of a trivalent edge)."""
    e = tissue.resolve_edge(e1)
    a, b = (int(v) for v in tissue.edges[e])
    out = []
    for k, (p, q) in enumerate(tissue.edges):
        if k != e and ({int(p), int(q)} & {a, b}):
            out.append(k)
    return out


class RosettePath:
    """Barrier of the rosette pathway: ``e1`` to a four-fold vertex, then ``e2`` into it.

    Parameters
    ----------
    model : VertexModel
    K : int, default 20
        Steps of each stage.
    minimizer : Minimizer, optional
        Default: L-BFGS, ``ftol=1e-9``, fixed topology (as :class:`T1Path`).
    passive_t1 : bool, default False
        Let other edges that close on the way reopen into new neighbour pairs.
    """

    def __init__(
        self,
        model: VertexModel,
        K: int = 20,
        minimizer: Minimizer | None = None,
        *,
        passive_t1: bool = False,
    ):
        if not isinstance(model, VertexModel):
            raise ValueError(f"model must be a VertexModel, got {type(model).__name__}")
        if int(K) != K or K < 1:
            raise ValueError(f"K must be a positive integer, got {K}")
        self.model = model
        self.K = int(K)
        self.minimizer = minimizer or Minimizer(model, topology="fixed")
        if self.minimizer.model is not model:
            self.minimizer.model = model
        self.passive_t1 = bool(passive_t1)

    def run(
        self, tissue: Tissue, e1: int | tuple[int, int], e2: int | tuple[int, int]
    ) -> RosetteResult:
        """The rosette of edges ``e1`` then ``e2`` (indices or pairs of cells).

        Raises
        ------
        ValueError
            If an edge is not in the tissue.
        TopologyError
            If ``e2`` does not share an end with ``e1``, an end is not three-fold, a cell
            that loses a side is a triangle, a cell would meet the rosette twice, or ``e1``
            closed while relaxing the start.
        """
        t0 = time.perf_counter()
        self.model.check_cells(tissue.n_cells)
        i1, i2 = tissue.resolve_edge(e1), tissue.resolve_edge(e2)
        a, b = (int(v) for v in tissue.edges[i1])
        p, q = (int(v) for v in tissue.edges[i2])
        if i1 == i2 or not ({p, q} & {a, b}):
            raise topo.TopologyError(f"edges {i1} and {i2} do not share a vertex")
        if {p, q} == {a, b}:
            raise topo.TopologyError("the two edges join the same two vertices")
        w = q if p in (a, b) else p
        cells = tissue.cells
        topo.t1_roles(cells, a, b)  # both ends of e1 three-fold
        deg = topo.vertex_degrees(cells, tissue.n_vertices)
        if deg[w] != 3:
            raise topo.TopologyError(f"the far end {w} of edge {i2} is {deg[w]}-fold")
        for c, verts in enumerate(cells):
            shares1 = a in verts and b in verts
            shares2 = p in verts and q in verts
            if (shares1 or shares2) and len(verts) <= 3:
                raise topo.TopologyError(f"cell {c} is a triangle and would lose a side")
            if shares1 and shares2 and len(verts) <= 4:
                raise topo.TopologyError(f"cell {c} would lose two sides and keep {len(verts) - 2}")
        mini = self.minimizer
        ref = topo.adjacency_pairs(cells)
        allowed = None if self.passive_t1 else ref
        state = State.from_tissue(tissue)
        lengths, energies, stages, events = [], [], [], []
        iters = 0
        ok, reason = True, "ok"

        def record(res, signed, stage, step):
            nonlocal iters, ok, reason
            iters += res.iterations
            for ev in res.events:
                events.append((stage, step, ev.kind, ev.cells))
            if not res.converged and ok:
                ok = False
                reason = f"stage {stage} step {step} (l = {signed:+.4g}): {res.reason}"
            lengths.append(signed)
            energies.append(res.energy)
            stages.append(stage)

        # --- stage 1: as T1Path up to its four-fold state (the same steps) ------------------
        res = mini.minimize(state, allowed_pairs=allowed, reference_pairs=ref)
        if not shares_edge(state.cells, a, b) or not shares_edge(state.cells, p, q):
            raise topo.TopologyError("an edge of the rosette closed while relaxing the start")
        L1 = float(np.linalg.norm(state.edge_vector(a, b)))
        record(res, -L1, 1, 0)
        stepper = EdgeStepper(mini, state)
        shrink_edge(
            stepper, a, b, L1, self.K, allowed, ref, lambda k, lk, r, _: record(r, -lk, 1, k)
        )
        v = a
        res = close_edge(stepper, a, b, allowed, ref)
        record(res, 0.0, 1, self.K)
        u_four = res.energy
        n1 = len(energies)
        # --- stage 2: the second edge into the four-fold vertex --------------------------------
        if not shares_edge(state.cells, v, w):
            raise topo.TopologyError(
                f"edge {i2} closed or changed on the way to the four-fold state"
            )
        L2 = float(np.linalg.norm(state.edge_vector(v, w)))
        shrink_edge(
            stepper,
            v,
            w,
            L2,
            self.K,
            allowed,
            ref,
            lambda k, lk, r, _: record(r, L2 - lk, 2, k),
            pinned={v},
        )
        res = close_edge(stepper, v, w, allowed, ref, pinned={v})
        record(res, L2, 2, self.K)
        ring = tuple(int(c) for c, _, _ in topo.ring(state.cells, v))
        e = np.asarray(energies)
        u_a = float(e[0])
        i_max = int(np.argmax(e))
        return RosetteResult(
            e1=i1,
            e2=i2,
            cells=ring,
            lengths=np.asarray(lengths),
            energies=e,
            stage=np.asarray(stages),
            u_a=u_a,
            u_four=float(u_four),
            u_five=float(res.energy),
            L1=L1,
            L2=L2,
            barrier=float(max(e[i_max] - u_a, 0.0)),
            stage1_barrier=float(max(e[:n1].max() - u_a, 0.0)),
            barrier_stage=int(stages[i_max]),
            converged=ok,
            reason=reason,
            events=events,
            iterations=iters,
            seconds=time.perf_counter() - t0,
            final_state=state,
        )


def t1_fourfold_barrier(result: T1Result) -> float:
    """The highest energy of a :class:`~intercalate.transition_run.T1Result` from A up to and
    including its four-fold state, minus ``U_A`` (the part of the T1 a rosette shares)."""
    e = np.asarray(result.energies)[: result.flip_index + 1]
    return float(max(e.max() - result.u_a, 0.0))


def compare_rosette(
    tissue: Tissue,
    model: VertexModel,
    e1: int | tuple[int, int],
    partners: Iterable[int | tuple[int, int]] | None = None,
    *,
    K: int = 20,
    minimizer: Minimizer | None = None,
) -> dict:
    """Rosette barriers of ``e1`` with each partner edge, beside the simple T1 barriers.

    Parameters
    ----------
    tissue : Tissue
        A relaxed tissue.
    e1 : int or (int, int)
    partners : sequence, optional
        Second edges (default :func:`rosette_partners`).

    Returns
    -------
    dict
        ``e1``, ``t1_e1`` (T1 barrier of ``e1``), ``t1_e1_fourfold`` (its barrier up to the
        four-fold state), ``saddle_at_fourfold``, and ``rosettes``: per partner, its
        :meth:`RosetteResult.summary` plus ``t1_e2`` (the T1 barrier of ``e2``; NaN when that
        T1 is refused) and ``error`` for a refused rosette.
    """
    from .transition import T1Path

    mini = minimizer or Minimizer(model, topology="fixed")
    e = tissue.resolve_edge(e1)
    # the reference protocol, as the rosette's own stages are run
    path = T1Path(
        model, K=K, minimizer=mini, warm_start="previous", path_ftol=None, refine_saddle=0
    )
    r1 = path.run(tissue, e)
    out = {
        "e1": e,
        "t1_e1": r1.barrier,
        "t1_e1_fourfold": t1_fourfold_barrier(r1),
        "saddle_at_fourfold": r1.saddle_step == r1.flip_index,
        "rosettes": [],
    }
    rp = RosettePath(model, K=K, minimizer=mini)
    for e2 in partners if partners is not None else rosette_partners(tissue, e):
        rec: dict = {"e2": int(tissue.resolve_edge(e2))}
        try:
            rec["t1_e2"] = path.run(tissue, e2).barrier
        except topo.TopologyError:
            rec["t1_e2"] = np.nan
        try:
            rec.update(rp.run(tissue, e, e2).summary())
        except topo.TopologyError as exc:
            rec["error"] = str(exc)
        out["rosettes"].append(rec)
    return out


def rosette_table(
    tissue: Tissue, model: VertexModel, first_edges: Iterable[int | tuple[int, int]], *, K: int = 20
) -> list[dict]:
    """:func:`compare_rosette` for several first edges, flattened to one row per rosette."""
    rows = []
    for e1 in first_edges:
        try:
            c = compare_rosette(tissue, model, e1, K=K)
        except topo.TopologyError:
            continue
        for r in c["rosettes"]:
            rows.append(
                {
                    "e1": c["e1"],
                    "t1_e1": c["t1_e1"],
                    "t1_e1_fourfold": c["t1_e1_fourfold"],
                    "saddle_at_fourfold": c["saddle_at_fourfold"],
                    **r,
                }
            )
    return rows

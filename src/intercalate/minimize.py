"""`Minimizer`: relax vertex positions to the nearest local minimum, with exact constraints.

Three methods, all written in the package so that every accepted step can be checked for
edges that close:

* ``"lbfgs"`` (default): limited-memory BFGS with a backtracking Armijo line search and a cap
  on the largest vertex displacement per step;
* ``"fire"``: the FIRE damped-dynamics minimiser (Bitzek et al., PRL 97, 170201, 2006);
* ``"newton"``: exact-Hessian Newton (:mod:`intercalate.newton`).

Convergence is declared on the largest force component in the minimiser's coordinates
(``ftol``). A result that did not converge says so (``converged=False`` and ``reason``);
it is never returned silently.

Vanishing edges
---------------
The energy depends on an edge's length, not its square, so it has a kink where an edge closes
and a gradient minimiser stalls there above the true minimum. Edges that reach zero length
(shorter than ``merge_length`` while their tension pulls them shut; a step that would turn
an edge through zero is refused and the line search backs off) are **merged**: their two
vertices become one multi-fold vertex, whose energy is smooth. After convergence every
multi-fold vertex is tested for **splitting**:
for each way of cutting its fan of cells into two arcs, the first-order energy change of
opening a new edge of length ``delta`` in direction ``u`` is::

    dE/d(delta) = T + u . (g_B - g_A) / 2

where ``T`` is the tension of the new edge (the sum of ``dU/dP`` of the two cells that
share it) and ``g_A``, ``g_B`` are the parts of the vertex's energy gradient that go with
the two arcs. The best direction gives ``T - |g_B - g_A| / 2``; if that is negative the
vertex splits along that direction and relaxation goes on, otherwise the merged vertex is a
genuine minimum (a stable four-fold vertex). With ``topology="fixed"`` only splits that
restore an adjacency of the starting tissue are allowed (no neighbour exchange); with
``topology="passive"`` any split is, and a split that makes two new neighbours is a passive
T1 (counted).

Constraints
-----------
:class:`EdgeLength` fixes the length of one edge exactly: its two vertices are replaced by
their midpoint ``m`` and the edge's angle ``phi``, ``x_{a,b} = m -/+ (l/2) (cos phi, sin phi)``,
so the constraint holds to rounding error in every state the minimiser visits. Length zero
means the two vertices are one (four-fold) vertex.

Modules
-------
This module is the minimiser (its options, the loop of stretches, merges, splits and saddle
escapes, the energy evaluation). The working state, its coordinates, merges and splits are
:mod:`intercalate.workstate`; the L-BFGS and FIRE stretches :mod:`intercalate.descent`
(compiled L-BFGS: :mod:`intercalate._lbfgs_numba`), the Newton stretch
:mod:`intercalate.newton`. The state's names are importable from here as before.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import descent, workstate
from . import topology as topo
from .energy import VertexModel, cell_geometry, energy_gradient_geometry
from .presets import METHODS as PRESET_METHODS
from .tissue import Tissue
from .workstate import Coordinates, EdgeLength, Event, State

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Callable, Iterable

__all__ = [
    "EdgeLength",
    "Minimizer",
    "MinimizeResult",
    "ConvergenceError",
    "State",
    "Coordinates",
    "Event",
    "METHODS",
    "select_kernel",
    "in_two_stages",
    "two_stage_minimize",
]

#: The minimisation methods (``"newton"``: :mod:`intercalate.newton`; ``"plbfgs"``: L-BFGS
#: preconditioned by the exact Hessian, :mod:`intercalate.preconditioner`); defined in presets.
METHODS = PRESET_METHODS


class ConvergenceError(RuntimeError):
    """Raised by :meth:`MinimizeResult.raise_if_failed` for a minimisation that failed."""


@dataclass
class MinimizeResult:
    """Outcome of a minimisation.

    Attributes
    ----------
    state : State
        Final working state (vertex ids as during the minimisation).
    energy : float
    max_force : float
        Largest force component in the minimiser's coordinates.
    iterations, evaluations : int
    converged : bool
    reason : str
        Why the minimisation stopped.
    events : list of Event
        Merges (edges that closed) and splits (multi-fold vertices that opened).
    certificate : intercalate.stability.Certificate or None
        Second-order verdict on the final state (None: not tested). With it, ``converged``
        means a certified minimum: saddles are left down their negative direction.
    escapes : int
        Saddles left that way.
    escalated : list of str
        The methods this minimisation handed over to when a stretch ran out of iterations
        (``Minimizer(escalate=...)``), in order; empty if none.
    """

    state: State
    energy: float
    max_force: float
    iterations: int
    evaluations: int
    converged: bool
    reason: str
    events: list = field(default_factory=list)
    certificate: object = None
    escapes: int = 0
    escalated: list = field(default_factory=list)

    @property
    def certified(self) -> bool | None:
        """Whether the final state is a certified minimum (None: not tested)."""
        return None if self.certificate is None else self.certificate.certified

    @property
    def min_eigenvalue(self) -> float:
        """Lowest Hessian eigenvalue without the translations (NaN: not computed)."""
        return np.nan if self.certificate is None else self.certificate.min_eigenvalue

    @property
    def index(self) -> int | None:
        """Number of negative Hessian eigenvalues of the final state (None: not tested)."""
        return None if self.certificate is None else self.certificate.index

    @property
    def passive_t1(self) -> int:
        """Number of splits that made two cells neighbours that were not before."""
        return sum(1 for e in self.events if e.kind == "split" and e.passive_t1)

    @property
    def collapsed_edges(self) -> list[tuple]:
        """Cell pairs of the edges that closed (merged) during the minimisation."""
        return [e.cells for e in self.events if e.kind == "merge"]

    @property
    def multifold_vertices(self) -> int:
        """Number of vertices of the final state shared by more than three cells."""
        deg = topo.vertex_degrees(self.state.cells, len(self.state.x))
        return int(np.count_nonzero(deg > 3))

    @property
    def tissue(self) -> Tissue:
        """The final state as a compact :class:`Tissue`."""
        return self.state.to_tissue()[0]

    def raise_if_failed(self) -> MinimizeResult:
        """This result, or :class:`ConvergenceError` (with ``reason``) if it did not converge."""
        if not self.converged:
            raise ConvergenceError(self.reason)
        return self


class Minimizer:
    """Relax a tissue to the nearest local minimum of a vertex model.

    Parameters
    ----------
    model : VertexModel
    method : {"lbfgs", "fire", "newton", "plbfgs"}, default "lbfgs"
        ``"newton"``: exact-Hessian Newton with sparse factorisations, negative-curvature
        steps at saddles, and the energy rule for sums of squares (:mod:`intercalate.newton`).
        ``"plbfgs"``: L-BFGS whose initial inverse Hessian is a factor of the exact Hessian,
        reused along a path (:mod:`intercalate.preconditioner`).
    ftol : float, default 1e-9
        Converged when the largest force component is below this (energy units per length).
    maxiter : int, default 20000
        Iterations per minimisation stretch (between topological events).
    topology : {"passive", "fixed"}, default "passive"
        Whether a multi-fold vertex may split into a new neighbour pair (a passive T1), or
        only back into an adjacency of the starting tissue.
    merge_length : float, default 1e-6
        An edge shorter than this, pulled shut by its tension, is merged.
    split_tol : float, default 1e-9
        A multi-fold vertex splits when opening lowers the energy at a rate above this.
    max_step : float, default 0.05
        Largest vertex displacement per step.
    max_events : int, default 200
        Give up (not converged) after this many merges and splits.
    kernel : {"auto", "numpy", "numba"}
        Energy/gradient kernel; ``"auto"`` uses numba when it is installed.
    certify : bool, default True
        :meth:`relax` certifies the final state by the Hessian (:mod:`intercalate.stability`)
        and steps down from saddles; :meth:`minimize` does when asked.
    max_escapes : int, default 20
        Saddles a minimisation may leave before it gives up (not converged).
    escalate : sequence of str, default ()
        Methods a minimisation hands over to, in turn, when a stretch runs out of
        ``maxiter`` iterations: the next one continues from where the last stopped (on the
        flat landscapes near the rigidity transition, the preconditioned L-BFGS finishes in
        a few hundred iterations what L-BFGS crawls through). Empty: such a stretch ends the
        minimisation, not converged (the default, and every preset's). The trajectory is
        then another one, and on a flat landscape so may be the minimum it ends in: near
        the rigidity transition a T1 path escalated this way can follow another branch, with
        another barrier, than the same path run by the preconditioned L-BFGS from the start.

    Examples
    --------
    >>> from intercalate.generate import voronoi_tissue
    >>> from intercalate.energy import VertexModel
    >>> res = Minimizer(VertexModel()).relax(voronoi_tissue(16, seed=0))
    >>> res.converged
    True
    """

    def __init__(
        self,
        model: VertexModel,
        method: str = "lbfgs",
        *,
        ftol: float = 1e-9,
        maxiter: int = 20000,
        topology: str = "passive",
        merge_length: float = 1e-6,
        split_tol: float = 1e-9,
        max_step: float = 0.05,
        max_events: int = 200,
        memory: int = 12,
        kernel: str = "auto",
        certify: bool = True,
        max_escapes: int = 20,
        escalate: Sequence[str] = (),
    ):
        if not isinstance(model, VertexModel):
            raise ValueError(f"model must be a VertexModel, got {type(model).__name__}")
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
        escalate = (escalate,) if isinstance(escalate, str) else tuple(escalate)
        for m in escalate:
            if m not in METHODS:
                raise ValueError(f"escalate must name methods ({', '.join(METHODS)}), got {m!r}")
        if topology not in ("passive", "fixed"):
            raise ValueError(f"topology must be 'passive' or 'fixed', got {topology!r}")
        for name, v in (("ftol", ftol), ("merge_length", merge_length), ("max_step", max_step)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be positive, got {v}")
        self.model = model
        self.method = method
        self.ftol = float(ftol)
        self.maxiter = int(maxiter)
        self.topology = topology
        self.merge_length = float(merge_length)
        self.split_tol = float(split_tol)
        self.max_step = float(max_step)
        self.max_events = int(max_events)
        self.memory = int(memory)
        self.kernel_name, self.kernel = select_kernel(kernel)
        self._coeffs = None
        self.certify = bool(certify)
        self.max_escapes = int(max_escapes)
        self.escalate = escalate

    def settings(self) -> dict:
        """The settings that change results (for cache keys and reports)."""
        return {
            "method": self.method,
            "ftol": self.ftol,
            "maxiter": self.maxiter,
            "topology": self.topology,
            "merge_length": self.merge_length,
            "split_tol": self.split_tol,
            "max_step": self.max_step,
            "max_events": self.max_events,
            "memory": self.memory,
            # only when set: the keys of every existing setting stay as they were
            **({"escalate": list(self.escalate)} if self.escalate else {}),
        }

    # ----------------------------------------------------------------- public API
    def relax(
        self, tissue: Tissue, constraint: EdgeLength | None = None, *, two_stage: bool = False
    ) -> MinimizeResult:
        """Relax a tissue; the input is not modified.

        With ``two_stage``, a tissue for which :func:`in_two_stages` holds is relaxed by
        :func:`two_stage_minimize` (both stages counting passive T1s against the start's
        adjacency); otherwise, and by default, by this minimiser alone.

        Returns
        -------
        MinimizeResult
            ``result.tissue`` is the relaxed tissue.
        """
        self.model.check_cells(tissue.n_cells)
        state = State.from_tissue(tissue)
        allowed = topo.adjacency_pairs(state.cells) if self.topology == "fixed" else None
        if two_stage and constraint is None and in_two_stages(self, tissue.n_cells):
            ref = topo.adjacency_pairs(state.cells)
            return two_stage_minimize(
                self, state, allowed_pairs=allowed, reference_pairs=ref, certify=self.certify
            )
        return self.minimize(
            state, constraint=constraint, allowed_pairs=allowed, certify=self.certify
        )

    def minimize(
        self,
        state: State,
        *,
        constraint: EdgeLength | None = None,
        allowed_pairs: set | None = None,
        pinned: Iterable[int] = (),
        protect: Iterable[tuple[int, int]] = (),
        reference_pairs: set | None = None,
        certify: bool | str = False,
    ) -> MinimizeResult:
        """Minimise a working :class:`State` in place.

        Parameters
        ----------
        state : State
            Modified in place (vertex ids are kept; merged vertices become unused).
        constraint : EdgeLength, optional
        allowed_pairs : set of (int, int), optional
            With fixed topology: cell pairs a split may create. ``None`` allows any.
        pinned : iterable of int
            Multi-fold vertices that must stay merged (the T1 point).
        protect : iterable of (int, int)
            Vertex pairs whose edge must not be merged.
        reference_pairs : set, optional
            Adjacency against which a split counts as a passive T1 (default: the state's).
        certify : bool or "inertia", default False
            Certify the final state by the Hessian and step down from saddles
            (:mod:`intercalate.stability`); ``converged`` then means a certified minimum.
            ``"inertia"``: the same verdict from factorisations alone, without
            ``min_eigenvalue`` (cheaper).
        """
        events: list[Event] = []
        pinned = set(int(v) for v in pinned)
        protect = {tuple(sorted(p)) for p in protect}
        if constraint is not None:
            protect.add(tuple(sorted((constraint.a, constraint.b))))
            if constraint.length == 0:
                raise ValueError("a zero-length constraint is a merged vertex: merge it first")
        if reference_pairs is None:
            reference_pairs = topo.adjacency_pairs(state.cells)
        if self.topology == "fixed" and allowed_pairs is None:
            allowed_pairs = set(reference_pairs)
        total_it = 0
        total_ev = 0
        split_history: dict = {}
        reason = ""
        converged = False
        energy = np.nan
        fmax = np.inf
        cert, escapes = None, 0
        method, escalated = self.method, []
        while True:
            coords = _Coords(state, constraint)
            run = {
                "lbfgs": self._lbfgs,
                "fire": self._fire,
                "newton": self._newton,
                "plbfgs": self._plbfgs,
            }[method]
            status, energy, fmax, it, nev, closing = run(state, coords, protect)
            total_it += it
            total_ev += nev
            if status == "event":
                for a, b in closing:
                    ev = self._merge(state, a, b, constraint, pinned, total_it)
                    if isinstance(ev, str):
                        return MinimizeResult(
                            state, energy, fmax, total_it, total_ev, False, ev, events
                        )
                    if ev is not None:
                        events.append(ev)
            elif status == "converged":
                ev = self._try_splits(
                    state,
                    pinned,
                    allowed_pairs,
                    reference_pairs,
                    constraint,
                    total_it,
                    split_history,
                )
                if ev is None and certify:
                    from .stability import certify as certify_state
                    from .stability import escape_saddle

                    cert = certify_state(
                        self, state, coords, energy, pinned, eigenvalue=certify != "inertia"
                    )
                    if cert.kind == "saddle":
                        if escapes < self.max_escapes and escape_saddle(
                            self, state, coords, protect, cert.vector
                        ):
                            escapes += 1
                            continue
                        reason = (
                            f"saddle point (index {cert.index}, lowest eigenvalue "
                            f"{cert.min_eigenvalue:.3g}) that could not be left"
                        )
                        break
                if ev is None:
                    converged = True
                    reason = "converged"
                    break
                events.append(ev)
            elif status == "stalled":
                pair = self._stalled_edge(state, protect)
                if pair is None:
                    reason = (
                        f"line search failed with max force {fmax:.3g} > ftol {self.ftol:.3g}"
                        " and no closing edge to merge"
                    )
                    break
                ev = self._merge(state, pair[0], pair[1], constraint, pinned, total_it)
                if isinstance(ev, str):
                    reason = ev
                    break
                events.append(ev)
            else:
                nxt = [m for m in self.escalate if m != method and m not in escalated]
                if nxt:
                    # the next method goes on from this state (iterations and evaluations
                    # of both count)
                    method = nxt[0]
                    escalated.append(method)
                    continue
                reason = f"no convergence in {self.maxiter} iterations (max force {fmax:.3g})"
                break
            if len(events) > self.max_events:
                reason = (
                    f"more than {self.max_events} topological events: the state keeps "
                    "closing and reopening edges"
                )
                break
        if converged:
            energy, g = self._eval(state.x, state)
            final = _Coords(state, constraint)
            fmax = float(np.max(np.abs(final.pull(g, final.pack(state))), initial=0.0))
        return MinimizeResult(
            state,
            float(energy),
            float(fmax),
            total_it,
            total_ev,
            converged,
            reason,
            events,
            cert,
            escapes,
            escalated,
        )

    # ----------------------------------------------------------------- energy
    def _full(self, x: np.ndarray, state: State):
        """Energy, gradient, edge vectors, lengths, areas, perimeters of positions ``x``."""
        if self.kernel_name == "numba":
            nf = len(state.cells)
            if self._coeffs is None or self._coeffs[0] is not self.model or self._coeffs[1] != nf:
                qf = tuple(
                    np.ascontiguousarray(a, dtype=np.float64) * np.ones(nf)
                    for a in self.model.quadratic_form(nf)
                )
                self._coeffs = (self.model, nf, qf)
            return self.kernel(self._coeffs[2], x, state.corners, state.box)
        return self.kernel(self.model, x, state.corners, state.box)

    def trial(self, z: np.ndarray, coords: Coordinates, x0: np.ndarray, state: State) -> tuple:
        """Evaluate the minimiser's coordinates ``z`` (the step test of every stretch).

        Returns
        -------
        energy, gradient, x, d, length
            ``gradient`` is None (and ``energy`` inf) when the state is not admissible: an
            inverted cell, a zero-length edge or a non-finite energy.
        """
        xx = coords.unpack(z, x0)
        e, g, d, length, area, _ = self._full(xx, state)
        if area.min() <= 0 or length.min() == 0 or not np.isfinite(e):
            return np.inf, None, xx, d, length
        return e, g, xx, d, length

    def _eval(self, x: np.ndarray, state: State):
        """Energy and gradient (shape (V, 2)) of positions ``x`` (shape (V, 2)) of ``state``."""
        r = self._full(x, state)
        return r[0], r[1]

    def _geometry(self, x, state):
        return cell_geometry(x, state.corners, state.box)

    # ----------------------------------------------------------------- stretches
    # The step tests (intercalate.descent) as the methods every stretch calls; the public
    # names are those another module uses (intercalate.newton, intercalate.stability).
    _protect_mask = staticmethod(descent.protect_mask)
    _reverses = staticmethod(descent.reverses)

    def _closing_edges(self, state, d_new, length_new, g, mask):
        """Edges shorter than ``merge_length`` that their tension pulls shut, shortest first."""
        return descent.closing_edges(state, d_new, length_new, g, mask, self.merge_length)

    def full_evaluation(
        self, x: np.ndarray, state: State
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Energy, gradient, edge vectors, lengths, areas, perimeters of positions ``x``.

        Shapes: scalar, (V, 2), (corners, 2), (corners,), (cells,), (cells,).
        """
        return self._full(x, state)

    evaluate = _eval
    protect_mask = _protect_mask
    reverses = _reverses
    closing_edges = _closing_edges

    def _newton(self, state: State, coords: Coordinates, protect):
        from .newton import newton_stretch

        return newton_stretch(self, state, coords, protect)

    def _plbfgs(self, state: State, coords: Coordinates, protect):
        from .preconditioner import plbfgs_stretch

        return plbfgs_stretch(self, state, coords, protect)

    def _lbfgs(self, state: State, coords: Coordinates, protect):
        if self.kernel_name == "numba":
            # the same loop compiled (bitwise the same iterates, tests/test_lbfgs_numba.py)
            from ._lbfgs_numba import numba_lbfgs

            return numba_lbfgs(self, state, coords, protect)
        return self._lbfgs_python(state, coords, protect)

    def _lbfgs_python(self, state: State, coords: Coordinates, protect):
        """The reference L-BFGS stretch (numpy kernel): :func:`.descent.lbfgs_stretch`."""
        return descent.lbfgs_stretch(self, state, coords, protect)

    def _fire(self, state: State, coords: Coordinates, protect):
        return descent.fire_stretch(self, state, coords, protect)

    # ----------------------------------------------------------------- topology
    def _merge(self, state: State, a: int, b: int, constraint, pinned, it):
        return workstate.merge_vertices(state, a, b, constraint, pinned, it)

    def merge(self, state: State, a: int, b: int, *, iteration: int = 0) -> Event | None:
        """Merge the edge ``a-b`` of ``state`` into one vertex at its midpoint, in place.

        The public form of the step the minimiser takes when an edge closes (used by the
        dynamics). Returns the merge ``Event``, or ``None`` if ``a-b`` is no longer an
        edge; raises :class:`~intercalate.topology.TopologyError` if it cannot be merged.
        """
        ev = self._merge(state, a, b, None, set(), iteration)
        if isinstance(ev, str):
            raise topo.TopologyError(ev)
        return ev

    def open_vertex(
        self, state: State, reference_pairs: set, *, iteration: int = 0
    ) -> Event | None:
        """Split one multi-fold vertex whose opening lowers the energy, in place.

        The same test and opening the minimiser applies after convergence
        (:meth:`split_rates`, then an energy check at ``100`` and ``10`` merge lengths).
        Returns the split ``Event`` (``passive_t1`` against ``reference_pairs``) or
        ``None`` if no multi-fold vertex wants to open.
        """
        return self._try_splits(state, set(), None, reference_pairs, None, iteration)

    def split_rates(
        self, state: State, v: int
    ) -> list[tuple[float, tuple[int, int], np.ndarray | None]]:
        """For each way of splitting multi-fold vertex ``v``: (rate, pair, direction).

        ``rate = T - |g_B - g_A| / 2`` is the first-order energy change per length of
        opening (most negative first); see :func:`intercalate.workstate.split_rates`.
        """
        return self._split_rates(state, v)

    def _split_rates(self, state: State, v: int, constraint: EdgeLength | None = None):
        return workstate.split_rates(self, state, v, constraint)

    def split(
        self,
        state: State,
        v: int,
        pair: tuple[int, int],
        u: np.ndarray,
        delta: float,
        keep_with: int | None = None,
    ) -> int:
        """Split multi-fold vertex ``v`` along ``u``: :func:`intercalate.workstate.split_vertex`."""
        return workstate.split_vertex(state, v, pair, u, delta, keep_with)

    def _try_splits(
        self, state, pinned, allowed_pairs, reference_pairs, constraint, it, history=None
    ):
        return workstate.try_splits(
            self, state, pinned, allowed_pairs, reference_pairs, constraint, it, history
        )

    def _stalled_edge(self, state: State, protect, stall_length: float = 0.05):
        return workstate.stalled_edge(self, state, protect, stall_length)


_Coords = Coordinates  # the historical private name


def select_kernel(name: str) -> tuple[str, Callable[..., tuple]]:
    """The energy kernel for ``name``: ``(resolved name, function)``.

    Parameters
    ----------
    name : {"auto", "numpy", "numba"}
        ``"auto"`` is numba when it is installed, else numpy.

    Returns
    -------
    str, callable
        ``"numpy"`` or ``"numba"``, and the energy/gradient/geometry kernel.
    """
    if name == "numpy":
        return "numpy", energy_gradient_geometry
    if name in ("auto", "numba"):
        try:
            from ._kernels import numba_energy_gradient_geometry
        except ImportError:
            if name == "numba":
                raise ValueError(
                    "kernel='numba' needs numba installed (pip install numba)"
                ) from None
            return "numpy", energy_gradient_geometry
        return "numba", numba_energy_gradient_geometry
    raise ValueError(f"kernel must be 'auto', 'numpy' or 'numba', got {name!r}")


_select_kernel = select_kernel  # the historical private name


def in_two_stages(mini: Minimizer, n_cells: int) -> bool:
    """Whether a free relaxation by ``mini`` of ``n_cells`` cells runs in two stages.

    L-BFGS (the presets' method) of a tissue of more than
    :data:`~intercalate.presets.TWO_STAGE_CELLS` cells, to a tolerance below
    :data:`~intercalate.presets.TWO_STAGE_FORCE` (:func:`two_stage_minimize`).

    Parameters
    ----------
    mini : Minimizer
    n_cells : int

    Returns
    -------
    bool
    """
    from .presets import TWO_STAGE_CELLS, TWO_STAGE_FORCE

    return mini.method == "lbfgs" and n_cells > TWO_STAGE_CELLS and mini.ftol < TWO_STAGE_FORCE


def two_stage_minimize(
    mini: Minimizer, state: State, *, certify: bool | str = False, **kwargs: Any
) -> MinimizeResult:
    """L-BFGS down to :data:`~intercalate.presets.TWO_STAGE_FORCE`, then the preconditioned
    L-BFGS to ``mini.ftol``: :meth:`Minimizer.minimize` in two stages.

    L-BFGS is cheap while the forces are large (and does the topological events); near the
    minimum its iterations grow with N, where the preconditioned L-BFGS needs a handful. The
    result counts the iterations, evaluations and events of both; it is the first stage's if
    that did not converge. ``reference_pairs`` should be given, so that both stages count
    passive T1s against the same adjacency.

    Parameters
    ----------
    mini : Minimizer
        Its ``ftol`` is the final tolerance.
    state : State
        Modified in place.
    certify : bool or "inertia"
        Certify the final state (the second stage's).
    **kwargs
        The other options of :meth:`Minimizer.minimize`, for both stages.

    Returns
    -------
    MinimizeResult

    Examples
    --------
    >>> from intercalate.generate import voronoi_tissue
    >>> from intercalate.energy import VertexModel
    >>> st = State.from_tissue(voronoi_tissue(16, seed=0))
    >>> ref = topo.adjacency_pairs(st.cells)
    >>> res = two_stage_minimize(Minimizer(VertexModel()), st, reference_pairs=ref)
    >>> res.converged, res.max_force < 1e-9
    (True, True)
    """
    import copy

    from .presets import TWO_STAGE_FORCE

    first = copy.copy(mini)
    first.ftol = max(TWO_STAGE_FORCE, mini.ftol)
    r1 = first.minimize(state, **kwargs)
    if not r1.converged:
        return r1
    second = copy.copy(mini)
    second.method = "plbfgs"
    r2 = second.minimize(state, certify=certify, **kwargs)
    r2.iterations += r1.iterations
    r2.evaluations += r1.evaluations
    r2.events[:0] = r1.events
    return r2

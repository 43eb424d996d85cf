"""`Minimizer`: relax vertex positions to the nearest local minimum, with exact constraints.

Two algorithms are provided, both written here so that every accepted step can be checked
for edges that close:

* ``"lbfgs"`` (default): limited-memory BFGS with a backtracking Armijo line search and a cap
  on the largest vertex displacement per step;
* ``"fire"``: the FIRE damped-dynamics minimiser (Bitzek et al., PRL 97, 170201, 2006).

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
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import topology as topo
from .energy import VertexModel, cell_geometry, energy_gradient_geometry
from .geometry import minimum_image, segments_intersect
from .presets import METHODS as PRESET_METHODS
from .tissue import Tissue

__all__ = [
    "EdgeLength",
    "Minimizer",
    "MinimizeResult",
    "ConvergenceError",
    "State",
    "Coordinates",
    "METHODS",
]

#: The minimisation methods (``"newton"``: :mod:`intercalate.newton`; ``"plbfgs"``: L-BFGS
#: preconditioned by the exact Hessian, :mod:`intercalate.preconditioner`); defined in presets.
METHODS = PRESET_METHODS


class ConvergenceError(RuntimeError):
    """Raised by :meth:`MinimizeResult.raise_if_failed` for a minimisation that failed."""


@dataclass(frozen=True)
class EdgeLength:
    """Holonomic constraint: the edge between vertices ``a`` and ``b`` has length ``length``."""

    a: int
    b: int
    length: float

    def __post_init__(self):
        if not np.isfinite(self.length) or self.length < 0:
            raise ValueError(
                f"a constrained edge length must be finite and >= 0, got {self.length}"
            )
        if self.a == self.b:
            raise ValueError("a constrained edge needs two different vertices")


@dataclass
class Event:
    """A topological event during a minimisation."""

    kind: str  # "merge" or "split"
    cells: tuple  # merge: the two cells that shared the closed edge; split: the new pair
    vertex: int
    passive_t1: bool = False
    iteration: int = 0


class State:
    """Mutable working copy of a tissue for the minimiser (vertices may be unused).

    Attributes
    ----------
    x : ndarray, shape (V, 2)
    cells : list of int arrays
    box : ndarray, shape (2,)
    frozen : frozenset of int
        Vertices every minimisation of this state holds where they are (default none; e.g.
        the tissue outside a neighbourhood, :mod:`intercalate.locality`).
    """

    def __init__(self, x, cells, box):
        self.x = np.array(x, dtype=float)
        self.cells = [np.asarray(c, dtype=np.int64) for c in cells]
        self.box = np.asarray(box, dtype=float)
        self.frozen: frozenset = frozenset()
        self._corners = None
        self._live = None

    @classmethod
    def from_tissue(cls, tissue: Tissue) -> State:
        return cls(tissue.vertices, tissue.cells, tissue.box)

    def copy(self) -> State:
        out = State(self.x.copy(), [c.copy() for c in self.cells], self.box.copy())
        # the same cells: share the (never modified) corner arrays and live vertices
        out._corners, out._live = self._corners, self._live
        out.frozen = self.frozen
        return out

    @property
    def corners(self):
        if self._corners is None:
            self._corners = topo.corner_arrays(self.cells)
        return self._corners

    def set_cells(self, cells) -> None:
        self.cells = cells
        self._corners = None
        self._live = None

    def live(self) -> np.ndarray:
        """Ids of the vertices used by some cell, increasing (a read-only array)."""
        n = len(self.x)
        if self._live is None or self._live[0] != n:
            cv = self.corners[0]
            live = np.flatnonzero(np.bincount(cv, minlength=n) > 0) if n else cv[:0]
            live.setflags(write=False)
            self._live = (n, live)
        return self._live[1]

    def to_tissue(self, validate: bool = True) -> tuple[Tissue, np.ndarray]:
        """Compact into a :class:`Tissue`; also returns the old index of each kept vertex."""
        cells, keep = topo.compact(self.cells, len(self.x))
        return Tissue(self.x[keep], cells, self.box, validate=validate), keep

    def edge_vector(self, a: int, b: int) -> np.ndarray:
        return minimum_image(self.x[b] - self.x[a], self.box)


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
        deg = topo.vertex_degrees(self.state.cells, len(self.state.x))
        return int(np.count_nonzero(deg > 3))

    @property
    def tissue(self) -> Tissue:
        """The final state as a compact :class:`Tissue`."""
        return self.state.to_tissue()[0]

    def raise_if_failed(self) -> MinimizeResult:
        if not self.converged:
            raise ConvergenceError(self.reason)
        return self


class Coordinates:
    """Map between full vertex coordinates and the minimiser's coordinates ``z``.

    ``z`` holds the free vertices' positions (live vertices in increasing order, without the
    constrained and frozen ones), then, for an :class:`EdgeLength` constraint of positive
    length, the edge's midpoint ``m`` and ``h * phi`` (its angle, scaled by ``h``).
    """

    def __init__(self, state: State, constraint: EdgeLength | None, frozen=()):
        live = state.live()
        self.constraint = constraint
        self.frozen = set(int(v) for v in frozen) | set(getattr(state, "frozen", ()))
        drop = set(self.frozen)
        if constraint is not None and constraint.length > 0:
            a, b = constraint.a, constraint.b
            drop.update((int(a), int(b)))
            d = state.edge_vector(a, b)
            self.phi0 = float(np.arctan2(d[1], d[0]))
            self.h = max(0.5 * constraint.length, 1e-3)
        # the live vertices in increasing order, without the constrained and frozen ones
        n = len(state.x)
        drop = [v for v in drop if 0 <= v < n]
        if drop:
            keep = np.zeros(n, dtype=bool)
            keep[live] = True
            keep[drop] = False
            live = np.flatnonzero(keep)
        self.free = np.ascontiguousarray(live, dtype=np.int64)
        self.nfree = len(self.free)

    def pack(self, state: State) -> np.ndarray:
        z = state.x[self.free].ravel()
        c = self.constraint
        if c is not None and c.length > 0:
            d = state.edge_vector(c.a, c.b)
            m = state.x[c.a] + 0.5 * d
            phi = np.arctan2(d[1], d[0])
            phi = self.phi0 + (phi - self.phi0 + np.pi) % (2 * np.pi) - np.pi
            z = np.concatenate([z, m, [self.h * phi]])
        return z

    def unpack(self, z: np.ndarray, x: np.ndarray) -> np.ndarray:
        x = x.copy()
        n = 2 * self.nfree
        x[self.free] = z[:n].reshape(-1, 2)
        c = self.constraint
        if c is not None and c.length > 0:
            m = z[n : n + 2]
            phi = z[n + 2] / self.h
            u = np.array([np.cos(phi), np.sin(phi)])
            x[c.a] = m - 0.5 * c.length * u
            x[c.b] = m + 0.5 * c.length * u
        return x

    def pull(self, g: np.ndarray, z: np.ndarray) -> np.ndarray:
        gz = g[self.free].ravel()
        c = self.constraint
        if c is not None and c.length > 0:
            n = 2 * self.nfree
            phi = z[n + 2] / self.h
            perp = np.array([-np.sin(phi), np.cos(phi)])
            gm = g[c.a] + g[c.b]
            gs = 0.5 * c.length * np.dot(g[c.b] - g[c.a], perp) / self.h
            gz = np.concatenate([gz, gm, [gs]])
        return gz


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
    ):
        if not isinstance(model, VertexModel):
            raise ValueError(f"model must be a VertexModel, got {type(model).__name__}")
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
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
        self.kernel_name, self.kernel = _select_kernel(kernel)
        self._coeffs = None
        self.certify = bool(certify)
        self.max_escapes = int(max_escapes)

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
        }

    # ----------------------------------------------------------------- public API
    def relax(self, tissue: Tissue, constraint: EdgeLength | None = None) -> MinimizeResult:
        """Relax a tissue; the input is not modified.

        Returns
        -------
        MinimizeResult
            ``result.tissue`` is the relaxed tissue.
        """
        self.model.check_cells(tissue.n_cells)
        state = State.from_tissue(tissue)
        allowed = topo.adjacency_pairs(state.cells) if self.topology == "fixed" else None
        return self.minimize(
            state, constraint=constraint, allowed_pairs=allowed, certify=self.certify
        )

    def minimize(
        self,
        state: State,
        *,
        constraint: EdgeLength | None = None,
        allowed_pairs: set | None = None,
        pinned=(),
        protect=(),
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
        while True:
            coords = _Coords(state, constraint)
            run = {
                "lbfgs": self._lbfgs,
                "fire": self._fire,
                "newton": self._newton,
                "plbfgs": self._plbfgs,
            }[self.method]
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

    def trial(self, z: np.ndarray, coords, x0: np.ndarray, state: State):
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
        r = self._full(x, state)
        return r[0], r[1]

    def _geometry(self, x, state):
        return cell_geometry(x, state.corners, state.box)

    # ----------------------------------------------------------------- algorithms
    @staticmethod
    def _protect_mask(state, protect) -> np.ndarray:
        """Corners whose outgoing edge is protected (never merged, may turn freely)."""
        cv, _, cn, _, _ = state.corners
        mask = np.zeros(len(cv), dtype=bool)
        if protect:
            a, b = cv, cv[cn]
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            for p, q in protect:
                mask |= (lo == p) & (hi == q)
        return mask

    @staticmethod
    def _reverses(d_old, d_new, mask) -> bool:
        """Whether an unprotected edge turned through zero length during a step.

        Such a step is refused (the line search backs off), so an edge approaches its kink
        continuously and closes only by ``_closing_edges``.
        """
        dot = np.einsum("ij,ij->i", d_old, d_new)
        return bool(np.any((dot <= 0) & ~mask))

    def _closing_edges(self, state, d_new, length_new, g, mask):
        """Edges shorter than ``merge_length`` that their tension pulls shut, shortest first."""
        cv, _, cn, _, _ = state.corners
        cand = np.flatnonzero((length_new < self.merge_length) & ~mask)
        out = []
        seen = set()
        for k in cand:
            a, b = int(cv[k]), int(cv[cn[k]])
            key = (min(a, b), max(a, b))
            if key in seen:
                continue
            seen.add(key)
            t = d_new[k] / max(length_new[k], 1e-300)
            pull = 0.5 * np.dot(g[b] - g[a], t)
            if pull > 0:
                out.append((length_new[k], key))
        out.sort()
        return [k for _, k in out]

    # public names of the pieces a stretch in another module uses (intercalate.newton)
    full_evaluation = _full
    protect_mask = _protect_mask
    reverses = _reverses
    closing_edges = _closing_edges

    def _newton(self, state: State, coords: _Coords, protect):
        from .newton import newton_stretch

        return newton_stretch(self, state, coords, protect)

    def _plbfgs(self, state: State, coords: _Coords, protect):
        from .preconditioner import plbfgs_stretch

        return plbfgs_stretch(self, state, coords, protect)

    def _lbfgs(self, state: State, coords: _Coords, protect):
        if self.kernel_name == "numba":
            # the same loop compiled (bitwise the same iterates, tests/test_lbfgs_numba.py)
            from ._lbfgs_numba import numba_lbfgs

            return numba_lbfgs(self, state, coords, protect)
        return self._lbfgs_python(state, coords, protect)

    def _lbfgs_python(self, state: State, coords: _Coords, protect):
        """The reference L-BFGS stretch (numpy kernel)."""
        x0 = state.x
        z = coords.pack(state)
        nev = 0
        mask = self._protect_mask(state, protect)

        def fg(zz):
            nonlocal nev
            nev += 1
            return self.trial(zz, coords, x0, state)

        f, g, x, d, length = fg(z)
        if g is None:
            return "stalled", f, np.inf, 0, nev, []
        gz = coords.pull(g, z)
        s_hist, y_hist, rho = [], [], []
        it = 0
        fmax = float(np.max(np.abs(gz), initial=0.0))
        while True:
            if fmax < self.ftol:
                state.x = x
                return "converged", f, fmax, it, nev, []
            if it >= self.maxiter:
                state.x = x
                return "maxiter", f, fmax, it, nev, []
            q = gz.copy()
            alphas = []
            for s_, y_, r_ in zip(reversed(s_hist), reversed(y_hist), reversed(rho), strict=True):
                a_ = r_ * np.dot(s_, q)
                alphas.append(a_)
                q -= a_ * y_
            if s_hist:
                q *= np.dot(s_hist[-1], y_hist[-1]) / np.dot(y_hist[-1], y_hist[-1])
            for (s_, y_, r_), a_ in zip(
                zip(s_hist, y_hist, rho, strict=True), reversed(alphas), strict=True
            ):
                b_ = r_ * np.dot(y_, q)
                q += (a_ - b_) * s_
            p = -q
            slope = np.dot(p, gz)
            if not slope < 0:
                s_hist, y_hist, rho = [], [], []
                p = -gz
                slope = -np.dot(gz, gz)
            pmax = np.max(np.abs(p))
            step = min(1.0, self.max_step / pmax) if pmax > 0 else 1.0
            if not s_hist:
                step = min(step, self.max_step / max(pmax, 1e-300))
            accepted = False
            for _ in range(40):
                zn = z + step * p
                fn, gn, xn, dn, ln = fg(zn)
                if gn is not None and not self._reverses(d, dn, mask):
                    if fn <= f + 1e-4 * step * slope:
                        accepted = True
                        break
                    # Near the minimum the energy change drops below rounding error:
                    # accept on the approximate Wolfe conditions (Hager & Zhang 2005).
                    if fn <= f + 1e-13 * (abs(f) + 1.0):
                        dphi = np.dot(coords.pull(gn, zn), p)
                        if 0.9 * slope <= dphi <= -0.8 * slope:
                            accepted = True
                            break
                step *= 0.5
            it += 1
            if not accepted:
                if s_hist:
                    s_hist, y_hist, rho = [], [], []
                    continue
                state.x = x
                return "stalled", f, fmax, it, nev, []
            gzn = coords.pull(gn, zn)
            sk = zn - z
            yk = gzn - gz
            sy = np.dot(sk, yk)
            if sy > 1e-16 * np.dot(sk, sk) ** 0.5 * np.dot(yk, yk) ** 0.5 and sy > 0:
                s_hist.append(sk)
                y_hist.append(yk)
                rho.append(1.0 / sy)
                if len(s_hist) > self.memory:
                    s_hist.pop(0)
                    y_hist.pop(0)
                    rho.pop(0)
            closing = self._closing_edges(state, dn, ln, gn, mask)
            z, f, g, gz, x, d = zn, fn, gn, gzn, xn, dn
            fmax = float(np.max(np.abs(gz)))
            if closing:
                state.x = x
                return "event", f, fmax, it, nev, closing

    def _fire(self, state: State, coords: _Coords, protect):
        x0 = state.x
        mask = self._protect_mask(state, protect)
        z = coords.pack(state)
        v = np.zeros_like(z)
        dt, dt_max = 0.02, 0.2
        alpha, n_pos = 0.1, 0
        nev = 0
        xx = coords.unpack(z, x0)
        f, g, d, length, _, _ = self._full(xx, state)
        nev += 1
        gz = coords.pull(g, z)
        fmax = float(np.max(np.abs(gz), initial=0.0))
        for it in range(self.maxiter):
            if fmax < self.ftol:
                state.x = xx
                return "converged", f, fmax, it, nev, []
            force = -gz
            power = np.dot(force, v)
            if power > 0:
                fn = np.linalg.norm(force)
                vn = np.linalg.norm(v)
                v = (1 - alpha) * v + alpha * vn * force / max(fn, 1e-300)
                n_pos += 1
                if n_pos > 5:
                    dt = min(dt * 1.1, dt_max)
                    alpha *= 0.99
            else:
                n_pos = 0
                dt *= 0.5
                alpha = 0.1
                z = z - 0.5 * dt * v
                v[:] = 0
            v = v + dt * force
            dz = dt * v
            dmax = np.max(np.abs(dz))
            if dmax > self.max_step:
                dz *= self.max_step / dmax
            zn = z + dz
            xn = coords.unpack(zn, x0)
            fn_, gn, dn, ln, area, _ = self._full(xn, state)
            nev += 1
            if (
                area.min() <= 0
                or ln.min() == 0
                or not np.isfinite(fn_)
                or self._reverses(d, dn, mask)
            ):
                v[:] = 0
                dt *= 0.5
                if dt < 1e-12:
                    state.x = xx
                    return "stalled", f, fmax, it, nev, []
                continue
            gzn = coords.pull(gn, zn)
            closing = self._closing_edges(state, dn, ln, gn, mask)
            z, xx, f, g, gz, d = zn, xn, fn_, gn, gzn, dn
            fmax = float(np.max(np.abs(gz)))
            if closing:
                state.x = xx
                return "event", f, fmax, it + 1, nev, closing
        state.x = xx
        return "maxiter", f, fmax, self.maxiter, nev, []

    # ----------------------------------------------------------------- topology
    def _merge(self, state: State, a: int, b: int, constraint, pinned, it):
        """Merge vertices ``a`` and ``b`` (survivor keeps constraint/pinned identity)."""
        if constraint is not None and b in (constraint.a, constraint.b):
            a, b = b, a
        if b in pinned:
            a, b = b, a
        if a in pinned and b in pinned:
            return "two pinned vertices met"
        with_a = [c for c, verts in enumerate(state.cells) if a in verts]
        with_b = [c for c, verts in enumerate(state.cells) if b in verts]
        shared = tuple(sorted(set(with_a) & set(with_b)))
        if len(shared) != 2:
            return None  # no longer an edge (an earlier merge in this batch changed it)
        try:
            cells = topo.merge_edge(state.cells, a, b)
        except topo.TopologyError as exc:
            return f"edge between cells {shared} closed but cannot be merged: {exc}"
        d = state.edge_vector(a, b)
        state.x[a] = state.x[a] + 0.5 * d
        state.set_cells(cells)
        return Event("merge", shared, a, iteration=it)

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

    def open_vertex(self, state: State, reference_pairs: set, *, iteration: int = 0):
        """Split one multi-fold vertex whose opening lowers the energy, in place.

        The same test and opening the minimiser applies after convergence
        (:meth:`split_rates`, then an energy check at ``100`` and ``10`` merge lengths).
        Returns the split ``Event`` (``passive_t1`` against ``reference_pairs``) or
        ``None`` if no multi-fold vertex wants to open.
        """
        return self._try_splits(state, set(), None, reference_pairs, None, iteration)

    def split_rates(self, state: State, v: int):
        """For each way of splitting multi-fold vertex ``v``: (rate, pair, direction).

        ``rate = T - |g_B - g_A| / 2`` is the first-order energy change per length of
        opening (most negative first); see the module docstring.
        """
        return self._split_rates(state, v)

    def _split_rates(self, state: State, v: int, constraint: EdgeLength | None = None):
        """For each way of splitting vertex ``v``: (rate, pair, direction A->B).

        If ``v`` is an end of a constrained edge, the constraint's reaction force (the
        Lagrange multiplier times the constraint gradient) goes with the half that keeps
        the constrained edge.
        """
        _, length, area, perim = self._geometry(state.x, state)
        _, ua, up = self.model.coefficients(area, perim)
        fan = topo.ring(state.cells, v, _cells_at(state, v))
        order = [c for c, _, _ in fan]
        reaction, w_cell = None, None
        if constraint is not None and v in (constraint.a, constraint.b) and constraint.length > 0:
            w = constraint.b if v == constraint.a else constraint.a
            _, g = self._eval(state.x, state)
            t = state.edge_vector(v, w)
            t = t / np.linalg.norm(t)
            mu = 0.5 * (np.dot(g[v], t) - np.dot(g[w], t))
            reaction = -mu * t
            w_cell = next((c for c, prv, _ in fan if prv == w), None)
        parts = {}
        for c, prv, nxt in fan:
            din = state.edge_vector(prv, v)
            dout = state.edge_vector(v, nxt)
            gin = 0.5 * ua[c] * np.array([din[1], -din[0]]) + up[c] * din / np.linalg.norm(din)
            gout = 0.5 * ua[c] * np.array([dout[1], -dout[0]]) - up[c] * dout / np.linalg.norm(dout)
            parts[c] = (gin, gout)
        n = len(order)
        out = []
        for p, q in topo.split_options(order):
            i, j = order.index(p), order.index(q)
            arc_x = [order[(i + k) % n] for k in range(1, (j - i) % n)]
            arc_y = [order[(j + k) % n] for k in range(1, (i - j) % n)]
            ga = sum((parts[c][0] + parts[c][1] for c in arc_x), np.zeros(2))
            gb = sum((parts[c][0] + parts[c][1] for c in arc_y), np.zeros(2))
            ga = ga + parts[p][0] + parts[q][1]
            gb = gb + parts[p][1] + parts[q][0]
            if reaction is not None:
                if w_cell in arc_x or w_cell == p:
                    ga = ga + reaction
                else:
                    gb = gb + reaction
            dvec = 0.5 * (gb - ga)
            nd = np.linalg.norm(dvec)
            tension = up[p] + up[q]
            u = -dvec / nd if nd > 0 else None
            out.append((tension - nd, (p, q), u))
        out.sort(key=lambda r: r[0])
        return out

    def split(
        self, state: State, v: int, pair, u, delta: float, keep_with: int | None = None
    ) -> int:
        """Split multi-fold vertex ``v`` along ``u`` into ``v`` and a new vertex.

        The new edge (shared by ``pair``) has length ``delta``; ``v`` moves to
        ``x - delta*u/2`` and the new vertex sits at ``x + delta*u/2``.

        ``keep_with``: a vertex that must stay joined to ``v`` by an edge (the other end of a
        constrained edge); if the split would give that edge to the new vertex, the two
        halves swap ids.

        Returns
        -------
        int
            Id of the new vertex.

        Raises
        ------
        TopologyError
            If the split is not allowed or leaves crossing edges.
        """
        nb = len(state.x)
        cells = topo.split_vertex(state.cells, v, nb, pair)
        x = state.x[v].copy()
        newx = np.vstack([state.x, x + 0.5 * delta * u])
        newx[v] = x - 0.5 * delta * u
        if keep_with is not None and not _joined(cells, v, keep_with):
            swap = np.arange(nb + 1)
            swap[v], swap[nb] = nb, v
            cells = [swap[c] for c in cells]
            newx[[v, nb]] = newx[[nb, v]]
        old_x, old_cells = state.x, state.cells
        state.x = newx
        state.set_cells(cells)
        if not self._split_valid(state, v, len(newx) - 1):
            state.x = old_x
            state.set_cells(old_cells)
            raise topo.TopologyError("the split leaves crossing edges")
        return len(newx) - 1

    def _split_valid(self, state: State, a: int, b: int) -> bool:
        """Local check that the edges at ``a`` and ``b`` do not cross and no cell inverts."""
        _, _, area, _ = self._geometry(state.x, state)
        if np.any(area <= 0):
            return False
        # the edges at a or b, cell by cell and corner by corner (from the corner arrays)
        cv, _, cn, _, _ = state.corners
        u_, w_ = cv, cv[cn]
        at = (u_ == a) | (u_ == b) | (w_ == a) | (w_ == b)
        segs = list(zip(u_[at].tolist(), w_[at].tolist(), strict=True))
        base = state.x[a]
        pts = {v: base + minimum_image(state.x[v] - base, state.box) for s in segs for v in s}
        uniq = {tuple(sorted(s)) for s in segs}
        lst = list(uniq)
        for i in range(len(lst)):
            for j in range(i + 1, len(lst)):
                s1, s2 = lst[i], lst[j]
                if set(s1) & set(s2):
                    continue
                if segments_intersect(pts[s1[0]], pts[s1[1]], pts[s2[0]], pts[s2[1]]):
                    return False
        return True

    def _try_splits(
        self, state, pinned, allowed_pairs, reference_pairs, constraint, it, history=None
    ):
        deg = topo.vertex_degrees(state.cells, len(state.x))
        e0 = None
        history = {} if history is None else history
        for v in np.flatnonzero(deg > 3):
            v = int(v)
            if v in pinned:
                continue
            for rate, pair, u in self._split_rates(state, v, constraint):
                if rate >= -self.split_tol or u is None:
                    break
                key = (min(pair), max(pair))
                if allowed_pairs is not None and key not in allowed_pairs:
                    continue
                # Hysteresis: an edge that was opened and closed again twice in this
                # minimisation reopens only if the energy falls at 100 merge lengths.
                cycling = history.get(key, 0) >= 2
                if e0 is None:
                    e0 = self._eval(state.x, state)[0]
                # Open by 100 and 10 merge lengths only: if the energy does not fall even at
                # 10 * merge_length, the optimal opening is shorter than that, the merged
                # vertex is the minimum to within |rate| * 10 * merge_length, and a shorter
                # opening would only be pulled shut again (a merge/split cycle).
                delta = 100.0 * self.merge_length
                while delta > (100.0 if cycling else 10.0) * self.merge_length * 0.99:
                    saved = (state.x.copy(), [c.copy() for c in state.cells])
                    keep = None
                    if constraint is not None and v in (constraint.a, constraint.b):
                        keep = constraint.b if v == constraint.a else constraint.a
                    try:
                        nb = self.split(state, v, pair, u, delta, keep_with=keep)
                    except topo.TopologyError:
                        delta *= 0.1
                        continue
                    e1 = self._eval(state.x, state)[0]
                    if e1 < e0:
                        history[key] = history.get(key, 0) + 1
                        passive = key not in reference_pairs
                        return Event("split", key, v, passive_t1=passive, iteration=it)
                    state.x, cells = saved
                    state.set_cells(cells)
                    delta *= 0.1
                    del nb
        return None

    def _stalled_edge(self, state: State, protect, stall_length: float = 0.05):
        """The shortest edge below ``stall_length`` that its tension pulls shut, if any."""
        cv, _, cn, _, _ = state.corners
        d, length, _, _ = self._geometry(state.x, state)
        _, g = self._eval(state.x, state)
        best = None
        for k in np.argsort(length):
            if length[k] >= stall_length:
                break
            a, b = int(cv[k]), int(cv[cn[k]])
            key = (min(a, b), max(a, b))
            if key in protect:
                continue
            t = d[k] / length[k]
            if 0.5 * np.dot(g[b] - g[a], t) > 0:
                best = key
                break
        return best


_Coords = Coordinates  # the historical private name


def _cells_at(state: State, v: int) -> list[int]:
    """The cells that contain vertex ``v``, in increasing order (from the corner arrays)."""
    cv, cc, _, _, _ = state.corners
    return np.unique(cc[cv == v]).tolist()


def _select_kernel(name: str):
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


def _joined(cells, a: int, b: int) -> bool:
    """Whether vertices ``a`` and ``b`` are consecutive in some cell."""
    for verts in cells:
        n = len(verts)
        idx = np.flatnonzero(verts == a)
        if len(idx):
            i = int(idx[0])
            if verts[(i + 1) % n] == b or verts[i - 1] == b:
                return True
    return False

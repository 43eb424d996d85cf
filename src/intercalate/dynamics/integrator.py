"""Overdamped Brownian and active dynamics of the vertex model on the periodic box.

Equations of motion (Euler-Maruyama, fixed step ``dt``)::

    dx_v/dt = -mu * grad_v U + v0 * nbar_v + sqrt(2 * mu * T) * xi_v(t)
    dtheta_c/dt = sqrt(2 * Dr) * eta_c(t)

``xi`` and ``eta`` are independent unit white noises. ``nbar_v`` is the **mean** of the
polarity vectors ``n_c = (cos theta_c, sin theta_c)`` of the cells that meet at vertex ``v``
(the usual active-vertex-model choice, e.g. Bi, Sussman, Schwarz & Manning PRX 2016 use it
for the self-propelled Voronoi model; here it is applied vertex by vertex). ``v0 = 0`` is the
Brownian model, and the same random numbers drive the positions whatever ``v0`` and ``Dr``
are (polarities have their own stream).

Topology changes are the minimiser's (:class:`intercalate.minimize.Minimizer`):

* an edge that closes in a step (shorter than ``merge_length`` or turned through zero) is
  **merged** into one multi-fold vertex at its midpoint (:meth:`Minimizer.merge`);
* after every step, each multi-fold vertex is offered the minimiser's split test
  (:meth:`Minimizer.open_vertex`: the first-order opening rate ``T_edge - |g_B - g_A|/2`` of
  every way to cut its fan, and an energy check at the opening length ``split_length``); it
  opens along the direction the forces choose, either back into the old pair or into a new
  one. The test uses the potential forces only: noise and self-propulsion move a multi-fold
  vertex as one, and reach the split through the forces they change.

A **T1** is recorded (against the first topology in which every vertex is three-fold)
when a cell pair that did not share an edge starts sharing one and the pair across it (two
cells that each touch both) stopped sharing one: lost pair, gained pair, time and step. A
multi-fold vertex that opens back into its old pair is no T1.

Stability: a step that inverts a cell, gives a non-finite energy, or moves a vertex by more
than ``max_drift`` through its drift is refused. With ``adaptive=False`` the run stops with a
:class:`DynamicsError` naming the step, the cause and the remedy; with ``adaptive=True`` the
step is done as two half steps whose Wiener increments are drawn as a Brownian bridge
conditioned on the full step's increment (so the noise path is the same one, refined), down
to ``dt / 2**max_halvings``.

Reproducibility: three ``numpy.random.Generator`` (PCG64) streams spawned from
``SeedSequence(seed)`` (positions, polarities, bridge refinements). Noise is drawn in blocks
and consumed step by step, so a run cut into pieces, checkpointed and resumed
(:mod:`intercalate.dynamics.store`) follows the same trajectory bit for bit.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .. import topology as topo
from ..energy import VertexModel
from ..minimize import Minimizer, State
from ..tissue import Tissue
from . import kernels as K

if TYPE_CHECKING:
    from .store import TrajectoryStore

__all__ = ["DynamicsSettings", "Dynamics", "DynamicsError", "T1Event", "SampleBuffer"]

NOISE_BLOCK_STEPS = 256


class DynamicsError(RuntimeError):
    """A dynamics run that cannot go on (unstable step, impossible topology change)."""


@dataclass(frozen=True)
class DynamicsSettings:
    """Everything that changes a trajectory (JSON-serialisable, for checkpoints and caches).

    Parameters
    ----------
    T : float
        Temperature, energy units (``K_A A0**2``). ``0`` is deterministic gradient flow.
    mu : float
        Vertex mobility (length**2 per energy per time); time is in units of ``1/(mu K_A A0)``
        when ``mu = 1``.
    dt : float
        Time step.
    v0 : float
        Self-propulsion speed (length per time); ``0`` is Brownian.
    Dr : float
        Rotational diffusion constant of the polarities (1/time).
    seed : int
        Seed of the random streams.
    adaptive : bool
        Halve a refused step (Brownian bridge) instead of stopping.
    max_halvings : int
        Deepest halving before giving up.
    merge_length : float
        An edge shorter than this after a step is merged.
    split_length : float
        Length of the new edge when a multi-fold vertex opens (energy checked).
    max_drift : float
        Largest vertex displacement through the drift in one step.
    sample_every : int
        Steps between recorded samples (cell centres, energy, shape).
    """

    T: float = 0.0
    mu: float = 1.0
    dt: float = 0.01
    v0: float = 0.0
    Dr: float = 1.0
    seed: int = 0
    adaptive: bool = False
    max_halvings: int = 12
    merge_length: float = 1e-6
    split_length: float = 1e-4
    max_drift: float = 0.05
    sample_every: int = 10

    def __post_init__(self):
        for name in ("T", "v0", "Dr"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        for name in ("mu", "dt", "merge_length", "split_length", "max_drift"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if self.split_length <= self.merge_length:
            raise ValueError(
                f"split_length ({self.split_length}) must exceed merge_length "
                f"({self.merge_length}), or a new edge would merge at once"
            )
        if int(self.sample_every) < 1:
            raise ValueError(f"sample_every must be >= 1, got {self.sample_every!r}")
        if int(self.seed) < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed!r}")

    def to_json(self) -> str:
        """The settings as a JSON object with sorted keys (what :meth:`from_json` reads)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> DynamicsSettings:
        """Settings from the JSON text of :meth:`to_json` (checked like any other).

        Parameters
        ----------
        text : str
            A JSON object with one entry per field.

        Returns
        -------
        DynamicsSettings
        """
        return cls(**json.loads(text))


@dataclass(frozen=True)
class T1Event:
    """A neighbour exchange: ``lost`` stopped sharing an edge, ``gained`` started."""

    step: int
    t: float
    lost: tuple
    gained: tuple


@dataclass
class _Topo:
    """Arrays the kernel needs for one topology."""

    cv: np.ndarray
    cc: np.ndarray
    cn: np.ndarray
    cp: np.ndarray
    off: np.ndarray
    inv_deg: np.ndarray
    multifold: bool


@dataclass
class SampleBuffer:
    """Samples recorded since the last flush (lists, one entry per sample)."""

    step: list = field(default_factory=list)
    t: list = field(default_factory=list)
    centres: list = field(default_factory=list)
    energy: list = field(default_factory=list)
    shape: list = field(default_factory=list)


class Dynamics:
    """Integrate the overdamped vertex model from a tissue.

    Parameters
    ----------
    model : VertexModel
    tissue : Tissue
        Starting state (not modified).
    settings : DynamicsSettings, optional
        Or give its fields as keywords.

    Attributes
    ----------
    step : int
        Steps taken.
    t : float
        Time, ``step * dt`` (a step refined by halving still counts as one step of ``dt``).
    t1_events : list of T1Event
    merges, splits : int
        Topological events so far (merges and openings of multi-fold vertices).

    Examples
    --------
    >>> from intercalate.generate import voronoi_tissue
    >>> from intercalate.energy import VertexModel
    >>> sim = Dynamics(VertexModel(), voronoi_tissue(16, seed=1), T=1e-3, dt=0.01, seed=2)
    >>> sim.run(200)
    >>> sim.step, sim.tissue.n_cells
    (200, 16)
    """

    def __init__(
        self,
        model: VertexModel,
        tissue: Tissue,
        settings: DynamicsSettings | None = None,
        **kw,
    ):
        if not isinstance(model, VertexModel):
            raise ValueError(f"model must be a VertexModel, got {type(model).__name__}")
        if settings is None:
            settings = DynamicsSettings(**kw)
        elif kw:
            raise ValueError("give either settings or keyword settings, not both")
        model.check_cells(tissue.n_cells)
        self.model = model
        self.settings = s = settings
        self.state = State(tissue.vertices.copy(), [c.copy() for c in tissue.cells], tissue.box)
        self.helper = Minimizer(model, merge_length=s.split_length / 100.0)
        seeds = np.random.SeedSequence(int(s.seed)).spawn(3)
        self.rng_x, self.rng_th, self.rng_bridge = (
            np.random.Generator(np.random.PCG64(q)) for q in seeds
        )
        n = tissue.n_cells
        self.theta = self.rng_th.uniform(0.0, 2.0 * np.pi, n)
        self.noise_x = np.zeros(0)
        self.noise_th = np.zeros(0)
        self.pos_x = 0
        self.pos_th = 0
        self.step = 0
        self.t = 0.0
        self.merges = 0
        self.splits = 0
        self.refined_steps = 0
        self.t1_events: list[T1Event] = []
        # T1s are counted against the first topology with every vertex three-fold
        deg = topo.vertex_degrees(self.state.cells, len(self.state.x))
        self.reference_pairs = topo.adjacency_pairs(self.state.cells) if deg.max() <= 3 else None
        coeffs = model.quadratic_form(n)
        self.coeffs = tuple(np.ascontiguousarray(np.asarray(a, float) * np.ones(n)) for a in coeffs)
        self._topo: _Topo | None = None
        self.energy = float("nan")
        centres, _, _ = self._centres_shapes()
        self.centres_last = centres
        self.centres_unwrapped = centres.copy()
        self.samples = SampleBuffer()
        self.energy = self._energy()
        self._record()

    # ----------------------------------------------------------------- properties
    @property
    def tissue(self) -> Tissue:
        """The current state as a compact :class:`Tissue` (vertices wrapped into the box)."""
        cells, keep = topo.compact(self.state.cells, len(self.state.x))
        x = self.state.x[keep]
        return Tissue(np.mod(x, self.state.box), cells, self.state.box)

    @property
    def n_cells(self) -> int:
        """Number of cells of the current state."""
        return len(self.state.cells)

    # ----------------------------------------------------------------- kernels
    def _arrays(self) -> _Topo:
        if self._topo is None:
            cv, cc, cn, cp, off = self.state.corners
            nv = len(self.state.x)
            deg = np.bincount(cv, minlength=nv)
            inv = np.where(deg > 0, 1.0 / np.maximum(deg, 1), 0.0)
            self._topo = _Topo(
                *(np.ascontiguousarray(a, dtype=np.int64) for a in (cv, cc, cn, cp, off)),
                inv_deg=inv,
                multifold=bool(np.any(deg > 3)),
            )
        return self._topo

    def _energy(self) -> float:
        a = self._arrays()
        e, _ = K.energy_gradient(
            self.state.x, a.cv, a.cc, a.cn, a.cp, a.off, self.state.box, *self.coeffs
        )
        return float(e)

    def _centres_shapes(self):
        a = self._arrays()
        return K.centres_shapes(self.state.x, a.cv, a.cn, a.off, self.state.box)

    def _refill(self) -> None:
        nv, nf = len(self.state.x), self.n_cells
        if self.pos_x + 2 * nv > len(self.noise_x):
            tail = self.noise_x[self.pos_x :]
            more = self.rng_x.standard_normal(2 * nv * NOISE_BLOCK_STEPS)
            self.noise_x = np.concatenate([tail, more])
            self.pos_x = 0
        if self.pos_th + nf > len(self.noise_th):
            tail = self.noise_th[self.pos_th :]
            more = self.rng_th.standard_normal(nf * NOISE_BLOCK_STEPS)
            self.noise_th = np.concatenate([tail, more])
            self.pos_th = 0

    # ----------------------------------------------------------------- running
    def run(
        self, n_steps: int, *, stop_on_t1: bool = False, store: TrajectoryStore | None = None
    ) -> None:
        """Advance by ``n_steps`` steps (fewer if ``stop_on_t1`` and a T1 happens).

        Parameters
        ----------
        n_steps : int
        stop_on_t1 : bool
            Return right after the step that completed the first new T1.
        store : intercalate.dynamics.store.TrajectoryStore, optional
            Streams samples to disk and checkpoints (see there).

        Raises
        ------
        DynamicsError
            If a step is unstable (and ``adaptive`` is off or halving fails) or an edge
            closes that cannot merge (a triangle would lose a side: T2, not modelled).
        """
        if int(n_steps) < 0:
            raise ValueError(f"n_steps must be >= 0, got {n_steps}")
        s = self.settings
        target = self.step + int(n_steps)
        amp_x = float(np.sqrt(2.0 * s.mu * s.T * s.dt))
        amp_th = float(np.sqrt(2.0 * s.Dr * s.dt))
        n_t1 = len(self.t1_events)
        try:
            while self.step < target:
                a = self._arrays()
                to_sample = s.sample_every - self.step % s.sample_every
                chunk = min(target - self.step, to_sample)
                if a.multifold:
                    chunk = 1
                nc = len(a.cv)
                flags = np.zeros(nc, dtype=np.int8)
                status, k, px, pth, e, bad = K.run_steps(
                    self.state.x,
                    self.theta,
                    a.cv,
                    a.cc,
                    a.cn,
                    a.cp,
                    a.off,
                    self.state.box,
                    *self.coeffs,
                    a.inv_deg,
                    float(s.mu),
                    float(s.dt),
                    amp_x,
                    float(s.v0),
                    amp_th,
                    self.noise_x,
                    self.pos_x,
                    self.noise_th,
                    self.pos_th,
                    int(chunk),
                    float(s.merge_length),
                    float(s.max_drift),
                    flags,
                )
                self.pos_x, self.pos_th = int(px), int(pth)
                self.step += int(k)
                self.t = self.step * s.dt
                self.energy = float(e)
                if status == K.NOISE:
                    self._refill()
                    continue
                changed = False
                if status == K.UNSTABLE:
                    changed = self._refine(bad, amp_th)
                elif status == K.EVENT:
                    self._merge(flags)
                    changed = True
                if self._arrays().multifold:
                    changed |= self._open()
                if changed:
                    self._compact()
                    self.energy = self._energy()
                if self.step % s.sample_every == 0:
                    self._record()
                    if store is not None:
                        store.sampled(self)
                if stop_on_t1 and len(self.t1_events) > n_t1:
                    break
        except KeyboardInterrupt:
            if store is not None:
                store.checkpoint(self)
            raise
        if store is not None:
            store.checkpoint(self)

    def _refine(self, bad: int, amp_th: float) -> bool:
        """The refused step: stop, or do it as Brownian-bridge half steps.

        Returns whether an edge closed (and was merged) in the refined step.
        """
        s = self.settings
        if bad >= 0:
            what = f"cell {bad} would invert (area <= 0)"
        elif bad == -1:
            what = "the energy would become non-finite"
        else:
            what = f"vertex {-2 - bad} would move by more than max_drift = {s.max_drift} by drift"
        if not s.adaptive:
            raise DynamicsError(
                f"step {self.step} (t = {self.t:.6g}): {what}; dt = {s.dt} is too large for this "
                "state: lower dt or pass adaptive=True"
            )
        nv = len(self.state.x)
        self._refill()
        xi = self.noise_x[self.pos_x : self.pos_x + 2 * nv].reshape(nv, 2)
        w = np.sqrt(s.dt) * xi
        x0 = self.state.x.copy()
        a = self._arrays()
        d0 = _edge_vectors(x0, a, self.state.box)
        ok = self._substep(x0, w, s.dt, 1)
        if ok is None:
            raise DynamicsError(
                f"step {self.step} (t = {self.t:.6g}): {what}, and halving the step "
                f"{s.max_halvings} times did not help: lower dt"
            )
        self.state.x = ok
        self.pos_x += 2 * nv
        nf = self.n_cells
        self.theta += amp_th * self.noise_th[self.pos_th : self.pos_th + nf]
        self.pos_th += nf
        self.step += 1
        self.t = self.step * s.dt
        self.refined_steps += 1
        d1 = _edge_vectors(self.state.x, a, self.state.box)
        ln = np.hypot(d1[:, 0], d1[:, 1])
        flags = ((ln < s.merge_length) | (np.einsum("ij,ij->i", d0, d1) <= 0)).astype(np.int8)
        self.energy = self._energy()
        if flags.any():
            self._merge(flags)
            return True
        return False

    def _substep(self, x, w, h, depth):
        """Positions after time ``h`` with Wiener increment ``w`` (V, 2), or ``None``."""
        s = self.settings
        a = self._arrays()
        _, g = K.energy_gradient(x, a.cv, a.cc, a.cn, a.cp, a.off, self.state.box, *self.coeffs)
        drift = -s.mu * g
        if s.v0 != 0.0:
            n = np.column_stack([np.cos(self.theta), np.sin(self.theta)])
            drift = drift + s.v0 * a.inv_deg[:, None] * _vertex_sum(a, n, len(x))
        xn = x + h * drift + np.sqrt(2.0 * s.mu * s.T) * w
        e, _ = K.energy_gradient(xn, a.cv, a.cc, a.cn, a.cp, a.off, self.state.box, *self.coeffs)
        _, _, area, _ = _geometry(xn, a, self.state.box)
        good = np.isfinite(e) and area.min() > 0 and np.max(np.abs(h * drift)) <= s.max_drift
        if good:
            return xn
        if depth > s.max_halvings:
            return None
        eta = self.rng_bridge.standard_normal(w.shape)
        w1 = 0.5 * w + 0.5 * np.sqrt(h) * eta
        x1 = self._substep(x, w1, 0.5 * h, depth + 1)
        if x1 is None:
            return None
        return self._substep(x1, w - w1, 0.5 * h, depth + 1)

    # ----------------------------------------------------------------- topology
    def close_edge(self, pair: Sequence[int]) -> None:
        """Merge the edge shared by the cell ``pair`` into a multi-fold vertex now.

        Starts a neighbour exchange by hand (the next steps open the vertex the way the
        forces choose). Raises ``ValueError`` if the two cells share no edge.
        """
        i, j = (int(c) for c in pair)
        a = self._arrays()
        for k in range(len(a.cv)):
            if a.cc[k] == i:
                u, v = int(a.cv[k]), int(a.cv[a.cn[k]])
                if any(a.cc[q] == j and a.cv[a.cn[q]] == u for q in np.flatnonzero(a.cv == v)):
                    flags = np.zeros(len(a.cv), dtype=np.int8)
                    flags[k] = 1
                    self._merge(flags)
                    self._compact()
                    self.energy = self._energy()
                    return
        raise ValueError(f"cells {i} and {j} share no edge")

    def _local(self, verts) -> tuple[list[int], State]:
        """The cells at ``verts`` and a working state of just those (same vertex ids)."""
        cv, cc = self.state.corners[0], self.state.corners[1]
        ids = np.unique(cc[np.isin(cv, verts)]).tolist()
        return ids, State(self.state.x, [self.state.cells[c] for c in ids], self.state.box)

    def _put_back(self, ids, sub: State) -> None:
        cells = list(self.state.cells)
        for c, verts in zip(ids, sub.cells, strict=True):
            cells[c] = verts
        self.state.x = sub.x
        self.state.set_cells(cells)
        self._topo = None

    def _merge(self, flags: np.ndarray) -> None:
        """Merge every edge flagged by the kernel (shortest first), as the minimiser does.

        The minimiser's merge acts on the cells at the edge only (a local working state), so
        the cost does not grow with the tissue.
        """
        a = self._arrays()
        corners = np.flatnonzero(flags)
        d = _edge_vectors(self.state.x, a, self.state.box)
        ln = np.hypot(d[:, 0], d[:, 1])
        order = corners[np.argsort(ln[corners], kind="stable")]
        keys = []
        for k in order:
            u, v = int(a.cv[k]), int(a.cv[a.cn[k]])
            key = (min(u, v), max(u, v))
            if key not in keys:
                keys.append(key)
        for key in keys:
            ids, sub = self._local(list(key))
            try:
                ev = self.helper.merge(sub, key[0], key[1], iteration=self.step)
            except topo.TopologyError as exc:
                raise DynamicsError(f"step {self.step} (t = {self.t:.6g}): {exc}") from None
            if ev is not None:
                self.merges += 1
                self._put_back(ids, sub)
        self._topo = None

    def _open(self) -> bool:
        """Offer every multi-fold vertex the minimiser's split test; True if one opened."""
        opened = False
        deg = topo.vertex_degrees(self.state.cells, len(self.state.x))
        for v in np.flatnonzero(deg > 3).tolist():
            for _ in range(8):  # a rosette may open in several steps
                ids, sub = self._local([v])
                if len(ids) < 4:
                    break
                ev = self.helper.open_vertex(sub, set(), iteration=self.step)
                if ev is None:
                    break
                self.splits += 1
                opened = True
                self._put_back(ids, sub)
                self._count_t1(ids, tuple(ids[c] for c in ev.cells))  # sub-state cell ids
        if opened:
            self._topo = None
        return opened

    def _compact(self) -> None:
        cells, keep = topo.compact(self.state.cells, len(self.state.x))
        if len(keep) != len(self.state.x):
            self.state = State(self.state.x[keep], cells, self.state.box)
        self._topo = None
        if self.reference_pairs is None and not self._arrays().multifold:
            self.reference_pairs = topo.adjacency_pairs(self.state.cells)

    def _count_t1(self, fan, pair) -> None:
        """After a split that gave ``pair`` an edge: a T1 if the pair is new.

        The lost pair is the reference pair among the split vertex's cells, disjoint from
        ``pair``, that no longer shares an edge.
        """
        ref = self.reference_pairs
        pair = (min(pair), max(pair))
        if ref is None or pair in ref:
            return
        lost = (-1, -1)
        for i in fan:
            for j in fan:
                if i < j and (i, j) in ref and not {i, j} & set(pair):
                    if not topo.cells_share_edge(self.state.cells, i, j):
                        lost = (i, j)
                        break
            if lost[0] >= 0:
                break
        ref.discard(lost)
        ref.add(pair)
        self.t1_events.append(T1Event(self.step, self.t, lost, pair))

    # ----------------------------------------------------------------- samples
    def _record(self) -> None:
        centres, area, perim = self._centres_shapes()
        step = centres - self.centres_last
        step -= self.state.box * np.round(step / self.state.box)
        self.centres_unwrapped = self.centres_unwrapped + step
        self.centres_last = centres
        sm = self.samples
        sm.step.append(self.step)
        sm.t.append(self.t)
        sm.centres.append(self.centres_unwrapped.copy())
        sm.energy.append(self.energy)
        sm.shape.append(perim / np.sqrt(area))

    def take_samples(self) -> dict:
        """The samples recorded since the last call, as arrays (and forget them).

        Returns
        -------
        dict
            ``step`` (n,), ``t`` (n,), ``centres`` (n, F, 2) unwrapped cell centroids,
            ``energy`` (n,), ``shape`` (n, F) shape indices ``p / sqrt(a)``.
        """
        sm = self.samples
        out = {
            "step": np.asarray(sm.step, dtype=np.int64),
            "t": np.asarray(sm.t, dtype=float),
            "centres": np.asarray(sm.centres, dtype=float).reshape(-1, self.n_cells, 2),
            "energy": np.asarray(sm.energy, dtype=float),
            "shape": np.asarray(sm.shape, dtype=float).reshape(-1, self.n_cells),
        }
        self.samples = SampleBuffer()
        return out

    def t1_array(self) -> np.ndarray:
        """T1 events as an int/float table: columns step, t, lost_i, lost_j, gained_k, gained_l."""
        if not self.t1_events:
            return np.zeros((0, 6))
        return np.array([[e.step, e.t, *e.lost, *e.gained] for e in self.t1_events], dtype=float)


def _edge_vectors(x, a: _Topo, box) -> np.ndarray:
    d = x[a.cv[a.cn]] - x[a.cv]
    return d - box * np.round(d / box)


def _geometry(x, a: _Topo, box):
    from ..energy import cell_geometry

    return cell_geometry(x, (a.cv, a.cc, a.cn, a.cp, a.off), box)


def _vertex_sum(a: _Topo, per_cell: np.ndarray, nv: int) -> np.ndarray:
    out = np.zeros((nv, 2))
    np.add.at(out, a.cv, per_cell[a.cc])
    return out

"""Stream a dynamics run to disk and resume it bit for bit.

A run directory holds::

    checkpoint.npz          the whole integrator state (positions, topology, polarities,
                            random-generator states and unused noise, T1 table, counters)
    samples_000000.npz ...  the recorded samples, in order (step, t, unwrapped centres,
                            energy, shape indices); each written once, never rewritten

Only ``.npz`` of plain numeric and string arrays (``allow_pickle=False`` throughout). The
checkpoint is written to a temporary file and renamed, so an interrupted write leaves the
previous one intact; a ``KeyboardInterrupt`` during :meth:`Dynamics.run` writes one before
it propagates.

Examples
--------
>>> import tempfile
>>> from intercalate.generate import voronoi_tissue
>>> from intercalate.energy import VertexModel
>>> from intercalate.dynamics import Dynamics
>>> d = tempfile.mkdtemp()
>>> m = VertexModel()
>>> sim = Dynamics(m, voronoi_tissue(16, seed=1), T=1e-3, seed=3)
>>> store = TrajectoryStore(d)
>>> sim.run(100, store=store)
>>> again = resume(d, m)
>>> again.step
100
>>> load_samples(d)["t"].shape
(11,)
"""

from __future__ import annotations

import glob
import json
import os

import numpy as np

from ..energy import VertexModel
from ..minimize import Minimizer, State
from .integrator import Dynamics, DynamicsSettings, SampleBuffer, T1Event

__all__ = ["TrajectoryStore", "resume", "load_samples", "load_t1"]

CHECKPOINT = "checkpoint.npz"


class TrajectoryStore:
    """Write samples in chunks and checkpoint after each chunk.

    Parameters
    ----------
    path : str or path-like
        Run directory (created).
    flush_every : int, default 100
        Samples per chunk file (a checkpoint follows each chunk).
    """

    def __init__(self, path, flush_every: int = 100):
        if int(flush_every) < 1:
            raise ValueError(f"flush_every must be >= 1, got {flush_every}")
        self.path = os.fspath(path)
        os.makedirs(self.path, exist_ok=True)
        self.flush_every = int(flush_every)
        self.n_chunks = len(glob.glob(os.path.join(self.path, "samples_*.npz")))

    def sampled(self, sim: Dynamics) -> None:
        """Called by :meth:`Dynamics.run` after each sample."""
        if len(sim.samples.step) >= self.flush_every:
            self.checkpoint(sim)

    def checkpoint(self, sim: Dynamics) -> str:
        """Write the pending samples as a chunk, then the checkpoint; returns its path."""
        if sim.samples.step:
            chunk = sim.take_samples()
            name = os.path.join(self.path, f"samples_{self.n_chunks:06d}.npz")
            _atomic_savez(name, **chunk)
            self.n_chunks += 1
        name = os.path.join(self.path, CHECKPOINT)
        _atomic_savez(name, **_state_arrays(sim))
        return name


def _atomic_savez(name: str, **arrays) -> None:
    tmp = name + ".tmp.npz"
    np.savez(tmp, **arrays)
    os.replace(tmp, name)


def _state_arrays(sim: Dynamics) -> dict:
    cells = sim.state.cells
    pairs = np.array(sorted(sim.reference_pairs), dtype=np.int64).reshape(-1, 2)
    rng = [g.bit_generator.state for g in (sim.rng_x, sim.rng_th, sim.rng_bridge)]
    return {
        "settings": np.array(sim.settings.to_json()),
        "rng": np.array(json.dumps(rng)),
        "x": sim.state.x,
        "box": sim.state.box,
        "cell_sizes": np.array([len(c) for c in cells], dtype=np.int64),
        "cell_vertices": np.concatenate(cells).astype(np.int64),
        "theta": sim.theta,
        "noise_x": sim.noise_x[sim.pos_x :],
        "noise_th": sim.noise_th[sim.pos_th :],
        "counters": np.array([sim.step, sim.merges, sim.splits, sim.refined_steps], dtype=np.int64),
        "t": np.array(sim.t),
        "energy": np.array(sim.energy),
        "t1": sim.t1_array(),
        "reference_pairs": pairs,
        "centres_last": sim.centres_last,
        "centres_unwrapped": sim.centres_unwrapped,
        "coeffs": np.array(sim.coeffs),
    }


def resume(path: str | os.PathLike[str], model: VertexModel) -> Dynamics:
    """The run in ``path`` as it was at its last checkpoint.

    Parameters
    ----------
    path : str or path-like
        A run directory written by :class:`TrajectoryStore`.
    model : VertexModel
        The run's model (checked against the coefficients stored with the run).

    Raises
    ------
    FileNotFoundError
        If there is no checkpoint in ``path``.
    ValueError
        If ``model`` is not the model the run used.
    """
    name = os.path.join(os.fspath(path), CHECKPOINT)
    if not os.path.exists(name):
        raise FileNotFoundError(f"no dynamics checkpoint in {os.fspath(path)!r}")
    with np.load(name, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    sizes = data["cell_sizes"]
    cells = np.split(data["cell_vertices"], np.cumsum(sizes)[:-1])
    n = len(cells)
    coeffs = tuple(
        np.ascontiguousarray(np.asarray(a, float) * np.ones(n)) for a in model.quadratic_form(n)
    )
    if not np.array_equal(np.array(coeffs), data["coeffs"]):
        raise ValueError(f"the model given is not the one the run in {os.fspath(path)!r} used")
    settings = DynamicsSettings.from_json(str(data["settings"]))
    sim = Dynamics.__new__(Dynamics)
    sim.model = model
    sim.settings = settings
    sim.state = State(data["x"], [np.asarray(c, dtype=np.int64) for c in cells], data["box"])
    sim.helper = Minimizer(model, merge_length=settings.split_length / 100.0)
    gens = []
    for st in json.loads(str(data["rng"])):
        bg = np.random.PCG64()
        bg.state = st
        gens.append(np.random.Generator(bg))
    sim.rng_x, sim.rng_th, sim.rng_bridge = gens
    sim.theta = data["theta"].copy()
    sim.noise_x = data["noise_x"].copy()
    sim.noise_th = data["noise_th"].copy()
    sim.pos_x = 0
    sim.pos_th = 0
    sim.step, sim.merges, sim.splits, sim.refined_steps = (int(v) for v in data["counters"])
    sim.t = float(data["t"])
    sim.energy = float(data["energy"])
    sim.t1_events = [
        T1Event(int(r[0]), float(r[1]), (int(r[2]), int(r[3])), (int(r[4]), int(r[5])))
        for r in data["t1"]
    ]
    sim.reference_pairs = {(int(a), int(b)) for a, b in data["reference_pairs"]}
    sim.coeffs = coeffs
    sim._topo = None
    sim.centres_last = data["centres_last"].copy()
    sim.centres_unwrapped = data["centres_unwrapped"].copy()
    sim.samples = SampleBuffer()
    return sim


def load_samples(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """All samples of a run directory, concatenated (see :meth:`Dynamics.take_samples`)."""
    files = sorted(glob.glob(os.path.join(os.fspath(path), "samples_*.npz")))
    if not files:
        raise FileNotFoundError(f"no dynamics samples in {os.fspath(path)!r}")
    parts = []
    for f in files:
        with np.load(f, allow_pickle=False) as z:
            parts.append({k: z[k] for k in z.files})
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def load_t1(path: str | os.PathLike[str]) -> np.ndarray:
    """The T1 table of a run's last checkpoint: step, t, lost_i, lost_j, gained_k, gained_l."""
    name = os.path.join(os.fspath(path), CHECKPOINT)
    with np.load(name, allow_pickle=False) as z:
        return z["t1"].copy()

"""The energy trace of a T1 path as CSV (one row per snapshot), with a JSON summary beside it.

Columns: ``step, signed_length, energy, delta_energy, phase, file``. ``delta_energy`` is
``energy - U_A``; ``phase`` is ``A`` (the start), ``shrink``, ``fourfold`` (the merged vertex)
or ``grow``; ``file`` is the snapshot's ``.vtu`` (relative to the CSV), empty when none.

The scalars of the path (``U_A``, ``U_C``, ``barrier``, ``barrier_length``,
``protocol_barrier``, ``protocol_length``, ``flip_index``, ``saddle_step``, ``L``, the roles)
go to ``<stem>.json`` beside the CSV, so the CSV stays a plain table any program reads.

Functions
---------
write(path, trace)   an :class:`EnergyTrace` (or a ``T1Result``) to CSV (+ JSON summary)
read(path) -> EnergyTrace
"""

from __future__ import annotations

import csv as _csv
import json
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Iterable

    from ..transition import T1Result

__all__ = ["EnergyTrace", "write", "read", "summary_path"]

COLUMNS = ("step", "signed_length", "energy", "delta_energy", "phase", "file")


@dataclass
class EnergyTrace:
    """Energy along a T1 path.

    Attributes
    ----------
    signed_length, energy : ndarray (S,)
    step : ndarray of int (S,)
    phase : list of str
    files : list of str
        Snapshot file of each row (relative to the CSV; ``""`` when none).
    summary : dict
        Path scalars (``barrier``, ``barrier_length``, ``u_a``, ``flip_index`` ...), may be empty.
    """

    signed_length: np.ndarray
    energy: np.ndarray
    step: np.ndarray | None = None
    phase: list = field(default_factory=list)
    files: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)

    def __post_init__(self):
        self.signed_length = np.asarray(self.signed_length, dtype=float).reshape(-1)
        self.energy = np.asarray(self.energy, dtype=float).reshape(-1)
        n = len(self.energy)
        if len(self.signed_length) != n:
            raise ValueError("signed_length and energy must have the same length")
        if self.step is None:
            self.step = np.arange(n, dtype=np.int64)
        self.step = np.asarray(self.step, dtype=np.int64).reshape(-1)
        if not self.phase:
            self.phase = _phases(self.signed_length, self.summary.get("flip_index"))
        if not self.files:
            self.files = [""] * n

    def __len__(self) -> int:
        return len(self.energy)

    @property
    def u_a(self) -> float:
        """Energy of state A, ``U_A`` (from the summary, else the first row's)."""
        return float(self.summary.get("u_a", self.energy[0]))

    @property
    def delta_energy(self) -> np.ndarray:
        """Energy of each row minus ``U_A``, shape (S,)."""
        return self.energy - self.u_a

    @property
    def barrier(self) -> float:
        """The saddle barrier (from the summary), else ``max(E) - U_A``."""
        b = self.summary.get("barrier")
        return float(b) if b is not None else float(np.max(self.delta_energy))

    @property
    def barrier_length(self) -> float:
        """Signed length at the barrier (from the summary), else at the highest energy."""
        b = self.summary.get("barrier_length")
        if b is not None:
            return float(b)
        return float(self.signed_length[int(np.argmax(self.energy))])

    @property
    def barrier_index(self) -> int:
        """Row of the barrier (the highest energy at ``barrier_length``)."""
        d = np.abs(self.signed_length - self.barrier_length)
        cand = np.flatnonzero(d <= 1e-12 + d.min())
        return int(cand[np.argmax(self.energy[cand])])

    @property
    def flip_index(self) -> int:
        """Row of the four-fold state (from the summary), else the first with length >= 0."""
        f = self.summary.get("flip_index")
        if f is not None:
            return int(f)
        z = np.flatnonzero(self.signed_length >= 0)
        return int(z[0]) if len(z) else len(self) - 1

    @classmethod
    def from_result(cls, result: T1Result, files: Iterable[str] | None = None) -> EnergyTrace:
        """The trace of a :class:`~intercalate.transition_run.T1Result`."""
        return cls(
            result.lengths,
            result.energies,
            np.arange(len(result.energies)),
            files=list(files) if files is not None else [],
            summary=result_summary(result),
        )


def result_summary(result: T1Result) -> dict:
    """JSON-ready scalars of a T1Result."""

    def f(x):
        return None if x is None else float(x)

    return {
        "u_a": f(result.u_a),
        "u_c": f(result.u_c),
        "barrier": f(result.barrier),
        "barrier_length": f(result.barrier_length),
        "protocol_barrier": f(result.protocol_barrier),
        "protocol_length": f(result.protocol_length),
        "flip_index": int(result.flip_index),
        "saddle_step": None if result.saddle_step is None else int(result.saddle_step),
        "L": f(result.L),
        "c_stable": bool(result.c_stable),
        "converged": bool(result.converged),
        "roles": {k: int(v) for k, v in result.roles.items()},
        "z": {k: int(v) for k, v in result.z.items()},
        "q_s": int(result.q_s),
        "n_states": len(result.energies),
    }


def _phases(lengths: np.ndarray, flip_index=None) -> list:
    n = len(lengths)
    if flip_index is None:
        z = np.flatnonzero(lengths >= 0)
        flip_index = int(z[0]) if len(z) else n - 1
    out = []
    for i in range(n):
        if i == flip_index:
            out.append("fourfold")
        elif i == 0:
            out.append("A")
        elif i < flip_index:
            out.append("shrink")
        else:
            out.append("grow")
    return out


def summary_path(path: str | os.PathLike[str]) -> str:
    """The JSON summary beside a trace CSV: ``x_energy.csv`` -> ``x_energy.json``."""
    root, _ = os.path.splitext(os.fspath(path))
    return root + ".json"


def write(path: str | os.PathLike[str], trace: EnergyTrace | T1Result) -> str:
    """Write a trace (an :class:`EnergyTrace` or a ``T1Result``) to CSV; returns the path."""
    if not isinstance(trace, EnergyTrace):
        trace = EnergyTrace.from_result(trace)
    path = os.fspath(path)
    d = trace.delta_energy
    with open(path, "w", newline="") as fh:
        w = _csv.writer(fh)
        w.writerow(COLUMNS)
        for i in range(len(trace)):
            w.writerow(
                [
                    int(trace.step[i]),
                    repr(float(trace.signed_length[i])),
                    repr(float(trace.energy[i])),
                    repr(float(d[i])),
                    trace.phase[i],
                    trace.files[i],
                ]
            )
    if trace.summary:
        with open(summary_path(path), "w") as fh:
            json.dump(trace.summary, fh, indent=1, sort_keys=True)
    return path


def read(path: str | os.PathLike[str]) -> EnergyTrace:
    """Read a trace CSV (and its JSON summary when it is there)."""
    path = os.fspath(path)
    with open(path, newline="") as fh:
        rows = list(_csv.DictReader(fh))
    if not rows or "energy" not in rows[0] or "signed_length" not in rows[0]:
        raise ValueError(f"{path}: not an energy trace (needs signed_length and energy columns)")
    summary = {}
    sp = summary_path(path)
    if os.path.exists(sp):
        with open(sp) as fh:
            summary = json.load(fh)
    return EnergyTrace(
        signed_length=[float(r["signed_length"]) for r in rows],
        energy=[float(r["energy"]) for r in rows],
        step=[int(r["step"]) for r in rows] if "step" in rows[0] else None,
        phase=[r.get("phase", "") for r in rows] if "phase" in rows[0] else [],
        files=[r.get("file", "") for r in rows] if "file" in rows[0] else [],
        summary=summary,
    )

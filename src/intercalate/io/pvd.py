"""A whole T1 path as a ParaView time series: ``.vtu`` snapshots plus a ``.pvd`` collection.

``write(path, result, model)`` writes, for ``path = out/t1.pvd`` (or a directory ``out/``,
which gets ``t1.pvd``)::

    out/t1.pvd              the collection (open this in ParaView)
    out/t1_0000.vtu ...     one snapshot per state of the path, in order
    out/t1_final.vtu        state C, the relaxed end (not part of the time series)
    out/t1_energy.csv       the energy trace (intercalate.io.csv)
    out/t1_energy.json      the path's scalars: barrier, U_A, flip index, roles ...

The collection's time is the signed edge length (``time="length"``, negative before the
flip, increasing along the path) or the step index (``time="step"``). Every snapshot also
carries it as ``TimeValue`` field data, with ``step``, ``signed_length``, the roles, and in
words ``time_meaning`` and ``role_legend`` (string field data; also a comment in the .pvd).
By default the frame is re-centred on the T1 edge (``frame="centred"``), so the four cells
are drawn together; ``frame="tiled"`` adds ghost cells around the box.

``read(path)`` gives a :class:`PathSeries`: the times and files of the collection, the
energy trace, and each snapshot read on demand.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from . import csv as trace_csv
from . import vtu
from .core import Snapshot, TilingError, frame_centre

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Iterable

    from ..energy import VertexModel
    from ..tissue import Tissue
    from ..transition import T1Result

__all__ = [
    "FRAMES",
    "PathFiles",
    "PathSeries",
    "read",
    "read_collection",
    "write",
    "write_collection",
]

#: How a path's snapshots are placed (see :func:`write`).
FRAMES = ("centred", "box", "tiled")
#: What the collection's time is, written into every snapshot as ``time_meaning``.
TIME_MEANING = {
    "length": "signed length of the T1 edge: -L..0 while it shrinks (before the flip), "
    "0..L while the new edge grows",
    "step": "step index along the path (0 = state A)",
}
#: The codes of the ``role`` cell data (also written as the string array ``role_name``).
ROLE_LEGEND = "0 other, 1 E1, 2 E2 (share the edge), 3 S1, 4 S2 (hold its ends)"


@dataclass
class PathFiles:
    """What :func:`write` wrote."""

    pvd: str
    snapshots: list
    csv: str
    summary: str
    final: str | None
    times: np.ndarray


def _stem(path) -> tuple[str, str]:
    path = os.fspath(path)
    if path.endswith(".pvd"):
        d, name = os.path.split(path)
        return d or ".", name[:-4]
    return path, "t1"


def write_collection(
    path: str | os.PathLike[str], entries: Iterable[tuple[float, str]], comment: str | None = None
) -> str:
    """Write a ``.pvd`` collection from ``(time, file)`` pairs (files relative to it);
    ``comment`` goes into the file as an XML comment (what time means, say)."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    if comment:
        root.append(ET.Comment(" " + comment.replace("--", "-") + " "))
    col = ET.SubElement(root, "Collection")
    for t, f in entries:
        ET.SubElement(col, "DataSet", timestep=repr(float(t)), group="", part="0", file=f)
    ET.indent(root)
    path = os.fspath(path)
    with open(path, "wb") as fh:
        fh.write(b'<?xml version="1.0"?>\n')
        fh.write(ET.tostring(root))
        fh.write(b"\n")
    return path


def read_collection(path: str | os.PathLike[str]) -> tuple[np.ndarray, list]:
    """``(times, absolute file paths)`` of a ``.pvd`` collection, in file order."""
    path = os.fspath(path)
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ValueError(f"{path}: not a readable PVD collection ({exc})") from exc
    if root.get("type") != "Collection":
        raise ValueError(f"{path}: not a PVD collection (VTKFile type={root.get('type')!r})")
    base = os.path.dirname(os.path.abspath(path))
    times, files = [], []
    for ds in root.iter("DataSet"):
        times.append(float(ds.get("timestep", len(times))))
        files.append(os.path.join(base, ds.get("file")))
    return np.asarray(times), files


def write(
    path: str | os.PathLike[str],
    result: T1Result,
    model: VertexModel | None = None,
    *,
    time: str = "length",
    final: bool = True,
    compression: str | None = "zlib",
    frame: str = "centred",
) -> PathFiles:
    """Write every state of a T1 path as a ParaView time series.

    Parameters
    ----------
    path : str or PathLike
        ``something.pvd``, or a directory (the collection is then ``t1.pvd`` in it).
    result : T1Result
    model : VertexModel, optional
        The model of the path: adds per-cell energies, preferred areas and forces.
    time : {"length", "step"}
        The collection's time: the signed edge length or the step index.
    final : bool, default True
        Also write state C as ``<stem>_final.vtu``.
    frame : {"centred", "box", "tiled"}, default "centred"
        ``"centred"``: the periodic frame shifted so that the T1 edge (its midpoint in
        state A) sits at the box centre, the same shift for every snapshot: the four cells
        of the T1 are drawn side by side. ``"box"``: cells drawn where their periodic
        coordinates put them (a T1 near the box edge is drawn in pieces). ``"tiled"``: centred,
        plus the eight periodic images around the box (ghost cells with ``image`` 1-8), so
        the boundary has no holes. Reading gives the same periodic tissue for all three.

    Raises
    ------
    ValueError
        For ``time="length"`` on a path whose signed lengths do not increase.
    """
    if time not in ("length", "step"):
        raise ValueError(f"time must be 'length' or 'step', got {time!r}")
    if frame not in FRAMES:
        raise ValueError(f"frame must be one of {FRAMES}, got {frame!r}")
    centre = None if frame == "box" else frame_centre(result.tissue(0), result.roles)
    placement = {"centre": centre, "tile": frame == "tiled"}
    directory, stem = _stem(path)
    os.makedirs(directory, exist_ok=True)
    lengths = np.asarray(result.lengths, dtype=float)
    n = len(result.states)
    if time == "length" and np.any(np.diff(lengths) <= 0):
        raise ValueError("the signed lengths of this path do not increase; use time='step'")
    times = lengths if time == "length" else np.arange(n, dtype=float)
    width = max(4, len(str(n - 1)))
    common = {
        "time_meaning": np.array([TIME_MEANING[time]]),
        "role_legend": np.array([ROLE_LEGEND]),
        "flip_index": np.array([int(result.flip_index)], dtype=np.int64),
        "n_states": np.array([n], dtype=np.int64),
        "u_a": np.array([float(result.u_a)]),
        "barrier": np.array([float(result.barrier)]),
        "barrier_length": np.array([float(result.barrier_length)]),
        "protocol_barrier": np.array([float(result.protocol_barrier)]),
    }
    names = []
    for i in range(n):
        name = f"{stem}_{i:0{width}d}.vtu"
        fd = dict(common)
        fd.update(
            {
                "step": np.array([i], dtype=np.int64),
                "signed_length": np.array([float(lengths[i])]),
                "TimeValue": np.array([float(times[i])]),
                "path_energy": np.array([float(result.energies[i])]),
            }
        )
        vtu.write(
            os.path.join(directory, name),
            result.tissue(i),
            model=model,
            roles=result.roles,
            field_data=fd,
            compression=compression,
            **placement,
        )
        names.append(name)
    pvd_path = write_collection(
        os.path.join(directory, stem + ".pvd"),
        zip(times, names, strict=True),
        comment=f"time: {TIME_MEANING[time]}; role: {ROLE_LEGEND}; frame: {frame}",
    )
    final_path = None
    if final and result.final_state is not None:
        final_path = os.path.join(directory, f"{stem}_final.vtu")
        fd = dict(common)
        fd["step"] = np.array([-1], dtype=np.int64)
        fd["path_energy"] = np.array([float(result.u_c)])
        vtu.write(
            final_path,
            result.final,
            model=model,
            roles=result.roles,
            field_data=fd,
            compression=compression,
            **placement,
        )
    trace = trace_csv.EnergyTrace.from_result(result, files=names)
    trace.summary["time"] = time
    csv_path = trace_csv.write(os.path.join(directory, f"{stem}_energy.csv"), trace)
    return PathFiles(
        pvd_path,
        [os.path.join(directory, f) for f in names],
        csv_path,
        trace_csv.summary_path(csv_path),
        final_path,
        np.asarray(times),
    )


@dataclass
class PathSeries:
    """A T1 path read back from its ``.pvd`` collection.

    Attributes
    ----------
    path : str
    times : ndarray (S,)
    files : list of str
    trace : EnergyTrace or None
        From ``<stem>_energy.csv`` beside the collection; when it is missing, a trace is
        rebuilt from the snapshots' field data on first use.
    """

    path: str
    times: np.ndarray
    files: list
    trace: trace_csv.EnergyTrace | None = None
    _cache: dict = field(default_factory=dict, repr=False)

    def __len__(self) -> int:
        return len(self.files)

    def snapshot(self, i: int) -> Snapshot:
        """Snapshot ``i`` (read on first use, then kept)."""
        i = int(i)
        if i < 0:
            i += len(self)
        if not 0 <= i < len(self):
            raise IndexError(f"snapshot {i} is not in the series (0..{len(self) - 1})")
        if i not in self._cache:
            self._cache[i] = vtu.read_snapshot(self.files[i])
        return self._cache[i]

    def __iter__(self):
        return (self.snapshot(i) for i in range(len(self)))

    def tissue(self, i: int) -> Tissue:
        """The tissue of snapshot ``i`` (:meth:`snapshot`)."""
        return self.snapshot(i).tissue

    def energy_trace(self) -> trace_csv.EnergyTrace:
        """The energy trace: the CSV's, or one rebuilt from the snapshots."""
        if self.trace is None:
            snaps = list(self)
            lengths = [s.scalar("signed_length", t) for s, t in zip(snaps, self.times, strict=True)]
            energy = [s.scalar("path_energy", s.scalar("energy_total", np.nan)) for s in snaps]
            summary = {}
            for key in ("u_a", "barrier", "barrier_length", "protocol_barrier", "flip_index"):
                v = snaps[0].scalar(key)
                if v is not None:
                    summary[key] = v
            self.trace = trace_csv.EnergyTrace(
                lengths, energy, summary=summary, files=[os.path.basename(f) for f in self.files]
            )
        return self.trace


def read(path: str | os.PathLike[str], *, trace: bool = True) -> PathSeries:
    """Read a ``.pvd`` collection written by :func:`write` (or any collection of tissues)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    times, files = read_collection(path)
    if not files:
        raise TilingError(f"{path}: the collection lists no data sets")
    missing = [f for f in files if not os.path.exists(f)]
    if missing:
        raise FileNotFoundError(f"{path}: snapshot {missing[0]} is missing")
    tr = None
    if trace:
        csv_path = path[:-4] + "_energy.csv" if path.endswith(".pvd") else None
        if csv_path and os.path.exists(csv_path):
            tr = trace_csv.read(csv_path)
            if len(tr) != len(files):
                tr = None
    return PathSeries(path, times, files, tr)

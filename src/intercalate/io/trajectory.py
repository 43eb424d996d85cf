"""A dynamics trajectory as a ParaView time series: one ``.vtu`` per frame and a ``.pvd``.

``write(path, tissues, times, model=None)`` with ``path = out/dynamics.pvd`` writes::

    out/dynamics.pvd            the collection (open this in ParaView; time = simulation time)
    out/dynamics_0000.vtu ...   one snapshot per frame (cell ids kept, so cells can be
                                followed; energy, preferred area and force with a model)

``read(path)`` gives the times and the frames as tissues.

Examples
--------
>>> import tempfile, os
>>> from intercalate.generate import voronoi_tissue
>>> d = tempfile.mkdtemp()
>>> t = voronoi_tissue(9, seed=1)
>>> p = write(os.path.join(d, "dynamics.pvd"), [t, t], [0.0, 1.5])
>>> times, frames = read(p)
>>> times.tolist(), frames[1].n_cells
([0.0, 1.5], 9)
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from . import pvd, vtu

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Iterable

    from numpy.typing import ArrayLike

    from ..energy import VertexModel
    from ..tissue import Tissue

__all__ = ["write", "read"]


def write(
    path: str | os.PathLike[str],
    tissues: Iterable[Tissue],
    times: ArrayLike,
    model: VertexModel | None = None,
) -> str:
    """Write frames ``tissues`` at ``times`` as ``.vtu`` files plus a ``.pvd`` collection.

    Parameters
    ----------
    path : str or PathLike
        The ``.pvd`` file (its directory is created).
    tissues : sequence of Tissue
    times : sequence of float
        Simulation time of each frame (increasing).
    model : VertexModel, optional
        Adds the model's per-cell and per-vertex arrays to each frame.

    Returns
    -------
    str
        The path of the ``.pvd``.
    """
    path = os.fspath(path)
    if not path.endswith(".pvd"):
        raise ValueError(f"a trajectory is written to a .pvd file, got {path!r}")
    tissues = list(tissues)
    times = np.asarray(times, dtype=float)
    if len(tissues) != len(times) or not tissues:
        raise ValueError("need one time per frame and at least one frame")
    if np.any(np.diff(times) <= 0):
        raise ValueError("frame times must increase")
    d, name = os.path.split(path)
    d = d or "."
    os.makedirs(d, exist_ok=True)
    stem = name[:-4]
    entries = []
    for k, (t, tissue) in enumerate(zip(times, tissues, strict=True)):
        f = f"{stem}_{k:04d}.vtu"
        vtu.write(os.path.join(d, f), tissue, model=model, field_data={"TimeValue": [t]})
        entries.append((t, f))
    return pvd.write_collection(path, entries)


def read(path: str | os.PathLike[str]) -> tuple[np.ndarray, list[Tissue]]:
    """``(times, tissues)`` of a trajectory written by :func:`write`."""
    times, files = pvd.read_collection(path)
    return times, [vtu.read(f) for f in files]

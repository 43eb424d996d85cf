"""Tissues and T1 paths to and from files (meshio), for ParaView and for re-rendering.

Usage::

    from intercalate import io
    io.write("tissue.vtu", tissue, model=model)
    io.read("tissue.vtu")                          # the same periodic tissue
    io.write_path("out/t1.pvd", result, model)     # a .vtu per state + .pvd + energy CSV
    series = io.read_path("out/t1.pvd")

Formats (each module has ``read`` and ``write``, as meshio's do):

* :mod:`~intercalate.io.vtu` -- one tissue, every array, the box in the field data;
* :mod:`~intercalate.io.pvd` -- a whole path as a time series;
* :mod:`~intercalate.io.csv` -- the energy trace of a path.

:func:`read` also takes anything else meshio reads (``.vtk``, ``.obj``, ``.ply``, ``.xdmf``
...) that holds a polygon tiling, given the box when the file does not store it; coincident
points (after wrapping into the box) are merged into one vertex. A mesh that is not a valid
periodic tiling raises :class:`TilingError` (a ``ValueError``) naming the file.

The file layout is described in :mod:`intercalate.io.core`. The command line
(``intercalate export``) is :mod:`intercalate.cli.export`.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

from . import csv, pvd, vtu
from .core import (
    ROLE_CODES,
    ROLE_NAMES,
    Snapshot,
    TilingError,
    from_meshio,
    role_array,
    to_meshio,
)
from .csv import EnergyTrace
from .pvd import PathFiles, PathSeries

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Mapping

    from numpy.typing import ArrayLike

    from ..energy import VertexModel
    from ..tissue import Tissue
    from ..transition import T1Result

__all__ = [
    "read",
    "write",
    "read_snapshot",
    "write_path",
    "read_path",
    "read_trace",
    "write_trace",
    "to_meshio",
    "from_meshio",
    "Snapshot",
    "PathSeries",
    "PathFiles",
    "EnergyTrace",
    "TilingError",
    "ROLE_CODES",
    "ROLE_NAMES",
    "role_array",
    "vtu",
    "pvd",
    "csv",
]


def _ext(path) -> str:
    return os.path.splitext(os.fspath(path))[1].lower()


def read_snapshot(
    path: str | os.PathLike[str],
    *,
    box: ArrayLike | None = None,
    merge_tol: float = 1e-6,
    use_vertex_id: bool | None = None,
    orient: bool = True,
    file_format: str | None = None,
) -> Snapshot:
    """A tissue and the arrays stored with it, from ``.vtu`` or any polygon mesh meshio reads.

    Parameters
    ----------
    path : str or PathLike
    box : (Lx, Ly), optional
        The periodic box, for files that do not store it (``box`` field data).
    merge_tol : float, default 1e-6
        Points closer than this (periodically) are one vertex, when the file has no
        ``vertex_id`` point data.
    use_vertex_id : bool, optional
        Default: use ``vertex_id`` when the file has it.
    orient : bool, default True
        Make clockwise polygons counter-clockwise.
    file_format : str, optional
        A meshio format name, when the extension does not tell.

    Raises
    ------
    TilingError
        A ValueError naming the file, when it is not a valid periodic tiling.
    """
    import meshio

    opts = {"box": box, "merge_tol": merge_tol, "use_vertex_id": use_vertex_id, "orient": orient}
    ext = _ext(path)
    if ext == ".pvd" and file_format is None:
        raise ValueError(f"{os.fspath(path)} is a time series: use intercalate.io.read_path")
    if (file_format or ext.lstrip(".")) == "vtu":
        return vtu.read_snapshot(path, **opts)
    p = os.fspath(path)
    if not os.path.exists(p):
        raise FileNotFoundError(f"{p}: no such file")
    try:
        mesh = meshio.read(p, file_format=file_format)
    except (Exception, SystemExit) as exc:  # meshio.read() calls sys.exit(1) on a bad file
        raise TilingError(f"{p}: meshio cannot read it ({exc})") from exc
    return from_meshio(mesh, source=p, **opts)


def read(path: str | os.PathLike[str], **options: Any) -> Tissue:
    """The periodic :class:`~intercalate.tissue.Tissue` stored in a file.

    Options as :func:`read_snapshot`. ``read(write(path, t))`` gives ``t`` back: the same
    cells in the same order, the same vertex coordinates, so the same energy.
    """
    return read_snapshot(path, **options).tissue


def write(
    path: str | os.PathLike[str],
    tissue: Tissue,
    *,
    model: VertexModel | None = None,
    roles: dict | None = None,
    cell_data: Mapping[str, ArrayLike] | None = None,
    point_data: Mapping[str, ArrayLike] | None = None,
    field_data: Mapping[str, ArrayLike] | None = None,
    file_format: str | None = None,
) -> str:
    """Write a tissue for ParaView (``.vtu`` keeps everything; other meshio formats too).

    Parameters
    ----------
    path : str or PathLike
    tissue : Tissue
    model : VertexModel, optional
        Adds ``energy``, ``preferred_area`` (cells) and ``force`` (points).
    roles : dict, optional
        ``{"E1": i, "E2": j, "S1": k, "S2": l}`` during a transition: adds ``role``.
    cell_data, point_data, field_data : dict, optional
        Extra arrays (per cell, per periodic vertex, per file).
    file_format : str, optional
        A meshio format name; by default from the extension. Formats other than ``.vtu``
        may drop the field data (the box): read them back with ``box=``.
    """
    import meshio

    kw = {
        "model": model,
        "roles": roles,
        "cell_data": cell_data,
        "point_data": point_data,
        "field_data": field_data,
    }
    ext = _ext(path)
    if ext == ".pvd":
        raise ValueError("a .pvd is a time series: use intercalate.io.write_path(path, result)")
    if (file_format or ext.lstrip(".")) == "vtu":
        return vtu.write(path, tissue, **kw)
    mesh = to_meshio(tissue, **kw)
    d = os.path.dirname(os.fspath(path))
    if d:
        os.makedirs(d, exist_ok=True)
    meshio.write(os.fspath(path), mesh, file_format=file_format)
    return os.fspath(path)


def write_path(
    path: str | os.PathLike[str],
    result: T1Result,
    model: VertexModel | None = None,
    *,
    time: str = "length",
    final: bool = True,
    frame: str = "centred",
) -> PathFiles:
    """Write a T1 path as ``.vtu`` snapshots + ``.pvd`` collection + energy CSV.

    See :func:`intercalate.io.pvd.write` (``frame``: ``"centred"`` on the T1 edge, the
    default; ``"box"``; ``"tiled"`` with ghost cells). Returns a :class:`PathFiles`.
    """
    return pvd.write(path, result, model, time=time, final=final, frame=frame)


def read_path(path: str | os.PathLike[str]) -> PathSeries:
    """A path written by :func:`write_path` (see :func:`intercalate.io.pvd.read`)."""
    return pvd.read(path)


def read_trace(path: str | os.PathLike[str]) -> EnergyTrace:
    """An energy trace CSV (see :mod:`intercalate.io.csv`)."""
    return csv.read(path)


def write_trace(path: str | os.PathLike[str], trace: EnergyTrace | T1Result) -> str:
    """Write an energy trace (or a T1Result's) to CSV."""
    return csv.write(path, trace)

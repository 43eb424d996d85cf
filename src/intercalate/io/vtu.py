"""VTK XML unstructured grids (``.vtu``): one tissue (or one snapshot of a path) per file.

Written with meshio (binary, zlib-compressed). meshio's VTU writer drops field data, so the
field data (the box above all) is added to the file as a ``<FieldData>`` block of ASCII
arrays, written with 17 significant digits so that every float reads back bit for bit.
ParaView, pyvista and meshio all read that block.

Functions
---------
write(path, tissue, **arrays)
    A tissue to ``.vtu`` (layout: :mod:`intercalate.io.core`).
read(path, **options) -> Tissue
read_snapshot(path, **options) -> Snapshot
    The tissue and every array stored with it.
"""

from __future__ import annotations

import os
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from .core import Snapshot, TilingError, from_meshio, to_meshio

__all__ = ["write", "read", "read_snapshot", "write_mesh"]


def _field_data_xml(field_data: dict) -> str:
    parts = []
    for name, v in field_data.items():
        a = np.asarray(v)
        if a.dtype.kind in "biu":
            typ, text = "Int64", " ".join(str(int(x)) for x in a.reshape(-1))
        elif a.dtype.kind == "f":
            typ, text = "Float64", " ".join(repr(float(x)) for x in a.reshape(-1))
        else:
            raise ValueError(f"field data {name!r} must be numeric, got dtype {a.dtype}")
        ntup = a.shape[0] if a.ndim >= 1 else 1
        ncomp = f' NumberOfComponents="{a.shape[1]}"' if a.ndim == 2 and a.shape[1] > 1 else ""
        parts.append(
            f'<DataArray type="{typ}" Name={quoteattr(str(name))} NumberOfTuples="{ntup}"'
            f'{ncomp} format="ascii">{text}</DataArray>'
        )
    return "<FieldData>" + "".join(parts) + "</FieldData>"


def write_mesh(path, mesh: meshio.Mesh, *, compression: str | None = "zlib") -> None:
    """Write a meshio mesh to ``.vtu``, field data included (meshio alone would drop it)."""
    path = os.fspath(path)
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    field_data = dict(mesh.field_data)
    plain = meshio.Mesh(
        mesh.points, mesh.cells, point_data=mesh.point_data, cell_data=mesh.cell_data
    )
    meshio.vtu.write(path, plain, binary=True, compression=compression)
    if not field_data:
        return
    with open(path, "rb") as fh:
        text = fh.read()
    tag = b"<UnstructuredGrid>"
    i = text.find(tag)
    if i < 0:  # pragma: no cover - meshio always writes this element
        raise RuntimeError(f"{path}: unexpected VTU layout from meshio, cannot add field data")
    j = i + len(tag)
    text = text[:j] + _field_data_xml(field_data).encode() + text[j:]
    with open(path, "wb") as fh:
        fh.write(text)


def write(
    path,
    tissue,
    *,
    model=None,
    roles=None,
    cell_data=None,
    point_data=None,
    field_data=None,
    compression: str | None = "zlib",
) -> str:
    """Write a tissue to a ``.vtu`` file; returns the path.

    Parameters
    ----------
    path : str or PathLike
    tissue : Tissue
    model : VertexModel, optional
        Adds energies, preferred areas and forces.
    roles : dict, optional
        ``E1, E2, S1, S2`` during a transition (adds the ``role`` cell data).
    cell_data, point_data, field_data : dict, optional
        Extra arrays (see :func:`intercalate.io.core.to_meshio`).
    compression : {"zlib", "lzma", None}
    """
    mesh = to_meshio(
        tissue,
        model=model,
        roles=roles,
        cell_data=cell_data,
        point_data=point_data,
        field_data=field_data,
    )
    write_mesh(path, mesh, compression=compression)
    return os.fspath(path)


def _read_mesh(path) -> meshio.Mesh:
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    try:
        # the format's own reader raises; meshio.read() would print and sys.exit(1)
        return meshio.vtu.read(path)
    except Exception as exc:  # meshio raises ReadError, ValueError, ParseError ...
        why = str(exc).strip().splitlines()
        why = why[0] if why else f"{type(exc).__name__} while parsing"
        raise TilingError(f"{path}: not a readable VTU file ({why})") from exc


def read_snapshot(path, **options) -> Snapshot:
    """The tissue of a ``.vtu`` file and all its arrays (options: :func:`from_meshio`)."""
    return from_meshio(_read_mesh(path), source=os.fspath(path), **options)


def read(path, **options):
    """The tissue of a ``.vtu`` file (options: box, merge_tol, use_vertex_id, orient)."""
    return read_snapshot(path, **options).tissue

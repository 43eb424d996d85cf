"""VTK XML unstructured grids (``.vtu``): one tissue (or one snapshot of a path) per file.

Written with meshio (binary, zlib-compressed). meshio's VTU writer drops field data, so the
field data (the box above all) is added to the file as a ``<FieldData>`` block of ASCII
arrays, written with 17 significant digits so that every float reads back bit for bit.
ParaView, pyvista and meshio all read that block.

Why not pyvista's writer (``UnstructuredGrid.save``), which keeps field data and string arrays
itself: the files VTK writes are not readable by meshio's VTU reader (a ``ReadError``), which
:func:`read` uses; reading with pyvista instead loses the field data on the way to meshio
(``pyvista.to_meshio``) and, on a damaged file, logs VTK errors and returns an empty grid
where meshio raises (the clear one-line error of :func:`read`).

Functions: ``write(path, tissue, **arrays)`` writes a tissue to ``.vtu`` (layout:
:mod:`intercalate.io.core`); ``read(path, **options)`` gives the :class:`~intercalate.tissue.Tissue`
back, ``read_snapshot(path, **options)`` the tissue and every array stored with it.
"""

from __future__ import annotations

import os
import re
import tempfile
from typing import TYPE_CHECKING, Any
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from .core import ROLE_NAMES, Snapshot, TilingError, from_meshio, to_meshio

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Mapping, Sequence

    from numpy.typing import ArrayLike

    from ..energy import VertexModel
    from ..tissue import Tissue

__all__ = ["write", "read", "read_snapshot", "write_mesh"]


_STRING_ARRAY = re.compile(rb'<DataArray type="String"[^>]*>[^<]*</DataArray>')


def string_array_xml(name: str, values: Sequence[str]) -> str:
    """A VTK XML ``String`` data array (ASCII: each string's bytes, then a 0)."""
    codes = []
    for v in values:
        codes.extend(str(b) for b in str(v).encode())
        codes.append("0")
    return (
        f'<DataArray type="String" Name={quoteattr(str(name))} NumberOfTuples="{len(values)}" '
        f'format="ascii">{" ".join(codes)}</DataArray>'
    )


def _field_data_xml(field_data: dict) -> str:
    parts = []
    for name, v in field_data.items():
        a = np.asarray(v)
        if a.dtype.kind in "USO":
            parts.append(string_array_xml(name, [str(x) for x in a.reshape(-1)]))
            continue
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


def write_mesh(
    path: str | os.PathLike[str],
    mesh: meshio.Mesh,
    *,
    compression: str | None = "zlib",
    string_cell_data: dict | None = None,
) -> None:
    """Write a meshio mesh to ``.vtu``, field data included (meshio alone would drop it).

    ``string_cell_data`` (name -> one string per cell, in file order) adds string cell
    arrays, which meshio cannot write (ParaView colours them as categories).
    """
    path = os.fspath(path)
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    field_data = dict(mesh.field_data)
    plain = meshio.Mesh(
        mesh.points, mesh.cells, point_data=mesh.point_data, cell_data=mesh.cell_data
    )
    meshio.vtu.write(path, plain, binary=True, compression=compression)
    if not field_data and not string_cell_data:
        return
    with open(path, "rb") as fh:
        text = fh.read()
    if string_cell_data:
        arrays = "".join(string_array_xml(k, list(v)) for k, v in string_cell_data.items())
        i = text.find(b"<CellData>")
        if i < 0:
            i = text.find(b"<Points>")
            arrays = f"<CellData>{arrays}</CellData>"
        else:
            i += len(b"<CellData>")
        if i < 0:  # pragma: no cover - meshio always writes points
            raise RuntimeError(f"{path}: unexpected VTU layout from meshio")
        text = text[:i] + arrays.encode() + text[i:]
    tag = b"<UnstructuredGrid>"
    i = text.find(tag)
    if i < 0:  # pragma: no cover - meshio always writes this element
        raise RuntimeError(f"{path}: unexpected VTU layout from meshio, cannot add field data")
    j = i + len(tag)
    if field_data:
        text = text[:j] + _field_data_xml(field_data).encode() + text[j:]
    with open(path, "wb") as fh:
        fh.write(text)


def write(
    path: str | os.PathLike[str],
    tissue: Tissue,
    *,
    model: VertexModel | None = None,
    roles: dict | None = None,
    cell_data: Mapping[str, ArrayLike] | None = None,
    point_data: Mapping[str, ArrayLike] | None = None,
    field_data: Mapping[str, ArrayLike] | None = None,
    compression: str | None = "zlib",
    centre: ArrayLike | None = None,
    tile: bool = False,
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
    centre : array_like (2,), optional
        Draw the cells around this point, moved to the box centre (see
        :func:`intercalate.io.core.to_meshio`).
    tile : bool, default False
        Add the eight periodic images around the box (ghost cells, ``image`` 1-8).
    """
    mesh = to_meshio(
        tissue,
        model=model,
        roles=roles,
        cell_data=cell_data,
        point_data=point_data,
        field_data=field_data,
        centre=centre,
        tile=tile,
    )
    strings = None
    if roles is not None:
        codes = np.concatenate(mesh.cell_data["role"])
        strings = {"role_name": [ROLE_NAMES[int(c)] for c in codes]}
    write_mesh(path, mesh, compression=compression, string_cell_data=strings)
    return os.fspath(path)


def _read_mesh(path) -> meshio.Mesh:
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    try:
        with open(path, "rb") as fh:
            text = fh.read()
        if b'type="String"' not in text:
            # the format's own reader raises; meshio.read() would print and sys.exit(1)
            return meshio.vtu.read(path)
        # meshio reads no string arrays (role_name, notes): read the file without them
        text = _STRING_ARRAY.sub(b"", text)
        with tempfile.TemporaryDirectory(prefix="intercalate-vtu-") as d:
            plain = os.path.join(d, "plain.vtu")
            with open(plain, "wb") as fh:
                fh.write(text)
            return meshio.vtu.read(plain)
    except Exception as exc:  # meshio raises ReadError, ValueError, ParseError ...
        why = str(exc).strip().splitlines()
        why = why[0] if why else f"{type(exc).__name__} while parsing"
        raise TilingError(f"{path}: not a readable VTU file ({why})") from exc


def read_snapshot(path: str | os.PathLike[str], **options: Any) -> Snapshot:
    """The tissue of a ``.vtu`` file and all its arrays (options: :func:`from_meshio`)."""
    return from_meshio(_read_mesh(path), source=os.fspath(path), **options)


def read(path: str | os.PathLike[str], **options: Any) -> Tissue:
    """The tissue of a ``.vtu`` file (options: box, merge_tol, use_vertex_id, orient)."""
    return read_snapshot(path, **options).tissue

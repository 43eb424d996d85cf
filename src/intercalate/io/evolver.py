"""Surface Evolver datafiles of a tissue, and Evolver's dumps read back into a tissue.

Bi, Lopez, Schwarz & Manning (Soft Matter 2014) computed their T1 barriers with Surface
Evolver. :func:`write_evolver` writes the same periodic tissue and the same vertex-model
energy as an Evolver datafile, so that both codes can relax it and walk the same T1 path
(``benchmarks/bench_evolver.py``; how Evolver is driven is in ``docs/guide/evolver.md``).

The datafile
------------
* ``STRING``, ``SPACE_DIMENSION 2``, ``TORUS`` with ``PERIODS`` ``Lx 0 / 0 Ly``: the cells
  are facets of the string model on the flat torus of the box.
* ``VERTICES``: every tissue vertex (Evolver id = tissue id + 1), as stored (in the box).
* ``EDGES``: every tissue edge (id = edge index + 1) from ``u`` to ``v`` with its wrap
  signs (``*`` none, ``+``/``-`` the head is one period up/down: Evolver's edge vector is
  ``x[v] + w * period - x[u]``), ``tension 0`` (the string model's default line tension of
  1 would add the edge lengths to the energy), and the method instances of its two cells.
* ``FACES``: one facet per cell (id = cell + 1), its signed edges counter-clockwise.
* the energy, as named quantities (see the "Named quantities" chapter of the Evolver
  manual): for each cell ``i`` (1-based) the method instances

  - ``cell_i_area``, method ``edge_torus_area`` (orientable): the integral of ``-y dx`` with
    the torus wrap correction, applied to the cell's edges with the cell's orientation
    (``cell_i_area-`` on an edge that runs clockwise around cell ``i``);
  - ``cell_i_peri``, method ``edge_length``, applied to the cell's edges;

  and the energy quantity, a function of the two instance values::

      QUANTITY cell_i_energy ENERGY FUNCTION
          (cell_i_area.value + c_i - pref_area)^2 + kappa*(cell_i_peri.value - shape_p0)^2

  with the parameters ``kappa``, ``shape_p0`` (``p0`` is a reserved word in Evolver) and
  ``pref_area``. ``edge_torus_area`` sums to a cell's area only up to a whole torus area,
  so ``c_i`` is that multiple of ``Lx*Ly`` (omitted when zero), fixed at writing time: the
  sum is continuous in the vertex positions, so it stays right while Evolver moves them.
  Models with per-cell parameters, several terms or a line tension get the general form
  ``ka*(A - a0)^2 + kp*(P - p0)^2 + lam*P + const`` with the numbers written in.
* optionally ``QUANTITY fixed_edge FIXED = l METHOD edge_length`` on one edge: Evolver then
  keeps that edge's length at ``fixed_edge.target`` exactly (a Lagrange constraint, projected
  at every step and honoured by ``hessian``), which is the T1 protocol's constraint.

Every number is written with ``repr`` (17 significant digits), so Evolver reads the same
doubles. :func:`parse_datafile` reads such a file, or an Evolver ``dump``, back;
:meth:`EvolverData.energy` evaluates the quantities it declares in Python, with Evolver's
formulas (tested against :meth:`intercalate.energy.VertexModel.energy`), and
:meth:`EvolverData.to_tissue` (or :func:`read_evolver`) turns it into a :class:`Tissue`.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..energy import AreaElasticity, PerimeterElasticity, VertexModel
from ..tissue import Tissue

if TYPE_CHECKING:  # pragma: no cover
    from numpy.typing import ArrayLike

__all__ = [
    "EvolverLayout",
    "EvolverData",
    "evolver_datafile",
    "write_evolver",
    "parse_datafile",
    "read_evolver",
    "edge_torus_area",
    "FIXED_EDGE",
]

#: Name of the quantity that fixes the length of the chosen edge.
FIXED_EDGE = "fixed_edge"

_WRAP_SIGN = {0: "*", 1: "+", -1: "-"}
_SIGN_WRAP = {"*": 0, "+": 1, "-": -1}


def area_name(i: int) -> str:
    """Name of cell ``i``'s (0-based) area method instance."""
    return f"cell_{i + 1}_area"


def perimeter_name(i: int) -> str:
    """Name of cell ``i``'s (0-based) perimeter method instance."""
    return f"cell_{i + 1}_peri"


def energy_name(i: int) -> str:
    """Name of cell ``i``'s (0-based) energy quantity."""
    return f"cell_{i + 1}_energy"


def _num(v) -> str:
    """A float as Evolver reads it back exactly (17 significant digits, no ``inf``/``nan``)."""
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"cannot write the non-finite number {v} to an Evolver datafile")
    return repr(v)


def edge_torus_area(
    tail: np.ndarray, head_unwrapped: np.ndarray, wrap_y: np.ndarray, box: ArrayLike
) -> np.ndarray:
    """Evolver's ``edge_torus_area`` of edges in a rectangular torus.

    In affine coordinates ``u = x / L`` the method is
    ``((u0_y + u1_y) * (u0_x - u1_x) / 2 + w_y * u1_x) * Lx * Ly``, with ``u0`` the tail,
    ``u1`` the head as Evolver sees it (the head vertex plus its wrap) and ``w_y`` the edge's
    wrap along the second period. Summed around a closed cell it is the cell's area up to a
    whole number of torus areas.

    Parameters
    ----------
    tail, head_unwrapped : ndarray, shape (E, 2)
    wrap_y : ndarray of int, shape (E,)
    box : array_like, shape (2,)

    Returns
    -------
    ndarray, shape (E,)
    """
    box = np.asarray(box, dtype=float)
    u0 = np.asarray(tail, dtype=float) / box
    u1 = np.asarray(head_unwrapped, dtype=float) / box
    a = 0.5 * (u0[:, 1] + u1[:, 1]) * (u0[:, 0] - u1[:, 0]) + np.asarray(wrap_y) * u1[:, 0]
    return a * float(box[0] * box[1])


# ------------------------------------------------------------------------------- writing
@dataclass
class EvolverLayout:
    """How a tissue was numbered in a datafile (Evolver ids are 1-based).

    Attributes
    ----------
    vertex_id : ndarray (V,)
        Evolver vertex id of each tissue vertex (``v + 1``).
    edge_id : ndarray (E,)
        Evolver edge id of each tissue edge (``e + 1``), in :attr:`Tissue.edges` order.
    edge_vertices : ndarray (E, 2)
        Tissue vertices ``(u, v)`` of each Evolver edge (tail, head).
    wraps : ndarray (E, 2)
        Wrap numbers of each edge (``-1, 0, 1``).
    facet_id : ndarray (F,)
        Evolver facet id of each cell (``c + 1``).
    area_offset : ndarray (F,)
        The whole torus areas ``c_i`` added to ``cell_i_area.value`` in the energy.
    fixed_edge : int or None
        Evolver id of the edge carrying :data:`FIXED_EDGE`, if any.
    fixed_length : float or None
        Its target length.
    energy : float
        The model's energy of the tissue as written.
    """

    vertex_id: np.ndarray
    edge_id: np.ndarray
    edge_vertices: np.ndarray
    wraps: np.ndarray
    facet_id: np.ndarray
    area_offset: np.ndarray
    fixed_edge: int | None = None
    fixed_length: float | None = None
    energy: float = float("nan")


def _standard_params(model: VertexModel):
    """``(kappa, p0, a0)`` for a model of one unit area term and one perimeter term with
    scalar parameters (the paper's energy), else None."""
    terms = model.terms
    if len(terms) != 2:
        return None
    area = [t for t in terms if isinstance(t, AreaElasticity)]
    perim = [t for t in terms if isinstance(t, PerimeterElasticity)]
    if len(area) != 1 or len(perim) != 1:
        return None
    a, p = area[0], perim[0]
    if any(isinstance(v, np.ndarray) for v in (a.k, a.a0, p.k, p.p0)) or a.k != 1.0:
        return None
    return float(p.k), float(p.p0), float(a.a0)


def _cell_expressions(tissue: Tissue, model: VertexModel, offsets: np.ndarray):
    """Top-section parameter lines and one energy expression per cell."""
    n = tissue.n_cells

    def area(i):
        off = offsets[i]
        return f"{area_name(i)}.value" + (f" + {_num(off)}" if off != 0 else "")

    std = _standard_params(model)
    if std is not None:
        kappa, p0, a0 = std
        params = [
            f"PARAMETER kappa = {_num(kappa)}",
            f"PARAMETER shape_p0 = {_num(p0)}",
            f"PARAMETER pref_area = {_num(a0)}",
        ]
        exprs = [
            f"({area(i)} - pref_area)^2 + kappa*({perimeter_name(i)}.value - shape_p0)^2"
            for i in range(n)
        ]
        return params, exprs
    ka, a0, kp, p0, lam = (
        np.broadcast_to(np.asarray(q, dtype=float), (n,)) for q in model.quadratic_form(n)
    )
    # constants the quadratic form drops (several area terms, say): put them back
    A, P = tissue.areas(), tissue.perimeters()
    const = model.cell_energies(tissue) - (ka * (A - a0) ** 2 + kp * (P - p0) ** 2 + lam * P)
    const = np.where(np.abs(const) < 1e-12 * (1 + np.abs(model.cell_energies(tissue))), 0.0, const)
    exprs = []
    for i in range(n):
        parts = []
        if ka[i] != 0:
            parts.append(f"{_num(ka[i])}*({area(i)} - {_num(a0[i])})^2")
        if kp[i] != 0:
            parts.append(f"{_num(kp[i])}*({perimeter_name(i)}.value - {_num(p0[i])})^2")
        if lam[i] != 0:
            parts.append(f"{_num(lam[i])}*{perimeter_name(i)}.value")
        if const[i] != 0:
            parts.append(_num(const[i]))
        exprs.append(" + ".join(parts) if parts else f"0*{perimeter_name(i)}.value")
    return [], exprs


def evolver_datafile(
    tissue: Tissue,
    model: VertexModel | None = None,
    *,
    fixed_edge: int | tuple[int, int] | None = None,
    fixed_length: float | None = None,
    title: str | None = None,
    read_section: str = "",
) -> tuple[str, EvolverLayout]:
    """The Surface Evolver datafile of a tissue and its vertex-model energy, as text.

    Parameters
    ----------
    tissue : Tissue
    model : VertexModel, optional
        Default ``VertexModel()`` (``kappa = 1``, ``p0 = 3.722``, unit preferred area).
    fixed_edge : int or (int, int), optional
        An edge (index or pair of cells) whose length is held fixed by the quantity
        :data:`FIXED_EDGE`.
    fixed_length : float, optional
        Its target length; default its current length.
    title : str, optional
        A comment line at the top.
    read_section : str, optional
        Commands written after ``READ`` (run by Evolver when it loads the file).

    Returns
    -------
    text : str
    layout : EvolverLayout
    """
    model = VertexModel() if model is None else model
    if not isinstance(model, VertexModel):
        raise ValueError(f"model must be a VertexModel, got {type(model).__name__}")
    model.check_cells(tissue.n_cells)
    x, box = tissue.vertices, tissue.box
    edges, ec = tissue.edges, tissue.edge_cells
    d = tissue.edge_vectors()
    wraps = np.rint((x[edges[:, 0]] + d - x[edges[:, 1]]) / box).astype(np.int64)
    if np.any(np.abs(wraps) > 1):
        raise ValueError("an edge wraps more than once around the box")
    head = x[edges[:, 1]] + wraps * box
    # each cell's edge_torus_area sum, to find its whole-torus offset
    ta = edge_torus_area(x[edges[:, 0]], head, wraps[:, 1], box)
    ev_area = np.bincount(ec[:, 0], ta, minlength=tissue.n_cells) - np.bincount(
        ec[:, 1], ta, minlength=tissue.n_cells
    )
    torus = float(box[0] * box[1])
    offsets = np.rint((tissue.areas() - ev_area) / torus) * torus

    fixed_id = None
    if fixed_edge is not None:
        fe = tissue.resolve_edge(fixed_edge)
        fixed_id = fe + 1
        if fixed_length is None:
            fixed_length = float(np.linalg.norm(d[fe]))
        if not (math.isfinite(fixed_length) and fixed_length >= 0):
            raise ValueError(f"fixed_length must be finite and >= 0, got {fixed_length}")
    elif fixed_length is not None:
        raise ValueError("fixed_length needs fixed_edge")

    energy = model.energy(tissue)
    params, exprs = _cell_expressions(tissue, model, offsets)
    out = [
        f"// {title}" if title else "// intercalate tissue as a Surface Evolver datafile",
        f"// {tissue.n_cells} cells, {tissue.n_vertices} vertices, {len(edges)} edges; "
        f"energy {_num(energy)}",
        "// vertex-model energy per cell: kappa*(P - p0)^2 + (A - 1)^2 (named quantities)",
        "",
        "STRING",
        "SPACE_DIMENSION 2",
        "TORUS",
        "PERIODS",
        f"{_num(box[0])} 0",
        f"0 {_num(box[1])}",
        "",
    ]
    out += params
    out.append("")
    if fixed_id is not None:
        out.append(f"QUANTITY {FIXED_EDGE} FIXED = {_num(fixed_length)} METHOD edge_length")
        out.append("")
    for i, expr in enumerate(exprs):
        out.append(f"METHOD_INSTANCE {area_name(i)} METHOD edge_torus_area")
        out.append(f"METHOD_INSTANCE {perimeter_name(i)} METHOD edge_length")
        out.append(f"QUANTITY {energy_name(i)} ENERGY FUNCTION {expr}")
    out += ["", "VERTICES"]
    for v in range(len(x)):
        out.append(f"{v + 1} {_num(x[v, 0])} {_num(x[v, 1])}")
    out += ["", "EDGES"]
    for k, (u, v) in enumerate(edges):
        c0, c1 = (int(c) for c in ec[k])
        extra = f" {FIXED_EDGE}" if k + 1 == fixed_id else ""
        out.append(
            f"{k + 1} {u + 1} {v + 1} {_WRAP_SIGN[int(wraps[k, 0])]} "
            f"{_WRAP_SIGN[int(wraps[k, 1])]} tension 0 {area_name(c0)} "
            f"{perimeter_name(c0)} {area_name(c1)}- {perimeter_name(c1)}{extra}"
        )
    out += ["", "FACES"]
    lookup = {(int(u), int(v)): k + 1 for k, (u, v) in enumerate(edges)}
    for i, c in enumerate(tissue.cells):
        signed = []
        for j in range(len(c)):
            a, b = int(c[j]), int(c[(j + 1) % len(c)])
            signed.append(lookup[(a, b)] if (a, b) in lookup else -lookup[(b, a)])
        out.append(f"{i + 1} " + " ".join(str(s) for s in signed))
    out += ["", "READ", read_section, ""]
    layout = EvolverLayout(
        vertex_id=np.arange(1, len(x) + 1),
        edge_id=np.arange(1, len(edges) + 1),
        edge_vertices=edges.copy(),
        wraps=wraps,
        facet_id=np.arange(1, tissue.n_cells + 1),
        area_offset=offsets,
        fixed_edge=fixed_id,
        fixed_length=None if fixed_id is None else float(fixed_length),
        energy=energy,
    )
    return "\n".join(out), layout


def write_evolver(
    path: str | os.PathLike[str], tissue: Tissue, model: VertexModel | None = None, **kwargs: Any
) -> EvolverLayout:
    """Write a tissue and its vertex-model energy as a Surface Evolver datafile.

    Parameters
    ----------
    path : str or os.PathLike
        Usually ``*.fe``.
    tissue : Tissue
    model : VertexModel, optional
    **kwargs
        ``fixed_edge``, ``fixed_length``, ``title``, ``read_section``: see
        :func:`evolver_datafile`.

    Returns
    -------
    EvolverLayout

    Examples
    --------
    >>> import tempfile, os
    >>> from intercalate.generate import honeycomb
    >>> d = tempfile.mkdtemp()
    >>> lay = write_evolver(os.path.join(d, "h.fe"), honeycomb(4, 4))
    >>> int(lay.edge_id[-1]), float(parse_datafile(os.path.join(d, "h.fe")).energy()) < 1e-4
    (48, True)
    """
    text, layout = evolver_datafile(tissue, model, **kwargs)
    with open(os.fspath(path), "w") as f:
        f.write(text)
    return layout


# ------------------------------------------------------------------------------- reading
@dataclass
class EvolverData:
    """What :func:`parse_datafile` found in a datafile or dump (Evolver ids kept).

    Attributes
    ----------
    periods : ndarray (2, 2) or None
    parameters : dict
        ``PARAMETER`` values.
    instances : dict
        Method instance name -> method name.
    quantities : dict
        Quantity name -> ``{"type": "energy"|"fixed"|"info_only"|"conserved", "target":
        float or None, "function": str or None, "methods": [(name, method)]}``.
    vertices : dict
        id -> ndarray (2,).
    edges : dict
        id -> ``{"v": (tail, head), "wrap": (wx, wy), "tension": float, "names":
        [(name, sign)]}``.
    faces : dict
        id -> list of signed edge ids.
    string, torus : bool
    space_dimension : int
    """

    periods: np.ndarray | None = None
    parameters: dict = field(default_factory=dict)
    instances: dict = field(default_factory=dict)
    quantities: dict = field(default_factory=dict)
    vertices: dict = field(default_factory=dict)
    edges: dict = field(default_factory=dict)
    faces: dict = field(default_factory=dict)
    string: bool = False
    torus: bool = False
    space_dimension: int = 3

    @property
    def box(self) -> np.ndarray:
        """``(Lx, Ly)`` of a rectangular torus."""
        if self.periods is None:
            raise ValueError("the datafile declares no periods")
        p = self.periods
        if abs(p[0, 1]) > 0 or abs(p[1, 0]) > 0:
            raise ValueError("only rectangular periods are supported")
        return np.array([p[0, 0], p[1, 1]])

    # ------------------------------------------------------------------ geometry
    def edge_geometry(
        self,
    ) -> tuple[list[int], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Evolver edge ids, tails and unwrapped heads (E, 2), wraps (E, 2) and vectors."""
        ids = sorted(self.edges)
        box = self.box if self.torus else np.zeros(2)
        tail = np.array([self.vertices[self.edges[k]["v"][0]] for k in ids])
        w = np.array([self.edges[k]["wrap"] for k in ids], dtype=np.int64).reshape(-1, 2)
        head = np.array([self.vertices[self.edges[k]["v"][1]] for k in ids]) + w * box
        return ids, tail, head, w, head - tail

    def method_values(self) -> dict:
        """Value of every method instance applied to edges, with Evolver's formulas.

        ``edge_length`` is the length of the (unwrapped) edge vector, ``edge_torus_area``
        is :func:`edge_torus_area` and ``edge_area`` the plain ``-y dx`` integral; an
        attachment written with a trailing ``-`` counts with the opposite sign (orientable
        methods only).
        """
        ids, tail, head, w, d = self.edge_geometry()
        length = np.linalg.norm(d, axis=1)
        torus_area = (
            edge_torus_area(tail, head, w[:, 1], self.box) if self.torus else np.zeros(len(ids))
        )
        plain_area = 0.5 * (tail[:, 1] + head[:, 1]) * (tail[:, 0] - head[:, 0])
        per_method = {
            "edge_length": length,
            "edge_tension": length,
            "edge_torus_area": torus_area,
            "edge_area": plain_area,
        }
        orientable = {"edge_torus_area", "edge_area"}
        values = {name: 0.0 for name in self.instances}
        for q in self.quantities.values():
            for name, _ in q["methods"]:
                values.setdefault(name, 0.0)
        for row, k in enumerate(ids):
            for name, sign in self.edges[k]["names"]:
                targets = self._resolve(name)
                for inst, method in targets:
                    if method not in per_method:
                        raise ValueError(f"method {method!r} is not evaluated here")
                    s = sign if method in orientable else 1
                    values[inst] = values.get(inst, 0.0) + s * float(per_method[method][row])
        return values

    def _resolve(self, name: str) -> list[tuple[str, str]]:
        if name in self.instances:
            return [(name, self.instances[name])]
        if name in self.quantities:
            return [(f"{name}#{m}", m) for _, m in self.quantities[name]["methods"]]
        raise ValueError(f"{name!r} is attached to an element but not declared")

    def quantity_values(self) -> dict:
        """Value of every named quantity: its function of instance values, or the sum of its
        methods."""
        inst = self.method_values()
        out = {}
        for qname, q in self.quantities.items():
            if q["function"] is not None:
                out[qname] = _evaluate(q["function"], inst, self.parameters)
            else:
                out[qname] = sum(inst.get(f"{qname}#{m}", 0.0) for _, m in q["methods"])
        return out

    def energy(self) -> float:
        """Total energy: the sum of the ``energy`` quantities (edge tensions included)."""
        vals = self.quantity_values()
        e = sum(vals[n] for n, q in self.quantities.items() if q["type"] == "energy")
        ids, _, _, _, d = self.edge_geometry()
        tension = np.array([self.edges[k]["tension"] for k in ids])
        return float(e + np.dot(tension, np.linalg.norm(d, axis=1)))

    # ------------------------------------------------------------------ topology
    def cells(self) -> list[list[int]]:
        """Each facet's Evolver vertex ids, in the facet's edge order (facets by id)."""
        out = []
        for f in sorted(self.faces):
            verts = []
            for s in self.faces[f]:
                tail, head = self.edges[abs(s)]["v"]
                verts.append(tail if s > 0 else head)
            out.append(verts)
        return out

    def to_tissue(self, *, validate: bool = True) -> tuple[Tissue, np.ndarray]:
        """The tissue of the facets: vertices renumbered 0.., cells in facet-id order.

        Returns
        -------
        tissue : Tissue
        evolver_ids : ndarray
            Evolver vertex id of each tissue vertex.
        """
        if not self.faces:
            raise ValueError("the datafile has no faces: no cells to build a tissue from")
        used = sorted({v for c in self.cells() for v in c})
        index = {v: i for i, v in enumerate(used)}
        x = np.array([self.vertices[v] for v in used])
        cells = [[index[v] for v in c] for c in self.cells()]
        return Tissue(x, cells, self.box, validate=validate), np.array(used)


_FUNCS = {
    "sqrt": math.sqrt,
    "abs": abs,
    "exp": math.exp,
    "log": math.log,
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "atan": math.atan,
    "pi": math.pi,
}


def _evaluate(expr: str, instances: dict, parameters: dict) -> float:
    """Evaluate an Evolver quantity function (``name.value``, parameters, ``^``, numbers)."""
    names = dict(_FUNCS)
    names.update({k: float(v) for k, v in parameters.items()})

    def value(m):
        key = m.group(1)
        if key not in instances:
            raise ValueError(f"unknown method instance {key!r} in {expr!r}")
        return f"({instances[key]!r})"

    py = re.sub(r"\b([A-Za-z_][A-Za-z0-9_]*)\.value\b", value, expr)
    py = py.replace("^", "**")
    if re.search(r"[^0-9A-Za-z_+\-*/(). eE,]", py):
        raise ValueError(f"cannot evaluate the quantity function {expr!r}")
    for tok in re.findall(r"\b[A-Za-z_][A-Za-z0-9_]*\b", re.sub(r"\d+\.?\d*[eE][-+]?\d+", "", py)):
        if tok not in names:
            raise ValueError(f"unknown name {tok!r} in the quantity function {expr!r}")
    return float(eval(py, {"__builtins__": {}}, names))  # noqa: S307 (checked tokens)


_SECTIONS = ("vertices", "edges", "faces", "facets", "bodies", "read")


def _logical_lines(text: str):
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    text = text.replace("\\\n", " ")
    return [ln.strip() for ln in text.splitlines()]


def parse_datafile(source: str | os.PathLike[str]) -> EvolverData:
    """Parse an Evolver datafile or dump (the subset :func:`write_evolver` writes).

    Reads ``STRING``, ``SPACE_DIMENSION``, ``TORUS``/``TORUS_FILLED``, ``PERIODS``,
    ``PARAMETER``, ``METHOD_INSTANCE``, ``QUANTITY`` (``ENERGY``/``FIXED = v``/``INFO_ONLY``
    with ``METHOD`` or ``FUNCTION``), and the ``VERTICES``, ``EDGES`` (wraps, ``tension`` or
    ``density``, attached names with an optional ``-``) and ``FACES`` sections; everything
    after ``READ`` and other top-section lines are ignored.

    Parameters
    ----------
    source : str or os.PathLike
        A path, or the text itself (anything containing a newline).

    Returns
    -------
    EvolverData
    """
    if isinstance(source, (str, os.PathLike)) and "\n" not in str(source):
        with open(os.fspath(source)) as f:
            text = f.read()
    else:
        text = str(source)
    data = EvolverData()
    lines = _logical_lines(text)
    section = "top"
    i = 0
    while i < len(lines):
        ln = lines[i]
        i += 1
        if not ln:
            continue
        words = ln.split()
        head = words[0].lower()
        if head in _SECTIONS and (len(words) == 1 or not words[1][0].isdigit() or head == "read"):
            section = "faces" if head == "facets" else head
            if section == "read":
                break
            continue
        if section == "top":
            i = _parse_top(data, words, lines, i)
        elif section == "vertices":
            vid = int(words[0])
            data.vertices[vid] = np.array([float(words[1]), float(words[2])])
        elif section == "edges":
            _parse_edge(data, words)
        elif section == "faces":
            fid = int(words[0])
            edges = []
            for w in words[1:]:
                if re.fullmatch(r"-?\d+", w):
                    edges.append(int(w))
                else:
                    break
            data.faces[fid] = edges
    return data


def _parse_top(data: EvolverData, words, lines, i) -> int:
    head = words[0].lower()
    if head == "string":
        data.string = True
    elif head == "space_dimension":
        data.space_dimension = int(words[1])
    elif head in ("torus", "torus_filled"):
        data.torus = True
    elif head in ("periods", "torus_periods"):
        rows = []
        while len(rows) < data.space_dimension:
            ln = lines[i]
            i += 1
            if ln:
                rows.append([float(_expr_number(w, data.parameters)) for w in ln.split()])
        data.periods = np.array(rows)
    elif head == "parameter":
        m = re.match(r"parameter\s+(\w+)\s*=\s*(\S+)", " ".join(words), flags=re.I)
        if m:
            data.parameters[m.group(1)] = float(m.group(2))
    elif head == "method_instance" and len(words) >= 4:
        data.instances[words[1]] = words[3].lower()
    elif head == "quantity" and len(words) >= 3:
        name = words[1].rstrip(";")
        kind = words[2].lower()
        q = {"type": kind, "target": None, "function": None, "methods": []}
        rest = words[3:]
        if kind == "fixed" and rest and rest[0] == "=":
            q["target"] = float(rest[1])
            rest = rest[2:]
        low = [w.lower() for w in rest]
        if "function" in low:
            q["function"] = " ".join(rest[low.index("function") + 1 :])
        else:
            for k, w in enumerate(low):
                if w in ("method", "global_method") and k + 1 < len(rest):
                    q["methods"].append((None, rest[k + 1].lower()))
        data.quantities[name] = q
    return i


def _expr_number(w: str, params: dict) -> float:
    try:
        return float(w)
    except ValueError:
        return float(params[w])


def _parse_edge(data: EvolverData, words) -> None:
    eid, tail, head = int(words[0]), int(words[1]), int(words[2])
    k = 3
    wrap = [0, 0]
    if data.torus:
        wrap = [_SIGN_WRAP[words[3]], _SIGN_WRAP[words[4]]]
        k = 5
    tension = 1.0 if data.string else 0.0
    names = []
    known = set(data.instances) | set(data.quantities)
    while k < len(words):
        w = words[k]
        low = w.lower()
        if low in ("tension", "density"):
            tension = float(words[k + 1])
            k += 2
            continue
        sign = -1 if w.endswith("-") else 1
        name = w[:-1] if sign < 0 else w
        if name in known:
            names.append((name, sign))
        k += 1
    data.edges[eid] = {"v": (tail, head), "wrap": tuple(wrap), "tension": tension, "names": names}


def read_evolver(path: str | os.PathLike[str]) -> Tissue:
    """Read an Evolver datafile or ``dump`` (string model, torus) back into a :class:`Tissue`.

    Cells are the facets in facet-id order; vertex ids are renumbered from 0 in Evolver-id
    order (for a file written by :func:`write_evolver`, and not remeshed since, both are the
    original tissue's).
    """
    return parse_datafile(path).to_tissue()[0]

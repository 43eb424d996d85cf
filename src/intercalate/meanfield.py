"""Four-cell mean-field model of a T1 energy barrier.

Bi, Lopez, Schwarz & Manning (Soft Matter 2014) note that during a T1 most of the energy change
sits in four cells: the two that share the shrinking edge and the two at its ends. The mean field
starts each of them as a regular polygon with the edge of the unit-area hexagon,
``L = sqrt(2) / 3**(3/4)``. It then shrinks the shared edge to zero and adds up the energies of
the four cells. There is no fitting parameter. This module gives the geometry along that path,
the profile ``u_mf(l)``, the barrier ``du_mf(Q_S)``, and a comparison with simulated T1s
(Fig. 2(a) collapse, Fig. 2(c) red dotted line).

Energy and units
----------------
This is the project's vertex-model energy (:mod:`intercalate.energy`). Lengths are in units of
``sqrt(A0)`` and energies in ``K_A A0**2``. Each cell contributes
``kappa (p - p0)**2 + (a - 1)**2`` (:func:`cell_energy`), with ``kappa`` the perimeter stiffness
relative to the area stiffness, and ``u`` is the sum over the four cells.

Roles and ``Q_S``
-----------------
``shared``
    The two cells on either side of the shrinking edge (the survey's E1, E2). They *lose* a
    side in the T1.
``ends``
    The two cells that each hold one end vertex of the edge (the survey's S1, S2). They *gain*
    a side and share the new edge after the flip.

``Q_S = (6 - Z_S1) + (6 - Z_S2)`` is the topological charge of the end cells, as in the paper,
in :class:`intercalate.transition.T1Path` and in the survey's ``Q_S`` column. Every function
here takes ``Q_S`` in that convention. By default (``q_on="ends"``) it is put on the end cells,
with the shared cells hexagons. ``q_on="shared"`` puts the same charge on the shared cells
instead, ``(6 - Z_E1) + (6 - Z_E2)``, with the end cells hexagons. In the ``"ends"`` reading
``du_mf`` falls with ``Q_S`` and vanishes for ``Q_S >= 1``, as the simulated barriers do. In the
``"shared"`` reading it rises with the shared cells' charge. :func:`du_mf_cells` takes all four
side numbers of a simulated edge at once.

Geometry and degrees of freedom
-------------------------------
Only the two vertices of the shrinking edge move. Every other vertex of the four cells stays
where the regular polygon puts it. Those vertices are shared with the rest of the tissue, which
the mean field does not model, so holding them fixed is the only choice that needs no extra
assumption. The cells are therefore no longer regular along the path. The frame is fixed: the
edge lies on the y axis, centred on the origin, with ``shared1`` at ``x < 0``, ``shared2`` at
``x > 0``, ``end1`` above and ``end2`` below.

``l >= 0`` (before the flip)
    The end vertices sit at ``(0, +-l/2)``: each moves by ``s = (L - l) / 2`` along the edge
    towards its midpoint. For a shared cell both ends of one of its edges slide inwards. For an
    end cell one vertex moves outwards along the bisector of its angle.
``l < 0`` (after the flip, new edge of length ``|l|``)
    The fourfold vertex splits along the x axis into ``(+-|l|/2, 0)``. A shared cell loses a
    vertex, and the remaining one moves into the cell along its bisector. An end cell gains a
    vertex.

Every polygon is regular at ``l = L``. The cells cannot tile unless every ``Z = 6``: the angles
at an end vertex sum to ``2 pi`` only for hexagons. So this is a per-cell mean field. Each cell
sees the same local motion of the T1 vertices, and their edges need not coincide. In the
all-hexagon case the four cells tile exactly and the motion is the honeycomb T1 with the
neighbours pinned.

``start="unit_area"`` is a variant: each cell starts as the regular polygon of unit area (its
own edge ``L_Z``), and its T1 vertices move by the same fraction ``l / L`` of that edge. Relaxed
tissues have cell areas close to 1 whatever ``Z`` is, while a regular pentagon of edge ``L`` has
area 0.66 and a heptagon 1.40, so this start is closer to a relaxed tissue. For hexagons the two
starts are the same.

The path is not symmetric under ``l -> -l``. After the flip the cells have ``Z - 1`` and
``Z + 1`` sides, and even for the honeycomb the four pinned outer vertices form a
``sqrt(3) L x 2 L`` rectangle rather than a square. With the outer vertices pinned, growing the
new edge keeps raising the energy: the branch ``l < 0`` is forced work, not relaxation. The
barrier is therefore taken on ``0 <= l <= L`` only, as ``du_mf = max u - u(L)``. That maximum is
at the fourfold vertex ``l = 0`` unless the path runs downhill (then ``du_mf = 0``). Any
combination of side numbers for the four cells is a :class:`FourCellCluster`.

Comparison with simulation
--------------------------
:func:`rescale_traces` rescales a simulated trace as Fig. 2(a) does: ``x = l / L`` (the signed
T1 edge length over its initial length) and ``y = (e - e_start) / du``, where ``du`` is the
trace's own barrier. :func:`compare_barriers` averages simulated barriers per ``Q_S`` and sets
them against ``du_mf``. The plots are in :mod:`intercalate.render.figures.meanfield`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import minimize_scalar

from intercalate.geometry import (
    HEXAGON_UNIT_EDGE,
    polygon_area,
    polygon_perimeter,
    regular_polygon,
)

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Iterable, Sequence

    from numpy.typing import ArrayLike

#: ``kappa`` and ``p0`` used throughout the paper's Fig. 2.
DEFAULT_KAPPA = 1.0
DEFAULT_P0 = 3.722

#: Names of the four cells, in the order of every ``(..., 4)`` array in this module.
ROLES = ("shared1", "shared2", "end1", "end2")


def cell_energy(
    area: ArrayLike, perimeter: ArrayLike, kappa: float = DEFAULT_KAPPA, p0: float = DEFAULT_P0
) -> np.ndarray:
    """Dimensionless vertex-model energy of a cell: ``kappa (p - p0)**2 + (a - 1)**2``.

    The same per-cell energy as ``intercalate.energy.VertexModel(kappa, p0)``, written out here so
    that the mean field needs no tissue (and no pyvista). A test checks that the two agree.
    """
    return kappa * (np.asarray(perimeter) - p0) ** 2 + (np.asarray(area) - 1.0) ** 2


def _regular(n: int, edge: float):
    """Interior angle and area of the regular ``n``-gon with side ``edge``."""
    return np.pi * (1.0 - 2.0 / n), n * edge**2 / (4.0 * np.tan(np.pi / n))


def unit_area_edge(n: int) -> float:
    """Side of the regular ``n``-gon of unit area, ``sqrt(4 tan(pi/n) / n)``.

    >>> round(unit_area_edge(6), 4) == round(HEXAGON_UNIT_EDGE, 4)
    True
    """
    return float(np.sqrt(4.0 * np.tan(np.pi / n) / n))


#: Starting shapes of the four cells: ``"edge"`` (every cell a regular polygon of edge ``L``,
#: the paper's mean field) or ``"unit_area"`` (every cell a regular polygon of unit area).
STARTS = ("edge", "unit_area")


def topological_charge(z1: ArrayLike, z2: ArrayLike) -> int | np.ndarray:
    """``(6 - z1) + (6 - z2)``: the ``Q_S`` of a pair of cells with ``z1`` and ``z2`` sides.

    >>> topological_charge(5, 7), topological_charge(5, 5)
    (0, 2)
    """
    q = (6 - np.asarray(z1)) + (6 - np.asarray(z2))
    return int(q) if q.ndim == 0 else q


@dataclass(frozen=True)
class FourCellCluster:
    """The four cells of a T1 in the mean field, as a function of the signed edge length ``l``.

    Parameters
    ----------
    z_shared : (int, int)
        Sides of the two cells that share the shrinking edge (``>= 4``, since they lose one).
    z_ends : (int, int)
        Sides of the two cells at its ends (``>= 3``).
    edge : float
        Side of every starting polygon, and the reference length of ``l``. The default is the
        unit-area hexagon's, ``0.6204``.
    start : {"edge", "unit_area"}
        ``"edge"``: every cell starts as the regular polygon of side ``edge`` (the paper's mean
        field). ``"unit_area"``: every cell starts as the regular polygon of unit area, of side
        :func:`unit_area_edge`, and its T1 vertices move by the same fraction ``l / edge`` of
        its own side.

    Examples
    --------
    >>> c = FourCellCluster((5, 5))
    >>> round(c.barrier(kappa=1.0, p0=3.722), 4)
    1.6597
    >>> c.q_s, c.q_shared
    (0, 2)
    >>> sorted(c.polygons(0.0))
    ['end1', 'end2', 'shared1', 'shared2']
    """

    z_shared: tuple[int, int] = (6, 6)
    z_ends: tuple[int, int] = (6, 6)
    edge: float = HEXAGON_UNIT_EDGE
    start: str = "edge"

    def __post_init__(self):
        zs = tuple(int(z) for z in self.z_shared)
        ze = tuple(int(z) for z in self.z_ends)
        if len(zs) != 2 or len(ze) != 2:
            raise ValueError("z_shared and z_ends each take two side numbers")
        if min(zs) < 4:
            raise ValueError(f"the shared cells lose a side and need >= 4 sides, got {zs}")
        if min(ze) < 3:
            raise ValueError(f"a polygon needs >= 3 sides, got z_ends={ze}")
        if not self.edge > 0:
            raise ValueError(f"edge must be positive, got {self.edge}")
        if self.start not in STARTS:
            raise ValueError(f"start must be one of {STARTS}, got {self.start!r}")
        object.__setattr__(self, "z_shared", zs)
        object.__setattr__(self, "z_ends", ze)

    @property
    def sides(self) -> tuple[int, int, int, int]:
        """Starting side numbers in :data:`ROLES` order."""
        return self.z_shared + self.z_ends

    @property
    def q_s(self) -> int:
        """``Q_S = (6 - Z_S1) + (6 - Z_S2)``, the topological charge of the end cells."""
        return int(topological_charge(*self.z_ends))

    @property
    def q_shared(self) -> int:
        """``(6 - Z_E1) + (6 - Z_E2)``, the topological charge of the shared cells."""
        return int(topological_charge(*self.z_shared))

    @property
    def cell_edges(self) -> tuple[float, float, float, float]:
        """Starting side of each cell's regular polygon, in :data:`ROLES` order."""
        if self.start == "edge":
            return (float(self.edge),) * 4
        return tuple(unit_area_edge(n) for n in self.sides)

    def _check_length(self, l):
        l = np.asarray(l, dtype=float)
        if np.any(np.abs(l) > self.edge * (1 + 1e-12)):
            raise ValueError(f"the path runs over -L <= l <= L with L = {self.edge}")
        return l

    # --- route 1: vertex coordinates ------------------------------------------------------
    def polygons(self, l: float) -> dict[str, np.ndarray]:
        """Vertex coordinates of the four cells at signed edge length ``l``.

        Returns
        -------
        dict
            :data:`ROLES` -> ndarray ``(n, 2)``, counter-clockwise. At ``l = 0`` a shared
            cell keeps both (coincident) ends of its collapsed edge. For ``l < 0`` it has
            ``Z - 1`` vertices and an end cell ``Z + 1``. With ``start="unit_area"`` each cell
            is drawn at its own scale: its T1 edge has length ``l * L_Z / L``.
        """
        l = float(self._check_length(l))
        out = {}
        edges = dict(zip(ROLES, self.cell_edges, strict=True))
        for name, n, mirror in (
            ("shared1", self.z_shared[0], 1.0),
            ("shared2", self.z_shared[1], -1.0),
        ):
            L = edges[name]
            lc = l * L / self.edge
            h, t = 0.5 * lc, -0.5 * lc
            # Regular n-gon left of the y axis; its edge (0, L/2)-(0, -L/2) is vertices 0 and n-1.
            apothem = L / (2 * np.tan(np.pi / n))
            xy = regular_polygon(n, _regular(n, L)[1], center=(-apothem, 0.0), phase=np.pi / n)
            if lc >= 0:
                xy[0], xy[-1] = (0.0, h), (0.0, -h)
            else:
                xy = xy[:-1]
                xy[0] = (-t, 0.0)
            out[name] = _mirror(xy, np.array([mirror, 1.0]))
        for name, n, mirror in (("end1", self.z_ends[0], 1.0), ("end2", self.z_ends[1], -1.0)):
            L = edges[name]
            lc = l * L / self.edge
            h, t = 0.5 * lc, -0.5 * lc
            # Regular n-gon above the x axis, vertex 0 at (0, L/2) and its bisector along +y.
            circumradius = L / (2 * np.sin(np.pi / n))
            center = (0.0, L / 2 + circumradius)
            xy = regular_polygon(n, _regular(n, L)[1], center=center, phase=-np.pi / 2)
            if lc >= 0:
                xy[0] = (0.0, h)
            else:
                xy = np.vstack([[(-t, 0.0), (t, 0.0)], xy[1:]])
            out[name] = _mirror(xy, np.array([1.0, mirror]))
        return out

    # --- route 2: closed form ----------------------------------------------------------------
    def shapes(self, l: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Areas and perimeters of the four cells in closed form, for scalar or array ``l``.

        Returns
        -------
        area, perimeter : ndarray, shape ``l.shape + (4,)``
            In :data:`ROLES` order.
        """
        l = self._check_length(l)
        before = l >= 0
        areas, perims = [], []
        edges = self.cell_edges
        for k, n in enumerate(self.sides):
            L = edges[k]
            lc = l * L / self.edge
            s = (L - np.where(before, lc, 0.0)) / 2  # how far each end vertex has moved inwards
            t = -np.where(before, 0.0, lc) / 2  # half the new edge
            th, a0 = _regular(n, L)
            if k < 2:  # a shared cell
                areas.append(
                    np.where(
                        before,
                        a0 - L * s * np.sin(th),
                        a0 - 0.5 * L**2 * np.sin(th) - 0.5 * L * (1 - 2 * np.cos(th)) * t,
                    )
                )
                perims.append(
                    np.where(
                        before,
                        (n - 3) * L + lc + 2 * np.sqrt(L**2 - 2 * L * s * np.cos(th) + s**2),
                        (n - 3) * L + 2 * np.hypot(L * np.sin(th) - t, L * (0.5 - np.cos(th))),
                    )
                )
            else:  # an end cell
                half = th / 2
                areas.append(
                    np.where(
                        before,
                        a0 + L * s * np.sin(half),
                        a0 + 0.5 * L**2 * np.sin(half) + L * (0.5 + np.cos(half)) * t,
                    )
                )
                perims.append(
                    np.where(
                        before,
                        (n - 2) * L + 2 * np.sqrt(L**2 + 2 * L * s * np.cos(half) + s**2),
                        (n - 2) * L
                        + 2 * t
                        + 2 * np.hypot(L * np.sin(half) - t, L * (0.5 + np.cos(half))),
                    )
                )
        return np.stack(areas, axis=-1), np.stack(perims, axis=-1)

    def energy(
        self,
        l: ArrayLike,
        kappa: float = DEFAULT_KAPPA,
        p0: float = DEFAULT_P0,
        *,
        method: str = "closed",
    ) -> float | np.ndarray:
        """Total energy ``u_mf(l)`` of the four cells.

        Parameters
        ----------
        l : float or array_like
            Signed edge length, ``-L <= l <= L``.
        method : {"closed", "polygons"}
            ``"closed"`` uses :meth:`shapes`. ``"polygons"`` builds :meth:`polygons` and measures
            them with :func:`~intercalate.geometry.polygon_area` and
            :func:`~intercalate.geometry.polygon_perimeter`. The two routes agree to round-off.
        """
        if method == "closed":
            a, p = self.shapes(l)
        elif method == "polygons":
            ls = self._check_length(l)
            shp = [
                [(polygon_area(xy), polygon_perimeter(xy)) for xy in self.polygons(x).values()]
                for x in ls.ravel()
            ]
            ap = np.asarray(shp, dtype=float).reshape(ls.shape + (4, 2))
            a, p = ap[..., 0], ap[..., 1]
        else:
            raise ValueError(f"method must be 'closed' or 'polygons', got {method!r}")
        return cell_energy(a, p, kappa, p0).sum(axis=-1)

    def barrier(self, kappa: float = DEFAULT_KAPPA, p0: float = DEFAULT_P0) -> float:
        """``du_mf = max_{0 <= l <= L} u(l) - u(L)``, the pre-flip barrier (``>= 0``)."""
        return self.saddle(kappa, p0)[1]

    def saddle(
        self, kappa: float = DEFAULT_KAPPA, p0: float = DEFAULT_P0, *, n: int = 513
    ) -> tuple[float, float]:
        """Where the pre-flip path peaks: ``(l_max, du_mf)``.

        The maximum of ``u(l) - u(L)`` over ``0 <= l <= L``, found on an ``n``-point grid and
        refined by a bounded scalar search if it lies inside the interval.
        """
        grid = np.linspace(0.0, self.edge, n)
        u = self.energy(grid, kappa, p0)
        i = int(np.argmax(u))
        l_max, u_max = grid[i], u[i]
        if 0 < i < n - 1:
            res = minimize_scalar(
                lambda x: -self.energy(x, kappa, p0),
                bounds=(grid[i - 1], grid[i + 1]),
                method="bounded",
                options={"xatol": 1e-12},
            )
            if -res.fun > u_max:
                l_max, u_max = float(res.x), float(-res.fun)
        return float(l_max), float(u_max - u[-1])


def _mirror(xy: np.ndarray, flip: np.ndarray) -> np.ndarray:
    """Reflect ``xy`` by ``flip`` (components +-1), keeping the vertex order counter-clockwise."""
    xy = xy * flip
    return xy[::-1].copy() if np.prod(flip) < 0 else xy


# --- barriers as functions of Q_S -------------------------------------------------------------
#: The two readings of which pair carries ``Q_S`` (see the module docstring).
Q_ON = ("ends", "shared")


def qs_splits(q_s: int, z_min: int = 4, z_max: int = 9) -> list[tuple[int, int]]:
    """Side numbers ``(z1, z2)``, ``z1 <= z2``, of a pair with charge ``Q_S``.

    ``(6 - z1) + (6 - z2) = Q_S``, i.e. ``z1 + z2 = 12 - Q_S``, with ``z_min <= z <= z_max``.

    >>> qs_splits(0)
    [(4, 8), (5, 7), (6, 6)]
    """
    total = 12 - int(q_s)
    return [(z, total - z) for z in range(z_min, total // 2 + 1) if z_min <= total - z <= z_max]


def even_split(q_s: int) -> tuple[int, int]:
    """The even split of ``Q_S``: side numbers equal or differing by one (smaller first).

    >>> even_split(0), even_split(1), even_split(-3)
    ((6, 6), (5, 6), (7, 8))
    """
    total = 12 - int(q_s)
    return (total // 2, total - total // 2)


def cluster_for_qs(
    q_s: int, split: tuple[int, int] | None = None, *, q_on: str = "ends", start: str = "edge"
) -> FourCellCluster:
    """The mean-field cluster for a given ``Q_S``, with the other pair hexagonal.

    Parameters
    ----------
    q_s : int
        ``Q_S = (6 - Z_1) + (6 - Z_2)`` of the pair that ``q_on`` names.
    split : (int, int), optional
        The side numbers ``(Z_1, Z_2)`` of that pair, with ``(6 - Z_1) + (6 - Z_2) = q_s``.
        Default: :func:`even_split`.
    q_on : {"ends", "shared"}
        Which pair carries ``Q_S``: the cells at the ends of the shrinking edge (default, the
        paper's S1 and S2), or the cells that share it.
    start : {"edge", "unit_area"}
        Starting shapes, see :class:`FourCellCluster`.

    Examples
    --------
    >>> cluster_for_qs(2).z_ends, cluster_for_qs(2, q_on="shared").z_shared
    ((5, 5), (5, 5))
    """
    q_s = int(q_s)
    split = even_split(q_s) if split is None else tuple(int(z) for z in split)
    if int(topological_charge(*split)) != q_s:
        raise ValueError(f"split {split} has charge {int(topological_charge(*split))}, not {q_s}")
    if q_on == "ends":
        return FourCellCluster(z_shared=(6, 6), z_ends=split, start=start)
    if q_on == "shared":
        return FourCellCluster(z_shared=split, z_ends=(6, 6), start=start)
    raise ValueError(f"q_on must be one of {Q_ON}, got {q_on!r}")


def du_mf(
    q_s: ArrayLike,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    q_on: str = "ends",
    start: str = "edge",
) -> np.ndarray:
    """Mean-field barrier ``du_mf(Q_S)`` for the even split of ``Q_S`` (scalar or array).

    For an unequal split, use ``cluster_for_qs(q_s, split).barrier(kappa, p0)``.

    Examples
    --------
    >>> du_mf([-2, 0, 2]).round(4)
    array([1.6784, 0.529 , 0.    ])
    """
    q = np.asarray(q_s)
    out = [cluster_for_qs(int(x), q_on=q_on, start=start).barrier(kappa, p0) for x in q.ravel()]
    return np.asarray(out, dtype=float).reshape(q.shape)


def du_mf_cells(
    z_e1: ArrayLike,
    z_e2: ArrayLike,
    z_s1: ArrayLike,
    z_s2: ArrayLike,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    start: str = "edge",
) -> np.ndarray:
    """Mean-field barrier of each edge from all four side numbers (arrays, one per edge).

    ``z_e1, z_e2`` are the sides of the cells sharing the edge and ``z_s1, z_s2`` those of the
    end cells (the survey's ``Z_E1 .. Z_S2``). Each distinct combination is computed once. An
    edge whose shared cell has fewer than 4 sides, or whose end cell has fewer than 3 (or a
    missing side number, ``-1`` in the survey), gets NaN.

    Examples
    --------
    >>> du_mf_cells([6, 5], [6, 5], [6, 6], [6, 6]).round(4)
    array([0.529 , 1.6597])
    """
    zs = [np.asarray(z, dtype=float).ravel() for z in (z_e1, z_e2, z_s1, z_s2)]
    n = zs[0].size
    if any(z.size != n for z in zs):
        raise ValueError("the four side-number arrays must have the same length")
    out = np.full(n, np.nan)
    cache: dict[tuple[int, ...], float] = {}
    for i in range(n):
        z = tuple(zs[k][i] for k in range(4))
        if not all(np.isfinite(z)) or min(z[:2]) < 4 or min(z[2:]) < 3:
            continue
        key = tuple(int(v) for v in z)
        if key not in cache:
            c = FourCellCluster(key[:2], key[2:], start=start)
            cache[key] = c.barrier(kappa, p0)
        out[i] = cache[key]
    return out


# --- comparison with simulation ----------------------------------------------------------------
def rescale_traces(
    traces: Iterable[tuple[Sequence[float], Sequence[float], float]],
    barriers: Sequence[float] | None = None,
    *,
    min_barrier: float = 0.0,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Rescale T1 energy traces as in Fig. 2(a).

    Parameters
    ----------
    traces : iterable of (signed_length, energy, L)
        One entry per T1. ``signed_length`` is the T1 edge length, positive before the flip and
        negative after. ``energy`` is the energy at each sample, in any consistent units. Only
        differences are used, so the total tissue energy will do. ``L`` is the initial edge
        length. The first sample is taken as the starting state.
    barriers : sequence of float, optional
        Energy scale for each trace. Default: its own barrier, ``max(energy) - energy[0]``, which
        is the collapse of Fig. 2(a). Passing ``du_mf`` of each trace's ``Q_S`` instead tests the
        magnitude as well as the shape.
    min_barrier : float
        Traces whose barrier is ``<= min_barrier`` cannot be rescaled. They are dropped with a
        warning.

    Returns
    -------
    list of (x, y)
        ``x = signed_length / L`` and ``y = (energy - energy[0]) / barrier``. With its own
        barrier, each kept trace starts at ``(x0, 0)`` and peaks at ``y = 1``.
    """
    traces = list(traces)
    if barriers is not None and len(barriers) != len(traces):
        raise ValueError(f"{len(barriers)} barriers for {len(traces)} traces")
    out, dropped = [], 0
    for k, (s, e, L) in enumerate(traces):
        s, e = np.asarray(s, dtype=float), np.asarray(e, dtype=float)
        if s.shape != e.shape or s.ndim != 1 or s.size < 2:
            raise ValueError(f"trace {k}: length and energy must be 1-d of equal size >= 2")
        if not L > 0:
            raise ValueError(f"trace {k}: initial length must be positive, got {L}")
        du = float(e.max() - e[0]) if barriers is None else float(barriers[k])
        if not du > min_barrier:
            dropped += 1
            continue
        out.append((s / L, (e - e[0]) / du))
    if dropped:
        warnings.warn(
            f"dropped {dropped} trace(s) with barrier <= {min_barrier}", UserWarning, stacklevel=2
        )
    return out


@dataclass(frozen=True)
class BarrierTable:
    """Mean simulated barrier per ``Q_S`` against the mean field (one row per ``Q_S``).

    ``du_sem`` is NaN for fewer than two samples. ``du_mean`` is NaN for none. ``ratio`` is
    ``du_mean / du_mf`` and is NaN where ``du_mf = 0``. ``du_mf_edges`` is the mean over the
    row's edges of each edge's own mean-field barrier (:func:`du_mf_cells`), and
    ``ratio_edges = du_mean / du_mf_edges``; both are NaN when no per-edge values were given.
    """

    q_s: np.ndarray
    du_mf: np.ndarray
    du_mean: np.ndarray
    du_sem: np.ndarray
    count: np.ndarray
    ratio: np.ndarray
    du_mf_edges: np.ndarray | None = None
    ratio_edges: np.ndarray | None = None

    def to_markdown(self, digits: int = 3) -> str:
        """The README table: Q_S, du_mf, mean simulated du +- s.e., n, ratio (and the per-edge
        mean field when it was given)."""

        def f(x):
            return "—" if not np.isfinite(x) else f"{x:.{digits}f}"

        per_edge = self.du_mf_edges is not None and np.isfinite(self.du_mf_edges).any()
        head = "| Q_S | du_mf | mean simulated du ± s.e. | n | ratio sim / mf |"
        rule = "|---:|---:|---:|---:|---:|"
        if per_edge:
            head += " per-edge du_mf | ratio sim / per-edge |"
            rule += "---:|---:|"
        rows = [head, rule]
        for i, q in enumerate(self.q_s):
            n = int(self.count[i])
            sim = "—" if n == 0 else f"{f(self.du_mean[i])} ± {f(self.du_sem[i])}"
            row = f"| {q} | {f(self.du_mf[i])} | {sim} | {n} | {f(self.ratio[i])} |"
            if per_edge:
                row += f" {f(self.du_mf_edges[i])} | {f(self.ratio_edges[i])} |"
            rows.append(row)
        return "\n".join(rows)


def _ratio(num, den):
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def compare_barriers(
    q_s: ArrayLike,
    du: ArrayLike,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    q_values: ArrayLike | None = None,
    q_on: str = "ends",
    start: str = "edge",
    du_mf_edges: ArrayLike | None = None,
) -> BarrierTable:
    """Group simulated barriers by ``Q_S`` and set them against ``du_mf(Q_S)``.

    Parameters
    ----------
    q_s : array_like of int
        ``Q_S`` of each simulated T1, counted before the flip on the pair ``q_on`` names:
        ``(6 - Z_S1) + (6 - Z_S2)`` for ``"ends"`` (the survey's ``Q_S`` column),
        ``(6 - Z_E1) + (6 - Z_E2)`` for ``"shared"``.
    du : array_like of float
        Its barrier, in the same units as the mean field (``K_A A0**2``, as in ``VertexModel``).
    kappa, p0 : float
        Parameters of the simulation, used for the mean field.
    q_values : array_like of int, optional
        Rows to report. Default: the ``Q_S`` present in the data. Rows with no data get count 0.
    q_on, start : str
        Passed to :func:`du_mf`.
    du_mf_edges : array_like of float, optional
        Each edge's own mean-field barrier (:func:`du_mf_cells`), averaged per row (NaNs
        ignored).
    """
    q_s = np.asarray(q_s)
    du = np.asarray(du, dtype=float)
    if q_s.shape != du.shape or q_s.ndim != 1:
        raise ValueError("q_s and du must be 1-d arrays of the same length")
    if q_s.size and not np.array_equal(q_s, np.round(q_s)):
        raise ValueError("Q_S must be whole numbers")
    q_s = q_s.astype(int)
    if du_mf_edges is not None:
        du_mf_edges = np.asarray(du_mf_edges, dtype=float)
        if du_mf_edges.shape != du.shape:
            raise ValueError("du_mf_edges must have one value per edge")
    rows = np.unique(q_s) if q_values is None else np.unique(np.asarray(q_values, dtype=int))
    mean, sem, count, edge_mf = [], [], [], []
    for q in rows:
        m = q_s == q
        x = du[m]
        count.append(x.size)
        mean.append(x.mean() if x.size else np.nan)
        sem.append(x.std(ddof=1) / np.sqrt(x.size) if x.size > 1 else np.nan)
        if du_mf_edges is not None:
            y = du_mf_edges[m]
            y = y[np.isfinite(y)]
            edge_mf.append(y.mean() if y.size else np.nan)
    mf = du_mf(rows, kappa, p0, q_on=q_on, start=start)
    mean = np.asarray(mean, dtype=float)
    edge_mf = np.asarray(edge_mf, dtype=float) if du_mf_edges is not None else None
    return BarrierTable(
        rows,
        mf,
        mean,
        np.asarray(sem, dtype=float),
        np.asarray(count),
        _ratio(mean, mf),
        edge_mf,
        None if edge_mf is None else _ratio(mean, edge_mf),
    )

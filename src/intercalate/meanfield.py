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

Roles
-----
``shared``
    The two cells on either side of the shrinking edge. They *lose* a side in the T1.
``ends``
    The two cells that each hold one end vertex of the edge. They *gain* a side and share the new
    edge after the flip.

The survey (``intercalate.survey.store.RESULT_FIELDS``) calls the shared pair E1, E2 and the end
pair S1, S2.

``Q_S`` is the sum of the sides of one pair. The module default puts it on the **shared** pair
(``q_on="shared"``, the survey's ``Z_E1 + Z_E2``), with the end cells hexagons. The issue's
wording gives ``Z_S`` to the end cells instead (the survey's ``Z_S1 + Z_S2``). With equal-edge
regular polygons that reading makes ``du_mf`` *increase* with ``Q_S``, so it contradicts the
result the model is meant to reproduce (lower ``Q_S``, higher barrier). The reason is that a
regular pentagon of edge ``L`` has ``a = 0.66 < 1`` and ``p = 3.10 < p0``. Pulling a vertex away
from it, as happens to an end cell, lowers its energy. Shrinking one of its edges, as happens to
a shared cell, raises it. The literal reading stays available as ``q_on="ends"``. The
comparison must count the same pair in the simulation as ``q_on`` does in the mean field. See
``docs/readme/meanfield.md``.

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
them against ``du_mf``. The plots are :func:`plot_collapse` and :func:`plot_barrier_vs_qs`.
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

#: ``kappa`` and ``p0`` used throughout the paper's Fig. 2.
DEFAULT_KAPPA = 1.0
DEFAULT_P0 = 3.722

#: Names of the four cells, in the order of every ``(..., 4)`` array in this module.
ROLES = ("shared1", "shared2", "end1", "end2")


def cell_energy(area, perimeter, kappa: float = DEFAULT_KAPPA, p0: float = DEFAULT_P0):
    """Dimensionless vertex-model energy of a cell: ``kappa (p - p0)**2 + (a - 1)**2``.

    The same per-cell energy as ``intercalate.energy.VertexModel(kappa, p0)``, written out here so
    that the mean field needs no tissue (and no pyvista). A test checks that the two agree.
    """
    return kappa * (np.asarray(perimeter) - p0) ** 2 + (np.asarray(area) - 1.0) ** 2


def _regular(n: int, edge: float):
    """Interior angle and area of the regular ``n``-gon with side ``edge``."""
    return np.pi * (1.0 - 2.0 / n), n * edge**2 / (4.0 * np.tan(np.pi / n))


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
        Side of every starting polygon. The default is the unit-area hexagon's, ``0.6204``.

    Examples
    --------
    >>> c = FourCellCluster((5, 5))
    >>> round(c.barrier(kappa=1.0, p0=3.722), 4)
    1.6597
    >>> sorted(c.polygons(0.0))
    ['end1', 'end2', 'shared1', 'shared2']
    """

    z_shared: tuple[int, int] = (6, 6)
    z_ends: tuple[int, int] = (6, 6)
    edge: float = HEXAGON_UNIT_EDGE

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
        object.__setattr__(self, "z_shared", zs)
        object.__setattr__(self, "z_ends", ze)

    @property
    def sides(self) -> tuple[int, int, int, int]:
        """Starting side numbers in :data:`ROLES` order."""
        return self.z_shared + self.z_ends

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
            ``Z - 1`` vertices and an end cell ``Z + 1``.
        """
        l = float(self._check_length(l))
        L, h, t = self.edge, 0.5 * l, -0.5 * l
        out = {}
        for name, n, mirror in (
            ("shared1", self.z_shared[0], 1.0),
            ("shared2", self.z_shared[1], -1.0),
        ):
            # Regular n-gon left of the y axis; its edge (0, L/2)-(0, -L/2) is vertices 0 and n-1.
            apothem = L / (2 * np.tan(np.pi / n))
            xy = regular_polygon(n, _regular(n, L)[1], center=(-apothem, 0.0), phase=np.pi / n)
            if l >= 0:
                xy[0], xy[-1] = (0.0, h), (0.0, -h)
            else:
                xy = xy[:-1]
                xy[0] = (-t, 0.0)
            out[name] = _mirror(xy, np.array([mirror, 1.0]))
        for name, n, mirror in (("end1", self.z_ends[0], 1.0), ("end2", self.z_ends[1], -1.0)):
            # Regular n-gon above the x axis, vertex 0 at (0, L/2) and its bisector along +y.
            circumradius = L / (2 * np.sin(np.pi / n))
            center = (0.0, L / 2 + circumradius)
            xy = regular_polygon(n, _regular(n, L)[1], center=center, phase=-np.pi / 2)
            if l >= 0:
                xy[0] = (0.0, h)
            else:
                xy = np.vstack([[(-t, 0.0), (t, 0.0)], xy[1:]])
            out[name] = _mirror(xy, np.array([1.0, mirror]))
        return out

    # --- route 2: closed form ----------------------------------------------------------------
    def shapes(self, l) -> tuple[np.ndarray, np.ndarray]:
        """Areas and perimeters of the four cells in closed form, for scalar or array ``l``.

        Returns
        -------
        area, perimeter : ndarray, shape ``l.shape + (4,)``
            In :data:`ROLES` order.
        """
        l = self._check_length(l)
        L = self.edge
        before = l >= 0
        s = (L - np.where(before, l, 0.0)) / 2  # how far each end vertex has moved inwards
        t = -np.where(before, 0.0, l) / 2  # half the new edge
        areas, perims = [], []
        for n in self.z_shared:
            th, a0 = _regular(n, L)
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
                    (n - 3) * L + l + 2 * np.sqrt(L**2 - 2 * L * s * np.cos(th) + s**2),
                    (n - 3) * L + 2 * np.hypot(L * np.sin(th) - t, L * (0.5 - np.cos(th))),
                )
            )
        for n in self.z_ends:
            th, a0 = _regular(n, L)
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

    def energy(self, l, kappa: float = DEFAULT_KAPPA, p0: float = DEFAULT_P0, *, method="closed"):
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

    def saddle(self, kappa: float = DEFAULT_KAPPA, p0: float = DEFAULT_P0, *, n: int = 513):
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
def qs_splits(q_s: int, z_min: int = 4, z_max: int = 9) -> list[tuple[int, int]]:
    """Splits ``(z1, z2)``, ``z1 <= z2``, of ``Q_S = z1 + z2`` with ``z_min <= z <= z_max``."""
    q_s = int(q_s)
    return [(z, q_s - z) for z in range(z_min, q_s // 2 + 1) if z_min <= q_s - z <= z_max]


def cluster_for_qs(
    q_s: int, split: tuple[int, int] | None = None, *, q_on: str = "shared"
) -> FourCellCluster:
    """The mean-field cluster for a given ``Q_S``, with the other pair hexagonal.

    Parameters
    ----------
    split : (int, int), optional
        ``(Z_S1, Z_S2)``, summing to ``q_s``. Default: the even split
        ``(q_s // 2, q_s - q_s // 2)``.
    q_on : {"shared", "ends"}
        Which pair ``Q_S`` counts: the cells sharing the shrinking edge (default), or the cells
        at its ends (the issue's literal wording; see the module docstring).
    """
    q_s = int(q_s)
    split = (q_s // 2, q_s - q_s // 2) if split is None else tuple(int(z) for z in split)
    if sum(split) != q_s:
        raise ValueError(f"split {split} does not add up to Q_S = {q_s}")
    if q_on == "shared":
        return FourCellCluster(z_shared=split, z_ends=(6, 6))
    if q_on == "ends":
        return FourCellCluster(z_shared=(6, 6), z_ends=split)
    raise ValueError(f"q_on must be 'shared' or 'ends', got {q_on!r}")


def du_mf(q_s, kappa: float = DEFAULT_KAPPA, p0: float = DEFAULT_P0, *, q_on: str = "shared"):
    """Mean-field barrier ``du_mf(Q_S)`` for the even split of ``Q_S`` (scalar or array).

    For an unequal split, use ``cluster_for_qs(q_s, split).barrier(kappa, p0)``.

    Examples
    --------
    >>> du_mf([10, 12, 14]).round(4)
    array([1.6597, 0.529 , 0.    ])
    """
    q = np.asarray(q_s)
    out = [cluster_for_qs(int(x), q_on=q_on).barrier(kappa, p0) for x in q.ravel()]
    return np.asarray(out, dtype=float).reshape(q.shape)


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
    ``du_mean / du_mf`` and is NaN where ``du_mf = 0``.
    """

    q_s: np.ndarray
    du_mf: np.ndarray
    du_mean: np.ndarray
    du_sem: np.ndarray
    count: np.ndarray
    ratio: np.ndarray

    def to_markdown(self, digits: int = 3) -> str:
        """The README table: Q_S, du_mf, mean simulated du +- s.e. (n), ratio."""

        def f(x):
            return "—" if not np.isfinite(x) else f"{x:.{digits}f}"

        rows = [
            "| Q_S | du_mf | mean simulated du ± s.e. (n) | ratio sim / mf |",
            "|---:|---:|---:|---:|",
        ]
        for q, m, d, e, n, r in zip(
            self.q_s, self.du_mf, self.du_mean, self.du_sem, self.count, self.ratio, strict=True
        ):
            sim = "—" if n == 0 else f"{f(d)} ± {f(e)} ({n})"
            rows.append(f"| {q} | {f(m)} | {sim} | {f(r)} |")
        return "\n".join(rows)


def compare_barriers(
    q_s,
    du,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    q_values=None,
    q_on: str = "shared",
) -> BarrierTable:
    """Group simulated barriers by ``Q_S`` and set them against ``du_mf(Q_S)``.

    Parameters
    ----------
    q_s : array_like of int
        ``Q_S`` of each simulated T1, counted before the flip on the pair ``q_on`` names.
    du : array_like of float
        Its barrier, in the same units as the mean field (``K_A A0**2``, as in ``VertexModel``).
    kappa, p0 : float
        Parameters of the simulation, used for the mean field.
    q_values : array_like of int, optional
        Rows to report. Default: the ``Q_S`` present in the data. Rows with no data get count 0.
    """
    q_s = np.asarray(q_s)
    du = np.asarray(du, dtype=float)
    if q_s.shape != du.shape or q_s.ndim != 1:
        raise ValueError("q_s and du must be 1-d arrays of the same length")
    if q_s.size and not np.array_equal(q_s, np.round(q_s)):
        raise ValueError("Q_S must be whole numbers")
    q_s = q_s.astype(int)
    rows = np.unique(q_s) if q_values is None else np.unique(np.asarray(q_values, dtype=int))
    mean, sem, count = [], [], []
    for q in rows:
        x = du[q_s == q]
        count.append(x.size)
        mean.append(x.mean() if x.size else np.nan)
        sem.append(x.std(ddof=1) / np.sqrt(x.size) if x.size > 1 else np.nan)
    mf = du_mf(rows, kappa, p0, q_on=q_on)
    mean = np.asarray(mean, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(mf > 0, mean / np.where(mf > 0, mf, 1.0), np.nan)
    return BarrierTable(rows, mf, mean, np.asarray(sem, dtype=float), np.asarray(count), ratio)


# --- plots -----------------------------------------------------------------------------------
def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure().add_subplot()
    return ax


def plot_cluster(cluster: FourCellCluster, l: float, ax=None, **kwargs):
    """Draw the four cells at signed edge length ``l`` (shared pair blue, end pair orange)."""
    ax = _axes(ax)
    colors = {"shared1": "C0", "shared2": "C0", "end1": "C1", "end2": "C1"}
    for name, xy in cluster.polygons(l).items():
        closed = np.vstack([xy, xy[:1]])
        ax.fill(*closed.T, color=colors[name], alpha=0.25, lw=0)
        ax.plot(*closed.T, color=colors[name], **kwargs)
    ax.set_aspect("equal")
    ax.set_title(f"$l/L$ = {l / cluster.edge:.2f}")
    return ax


def plot_profiles(
    q_s: Iterable[int] = (8, 10, 12),
    ax=None,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    rescaled: bool = True,
    after: bool = False,
    q_on: str = "shared",
    n: int = 201,
    **kwargs,
):
    """Mean-field profiles against ``l / L`` for the even split of each ``Q_S``.

    ``rescaled=True`` draws ``(u - u(L)) / du_mf``, the Fig. 2(a) curve, and skips ``Q_S`` with
    ``du_mf = 0``. ``rescaled=False`` draws ``u - u(L)``. ``after=True`` also draws the
    pinned-vertex continuation past the flip (``-1 <= l/L < 0``), dotted. That branch is not a
    relaxation path.
    """
    ax = _axes(ax)
    for k, q in enumerate(q_s):
        c = cluster_for_qs(q, q_on=q_on)
        du = c.barrier(kappa, p0)
        if rescaled and du <= 0:
            continue
        scale = du if rescaled else 1.0
        x = np.linspace(1.0, 0.0, n)
        u0 = c.energy(c.edge, kappa, p0)
        (line,) = ax.plot(
            x,
            (c.energy(x * c.edge, kappa, p0) - u0) / scale,
            label=f"MF $Q_S$={q}",
            **{"color": f"C{k}", **kwargs},
        )
        if after:
            xa = np.linspace(0.0, -1.0, n)
            ax.plot(
                xa, (c.energy(xa * c.edge, kappa, p0) - u0) / scale, ":", color=line.get_color()
            )
    ax.set_xlabel("$l / L$")
    ax.set_ylabel(r"$\Delta u / \Delta u_{\rm barrier}$" if rescaled else r"$u - u(L)$")
    return ax


def plot_collapse(
    traces=(),
    ax=None,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    q_s: Iterable[int] = (8, 10, 12),
    q_on: str = "shared",
):
    """Fig. 2(a): rescaled simulated traces (grey) over the rescaled mean-field profiles.

    ``traces`` takes the same input as :func:`rescale_traces` and may be empty. The mean field
    is drawn for each ``Q_S`` in ``q_s``. Its rescaled shape depends on ``Q_S``: it is nearly
    linear at ``Q_S = 8`` and quadratic at ``Q_S = 12``, so it is a band, not one universal
    curve.
    """
    ax = _axes(ax)
    for x, y in rescale_traces(traces):
        ax.plot(x, y, color="0.6", lw=0.6, alpha=0.6)
    plot_profiles(q_s, ax, kappa, p0, rescaled=True, q_on=q_on, lw=2)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.legend(frameon=False)
    return ax


def plot_barrier_vs_qs(
    table: BarrierTable | None = None,
    ax=None,
    kappa: float = DEFAULT_KAPPA,
    p0: float = DEFAULT_P0,
    *,
    q_s: Iterable[int] | None = None,
    splits: bool = True,
    q_on: str = "shared",
):
    """Fig. 2(c): mean simulated barrier per ``Q_S`` with the mean-field red dotted line.

    ``table`` (from :func:`compare_barriers`) supplies the simulated means and standard errors
    and is optional. ``q_s`` sets the range of the line: the table's rows if given, else 8..16.
    ``splits=True`` also marks ``du_mf`` for the other splits of each ``Q_S`` into two side
    numbers (:func:`qs_splits`). The even split is the line.
    """
    ax = _axes(ax)
    if q_s is None:
        q_s = table.q_s if table is not None else np.arange(8, 17)
    q_s = np.asarray(list(q_s), dtype=int)
    ax.plot(q_s, du_mf(q_s, kappa, p0, q_on=q_on), "r:", lw=2, label="mean field (even split)")
    if splits:
        pts = [
            (q, cluster_for_qs(q, sp, q_on=q_on).barrier(kappa, p0))
            for q in q_s
            for sp in qs_splits(q)
            if sp[1] - sp[0] > 1
        ]
        if pts:
            ax.plot(*np.array(pts).T, "r+", label="mean field, other splits")
    if table is not None:
        has = table.count > 0
        ax.errorbar(
            table.q_s[has],
            table.du_mean[has],
            yerr=np.nan_to_num(table.du_sem[has]),
            fmt="ko",
            ms=4,
            capsize=2,
            label="simulation",
        )
    ax.set_xlabel("$Q_S$")
    ax.set_ylabel(r"$\Delta u$")
    ax.legend(frameon=False)
    return ax

"""The vertex-model energy, its separate terms, and its analytic gradient.

Dimensionless form (Bi, Lopez, Schwarz & Manning, Soft Matter 2014), lengths in units of
``sqrt(A0)`` and energies in units of ``K_A * A0**2``::

    u_i = kappa * (p_i - p0)**2 + (a_i - a0_i)**2

Expanded, ``u_i = kappa*p_i**2 - 2*kappa*p0*p_i + kappa*p0**2 + (a_i - 1)**2``. The paper
prints the linear term as ``+2*kappa*p0*p_i``; that sign is a misprint: only with
``-2*kappa*p0*p_i`` is the regular unit-area hexagon (``p = sqrt(8*sqrt(3)) = 3.7224``) a
zero-energy minimum at ``p0 = 3.722``.

Dimensional form, with cell area ``A``, perimeter ``P`` and preferred area ``A0``::

    U_i = xi * P_i**2 + gamma * P_i + beta * (A_i - A0)**2

Dividing by ``beta * A0**2`` and measuring lengths in ``sqrt(A0)``::

    U_i / (beta*A0**2) = kappa * (p_i - p0)**2 + (a_i - 1)**2 - kappa * p0**2
    kappa = xi / (beta * A0),    p0 = -gamma / (2 * xi * sqrt(A0))

(the constant ``-kappa*p0**2`` per cell changes no force and no barrier). See
:meth:`VertexModel.from_dimensional` and :meth:`VertexModel.dimensionless`.

Every term is a quadratic or linear function of one cell's area and perimeter, so the
energy and gradient are computed by one kernel from per-cell coefficients; a term a model
does not include adds nothing to the numpy kernel's work.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .geometry import HEXAGON_SHAPE_INDEX
from .tissue import Tissue

if TYPE_CHECKING:  # pragma: no cover
    import scipy.sparse as sp

__all__ = [
    "AreaElasticity",
    "PerimeterElasticity",
    "LineTension",
    "VertexModel",
    "cell_geometry",
    "energy_and_gradient",
    "energy_gradient_geometry",
    "HEXAGON_SHAPE_INDEX",
]


def _param(value, name: str, *, positive: bool = False, nonneg: bool = False):
    v = np.asarray(value, dtype=float)
    if v.ndim > 1:
        raise ValueError(f"{name} must be a number or a per-cell 1-D array")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and np.any(v <= 0):
        raise ValueError(f"{name} must be positive, got {value!r}")
    if nonneg and np.any(v < 0):
        raise ValueError(f"{name} must be non-negative, got {value!r}")
    return float(v) if v.ndim == 0 else v


@dataclass(frozen=True)
class AreaElasticity:
    """``k * (A - a0)**2`` per cell. ``k``, ``a0``: numbers or per-cell arrays (F,)."""

    k: float | np.ndarray = 1.0
    a0: float | np.ndarray = 1.0

    def __post_init__(self):
        object.__setattr__(self, "k", _param(self.k, "area stiffness k", nonneg=True))
        object.__setattr__(self, "a0", _param(self.a0, "preferred area a0", positive=True))

    def coefficients(
        self, area: np.ndarray, perimeter: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Per-cell energy of the term and its derivatives in area and perimeter.

        Parameters
        ----------
        area, perimeter : ndarray, shape (F,)
            Cell areas and perimeters.

        Returns
        -------
        u, du_da : ndarray, shape (F,)
        du_dp : float
            Zero (the term does not depend on the perimeter).
        """
        da = area - self.a0
        return self.k * da * da, 2.0 * self.k * da, 0.0


@dataclass(frozen=True)
class PerimeterElasticity:
    """``k * (P - p0)**2`` per cell (``k`` is kappa in the dimensionless model)."""

    k: float | np.ndarray = 1.0
    p0: float | np.ndarray = 3.722

    def __post_init__(self):
        object.__setattr__(self, "k", _param(self.k, "perimeter stiffness kappa", nonneg=True))
        object.__setattr__(self, "p0", _param(self.p0, "preferred perimeter p0"))

    def coefficients(
        self, area: np.ndarray, perimeter: np.ndarray
    ) -> tuple[np.ndarray, float, np.ndarray]:
        """Per-cell energy of the term and its derivatives in area and perimeter.

        Parameters
        ----------
        area, perimeter : ndarray, shape (F,)
            Cell areas and perimeters.

        Returns
        -------
        u : ndarray, shape (F,)
        du_da : float
            Zero (the term does not depend on the area).
        du_dp : ndarray, shape (F,)
        """
        dp = perimeter - self.p0
        return self.k * dp * dp, 0.0, 2.0 * self.k * dp


@dataclass(frozen=True)
class LineTension:
    """``gamma * P`` per cell: a tension ``gamma`` along each cell's boundary.

    An edge shared by cells ``i`` and ``j`` then has tension ``gamma_i + gamma_j``.
    """

    gamma: float | np.ndarray = 0.0

    def __post_init__(self):
        object.__setattr__(self, "gamma", _param(self.gamma, "line tension gamma"))

    def coefficients(
        self, area: np.ndarray, perimeter: np.ndarray
    ) -> tuple[np.ndarray, float, float | np.ndarray]:
        """Per-cell energy of the term and its derivatives in area and perimeter.

        Parameters
        ----------
        area, perimeter : ndarray, shape (F,)
            Cell areas and perimeters.

        Returns
        -------
        u : ndarray, shape (F,)
        du_da : float
            Zero (the term does not depend on the area).
        du_dp : float or ndarray, shape (F,)
            ``gamma``.
        """
        return self.gamma * perimeter, 0.0, self.gamma


class VertexModel:
    """Vertex-model energy of a tissue, as a sum of per-cell terms.

    Parameters
    ----------
    kappa : float or ndarray (F,), default 1
        Perimeter stiffness relative to area stiffness. Must be >= 0.
    p0 : float or ndarray (F,), default 3.722
        Target shape index.
    a0 : float or ndarray (F,), default 1
        Preferred areas (cell-to-cell variation allowed).
    terms : sequence, optional
        Explicit list of terms (:class:`AreaElasticity`, :class:`PerimeterElasticity`,
        :class:`LineTension`); overrides ``kappa``, ``p0`` and ``a0``.

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> m = VertexModel(kappa=1.0, p0=HEXAGON_SHAPE_INDEX)
    >>> abs(m.energy(honeycomb(4, 4))) < 1e-20
    True
    """

    def __init__(self, kappa=1.0, p0=3.722, a0=1.0, *, terms=None):
        if terms is None:
            terms = (AreaElasticity(1.0, a0), PerimeterElasticity(kappa, p0))
        terms = tuple(terms)
        for t in terms:
            if not hasattr(t, "coefficients"):
                raise ValueError(f"{t!r} is not an energy term")
        if not terms:
            raise ValueError("a model needs at least one energy term")
        self.terms = terms

    # ----------------------------------------------------------------- constructors
    @classmethod
    def from_dimensional(
        cls, xi: float, gamma: float, beta: float, A0: float | np.ndarray = 1.0
    ) -> VertexModel:
        """The dimensional model ``xi*P**2 + gamma*P + beta*(A - A0)**2``, as terms."""
        xi = _param(xi, "xi", nonneg=True)
        beta = _param(beta, "beta", nonneg=True)
        return cls(
            terms=(AreaElasticity(beta, A0), PerimeterElasticity(xi, 0.0), LineTension(gamma))
        )

    @staticmethod
    def dimensionless(xi: float, gamma: float, beta: float, A0: float = 1.0) -> dict:
        """Dimensionless parameters of ``xi*P**2 + gamma*P + beta*(A - A0)**2``.

        Returns
        -------
        dict
            ``kappa = xi/(beta*A0)``, ``p0 = -gamma/(2*xi*sqrt(A0))``, ``energy_unit =
            beta*A0**2``, ``length_unit = sqrt(A0)`` and ``offset_per_cell = -kappa*p0**2``
            (dimensional energy = energy_unit * (dimensionless energy + N * offset)).
        """
        if not (xi > 0 and beta > 0 and A0 > 0):
            raise ValueError("xi, beta and A0 must be positive for a dimensionless form")
        kappa = xi / (beta * A0)
        p0 = -gamma / (2.0 * xi * np.sqrt(A0))
        return {
            "kappa": kappa,
            "p0": p0,
            "energy_unit": beta * A0**2,
            "length_unit": float(np.sqrt(A0)),
            "offset_per_cell": -kappa * p0**2,
        }

    def with_params(self, **changes: float | np.ndarray) -> VertexModel:
        """A copy with ``kappa``, ``p0`` or ``a0`` replaced (standard two-term models)."""
        p = self.params()
        p.update(changes)
        return VertexModel(p["kappa"], p["p0"], p["a0"])

    def params(self) -> dict:
        """``kappa``, ``p0``, ``a0`` of a standard model (area + perimeter elasticity)."""
        out = {"kappa": 0.0, "p0": 0.0, "a0": 1.0}
        for t in self.terms:
            if isinstance(t, AreaElasticity):
                out["a0"] = t.a0
            elif isinstance(t, PerimeterElasticity):
                out["kappa"], out["p0"] = t.k, t.p0
        return out

    # ----------------------------------------------------------------- per-cell pieces
    def coefficients(
        self, area: np.ndarray, perimeter: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-cell energy and its derivatives in area and perimeter.

        Returns
        -------
        u, du_da, du_dp : ndarray, shape (F,)
        """
        u = np.zeros_like(area)
        ua = np.zeros_like(area)
        up = np.zeros_like(area)
        for t in self.terms:
            a, b, c = t.coefficients(area, perimeter)
            u += a
            ua += b
            up += c
        return u, ua, up

    def quadratic_form(
        self, n_cells: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per-cell ``(ka, a0, kp, p0, lam)`` with ``u = ka(A-a0)^2 + kp(P-p0)^2 + lam P``.

        Used by the compiled kernel. Constant offsets are dropped (they move no vertex).
        """
        ka = np.zeros(n_cells)
        a0 = np.ones(n_cells)
        kp = np.zeros(n_cells)
        p0 = np.zeros(n_cells)
        lam = np.zeros(n_cells)
        for t in self.terms:
            if isinstance(t, AreaElasticity):
                # k1(A-a1)^2 + k2(A-a2)^2 = (k1+k2)(A - abar)^2 + const
                k_new = ka + t.k
                a0 = np.where(k_new > 0, (ka * a0 + t.k * t.a0) / np.where(k_new > 0, k_new, 1), a0)
                ka = k_new
            elif isinstance(t, PerimeterElasticity):
                k_new = kp + t.k
                p0 = np.where(k_new > 0, (kp * p0 + t.k * t.p0) / np.where(k_new > 0, k_new, 1), p0)
                kp = k_new
            elif isinstance(t, LineTension):
                lam = lam + t.gamma
            else:
                raise ValueError(f"no compiled form for term {t!r}")
        return ka, a0, kp, p0, lam

    def check_cells(self, n_cells: int) -> None:
        """Raise if a per-cell parameter array does not have one entry per cell."""
        for t in self.terms:
            for name, v in vars(t).items():
                if isinstance(v, np.ndarray) and v.shape != (n_cells,):
                    raise ValueError(
                        f"{type(t).__name__}.{name} has shape {v.shape}, but the tissue has "
                        f"{n_cells} cells"
                    )

    # ----------------------------------------------------------------- on tissues
    def cell_energies(self, tissue: Tissue) -> np.ndarray:
        """Energy of each cell, shape (F,)."""
        self.check_cells(tissue.n_cells)
        u, _, _ = self.coefficients(tissue.areas(), tissue.perimeters())
        return u

    def energy(self, tissue: Tissue) -> float:
        """Total energy of the tissue."""
        return float(self.cell_energies(tissue).sum())

    def gradient(self, tissue: Tissue) -> np.ndarray:
        """Gradient of the total energy with respect to vertex positions, shape (V, 2)."""
        self.check_cells(tissue.n_cells)
        _, g = energy_and_gradient(self, tissue.vertices, tissue._corners, tissue.box)
        return g

    def hessian(self, tissue: Tissue) -> sp.csr_matrix:
        """Exact Hessian of the total energy in vertex positions, sparse, shape (2V, 2V).

        Coordinates ordered ``(x_0, y_0, x_1, y_1, ...)``; see :mod:`intercalate.hessian`.
        """
        from .hessian import hessian

        self.check_cells(tissue.n_cells)
        return hessian(self, tissue.vertices, tissue._corners, tissue.box)

    def forces(self, tissue: Tissue) -> np.ndarray:
        """Forces on the vertices, ``-gradient``, shape (V, 2)."""
        return -self.gradient(tissue)

    def __repr__(self) -> str:
        return f"VertexModel({', '.join(repr(t) for t in self.terms)})"


# --------------------------------------------------------------------- kernels
def cell_geometry(
    x: np.ndarray, corners: tuple[np.ndarray, ...], box: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Edge vectors, lengths, cell areas and perimeters from flat corner arrays.

    Parameters
    ----------
    x : ndarray, shape (V, 2)
    corners : tuple
        ``(corner_vertex, corner_cell, corner_next, corner_prev, offsets)`` from
        :func:`intercalate.topology.corner_arrays`.
    box : ndarray, shape (2,)

    Returns
    -------
    d : ndarray, shape (C, 2)
        Minimum-image vector from each corner to the next one.
    length : ndarray, shape (C,)
    area, perimeter : ndarray, shape (F,)
    """
    cv, cc, cn, _, off = corners
    nf = len(off) - 1
    d = x[cv[cn]] - x[cv]
    d -= box * np.round(d / box)
    length = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    perimeter = np.bincount(cc, length, minlength=nf)
    cs = np.cumsum(d, axis=0)
    excl = cs - d
    r = excl - excl[off[:-1]][cc]
    area = 0.5 * np.bincount(cc, r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0], minlength=nf)
    return d, length, area, perimeter


def energy_and_gradient(
    model: VertexModel, x: np.ndarray, corners: tuple[np.ndarray, ...], box: np.ndarray
) -> tuple[float, np.ndarray]:
    """Total energy and its gradient (numpy reference kernel); see
    :func:`energy_gradient_geometry`.

    Returns
    -------
    energy : float
    gradient : ndarray, shape (V, 2)
    """
    e, g, _, _, _, _ = energy_gradient_geometry(model, x, corners, box)
    return e, g


def energy_gradient_geometry(
    model: VertexModel, x: np.ndarray, corners: tuple[np.ndarray, ...], box: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Total energy and its gradient (numpy reference kernel).

    At a corner ``k`` with incoming edge ``d_prev`` and outgoing edge ``d``:
    ``dA/dx_k = (d_prev + d)_y / 2``, ``dA/dy_k = -(d_prev + d)_x / 2`` and
    ``dP/dr_k = d_prev/|d_prev| - d/|d|``. Zero-length edges never occur: two vertices that
    meet are merged into one vertex by the minimiser.

    Returns
    -------
    energy : float
    gradient : ndarray, shape (V, 2)
    d : ndarray, shape (C, 2)
        Edge vectors from each corner to the next.
    length : ndarray, shape (C,)
    area, perimeter : ndarray, shape (F,)
    """
    cv, cc, _, cp, _ = corners
    d, length, area, perimeter = cell_geometry(x, corners, box)
    u, ua, up = model.coefficients(area, perimeter)
    t = d / length[:, None]
    s = d[cp] + d
    wa = 0.5 * ua[cc]
    wp = up[cc]
    gx = wa * s[:, 1] + wp * (t[cp, 0] - t[:, 0])
    gy = -wa * s[:, 0] + wp * (t[cp, 1] - t[:, 1])
    nv = len(x)
    g = np.empty((nv, 2))
    g[:, 0] = np.bincount(cv, gx, minlength=nv)
    g[:, 1] = np.bincount(cv, gy, minlength=nv)
    return float(u.sum()), g, d, length, area, perimeter

"""Linear elasticity of a relaxed tissue: shear and bulk moduli and the residual stress.

A homogeneous deformation ``F`` of the periodic box and of every vertex maps each
minimum-image edge vector ``d`` to ``F d``, so every cell's area becomes ``det(F) A`` and its
perimeter ``sum |F d|``. Along a one-parameter path ``F(eps)`` with ``F(0) = I``,
``F'(0) = S`` and ``F''(0) = T``, the energy of the *affinely* deformed tissue has, cell by
cell (``u_A``, ``u_P`` the derivatives of the cell energy in area and perimeter)::

    dA/deps   = det'  A            d2A/deps2 = det'' A
    dl/deps   = t.(S d)            d2l/deps2 = t.(T d) + (|S d|**2 - (t.S d)**2) / l
    dE/deps   = sum u_A dA + u_P dP
    d2E/deps2 = sum u_AA dA**2 + u_PP dP**2 + u_A d2A + u_P d2P

with ``det' = tr S`` and ``det'' = tr T + 2 det-like(S) = tr T + 2 (S_xx S_yy - S_xy S_yx)``.
The mixed derivative ``Xi = d(grad_x E)/deps`` follows from ``grad_x A -> det(F) grad_x A``
and ``grad_d |F d| = F^T F d / |F d|``, whose derivative is ``(S + S^T) t - t (t.S t)``.
Relaxing the vertices at fixed topology removes ``Xi^T H^+ Xi`` (``H`` the Hessian, zero
modes -- translations, floppy modes -- projected out), so::

    E(eps) = E(0) + E'(0) eps + (d2E/deps2 - Xi^T H^+ Xi) eps**2 / 2 + O(eps**3).

Conventions (``A`` the box area; isotropic 2-D linear elasticity with
``e = K/2 (tr eps)**2 + G |dev eps|**2``):

* pure shear ``x -> (1 + eps) x``, ``y -> y / (1 + eps)``: ``E = E0 + 2 G A eps**2``;
* simple shear ``x -> x + gamma y``: ``E = E0 + G A gamma**2 / 2``;
* dilation ``x -> (1 + eps) x``: ``E = E0 + E' eps + 2 K A eps**2``.

With a residual stress the second derivative carries a prestress term ``A sigma : T``, part
of the definition above (it makes, for the honeycomb, the whole of the foam modulus).
The residual stress is ``sigma_ab = (1/A) dE/dF_ab`` at ``F = I`` (the virial):
``sigma = (1/A) sum_cells [u_A A I + u_P sum_edges l t t^T]``; positive is tension.

Zero modes are the eigenvalues inside the package's one zero-eigenvalue rule,
``|lambda| <= 1e-8 * scale + ftol`` (:func:`intercalate.stability.zero_eigenvalue_tol`,
``scale`` the Hessian's largest diagonal entry, ``ftol`` the force tolerance of the
relaxation), the rule the relaxation certifies minima with: an eigenvalue below ``-tol``
makes the state "not a minimum", one inside the band is projected out of ``H^+``, and the
strain must then not push along it (``null_overlap``). A state the relaxation certified is
never rejected here for its curvature.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import topology as topo
from .energy import VertexModel, cell_geometry
from .presets import DEFAULT_PRESET, PRESETS
from .stability import hessian_scale, zero_eigenvalue_tol
from .tissue import Tissue

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Iterable

    import scipy.sparse as sp
    from numpy.typing import ArrayLike

__all__ = [
    "STRAIN_PATHS",
    "strain_path",
    "strain_derivatives",
    "strained_energy_gradient",
    "residual_stress",
    "Stress",
    "ModulusResult",
    "modulus",
    "shear_modulus",
    "simple_shear_modulus",
    "bulk_modulus",
    "relax_under_strain",
    "shear_modulus_scan",
    "shear_response",
]

#: Strain paths ``name -> (S, T, factor)``: ``F = I + S eps + T eps**2 / 2 + ...`` and the
#: factor ``c`` in ``E = E0 + E' eps + c M A eps**2`` defining the modulus ``M``.
STRAIN_PATHS = {
    "pure_shear": (np.diag([1.0, -1.0]), np.diag([0.0, 2.0]), 2.0),
    "simple_shear": (np.array([[0.0, 1.0], [0.0, 0.0]]), np.zeros((2, 2)), 0.5),
    "bulk": (np.eye(2), np.zeros((2, 2)), 2.0),
}


def strain_path(kind: str, eps: float) -> np.ndarray:
    """The deformation gradient ``F(eps)`` of a named strain path, shape (2, 2).

    Examples
    --------
    >>> strain_path("pure_shear", 0.1).round(4).tolist()
    [[1.1, 0.0], [0.0, 0.9091]]
    """
    if kind == "pure_shear":
        return np.diag([1.0 + eps, 1.0 / (1.0 + eps)])
    if kind == "simple_shear":
        return np.array([[1.0, eps], [0.0, 1.0]])
    if kind == "bulk":
        return (1.0 + eps) * np.eye(2)
    raise ValueError(f"unknown strain {kind!r}; choose one of {sorted(STRAIN_PATHS)}")


def _coefficients(model: VertexModel, n_cells: int):
    ka, a0, kp, p0, lam = (
        np.asarray(q, float) * np.ones(n_cells) for q in model.quadratic_form(n_cells)
    )
    return ka, a0, kp, p0, lam


def strain_derivatives(
    model: VertexModel, tissue: Tissue, S: ArrayLike, T: ArrayLike | None = None
) -> tuple[float, float, np.ndarray]:
    """Affine strain derivatives of the energy and the mixed derivative ``Xi``.

    Parameters
    ----------
    model : VertexModel
    tissue : Tissue
    S, T : array_like, shape (2, 2)
        First and second derivatives of ``F(eps)`` at ``eps = 0`` (``T`` default zero).

    Returns
    -------
    d1 : float
        ``dE/deps`` (energy units).
    d2 : float
        ``d2E/deps2`` of the affine deformation.
    xi : ndarray, shape (V, 2)
        ``d(grad_x E)/deps`` (energy per length), the force the strain puts on each vertex.

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> d1, d2, xi = strain_derivatives(VertexModel(p0=3.0), honeycomb(2, 2), np.eye(2))
    >>> bool(d1 > 0), bool(np.abs(xi).max() < 1e-12)
    (True, True)
    """
    S = np.asarray(S, float)
    T = np.zeros((2, 2)) if T is None else np.asarray(T, float)
    model.check_cells(tissue.n_cells)
    corners = topo.corner_arrays(tissue.cells)
    cv, cc, cn, cp, off = corners
    nf = len(off) - 1
    x = tissue.vertices
    d, length, area, perim = cell_geometry(x, corners, tissue.box)
    ka, a0, kp, p0, lam = _coefficients(model, nf)
    ua = 2.0 * ka * (area - a0)
    up = 2.0 * kp * (perim - p0) + lam
    uaa, upp = 2.0 * ka, 2.0 * kp
    det1 = float(np.trace(S))
    det2 = float(np.trace(T) + 2.0 * (S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]))
    t = d / length[:, None]
    sd = d @ S.T  # S d per corner
    td = d @ T.T
    tsd = np.einsum("ij,ij->i", t, sd)
    dl = tsd
    d2l = np.einsum("ij,ij->i", t, td) + (np.einsum("ij,ij->i", sd, sd) - tsd**2) / length
    dp = np.bincount(cc, dl, minlength=nf)
    d2p = np.bincount(cc, d2l, minlength=nf)
    da = det1 * area
    d2a = det2 * area
    d1 = float(np.sum(ua * da + up * dp))
    d2 = float(np.sum(uaa * da**2 + upp * dp**2 + ua * d2a + up * d2p))
    # Xi: d/deps of sum_c u_A gA + u_P gP
    s = d[cp] + d
    ga = 0.5 * np.column_stack([s[:, 1], -s[:, 0]])  # dA_c / dx at each corner
    gp = t[cp] - t  # dP_c / dx at each corner
    ca = (uaa * da)[cc] + det1 * ua[cc]  # coefficient of gA
    cpp = (upp * dp)[cc]  # coefficient of gP
    w1 = (
        t @ S.T + t @ S - t * (tsd / length)[:, None]
    )  # d/deps of t for the edge leaving each corner
    gpd = w1[cp] - w1  # d/deps of dP_c/dx at each corner
    xc = ca[:, None] * ga + cpp[:, None] * gp + up[cc][:, None] * gpd
    nv = len(x)
    xi = np.column_stack(
        [np.bincount(cv, xc[:, 0], minlength=nv), np.bincount(cv, xc[:, 1], minlength=nv)]
    )
    return d1, d2, xi


def strained_energy_gradient(
    model: VertexModel, tissue: Tissue, F: ArrayLike, x: ArrayLike | None = None
) -> tuple[float, np.ndarray]:
    """Energy of the tissue with every minimum-image edge vector mapped by ``F``.

    The vertices are at reference positions ``x`` (default the tissue's) in the tissue's box;
    this is the energy of the box deformed by ``F`` with the vertices at ``F x``, valid for
    any ``F`` (a sheared box too) while the reference minimum images do not change.

    Parameters
    ----------
    model : VertexModel
    tissue : Tissue
        Gives the cells and the reference box.
    F : array_like, shape (2, 2)
    x : ndarray, shape (V, 2), optional
        Reference positions.

    Returns
    -------
    energy : float
    gradient : ndarray, shape (V, 2)
        With respect to the reference positions ``x``.

    Examples
    --------
    >>> from intercalate.generate import voronoi_tissue
    >>> t, m = voronoi_tissue(16, seed=1), VertexModel()
    >>> e, g = strained_energy_gradient(m, t, np.eye(2))
    >>> bool(abs(e - m.energy(t)) < 1e-12 and np.allclose(g, m.gradient(t)))
    True
    """
    F = np.asarray(F, float)
    corners = topo.corner_arrays(tissue.cells)
    cv, cc, cn, cp, off = corners
    nf = len(off) - 1
    x = tissue.vertices if x is None else np.asarray(x, float)
    d0, _, _, _ = cell_geometry(x, corners, tissue.box)
    d = d0 @ F.T
    length = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    perim = np.bincount(cc, length, minlength=nf)
    cs = np.cumsum(d0, axis=0)
    excl = cs - d0
    r = excl - excl[off[:-1]][cc]
    area0 = 0.5 * np.bincount(cc, r[:, 0] * d0[:, 1] - r[:, 1] * d0[:, 0], minlength=nf)
    det = float(np.linalg.det(F))
    area = det * area0
    ka, a0, kp, p0, lam = _coefficients(model, nf)
    u = ka * (area - a0) ** 2 + kp * (perim - p0) ** 2 + lam * perim
    ua = 2.0 * ka * (area - a0)
    up = 2.0 * kp * (perim - p0) + lam
    # dE/dd0 for each corner's outgoing edge (perimeter), area through the reference gradient
    w = (d / length[:, None]) @ F  # F^T F d0 / |F d0|
    s = d0[cp] + d0
    ga = 0.5 * np.column_stack([s[:, 1], -s[:, 0]])
    gc = (det * ua[cc])[:, None] * ga + up[cc][:, None] * (w[cp] - w)
    nv = len(x)
    g = np.column_stack(
        [np.bincount(cv, gc[:, 0], minlength=nv), np.bincount(cv, gc[:, 1], minlength=nv)]
    )
    return float(u.sum()), g


@dataclass(frozen=True)
class Stress:
    """Residual (virial) stress of a tissue state, ``sigma = (1/A) dE/dF`` at ``F = I``.

    Attributes
    ----------
    sigma : ndarray, shape (2, 2)
        Stress tensor (energy per area; positive = tension, the tissue pulls inwards).
    area_part, perimeter_part : ndarray, shape (2, 2)
        The contributions of the area terms (``-Pi_A I``) and of the perimeter tensions.
    """

    sigma: np.ndarray
    area_part: np.ndarray
    perimeter_part: np.ndarray

    @property
    def tension(self) -> float:
        """Isotropic tension ``tr(sigma) / 2`` (minus the pressure)."""
        return float(0.5 * np.trace(self.sigma))

    @property
    def pressure(self) -> float:
        """Pressure ``-tr(sigma) / 2``."""
        return -self.tension

    @property
    def shear_stress(self) -> float:
        """Magnitude of the deviatoric stress, ``sqrt(((sxx - syy)/2)**2 + sxy**2)``."""
        s = self.sigma
        return float(np.hypot(0.5 * (s[0, 0] - s[1, 1]), 0.5 * (s[0, 1] + s[1, 0])))


def residual_stress(tissue: Tissue, model: VertexModel) -> Stress:
    """The residual stress of a tissue state (the strain derivative of the energy).

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> st = residual_stress(honeycomb(2, 2), VertexModel(p0=3.6))
    >>> round(st.tension, 6), round(st.shear_stress, 12)
    (0.455696, 0.0)
    """
    model.check_cells(tissue.n_cells)
    corners = topo.corner_arrays(tissue.cells)
    cc = corners[1]
    nf = tissue.n_cells
    d, length, area, perim = cell_geometry(tissue.vertices, corners, tissue.box)
    ka, a0, kp, p0, lam = _coefficients(model, nf)
    ua = 2.0 * ka * (area - a0)
    up = 2.0 * kp * (perim - p0) + lam
    box_area = float(np.prod(tissue.box))
    sa = np.eye(2) * float(np.sum(ua * area)) / box_area
    w = (up[cc] / length)[:, None, None] * d[:, :, None] * d[:, None, :]
    sp_ = w.sum(axis=0) / box_area
    return Stress(sa + sp_, sa, sp_)


@dataclass
class ModulusResult:
    """A modulus from the linear response, with what it rests on.

    Attributes
    ----------
    kind : str
        ``"pure_shear"``, ``"simple_shear"`` or ``"bulk"``.
    modulus : float
        The modulus (energy per area), see the module docstring for the conventions.
    affine, nonaffine : float
        ``d2E/deps2`` and ``Xi^T H^+ Xi`` (energy units); ``modulus = (affine -
        nonaffine) / (2 c A)`` with ``c`` the factor of ``STRAIN_PATHS``.
    first_derivative : float
        ``dE/deps`` at ``eps = 0`` (``A sigma : S``).
    box_area : float
    n_zero_modes : int
        Eigenvalues of ``H`` with ``|lambda| <= tol`` (two translations, plus the floppy
        modes; ``tol``: :func:`intercalate.stability.zero_eigenvalue_tol`).
    null_overlap : float
        ``|Xi|`` in the zero modes over ``|Xi|``: the strain must not push along a zero mode
        for the linear response to exist (rounding level when all is well).
    min_eigenvalue : float
        Lowest eigenvalue above the zero modes' band (negative: not a minimum).
    max_force : float
        Largest gradient component of the state (it should be a minimum).
    certified : bool
        ``max_force <= force_tol``, no eigenvalue below ``-tol`` and
        ``null_overlap <= 1e-6``.
    message : str
    """

    kind: str
    modulus: float
    affine: float
    nonaffine: float
    first_derivative: float
    box_area: float
    n_zero_modes: int
    null_overlap: float
    min_eigenvalue: float
    max_force: float
    certified: bool
    message: str = ""
    extra: dict = field(default_factory=dict)

    def __float__(self) -> float:
        return float(self.modulus)


def _live_vertices(tissue: Tissue) -> np.ndarray:
    return np.unique(np.concatenate(tissue.cells))


def modulus(
    tissue: Tissue,
    model: VertexModel,
    kind: str = "pure_shear",
    *,
    ftol: float = PRESETS[DEFAULT_PRESET].tolerance,
    force_tol: float = 1e-7,
    hessian: sp.spmatrix | np.ndarray | None = None,
    solver: str = "auto",
) -> ModulusResult:
    """A modulus of a relaxed tissue from the linear response at fixed topology.

    Parameters
    ----------
    tissue : Tissue
        A relaxed state (a local minimum at fixed box).
    model : VertexModel
    kind : {"pure_shear", "simple_shear", "bulk"}
    ftol : float, default the default preset's tolerance (1e-9)
        The force tolerance the state was relaxed to; with the Hessian's largest diagonal
        entry it sets the zero-eigenvalue band ``|lambda| <= tol``,
        ``tol = zero_eigenvalue_tol(scale, ftol)`` (:mod:`intercalate.stability`: the
        relaxation's own rule). Eigenvalues in the band are zero modes (pseudo-inverse),
        below ``-tol`` the state is not a minimum.
    force_tol : float, default 1e-7
        Largest gradient component for the state to count as a minimum.
    hessian : sparse or dense matrix (2V, 2V), optional
        The Hessian if already computed (default: :meth:`~intercalate.energy.VertexModel.hessian`).
    solver : {"auto", "dense", "sparse"}, default "auto"
        ``"dense"``: ``eigh`` of the whole Hessian (every zero mode found and projected out;
        ``O(V**3)``: about a minute at 1024 cells). ``"sparse"``: one vertex pinned (which
        removes the two translations exactly, since ``Xi`` has no net force), a sparse
        inertia test that every other eigenvalue exceeds ``tol``,
        then one sparse solve; if the test fails (floppy modes, or a saddle) it falls back
        on the dense route, and ``extra["solver"]`` says which was used. Its
        ``min_eigenvalue`` is the lowest eigenvalue of the pinned Hessian, which lies between
        0 and the lowest non-zero eigenvalue of ``H`` (Cauchy interlacing). ``"auto"``:
        sparse above 500 live vertices.

    Returns
    -------
    ModulusResult

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> from intercalate.geometry import HEXAGON_UNIT_EDGE as l
    >>> from intercalate.geometry import HEXAGON_SHAPE_INDEX as ph
    >>> r = modulus(honeycomb(4, 4), VertexModel(kappa=1.0, p0=3.6))
    >>> bool(abs(r.modulus - 4 * (ph - 3.6) / (2 * np.sqrt(3) * l)) < 1e-9), r.certified
    (True, True)
    """
    if kind not in STRAIN_PATHS:
        raise ValueError(f"unknown strain {kind!r}; choose one of {sorted(STRAIN_PATHS)}")
    S, T, factor = STRAIN_PATHS[kind]
    d1, d2, xi = strain_derivatives(model, tissue, S, T)
    if solver not in ("auto", "dense", "sparse"):
        raise ValueError(f"unknown solver {solver!r}; choose 'auto', 'dense' or 'sparse'")
    h = model.hessian(tissue) if hessian is None else hessian
    live = _live_vertices(tissue)
    dof = np.column_stack([2 * live, 2 * live + 1]).ravel()
    b = xi[live].ravel()
    g = model.gradient(tissue)
    fmax = float(np.abs(g[live]).max())
    box_area = float(np.prod(tissue.box))
    tol = zero_eigenvalue_tol(hessian_scale(h, dof), ftol)
    if solver == "sparse" or (solver == "auto" and len(live) > 500):
        sparse = _sparse_response(h, dof, b, tol)
        if sparse is not None:
            nonaffine, overlap, min_eig = sparse
            problems = []
            if fmax > force_tol:
                problems.append(f"not a minimum: max force {fmax:.3g} > {force_tol:.3g}")
            if overlap > 1e-6:
                problems.append(f"the strain pushes along zero modes (overlap {overlap:.3g})")
            return ModulusResult(
                kind=kind,
                modulus=(d2 - nonaffine) / (2.0 * factor * box_area),
                affine=d2,
                nonaffine=nonaffine,
                first_derivative=d1,
                box_area=box_area,
                n_zero_modes=2,
                null_overlap=overlap,
                min_eigenvalue=min_eig,
                max_force=fmax,
                certified=not problems,
                message="; ".join(problems) if problems else "certified minimum",
                extra={"solver": "sparse", "zero_tol": tol},
            )
    h = h.toarray() if hasattr(h, "toarray") else np.asarray(h, float)
    hl = h[np.ix_(dof, dof)]
    w, v = np.linalg.eigh(0.5 * (hl + hl.T))
    zero = np.abs(w) <= tol
    bv = v.T @ b
    nonaffine = float(np.sum(bv[~zero] ** 2 / w[~zero]))
    bnorm = float(np.linalg.norm(b))
    overlap = float(np.linalg.norm(bv[zero]) / bnorm) if bnorm > 0 else 0.0
    above = w[~zero]
    min_eig = float(above.min()) if above.size else 0.0
    problems = []
    if fmax > force_tol:
        problems.append(f"not a minimum: max force {fmax:.3g} > {force_tol:.3g}")
    if min_eig < -tol:
        problems.append(f"not a minimum: Hessian eigenvalue {min_eig:.3g} < 0")
    if overlap > 1e-6:
        problems.append(f"the strain pushes along zero modes (overlap {overlap:.3g})")
    return ModulusResult(
        kind=kind,
        modulus=(d2 - nonaffine) / (2.0 * factor * box_area),
        affine=d2,
        nonaffine=nonaffine,
        first_derivative=d1,
        box_area=box_area,
        n_zero_modes=int(zero.sum()),
        null_overlap=overlap,
        min_eigenvalue=min_eig,
        max_force=fmax,
        certified=not problems,
        message="; ".join(problems) if problems else "certified minimum",
        extra={"solver": "dense", "zero_tol": tol},
    )


def _sparse_response(h, dof, b, tol: float):
    """``(Xi^T H^+ Xi, overlap with the translations, lowest pinned eigenvalue)`` or None.

    None when the pinned Hessian has an eigenvalue at or below ``tol`` (the zero-eigenvalue
    rule: floppy modes or a saddle; the dense route decides).
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import eigsh

    from .newton import factor_with_inertia

    hl = sp.csr_matrix(h)[dof][:, dof]
    hl = (0.5 * (hl + hl.T)).tocsc()
    keep = np.arange(2, hl.shape[0])  # pin the first live vertex: no translations left
    hr = hl[keep][:, keep].tocsc()
    eye = sp.identity(hr.shape[0], format="csc")
    _, neg = factor_with_inertia(hr - tol * eye)
    if neg != 0:
        return None
    lu, neg = factor_with_inertia(hr)
    if lu is None or neg != 0:
        return None
    br = b[keep]
    y = lu.solve(br)
    n = len(b) // 2
    tr = np.zeros((len(b), 2))
    tr[0::2, 0] = tr[1::2, 1] = 1.0 / np.sqrt(n)
    bnorm = float(np.linalg.norm(b))
    overlap = float(np.linalg.norm(tr.T @ b) / bnorm) if bnorm > 0 else 0.0
    try:
        low = eigsh(hr, k=1, sigma=0.0, which="LM", return_eigenvectors=False, tol=1e-6)
        min_eig = float(low[0])
    except Exception:  # noqa: BLE001 -- a diagnostic only
        min_eig = float("nan")
    return float(br @ y), overlap, min_eig


def shear_modulus(tissue: Tissue, model: VertexModel, **kwargs: Any) -> ModulusResult:
    """Pure-shear modulus ``G``: ``E(eps) = E0 + 2 G A eps**2`` (see :func:`modulus`).

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> float(shear_modulus(honeycomb(4, 4), VertexModel(p0=3.9))) < 1e-9
    True
    """
    return modulus(tissue, model, "pure_shear", **kwargs)


def simple_shear_modulus(tissue: Tissue, model: VertexModel, **kwargs: Any) -> ModulusResult:
    """Simple-shear modulus: ``E(gamma) = E0 + G A gamma**2 / 2`` (see :func:`modulus`)."""
    return modulus(tissue, model, "simple_shear", **kwargs)


def bulk_modulus(tissue: Tissue, model: VertexModel, **kwargs: Any) -> ModulusResult:
    """Bulk modulus: ``E(eps) = E0 + E' eps + 2 K A eps**2`` under ``x -> (1+eps) x``."""
    return modulus(tissue, model, "bulk", **kwargs)


def relax_under_strain(
    tissue: Tissue,
    model: VertexModel,
    F: ArrayLike,
    *,
    gtol: float = 1e-12,
    maxiter: int = 200000,
    newton_steps: int = 4,
) -> tuple[float, np.ndarray, float]:
    """Relax the vertices at fixed topology with the box and every edge deformed by ``F``.

    The reference positions are minimised (scipy L-BFGS-B, no merges or splits), so this is
    the finite-strain counterpart of :func:`modulus` for any ``F``, a sheared box included.

    Parameters
    ----------
    tissue : Tissue
        Reference state (cells, box, starting positions).
    model : VertexModel
    F : array_like, shape (2, 2)
    gtol : float, default 1e-12
        Largest gradient component at convergence.
    newton_steps : int, default 4
        Newton steps after L-BFGS (dense Hessian by differences: small tissues only).
    maxiter : int, default 200000
        Iteration limit of the L-BFGS-B stage.

    Returns
    -------
    energy : float
    x : ndarray, shape (V, 2)
        Relaxed reference positions (actual positions are ``x @ F.T``).
    max_force : float
        Largest gradient component reached (compare with ``gtol``).

    Examples
    --------
    >>> from intercalate.generate import honeycomb
    >>> e, x, f = relax_under_strain(honeycomb(2, 2), VertexModel(p0=3.6), np.eye(2))
    >>> bool(f < 1e-12)
    True
    """
    from scipy.optimize import minimize

    F = np.asarray(F, float)
    live = _live_vertices(tissue)
    x0 = tissue.vertices.copy()

    def fg(z):
        x = x0.copy()
        x[live] = z.reshape(-1, 2)
        e, g = strained_energy_gradient(model, tissue, F, x)
        return e, g[live].ravel()

    res = minimize(
        fg,
        x0[live].ravel(),
        jac=True,
        method="L-BFGS-B",
        options={"gtol": gtol, "ftol": 1e-17, "maxiter": maxiter, "maxcor": 30},
    )
    z = res.x
    # Newton polish (L-BFGS stalls near 1e-8 on rounding): Hessian by central differences of
    # the exact gradient, pseudo-inverse for the translations
    for _ in range(newton_steps):
        e, gz = fg(z)
        if np.abs(gz).max() <= gtol:
            break
        h = 1e-6
        hz = np.empty((len(z), len(z)))
        for i in range(len(z)):
            zp, zm = z.copy(), z.copy()
            zp[i] += h
            zm[i] -= h
            hz[:, i] = (fg(zp)[1] - fg(zm)[1]) / (2 * h)
        step = np.linalg.lstsq(0.5 * (hz + hz.T), -gz, rcond=1e-10)[0]
        if fg(z + step)[0] > e + 1e-12 * max(1.0, abs(e)):
            break
        z = z + step
    x = x0.copy()
    x[live] = z.reshape(-1, 2)
    e, g = strained_energy_gradient(model, tissue, F, x)
    return float(e), x, float(np.abs(g[live]).max())


def shear_modulus_scan(
    tissue: Tissue,
    p0_values: Iterable[float],
    kappa: float = 1.0,
    *,
    minimizer: dict | None = None,
    floppy_tol: float = 1e-8,
) -> list[dict]:
    """Relax one tissue at each ``p0`` (from the same start) and measure its moduli.

    Parameters
    ----------
    tissue : Tissue
        The unrelaxed start (every ``p0`` starts from it; passive T1s allowed, as the
        survey relaxes its tissues).
    p0_values : sequence of float
    kappa : float, default 1
    minimizer : dict, optional
        Keyword arguments of :class:`~intercalate.minimize.Minimizer` (default
        ``ftol=1e-10``).
    floppy_tol : float, default 1e-8
        ``G`` at or below this (energy per area) counts as zero: the tissue is floppy.

    Returns
    -------
    list of dict
        One row per ``p0``: ``p0``, ``G`` (pure shear), ``G_simple``, ``K`` (bulk),
        ``tension``, ``energy_per_cell``, ``n_zero_modes``, ``rigid`` (``G > floppy_tol``),
        ``certified`` (a converged relaxation and a certified minimum), ``message``.
    """
    from .minimize import Minimizer

    kw = {"ftol": 1e-10}
    kw.update(minimizer or {})
    rows = []
    for p0 in p0_values:
        model = VertexModel(kappa, float(p0))
        res = Minimizer(model, **kw).relax(tissue)
        t = res.tissue
        h = model.hessian(t)
        g = modulus(t, model, "pure_shear", hessian=h)
        gs = modulus(t, model, "simple_shear", hessian=h)
        kb = modulus(t, model, "bulk", hessian=h)
        msg = g.message if res.converged else f"relaxation: {res.reason}"
        rows.append(
            {
                "p0": float(p0),
                "G": g.modulus,
                "G_simple": gs.modulus,
                "K": kb.modulus,
                "tension": residual_stress(t, model).tension,
                "energy_per_cell": float(res.energy) / t.n_cells,
                "n_zero_modes": g.n_zero_modes,
                "rigid": bool(g.modulus > floppy_tol),
                "certified": bool(res.converged and g.certified),
                "message": msg,
            }
        )
    return rows


def shear_response(
    tissue: Tissue, model: VertexModel, *, floppy: bool = False, solver: str = "auto"
) -> dict:
    """The pure-shear modulus of a relaxed tissue and what it rests on, as plain values.

    Parameters
    ----------
    tissue : Tissue
        A relaxed state.
    model : VertexModel
    floppy : bool, default False
        The tissue has zero energy (every cell at its targets: no stress, a manifold of
        minima). ``G`` is then 0 by definition and nothing is computed (tested against the
        linear response in ``tests/test_elasticity.py``).
    solver : str, default "auto"
        As for :func:`modulus`.

    Returns
    -------
    dict
        ``G`` (energy per area), ``G_affine``, ``G_certified``, ``G_message``,
        ``G_zero_modes``, ``G_min_eigenvalue``, ``G_solver`` (``"dense"``, ``"sparse"`` or
        ``"floppy"``), ``G_zero_tol`` (the zero-eigenvalue band used, see
        :func:`intercalate.stability.zero_eigenvalue_tol`; NaN when floppy) and ``tension``
        (``tr(sigma) / 2``).
    """
    if floppy:
        return {
            "G": 0.0,
            "G_affine": float("nan"),
            "G_certified": True,
            "G_message": "floppy: zero energy, no linear shear modulus",
            "G_zero_modes": -1,
            "G_min_eigenvalue": float("nan"),
            "G_solver": "floppy",
            "G_zero_tol": float("nan"),
            "tension": 0.0,
        }
    r = modulus(tissue, model, "pure_shear", solver=solver)
    return {
        "G": float(r.modulus),
        "G_affine": float(r.affine),
        "G_certified": bool(r.certified),
        "G_message": r.message,
        "G_zero_modes": int(r.n_zero_modes),
        "G_min_eigenvalue": float(r.min_eigenvalue),
        "G_solver": r.extra.get("solver", ""),
        "G_zero_tol": float(r.extra.get("zero_tol", float("nan"))),
        "tension": float(residual_stress(tissue, model).tension),
    }

"""The summaries of a sweep's points: each tissue's classified barriers (:class:`TissueResult`)
and each point's statistics (:class:`PointSummary`).

:class:`intercalate.survey.sweep.Sweep` makes them from its store (``Sweep.collect``), into a
:class:`intercalate.survey.sweep.SweepResult`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..analysis.rigidity_barriers import (
    RIGID_G_TOL,
    cluster_mean,
    is_floppy,
    mean_se,
    regular_polygon_shape_index,
)
from ..recipe import TissueSpec

__all__ = [
    "ROW_KINDS",
    "PointSummary",
    "TissueResult",
    "classify_row",
    "summarise_point",
    "tissue_result",
]


#: Row classes of a sweep (``TissueResult.kinds``).
ROW_KINDS = ("ok", "zero", "floppy_zero", "failed", "refused", "absent")


@dataclass
class TissueResult:
    """One tissue at one point: its relaxed state and its classified barriers.

    Attributes
    ----------
    spec : TissueSpec
    energy_per_cell, shape_index : float
        Of the relaxed tissue (NaN when its tissue row is missing or failed).
    floppy : bool
        ``energy_per_cell <= floppy_tol``.
    edge_ids : ndarray of int
    du : ndarray of float
        Barrier per row after classification: 0 for vanishing ones, NaN for failed, refused
        and absent rows.
    kinds : ndarray of str
        One of :data:`ROW_KINDS` per row.
    raw : ndarray of float
        The stored barrier of each row.
    protocol_raw : ndarray of float
        The stored ``protocol_barrier`` of each row (the highest energy of the whole forced
        path, not only up to the saddle, minus ``U_A``; NaN where absent).
    n_missing : int
        Requested rows not yet in the store (-1: all edges were asked and none is stored).
    info : dict
        The tissue row's ``extra`` (``n_few_sided``, ``min_sides``, ...).
    cells : ndarray of int, shape (k, 2)
        The two cells sharing each row's edge (``E1``, ``E2``, the smaller first): the same
        pair names the same cell-cell contact at every point of a sweep (cell ids are the
        tissue's seed points). ``-1`` where a row has none (a failed or absent row).
    """

    spec: TissueSpec
    energy_per_cell: float
    shape_index: float
    floppy: bool
    edge_ids: np.ndarray
    du: np.ndarray
    kinds: np.ndarray
    raw: np.ndarray
    n_missing: int = 0
    info: dict = field(default_factory=dict)
    protocol_raw: np.ndarray | None = None
    cells: np.ndarray | None = None

    @property
    def valid(self) -> np.ndarray:
        """Rows that count in the statistics (measured barriers, zeros included)."""
        return np.isin(self.kinds, ("ok", "zero", "floppy_zero"))

    @property
    def shear_modulus(self) -> float:
        """The relaxed tissue's pure-shear modulus ``G`` (NaN if missing or uncertified)."""
        g = self.info.get("G")
        if g is None or not self.info.get("G_certified", False):
            return np.nan
        return float(g)


def classify_row(row: Mapping, floppy: bool, zero_tol: float) -> tuple[float, str]:
    """The barrier a sweep counts for one stored row, and the row's kind.

    Parameters
    ----------
    row : mapping
        A barrier row of the store.
    floppy : bool
        Whether its tissue is floppy (then a failed path whose whole-path barrier is at most
        ``zero_tol`` counts as a vanishing barrier, ``"floppy_zero"``).
    zero_tol : float
        Barriers at or below it vanish (energy units of the model).

    Returns
    -------
    du : float
        0 for a vanishing barrier, NaN for a failed, refused or absent row.
    kind : str
        One of :data:`ROW_KINDS`.
    """
    status = row.get("status") or "ok"
    reason = row.get("reason") or ""
    b = row.get("barrier")
    b = np.nan if b is None else float(b)
    if row.get("edge_id", 0) < 0:
        return np.nan, "failed"
    if status == "failed":
        if reason.startswith("refused") or "not allowed" in reason:
            return np.nan, "refused"
        if "is not in the tissue" in reason:
            return np.nan, "absent"
        extra = row.get("extra") or {}
        pb = extra.get("protocol_barrier", row.get("protocol_barrier"))
        pb = np.nan if pb is None else float(pb)
        if floppy and np.isfinite(pb) and pb <= zero_tol:
            return 0.0, "floppy_zero"
        return np.nan, "failed"
    if not np.isfinite(b):
        return np.nan, "failed"
    if b <= zero_tol:
        return 0.0, "floppy_zero" if floppy else "zero"
    return b, "ok"


def tissue_result(
    spec: TissueSpec,
    trow: Mapping | None,
    rows: Sequence[Mapping],
    n_missing: int,
    zero_tol: float,
    floppy_tol: float,
) -> TissueResult:
    """One tissue's :class:`TissueResult` from its tissue row and its barrier rows.

    Parameters
    ----------
    spec : TissueSpec
    trow : mapping or None
        The tissue task's row (``None``: not stored yet).
    rows : sequence of mapping
        Its barrier rows at this point.
    n_missing : int
        Requested rows not in the store (-1: every edge asked, none stored).
    zero_tol, floppy_tol : float
        Vanishing-barrier tolerance; energy per cell at or below which the tissue is floppy.

    Returns
    -------
    TissueResult
    """
    info: dict = {}
    e_cell = q = np.nan
    if trow is not None and trow.get("status") != "failed":
        info = dict(trow.get("extra") or {})
        e_cell = float(info.get("energy_per_cell", np.nan))
        q = float(info.get("shape_index_mean", np.nan))
    elif trow is not None:  # a failed relaxation, told apart from a row not yet computed
        info = {"failed": trow.get("reason") or "failed"}
    floppy = is_floppy(e_cell, floppy_tol)
    rows = sorted(rows, key=lambda r: r["edge_id"])
    du, kinds, raw = [], [], []
    for r in rows:
        d, k = classify_row(r, floppy, zero_tol)
        du.append(d)
        kinds.append(k)
        b = r.get("barrier")
        raw.append(np.nan if b is None else float(b))
    return TissueResult(
        spec=spec,
        energy_per_cell=e_cell,
        shape_index=q,
        floppy=floppy,
        edge_ids=np.array([r["edge_id"] for r in rows], dtype=np.int64),
        du=np.array(du, dtype=float),
        kinds=np.array(kinds, dtype=str),
        raw=np.array(raw, dtype=float),
        n_missing=int(n_missing),
        info=info,
        protocol_raw=np.array(
            [np.nan if r.get("protocol_barrier") is None else r["protocol_barrier"] for r in rows],
            dtype=float,
        ),
        cells=np.array([_cell_pair(r) for r in rows], dtype=np.int64).reshape(-1, 2),
    )


def _cell_pair(row: Mapping) -> tuple[int, int]:
    a, b = row.get("E1"), row.get("E2")
    if a is None or b is None or a < 0 or b < 0:
        return (-1, -1)
    return (min(int(a), int(b)), max(int(a), int(b)))


@dataclass
class PointSummary:
    """The statistics of one sweep point.

    Attributes
    ----------
    values : dict
        The swept values.
    mean_du, se_du : float
        Mean of all valid barriers (zeros included) and its standard error over tissues
        (cluster-robust: tissues are the independent units).
    frac_zero, se_frac_zero : float
        Fraction of valid barriers that vanish (``du <= zero_tol``), and its s.e. over tissues.
    energy_per_cell, se_energy_per_cell, shape_index, se_shape_index : float
        Mean over tissues of the relaxed tissue's energy per cell and mean shape index.
    n_floppy : int
        Floppy tissues (relaxed energy per cell <= ``floppy_tol``).
    n_floppy_zero : int
        Rows reported as 0 because their tissue is floppy.
    n_frustrated : int
        For ``p0 >= 3.812`` (the regular pentagon's shape index, so that every cell of five
        or more sides can have ``p = p0``): tissues that are not floppy and hold a cell of
        fewer sides that cannot (a square when ``p0 < 4``). Their residual energy may be
        local frustration around that cell rather than rigidity of the whole tissue. Zero
        below 3.812.
    n_unrelaxed : int
        Tissues whose relaxation failed (or whose tissue row is missing): no energy, no
        shape index, and their barrier rows are failed rows.
    mean_G, se_G : float
        Mean pure-shear modulus of the tissues with a certified ``G``, and its s.e.
    n_rigid, n_G : int
        Tissues with ``G > RIGID_G_TOL`` among the ``n_G`` with a certified ``G``.
    counts : dict
        Rows of each kind (:data:`ROW_KINDS`) and ``missing``.
    """

    values: dict
    label: str
    n_cells: int
    kappa: float
    p0: float
    n_tissues: int
    n_valid: int
    mean_du: float
    se_du: float
    frac_zero: float
    se_frac_zero: float
    energy_per_cell: float
    se_energy_per_cell: float
    shape_index: float
    se_shape_index: float
    n_floppy: int
    n_floppy_zero: int
    counts: dict
    zero_tol: float
    floppy_tol: float
    tissues: list = field(default_factory=list, repr=False)
    n_frustrated: int = 0
    n_unrelaxed: int = 0
    mean_G: float = np.nan
    se_G: float = np.nan
    n_rigid: int = 0
    n_G: int = 0

    @property
    def frac_floppy(self) -> float:
        """Fraction of the tissues that are floppy (NaN without tissues)."""
        return self.n_floppy / self.n_tissues if self.n_tissues else np.nan

    @property
    def mean_du_over_kappa(self) -> float:
        """``<du> / kappa`` (NaN for kappa = 0)."""
        return self.mean_du / self.kappa if self.kappa else np.nan

    def barriers(self) -> np.ndarray:
        """All valid barriers of the point (zeros included), tissue after tissue."""
        parts = [t.du[t.valid] for t in self.tissues]
        return np.concatenate(parts) if parts else np.zeros(0)

    def as_dict(self) -> dict:
        """The summary as a dict, without the per-tissue results."""
        d = {k: v for k, v in self.__dict__.items() if k != "tissues"}
        d["frac_floppy"] = self.frac_floppy
        d["mean_du_over_kappa"] = self.mean_du_over_kappa
        return d


def summarise_point(
    point: Any, tissues: Sequence[TissueResult], zero_tol: float, floppy_tol: float
) -> PointSummary:
    """The :class:`PointSummary` of one sweep point from its tissues' results.

    Parameters
    ----------
    point : SweepPoint
        The point (its ``values``, ``label`` and ``specs`` are read).
    tissues : sequence of TissueResult
    zero_tol, floppy_tol : float

    Returns
    -------
    PointSummary
    """
    parts = [t.du[t.valid] for t in tissues]
    mean_du, se_du = cluster_mean(parts)
    fz, se_fz = cluster_mean([(p <= 0).astype(float) for p in parts])
    e, se_e = mean_se([t.energy_per_cell for t in tissues])
    q, se_q = mean_se([t.shape_index for t in tissues])
    counts = {k: int(sum(np.count_nonzero(t.kinds == k) for t in tissues)) for k in ROW_KINDS}
    counts["missing"] = int(sum(max(t.n_missing, 0) for t in tissues))
    spec0 = point.specs[0]
    p0 = float(spec0.params.get("p0", 3.722))
    frustrated = 0
    if p0 >= regular_polygon_shape_index(5):  # every cell of 5 or more sides can reach p0
        for t in tissues:
            ms = t.info.get("min_sides")
            if not t.floppy and ms is not None and regular_polygon_shape_index(int(ms)) > p0:
                frustrated += 1
    g = np.array([t.shear_modulus for t in tissues], dtype=float)
    g = g[np.isfinite(g)]
    mean_g, se_g = mean_se(g) if g.size else (np.nan, np.nan)
    return PointSummary(
        values=dict(point.values),
        label=point.label,
        n_cells=spec0.n_cells,
        kappa=float(spec0.params.get("kappa", 1.0)),
        p0=p0,
        n_tissues=len(tissues),
        n_valid=int(sum(p.size for p in parts)),
        mean_du=mean_du,
        se_du=se_du,
        frac_zero=fz,
        se_frac_zero=se_fz,
        energy_per_cell=e,
        se_energy_per_cell=se_e,
        shape_index=q,
        se_shape_index=se_q,
        n_floppy=int(sum(t.floppy for t in tissues)),
        n_floppy_zero=counts["floppy_zero"],
        counts=counts,
        zero_tol=float(zero_tol),
        floppy_tol=float(floppy_tol),
        tissues=tissues,
        n_frustrated=frustrated,
        n_unrelaxed=int(sum(not np.isfinite(t.energy_per_cell) for t in tissues)),
        mean_G=mean_g,
        se_G=se_g,
        n_rigid=int(np.count_nonzero(g > RIGID_G_TOL)),
        n_G=int(g.size),
    )

"""The predefined sweep studies: the ``p0`` study (64 and 256 cells, the ``p0*`` estimate)
and the robustness of ``c`` (kappa, p0, A0 spread, generation method, passive T1s).

``intercalate sweep --study p0`` / ``--study robustness`` run them.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence

from .sweep import Sweep, parse_values, tissue_task

__all__ = [
    "STALE_EIGENVALUE_BOUND",
    "P0_VALUES_PROTOCOL",
    "P0_VALUES_SIZES",
    "p0_protocol_study",
    "p0_sizes_study",
    "p0_study",
    "robustness_study",
    "stale_modulus_rows",
]


# --------------------------------------------------------------------------------------------
# the studies of issue 9
# --------------------------------------------------------------------------------------------

#: p0 values of the 64-cell sweep: 3.60 .. 3.90 in steps of 0.02, plus 3.79, 3.81, 3.83.
P0_VALUES_64 = sorted(set(parse_values("3.60:3.90:0.02")) | {3.79, 3.81, 3.83})
#: p0 values of the 256-cell sweep (the run in docs/guide/rigidity.md; ``full`` uses
#: :data:`P0_VALUES_64`).
P0_VALUES_256 = [3.70, 3.78, 3.82]


def p0_study(
    full: bool = False,
    *,
    edges_per_tissue: int | None = 6,
    seeds: tuple[int, int] = (20, 4),
    tissue_seeds: int = 20,
) -> dict[str, Sweep]:
    """The ``p0`` sweeps of the rigidity study (``kappa = 1``), by name.

    ``"N64"`` and ``"N256"``: barriers of ``seeds[0]`` tissues of 64 cells on
    :data:`P0_VALUES_64` and of ``seeds[1]`` tissues of 256 cells on :data:`P0_VALUES_256`,
    ``edges_per_tissue`` edges each; ``"N64-tissues"`` and ``"N256-tissues"``: only the
    relaxed tissues (energy, shape index, floppiness; cheap) of ``tissue_seeds`` tissues of
    each size on the 64-cell grid. The defaults are the run reported in
    docs/guide/rigidity.md; edge subsets are prefixes of one permutation, so a larger
    ``edges_per_tissue`` extends a store made with a smaller one. ``full=True``: the issue's
    full size, every edge of 20 tissues at both sizes on the 64-cell grid.
    """
    base = {"kappa": 1.0}
    if full:
        edges_per_tissue, seeds, grid256 = None, (20, 20), P0_VALUES_64
    else:
        grid256 = P0_VALUES_256
    return {
        "N64": Sweep(
            {"p0": P0_VALUES_64},
            n_cells=64,
            seeds=seeds[0],
            params=base,
            edges_per_tissue=edges_per_tissue,
            name="p0-N64",
        ),
        "N256": Sweep(
            {"p0": grid256},
            n_cells=256,
            seeds=seeds[1],
            params=base,
            edges_per_tissue=edges_per_tissue,
            name="p0-N256",
        ),
        "N64-tissues": Sweep(
            {"p0": P0_VALUES_64},
            n_cells=64,
            seeds=tissue_seeds,
            params=base,
            edges_per_tissue=0,
            name="p0-N64-tissues",
        ),
        "N256-tissues": Sweep(
            {"p0": P0_VALUES_64},
            n_cells=256,
            seeds=tissue_seeds,
            params=base,
            edges_per_tissue=0,
            name="p0-N256-tissues",
        ),
    }


# --------------------------------------------------------------------------------------------
# the study of issue 13: three sizes, both order parameters
# --------------------------------------------------------------------------------------------

#: p0 values of the three-size study: 3.70, 3.74, 3.76, then 3.78 .. 3.88 in steps of 0.01,
#: and 3.90.
P0_VALUES_SIZES = sorted({3.70, 3.74, 3.76, 3.90} | set(parse_values("3.78:3.88:0.01")))

#: Tissues per size of the three-size study (the issue's minimum numbers).
SIZES_TISSUES = {64: 40, 256: 20, 1024: 8}

#: Edges per tissue of the three-size study's barrier sweeps (extendable: nested subsets).
SIZES_EDGES = {64: 4, 256: 2, 1024: 1}


def p0_sizes_study(
    tissues: dict[int, int] | None = None,
    edges: dict[int, int] | None = None,
    p0_values: Sequence[float] | None = None,
) -> dict[str, Sweep]:
    """The rigidity study at 64, 256 and 1024 cells: shear modulus and barriers, by name.

    ``"N{n}-G"``: only the relaxed tissues (energy, shape index, the shear modulus ``G``);
    cheap. ``"N{n}"``: the barriers of the same tissues, ``edges[n]`` edges each (their
    tissue rows are the ``-G`` sweep's). The order is cheapest first (every ``G``, then the
    64-cell barriers, then the larger sizes' barriers), so a run stopped early has the
    cheap results complete; re-running resumes. ``kappa = 1``, RSA tissues, the default
    preset; the grid is :data:`P0_VALUES_SIZES`.

    Parameters
    ----------
    tissues : dict of int to int, optional
        Tissues per size (default :data:`SIZES_TISSUES`).
    edges : dict of int to int, optional
        Edges per tissue per size (default :data:`SIZES_EDGES`); a larger number extends a
        store made with a smaller one.
    p0_values : sequence of float, optional

    Returns
    -------
    dict of str to Sweep
    """
    tissues = dict(SIZES_TISSUES if tissues is None else tissues)
    edges = {**SIZES_EDGES, **(edges or {})}
    grid = list(P0_VALUES_SIZES if p0_values is None else p0_values)
    base = {"kappa": 1.0}

    def make(n: int, k: int, suffix: str) -> Sweep:
        return Sweep(
            {"p0": grid},
            n_cells=n,
            seeds=tissues[n],
            params=base,
            edges_per_tissue=k,
            name=f"p0-N{n}{suffix}",
        )

    out: dict[str, Sweep] = {}
    for n in tissues:
        out[f"N{n}-G"] = make(n, 0, "-G")
    for n in tissues:
        out[f"N{n}"] = make(n, edges.get(n, 1), "")
    return out


#: p0 values of the protocol comparison (a subset of :data:`P0_VALUES_SIZES`).
P0_VALUES_PROTOCOL = [3.78, 3.80, 3.82, 3.84, 3.86]


def p0_protocol_study(
    tissues: int = 20, edges: int = 2, p0_values: Sequence[float] | None = None
) -> dict[str, Sweep]:
    """The protocol choices that may move ``p0*``, at 64 cells, by name.

    ``"rsa"``: the reference (the 64-cell sweep of :func:`p0_sizes_study` on fewer tissues
    and points: the same rows); ``"passive"``: passive T1s along the path (another edge that
    closes flips); ``"poisson"``: Poisson instead of RSA initial points. The saddle against
    the whole path's maximum needs no run: every barrier row holds both
    (``mean_du_protocol`` in :mod:`intercalate.analysis.rigidity_sizes`).

    Parameters
    ----------
    tissues : int, default 20
        Seeds ``1..tissues`` (a subset of the sizes study's 40).
    edges : int, default 2
        Edges per tissue (the same edge ids as the sizes study's: nested subsets).
    p0_values : sequence of float, optional
        Default :data:`P0_VALUES_PROTOCOL`.

    Returns
    -------
    dict of str to Sweep
    """
    grid = list(P0_VALUES_PROTOCOL if p0_values is None else p0_values)
    kw = dict(n_cells=64, seeds=tissues, params={"kappa": 1.0}, edges_per_tissue=edges)
    return {
        "rsa": Sweep({"p0": grid}, name="protocol-rsa", **kw),
        "passive": Sweep(
            {"p0": grid}, settings={"passive_t1": True}, name="protocol-passive", **kw
        ),
        "poisson": Sweep({"p0": grid}, method="poisson", name="protocol-poisson", **kw),
    }


def robustness_study(n_tissues: int = 6, edges_per_tissue: int | None = 24) -> dict[str, Sweep]:
    """One sweep per varied quantity around the paper's point (64 cells, kappa 1, p0 3.722).

    ``p0`` is also covered by :func:`p0_study` (more tissues per point); here it is varied
    below the transition with the robustness sampling.
    """
    base = {"kappa": 1.0, "p0": 3.722}
    kw = dict(n_cells=64, seeds=n_tissues, edges_per_tissue=edges_per_tissue)
    return {
        "kappa": Sweep({"kappa": [0.25, 0.5, 1.0, 2.0, 4.0]}, params=base, name="kappa", **kw),
        "p0": Sweep({"p0": [3.55, 3.60, 3.65, 3.70, 3.722, 3.75]}, params=base, name="p0", **kw),
        "a0_spread": Sweep(
            {"a0_spread": [0.0, 0.1, 0.2, 0.3]}, params=base, name="a0_spread", **kw
        ),
        "method": Sweep({"method": ["rsa", "poisson"]}, params=base, name="method", **kw),
        "passive_t1": Sweep({"passive_t1": [False, True]}, params=base, name="passive_t1", **kw),
    }


# --------------------------------------------------------------------------------------------
# tissue rows made before the one zero-eigenvalue rule
# --------------------------------------------------------------------------------------------

#: A stored ``G`` whose lowest eigenvalue is below this (in absolute value) may depend on the
#: zero-eigenvalue band (:func:`intercalate.stability.zero_eigenvalue_tol` is about
#: ``5e-8 .. 2e-7`` on these tissues): ten times the largest band seen.
STALE_EIGENVALUE_BOUND = 1e-6


def stale_modulus_rows(store: str | os.PathLike, *, delete: bool = False) -> list[dict]:
    """Tissue rows whose ``G`` was computed before the one zero-eigenvalue rule and may change.

    Rows of :func:`intercalate.survey.sweep.tissue_task` carry ``G_zero_tol`` since the modulus
    uses the relaxation certificate's band (:mod:`intercalate.stability`). An older row is
    *stale* when its verdict may depend on the band: ``G`` not certified, or certified with a
    lowest eigenvalue below :data:`STALE_EIGENVALUE_BOUND` (or none recorded), except floppy
    tissues (``G = 0`` by definition). Every other older row is the same under both bands.
    With ``delete=True`` they are removed, so that re-running the sweep recomputes exactly
    them (the store is resumable).

    Parameters
    ----------
    store : path
        A sweep's SQLite store.
    delete : bool, default False

    Returns
    -------
    list of dict
        ``n_cells``, ``seed``, ``p0``, ``G``, ``G_certified``, ``G_min_eigenvalue`` of each
        stale row.
    """
    import sqlite3

    con = sqlite3.connect(os.fspath(store))
    try:
        rows = con.execute(
            "SELECT tissue_key, settings_key, edge_id, n_cells, seed, params, extra "
            "FROM transitions WHERE task = ?",
            (tissue_task.task_name,),
        ).fetchall()
        stale, ids = [], []
        for tkey, skey, edge, n, seed, params, extra in rows:
            e = json.loads(extra) if extra else {}
            if "G" not in e or "G_zero_tol" in e or e.get("G_solver") == "floppy":
                continue
            low = e.get("G_min_eigenvalue")
            near = low is None or not abs(low) >= STALE_EIGENVALUE_BOUND  # NaN counts as near
            if not e.get("G_certified") or near:
                ids.append((tissue_task.task_name, tkey, skey, edge))
                stale.append(
                    {
                        "n_cells": n,
                        "seed": seed,
                        "p0": json.loads(params).get("p0") if params else None,
                        "G": e.get("G"),
                        "G_certified": bool(e.get("G_certified")),
                        "G_min_eigenvalue": low,
                    }
                )
        if delete and ids:
            with con:
                con.executemany(
                    "DELETE FROM transitions WHERE task = ? AND tissue_key = ? "
                    "AND settings_key = ? AND edge_id = ?",
                    ids,
                )
    finally:
        con.close()
    return stale

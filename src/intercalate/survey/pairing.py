"""Paired rows of a sweep: the barrier of the same cell-cell contact at neighbouring points.

A sweep relaxes the same tissues (the same seed points, so the same cells) at every point,
and draws the same edge ids at every point. An edge id of a relaxed tissue names a different
contact wherever the relaxation changed the topology, so two points' rows are paired by the
cells sharing the edge instead. :func:`completion_edges` finds, for every study row at a
point, the edge between the same two cells at its neighbouring points (the tissue relaxed
there), so that a sweep run with ``Sweep.with_extra_edges`` computes the missing half of each
pair. :func:`intercalate.analysis.rigidity_barriers.paired_neighbours` reads the differences.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from ..analysis.rigidity_barriers import P0_FIT_WINDOW
from ..recipe import relax

if TYPE_CHECKING:  # pragma: no cover
    from .store import SurveyStore
    from .sweep import Sweep

__all__ = ["completion_edges", "neighbour_points"]


def neighbour_points(
    sweep: Sweep, window: tuple[float, float] = P0_FIT_WINDOW, param: str = "p0"
) -> list[tuple[int, int]]:
    """Indices of the sweep's consecutive points in ``param`` order, both inside ``window``.

    Parameters
    ----------
    sweep : Sweep
        A sweep along one axis ``param``.
    window : (float, float)
        Closed range of ``param``.
    param : str

    Returns
    -------
    list of (int, int)

    Examples
    --------
    >>> from intercalate.survey.sweep import Sweep
    >>> sw = Sweep({"p0": [3.9, 3.7, 3.8]}, n_cells=16, seeds=1, edges_per_tissue=1)
    >>> neighbour_points(sw, window=(3.7, 3.8))
    [(1, 2)]
    """
    lo, hi = window
    eps = 1e-9
    order = sorted(range(len(sweep.points)), key=lambda i: sweep.points[i].values[param])
    out = []
    for i, j in zip(order, order[1:], strict=False):
        a, b = sweep.points[i].values[param], sweep.points[j].values[param]
        if lo - eps <= a and b <= hi + eps:
            out.append((i, j))
    return out


def completion_edges(
    sweep: Sweep,
    store: SurveyStore | str,
    window: tuple[float, float] = P0_FIT_WINDOW,
    *,
    param: str = "p0",
    progress: bool = True,
) -> tuple[dict[str, list[int]], dict[str, int]]:
    """The edges to compute so that every study row in ``window`` has its neighbours' pair.

    For each pair of neighbouring points ``(a, b)`` (:func:`neighbour_points`) and each
    tissue, the cells of the study's rows at ``a`` are looked up in the tissue relaxed at
    ``b`` and the other way round. Cell pairs that already have a row at the other point
    (any status) are skipped, so a second call after the run returns nothing.

    Parameters
    ----------
    sweep : Sweep
        A sweep with an edge selection (``edges_per_tissue`` or ``edges``).
    store : SurveyStore or path
        Where the study rows are (read only).
    window : (float, float)
    param : str
    progress : bool
        One line on stderr per tissue relaxed.

    Returns
    -------
    extra_edges : dict of str to list of int
        Edge ids by ``TissueSpec.key`` (for ``Sweep.with_extra_edges``).
    counts : dict of str to int
        ``wanted`` (cell pairs without a row at the other point), ``edges`` (found there as
        an edge), ``lost`` (the two cells share no edge there: the contact changed in that
        relaxation), ``unrelaxed`` (the tissue did not relax there).
    """
    study = sweep.collect(store)
    every = sweep.collect(store, every_row=True)
    need: dict[tuple[int, int], set[tuple[int, int]]] = {}  # (point, tissue) -> cell pairs
    for i, j in neighbour_points(sweep, window, param):
        for src, dst in ((i, j), (j, i)):
            for k, t in enumerate(study.points[src].tissues):
                if t.cells is None:
                    continue
                there = every.points[dst].tissues[k]
                have = set() if there.cells is None else {tuple(c) for c in there.cells.tolist()}
                for c in t.cells.tolist():
                    if c[0] >= 0 and tuple(c) not in have:
                        need.setdefault((dst, k), set()).add(tuple(c))
    counts = {"wanted": sum(len(v) for v in need.values()), "edges": 0, "lost": 0, "unrelaxed": 0}
    extra: dict[str, list[int]] = {}
    for n, ((p, k), cells) in enumerate(sorted(need.items())):
        point = sweep.points[p]
        spec = point.specs[k]
        if progress:
            print(
                f"pairing: tissue {n + 1}/{len(need)} (seed {spec.seed}, {param} = "
                f"{point.values[param]}): {len(cells)} contacts",
                file=sys.stderr,
                flush=True,
            )
        try:
            tissue = relax(spec, point.settings.accuracy).tissue
        except RuntimeError:
            counts["unrelaxed"] += len(cells)
            continue
        ids = []
        for c1, c2 in sorted(cells):
            try:
                ids.append(tissue.edge(c1, c2))
            except ValueError:
                counts["lost"] += 1
        counts["edges"] += len(ids)
        if ids:
            extra.setdefault(spec.key, []).extend(ids)
    return {k: sorted(set(v)) for k, v in extra.items()}, counts

"""Re-check stored rows: recompute a random sample of a sweep's barrier rows with the code as
it is now, and report what moved.

A store outlives the code that filled it. After a change to the engine (or on another
machine), :func:`verify_rows` recomputes ``k`` of a sweep's stored barrier rows in this
process, one at a time, and compares the barrier, the status and the evaluation count with
the stored ones. Bitwise-equal rows say that the change did not touch those paths; a row that
moved on a flat landscape near ``p0*`` is a branch choice of the minimiser, which the report
shows rather than hides. ``intercalate sweep ... --verify K`` is the command.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .runner import resolve_task
from .store import SurveyStore

if TYPE_CHECKING:  # pragma: no cover
    from .sweep import Sweep

__all__ = ["VerifyReport", "verify_rows"]


@dataclass
class VerifyReport:
    """The rows :func:`verify_rows` recomputed, and what moved.

    Attributes
    ----------
    name : str
        The sweep's name.
    rtol : float
        Relative tolerance of a row that is *close* (not moved).
    rows : list of dict
        Per row: ``n_cells``, ``point`` (the point's label), ``seed``, ``edge_id``,
        ``stored`` and ``recomputed`` barrier (None where the row has none), ``status``
        (stored, recomputed), ``evaluations`` (stored, recomputed), ``verdict``
        (``"equal"``: the same bits and status; ``"close"``: within ``rtol``; ``"moved"``)
        and ``cpu_seconds`` of the recomputation.
    n_stored : int
        Stored barrier rows of the sweep the sample was drawn from.
    """

    name: str
    rtol: float
    rows: list[dict] = field(default_factory=list)
    n_stored: int = 0

    def count(self, verdict: str) -> int:
        """Rows with this verdict (``"equal"``, ``"close"`` or ``"moved"``)."""
        return sum(1 for r in self.rows if r["verdict"] == verdict)

    @property
    def n_moved(self) -> int:
        """Rows that moved by more than ``rtol`` or changed status."""
        return self.count("moved")

    def text(self) -> str:
        """A table of every recomputed row and a summary line."""
        lines = [
            f"{self.name}: {len(self.rows)} of {self.n_stored} stored rows recomputed",
            "| N | point | seed | edge | stored | recomputed | rel. change | status | evals "
            "stored / now | CPU s | verdict |",
            "|---:|---|---:|---:|---:|---:|---:|---|---|---:|---|",
        ]
        for r in self.rows:
            rel = "-" if r["rel_change"] is None else f"{r['rel_change']:.2e}"
            lines.append(
                f"| {r['n_cells']} | {r['point']} | {r['seed']} | {r['edge_id']} | "
                f"{_num(r['stored'])} | {_num(r['recomputed'])} | {rel} | "
                f"{r['status'][0]} / {r['status'][1]} | {r['evaluations'][0]} / "
                f"{r['evaluations'][1]} | {r['cpu_seconds']:.1f} | {r['verdict']} |"
            )
        lines.append(
            f"{self.name}: {self.count('equal')} equal (same bits and status), "
            f"{self.count('close')} within rel. {self.rtol:g}, {self.n_moved} moved; "
            f"{sum(r['cpu_seconds'] for r in self.rows):.1f} CPU s"
        )
        return "\n".join(lines)


def _num(v) -> str:
    return "-" if v is None else f"{v:.10g}"


def _verdict(old: dict, new: dict, rtol: float) -> tuple[str, float | None]:
    b0, b1 = old.get("barrier"), new.get("barrier")
    s0, s1 = old.get("status") or "ok", new.get("status") or "ok"
    if b0 is None or b1 is None:
        same = b0 is None and b1 is None and s0 == s1
        return ("equal" if same else "moved"), None
    b0, b1 = float(b0), float(b1)
    rel = abs(b1 - b0) / max(abs(b0), abs(b1)) if max(abs(b0), abs(b1)) > 0 else 0.0
    if s0 != s1:
        return "moved", rel
    if b0 == b1:
        return "equal", rel
    return ("close" if rel <= rtol else "moved"), rel


def verify_rows(
    sweep: Sweep,
    store: SurveyStore | str,
    k: int,
    *,
    seed: int = 0,
    rtol: float = 1e-9,
    progress: bool = True,
) -> VerifyReport:
    """Recompute ``k`` randomly drawn stored barrier rows of a sweep and compare them.

    Parameters
    ----------
    sweep : Sweep
        The rows drawn are the sweep's own (its points' tissues and settings, any edge
        stored for them).
    store : SurveyStore or path
        Read only.
    k : int
        Rows to recompute (all of them when fewer are stored); ``k >= 1``.
    seed : int
        Of the draw (the same seed draws the same rows from the same store).
    rtol : float
        Relative change of the barrier up to which a row is *close*, not moved.
    progress : bool
        One line on stderr per row.

    Returns
    -------
    VerifyReport

    Raises
    ------
    ValueError
        If ``k < 1`` or ``rtol < 0``.
    """
    if int(k) < 1:
        raise ValueError(f"--verify: k must be >= 1, got {k}")
    if not (rtol >= 0 and math.isfinite(rtol)):
        raise ValueError(f"rtol must be a finite number >= 0, got {rtol}")
    task_fn, task = resolve_task(sweep.task_fn)  # None: the default barrier task
    own = not isinstance(store, SurveyStore)
    st = SurveyStore(store) if own else store
    try:
        pool = []
        for p in sweep.points:
            specs = {s.key: s for s in p.specs}
            for r in st.rows(task=task, tissue_keys=p.specs, settings_key=p.settings):
                if r["edge_id"] >= 0:
                    pool.append((p, specs[r["tissue_key"]], r))
    finally:
        if own:
            st.close()
    report = VerifyReport(name=sweep.name, rtol=float(rtol), n_stored=len(pool))
    if not pool:
        return report
    rng = np.random.default_rng(seed)
    pick = sorted(rng.choice(len(pool), size=min(int(k), len(pool)), replace=False))
    for n, i in enumerate(pick):
        point, spec, old = pool[i]
        t0 = time.process_time()
        (new,) = list(task_fn(spec, [old["edge_id"]], point.settings))
        cpu = time.process_time() - t0
        verdict, rel = _verdict(old, new, rtol)
        row = {
            "n_cells": spec.n_cells,
            "point": point.label,
            "seed": spec.seed,
            "edge_id": int(old["edge_id"]),
            "stored": old.get("barrier"),
            "recomputed": new.get("barrier"),
            "rel_change": rel,
            "status": [old.get("status") or "ok", new.get("status") or "ok"],
            "evaluations": [old.get("evaluations"), new.get("evaluations")],
            "verdict": verdict,
            "cpu_seconds": cpu,
        }
        report.rows.append(row)
        if progress:
            print(
                f"verify {sweep.name}: {n + 1}/{len(pick)} {point.label} seed {spec.seed} "
                f"edge {row['edge_id']}: {verdict} ({cpu:.1f} CPU s)",
                file=sys.stderr,
                flush=True,
            )
    return report

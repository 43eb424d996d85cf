"""Recompute the rows of a local-patch survey store with the current ``local_barrier``.

The rows that went to the whole tissue hold the exact whole-tissue barrier: each is computed
again from patches (``intercalate.patch.local_barrier`` at the store's ``local_rtol``), and
its error against the stored barrier is printed in units of ``rtol``. A random sample of the
other rows (``--sample``, seed 22) is computed again too, and must give the stored barrier
bitwise. Then the mean CPU per barrier projected from the store (its patch rows at their
stored CPU, its whole-tissue rows at the CPU measured here) and the time of an all-edge
survey on 2 cores. One tissue and one settings row per store (as ``intercalate survey
--cells N --seeds 1 ... --setting local_rtol=...`` writes); the store is opened read-only.

Usage::

    python benchmarks/patch_recheck.py STORE.sqlite [--sample 150]
"""

from __future__ import annotations

import argparse
import sqlite3

import numpy as np

from intercalate.patch import TissueTables, local_barrier
from intercalate.recipe import model_for, relax
from intercalate.survey.store import SurveyStore


def _rows(db, ok: bool) -> list[tuple]:
    """The store's patch rows (``ok``) or its whole-tissue rows, by ``extra.local_whole``."""
    want = 0 if ok else 1
    return db.execute(
        "select edge_id, barrier, cpu_seconds from transitions where "
        f"coalesce(json_extract(extra, '$.local_whole'), 0) = {want} order by edge_id"
    ).fetchall()


def main(path: str, sample: int) -> None:
    with SurveyStore(path) as store:  # one tissue and one settings row
        (spec,), (settings,) = store.specs(), store.settings()
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    rtol = settings.local_rtol
    tissue = relax(spec, settings.accuracy).tissue
    model = model_for(spec)
    path_ = settings.path(model)
    tables = TissueTables(tissue, model)
    _ = tables.far_field

    def run(e: int):
        return local_barrier(tissue, model, e, rtol=rtol, tables=tables, path=path_)

    whole_rows, ok_rows = _rows(db, False), _rows(db, True)
    out = [(run(e), b) for e, b, _ in whole_rows]
    rescued = [(lb, b) for lb, b in out if not lb.whole]
    err = [abs(lb.barrier / b - 1) / rtol for lb, b in rescued]
    cpu = [lb.cpu_seconds for lb, _ in out]
    stored = f" (mean {np.mean([r[2] for r in whole_rows]):.2f} CPU s)" if whole_rows else ""
    print(f"rows on the whole tissue in the store: {len(out)}{stored}")
    print(
        f"now from patches: {len(rescued)}, of which after fragile patch paths "
        f"{sum(lb.reason.startswith('ok after') for lb, _ in rescued)}; "
        f"still whole: {[(lb.rings, lb.reason) for lb, _ in out if lb.whole]}"
    )
    if err:
        print(
            f"error / rtol against the stored whole-tissue barrier: median {np.median(err):.3f}, "
            f"max {max(err):.3f}; {sum(x > 1 for x in err)} above 1"
        )
    if cpu:
        print(f"mean CPU s now: {np.mean(cpu):.3f}")
    rng = np.random.default_rng(22)
    pick = sorted(rng.choice(len(ok_rows), size=min(sample, len(ok_rows)), replace=False))
    same = sum(run(ok_rows[i][0]).barrier == ok_rows[i][1] for i in pick)
    print(f"patch rows computed again: {len(pick)}, bitwise the stored barrier: {same}")
    n = len(whole_rows) + len(ok_rows)
    mean = (sum(r[2] for r in ok_rows) + sum(cpu)) / n
    n_edges = tissue.n_edges
    print(
        f"projected: {mean:.3f} CPU s a barrier; {n_edges} edges on 2 cores: "
        f"{n_edges * mean / 2 / 3600:.2f} h"
    )


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("--sample", type=int, default=150)
    a = ap.parse_args()
    main(a.store, a.sample)

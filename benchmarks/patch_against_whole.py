"""A random sample of a local-patch survey store's rows against the whole tissue.

For ``--sample`` rows drawn at random (``--seed``) from each kind of patch row (patches at
once, and patches after fragile patch paths grew the patch), the barrier is computed again on
the whole tissue (the survey's ``T1Path``, exact) and the stored local barrier's error is
printed in units of the store's ``local_rtol``, with the stored error estimate beside it.
One tissue and one settings row per store (as ``intercalate survey --cells N --seeds 1 ...
--setting local_rtol=...`` writes); the store is opened read-only. Nothing is asserted: this
is a measurement (docs/guide/patch_against_whole_4096.txt).

Usage::

    python benchmarks/patch_against_whole.py STORE.sqlite [--sample 20] [--seed 5]
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import time

import numpy as np

from intercalate.recipe import model_for, relax
from intercalate.survey.store import SurveyStore

KINDS = {
    "patches at once": "json_extract(extra, '$.local_reason') = 'ok'",
    "patches after fragile patch paths": "json_extract(extra, '$.local_reason') like 'ok after%'",
}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("--sample", type=int, default=20, help="rows of each kind")
    ap.add_argument("--seed", type=int, default=5)
    args = ap.parse_args(argv)
    with SurveyStore(args.store) as store:  # one tissue and one settings row
        (spec,), (settings,) = store.specs(), store.settings()
    db = sqlite3.connect(f"file:{args.store}?mode=ro", uri=True)
    rtol = settings.local_rtol
    tissue = relax(spec, settings.accuracy).tissue
    path = settings.path(model_for(spec))
    rng = np.random.default_rng(args.seed)
    print(f"store {args.store}: {spec.n_cells} cells, local_rtol {rtol}, seed {args.seed}")
    head = "| kind | rows | sampled | error / rtol median | max | above 1 | estimate / rtol max |"
    print(head + " whole CPU s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for kind, where in KINDS.items():
        rows = db.execute(
            f"select edge_id, barrier, extra from transitions where {where} order by edge_id"
        ).fetchall()
        if not rows:
            continue
        pick = sorted(rng.choice(len(rows), size=min(args.sample, len(rows)), replace=False))
        err, est, cpu = [], [], []
        for i in pick:
            e, b, extra = rows[i]
            c = time.process_time()
            full = path.run(tissue, int(e)).barrier
            cpu.append(time.process_time() - c)
            err.append(abs(b / full - 1) / rtol)
            est.append(json.loads(extra)["local_error"] / max(b, 1e-300) / rtol)
        print(
            f"| {kind} | {len(rows)} | {len(pick)} | {np.median(err):.3f} | {max(err):.3f} | "
            f"{sum(x > 1 for x in err)} | {max(est):.3f} | {np.mean(cpu):.2f} |"
        )


if __name__ == "__main__":
    main()

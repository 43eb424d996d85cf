"""Local barriers in soft tissues: the far-field estimate against the patch barrier, and the
cost of ``local_rtol`` against the whole tissue, at several ``p0`` (docs/guide/patch_soft.txt).

For a relaxed RSA tissue (``TissueSpec(N, seed=2)``, ``kappa = 1``) at each ``p0``: for a few
edges, the far-field estimate over the patch barrier at 2, 3 and 4 rings (what
``local_barrier(far_field_limit=0.5)`` compares), then the survey task's rows on the whole
tissue and with ``local_rtol = 0.01`` (CPU seconds, the relaxation in the whole tissue's, the
largest relative difference, and why each local row went where it went). Nothing is asserted:
this is a measurement.

Usage::

    python benchmarks/patch_soft.py [--cells 256] [--p0 3.722,3.84,3.95] [--edges 0,50,100,150]
"""

from __future__ import annotations

import argparse
import time

from intercalate.patch import TissueTables, patch_barrier
from intercalate.recipe import TissueSpec, model_for, relax
from intercalate.task import SurveySettings, barrier_task


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=256)
    ap.add_argument("--p0", default="3.722,3.84,3.95")
    ap.add_argument("--edges", default="0,50,100,150")
    args = ap.parse_args(argv)
    edges = [int(e) for e in args.edges.split(",")]
    for p0 in (float(v) for v in args.p0.split(",")):
        spec = TissueSpec(args.cells, seed=2, params={"kappa": 1.0, "p0": p0})
        c = time.process_time()
        full = list(barrier_task(spec, edges, SurveySettings()))
        t_full = time.process_time() - c
        c = time.process_time()
        loc = list(barrier_task(spec, edges, SurveySettings(local_rtol=0.01)))
        t_loc = time.process_time() - c
        worst = max(
            abs(b["barrier"] - a["barrier"]) / max(a["barrier"], 1e-12)
            for a, b in zip(full, loc, strict=True)
        )
        print(
            f"\n## p0 {p0}, {args.cells} cells, edges {args.edges}: whole tissue {t_full:.2f} s "
            f"CPU (relaxation included), local_rtol 0.01 {t_loc:.2f} s CPU, largest relative "
            f"difference {worst:.3g}"
        )
        tissue, model = relax(spec, "default").tissue, model_for(spec)
        tables, path = TissueTables(tissue, model), SurveySettings().path(model)
        print("| edge | far field / patch barrier at 2, 3, 4 rings | local row |")
        print("|---:|---|---|")
        for e, row in zip(edges, loc, strict=True):
            ratios = []
            for rings in (2, 3, 4):
                pb = patch_barrier(tissue, e, rings, path, tables=tables)
                x = tables.far_field.energy(pb.rim_vertices, pb.rim_forces)
                ratios.append(f"{x / pb.barrier:.3g}" if pb.barrier > 0 else "-")
            print(f"| {e} | {', '.join(ratios)} | {row['local_reason']} |")


if __name__ == "__main__":
    main()

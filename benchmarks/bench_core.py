"""Core benchmark: energy+gradient throughput, relaxation and T1 barrier times.

Run: ``.venv/bin/python benchmarks/bench_core.py [--quick]``. Prints a table; asserts nothing.
For N = 64 and N = 1024: energy+gradient evaluations per second (numpy and numba kernels),
the time to relax a fresh Voronoi tissue, and the time per T1 barrier at the default K and
tolerance (median over a few edges).
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from intercalate.energy import VertexModel, energy_and_gradient
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer, _select_kernel
from intercalate.transition import T1Path


def evals_per_second(kernel, args, seconds=0.5):
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        kernel(*args)
        n += 1
    return n / (time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer edges")
    args = ap.parse_args(argv)
    model = VertexModel()
    print(
        f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    rows = []
    for n in (64, 1024):
        t = voronoi_tissue(n, seed=1)
        ev_np = evals_per_second(energy_and_gradient, (model, t.vertices, t._corners, t.box))
        name, kern = _select_kernel("auto")
        qf = tuple(np.asarray(q, float) * np.ones(n) for q in model.quadratic_form(n))
        kern(qf, t.vertices, t._corners, t.box)  # compile
        ev_nb = evals_per_second(kern, (qf, t.vertices, t._corners, t.box))
        t0 = time.perf_counter()
        res = Minimizer(model).relax(t)
        t_relax = time.perf_counter() - t0
        relaxed = res.tissue
        path = T1Path(model)
        edges = np.linspace(0, relaxed.n_edges - 1, 3 if args.quick or n > 100 else 8).astype(int)
        times, evals = [], []
        for e in edges:
            t0 = time.perf_counter()
            r = path.run(relaxed, int(e))
            times.append(time.perf_counter() - t0)
            evals.append(r.evaluations)
        rows.append((n, ev_np, ev_nb, t_relax, res.evaluations, np.median(times), np.median(evals)))
    print()
    print(
        "| N | evals/s numpy | evals/s numba | relax fresh Voronoi (s) | relax evals "
        "| s per T1 barrier (K=20) | evals per barrier |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for n, a, b, tr, re, tb, eb in rows:
        print(f"| {n} | {a:,.0f} | {b:,.0f} | {tr:.2f} | {re} | {tb:.2f} | {eb:,.0f} |")


if __name__ == "__main__":
    main()

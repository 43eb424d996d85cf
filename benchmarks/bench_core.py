"""Core benchmark: energy+gradient throughput, relaxation and T1 barrier times.

Run: ``.venv/bin/python benchmarks/bench_core.py [--quick] [--scaling 64,256,1024,4096]``.
Prints tables; asserts nothing.

1. For N = 64 and N = 1024: energy+gradient evaluations per second (numpy and numba
   kernels), exact sparse Hessians per second (assembly with a reused pattern, and the
   sparse factorisation Newton does per iteration), the time to relax a fresh Voronoi
   tissue, and the time per T1 barrier at the default K and tolerance (median over a few
   edges).
2. ``--scaling``: for each N and each method (``--methods``, default L-BFGS, the
   preconditioned L-BFGS ``plbfgs`` and Newton, at the ``default`` preset), the median CPU
   time and evaluations per barrier of a few edges of one relaxed tissue, the sparse
   factorisations per barrier and their CPU time (SuperLU, counted by wrapping
   ``intercalate.newton.factor_with_inertia``: certificates, Newton steps, preconditioners;
   ``counters.SecondOrderCounter``, shared with ``bench_limit.py``),
   and the ratio to the first N (all in one run; every method's compiled loops are
   compiled or loaded before the first timing).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from intercalate.energy import VertexModel, energy_and_gradient
from intercalate.generate import voronoi_tissue
from intercalate.hessian import HessianAssembler
from intercalate.minimize import Minimizer, select_kernel
from intercalate.newton import factor_with_inertia
from intercalate.presets import PRESETS
from intercalate.transition import T1Path

sys.path.insert(0, str(Path(__file__).parent))

from counters import SecondOrderCounter  # noqa: E402


def evals_per_second(kernel, args, seconds=0.5):
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        kernel(*args)
        n += 1
    return n / (time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer edges")
    ap.add_argument("--scaling", default="", help="e.g. 64,256,1024,4096: barrier cost per N")
    ap.add_argument("--edges", type=int, default=3, help="edges per N in --scaling")
    ap.add_argument("--skip-core", action="store_true", help="only the --scaling table")
    ap.add_argument(
        "--methods", default="lbfgs,plbfgs,newton", help="minimisers of the --scaling table"
    )
    ap.add_argument(
        "--newton-max-n",
        type=int,
        default=1024,
        help="skip Newton above this N in --scaling (about 150 factorisations per barrier)",
    )
    args = ap.parse_args(argv)
    if args.skip_core:
        scaling(args)
        return
    model = VertexModel()
    print(
        f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    rows = []
    hess_rows = []
    for n in (64, 1024):
        t = voronoi_tissue(n, seed=1)
        ev_np = evals_per_second(energy_and_gradient, (model, t.vertices, t._corners, t.box))
        name, kern = select_kernel("auto")
        qf = tuple(np.asarray(q, float) * np.ones(n) for q in model.quadratic_form(n))
        kern(qf, t.vertices, t._corners, t.box)  # compile
        ev_nb = evals_per_second(kern, (qf, t.vertices, t._corners, t.box))
        asm = HessianAssembler(t._corners, t.n_vertices)
        hs = evals_per_second(asm.matrix, (model, t.vertices, t.box, qf))
        h = asm.matrix(model, t.vertices, t.box, qf)
        shifted = h + 10.0 * sp.identity(h.shape[0])
        fs = evals_per_second(factor_with_inertia, (shifted,))
        hess_rows.append((n, ev_nb, hs, fs, h.shape[0], h.nnz))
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
    print()
    print(
        "| N | unknowns | Hessian nnz | energy+gradient /s (numba) | Hessians /s (numpy) "
        "| factorisations /s (SuperLU) |"
    )
    print("|---:|---:|---:|---:|---:|---:|")
    for n, ev, hs, fs, nu, nnz in hess_rows:
        print(f"| {n} | {nu} | {nnz:,} | {ev:,.0f} | {hs:,.1f} | {fs:,.1f} |")
    if args.scaling:
        scaling(args)


def scaling(args):
    """Cost per barrier against N for each method (default preset), one run."""
    sizes = [int(v) for v in args.scaling.split(",")]
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    model = VertexModel()
    counter = SecondOrderCounter().install()
    out = {}
    print()
    print(f"default preset, {args.edges} edges per tissue (median), relaxed RSA tissue seed 1")
    print(
        "| N | method | relax CPU s | CPU s per barrier | evals per barrier "
        "| factorisations per barrier | their CPU s | ratio to N="
        f"{sizes[0]} |"
    )
    print("|---:|---|---:|---:|---:|---:|---:|---:|")
    # compile (or load from numba's cache) every method's loops before anything is timed
    small = Minimizer(model, topology="fixed").relax(voronoi_tissue(16, seed=1)).tissue
    for method in methods:
        replace(PRESETS["default"], method=method).t1_path(model).run(small, 0)
    for n in sizes:
        t = voronoi_tissue(n, seed=1)
        for method in methods:
            if method == "newton" and n > args.newton_max_n:
                print(f"| {n} | newton | skipped (--newton-max-n {args.newton_max_n}) | | | | | |")
                continue
            c0 = time.process_time()
            res = Minimizer(model, method, topology="fixed").relax(t)
            t_relax = time.process_time() - c0
            relaxed = res.tissue
            acc = replace(PRESETS["default"], method=method)
            path = acc.t1_path(model)
            edges = np.linspace(0, relaxed.n_edges - 1, args.edges + 2).astype(int)[1:-1]
            cpu, evals, nfac, tfac, ok = [], [], [], [], True
            for e in edges:
                n0, f0 = counter.n_factorisations, counter.cpu_factorisations
                c0 = time.process_time()
                r = path.run(relaxed, int(e))
                cpu.append(time.process_time() - c0)
                evals.append(r.evaluations)
                nfac.append(counter.n_factorisations - n0)
                tfac.append(counter.cpu_factorisations - f0)
                ok &= r.converged
            med = float(np.median(cpu))
            out[(n, method)] = med
            base = out.get((sizes[0], method), med)
            flag = "" if ok else " (a path failed)"
            print(
                f"| {n} | {method} | {t_relax:.2f} | {med:.3f}{flag} | {np.median(evals):,.0f} "
                f"| {np.median(nfac):.0f} | {np.median(tfac):.3f} | {med / base:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()

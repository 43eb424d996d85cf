"""Flat landscapes near the rigidity transition: failed paths and unconverged relaxations.

Run: ``python benchmarks/bench_flat.py [--p0 3.80,3.86] [--methods lbfgs-t1path,...]``.
Prints one table; asserts nothing.

For each ``p0`` (default 3.80, 3.84, 3.86, 3.90, 3.95), kappa 1, relaxed 64-cell RSA
tissues (seeds 1-3, relaxed by the same method) and edges 0, 16, ..., 176: the number of
T1 paths that did not converge, of relaxations that did not converge, the median and
largest barrier difference to the Newton preset's, and the CPU time. Configurations:

``lbfgs-old``
    ``T1Path(model, certify=False, fallback=None)``: the ``T1Path`` defaults before the
    Newton fallback (L-BFGS, ``ftol = 1e-9``, ``K = 20``);
``lbfgs-t1path``
    ``T1Path(model)`` defaults (L-BFGS with the Newton fallback for failed paths);
``lbfgs-default``
    the ``default`` accuracy preset with L-BFGS (and the Newton fallback);
``newton-default``
    the same preset with ``method = "newton"``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.presets import PRESETS
from intercalate.recipe import TissueSpec, relax
from intercalate.transition import T1Path

CONFIGS = ("lbfgs-old", "lbfgs-t1path", "lbfgs-default", "newton-default")


def path_for(config: str, model: VertexModel) -> T1Path:
    if config == "lbfgs-old":
        return T1Path(model, certify=False, fallback=None)
    if config == "lbfgs-t1path":
        return T1Path(model)
    method = config.split("-")[0]
    return replace(PRESETS["default"], method=method).t1_path(model)


def run_point(p0: float, config: str, seeds, edges, paths_verbose: bool = False):
    model = VertexModel(kappa=1.0, p0=p0)
    method = config.split("-")[0]
    failed_paths, failed_relax, barriers, reasons = 0, 0, {}, []
    t0 = time.process_time()
    for seed in seeds:
        if config == "lbfgs-old":
            res = Minimizer(model, method, certify=False).relax(voronoi_tissue(64, seed=seed))
            failed_relax += not res.converged
            tissue = res.tissue
        else:
            # the relaxation every entry point uses (recipe.relax: the method, then Newton)
            spec = TissueSpec(64, seed=seed, params={"p0": p0, "kappa": 1.0})
            try:
                tissue = relax(spec, replace(PRESETS["default"], method=method)).tissue
            except RuntimeError as exc:
                failed_relax += 1
                reasons.append(f"seed {seed} relaxation: {exc}"[:100])
                continue
        path = path_for(config, model)
        for e in edges:
            if e >= tissue.n_edges:
                continue
            try:
                r = path.run(tissue, int(e))
            except Exception as exc:  # noqa: BLE001 -- a refused T1 counts as no path
                reasons.append(f"seed {seed} edge {e}: {type(exc).__name__}")
                continue
            if paths_verbose:
                print(
                    f"       seed {seed} edge {e}: {r.barrier:.6g} "
                    f"{'ok' if r.converged else 'FAILED'} {r.seconds:.1f} s",
                    flush=True,
                )
            if not r.converged:
                failed_paths += 1
                reasons.append(f"seed {seed} edge {e}: {r.reason[:70]}")
            barriers[(seed, int(e))] = r.barrier
    return failed_paths, failed_relax, barriers, time.process_time() - t0, reasons


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--p0", default="3.80,3.84,3.86,3.90,3.95")
    ap.add_argument(
        "--methods",
        default=",".join(CONFIGS[::-1]),
        help="configurations, run in this order (newton-default first: the reference)",
    )
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--edges", default="0:177:16")
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--paths", action="store_true", help="print every path as it ends")
    args = ap.parse_args(argv)
    p0s = [float(v) for v in args.p0.split(",")]
    configs = args.methods.split(",")
    seeds = [int(s) for s in args.seeds.split(",")]
    lo, hi, st = (int(v) for v in args.edges.split(":"))
    edges = list(range(lo, hi, st))
    print(f"64 cells, kappa 1, seeds {seeds}, edges {edges[0]}..{edges[-1]} step {st}")
    print(
        f"{'p0':>5} {'config':>15} {'paths':>6} {'failed':>7} {'relax fail':>10} "
        f"{'CPU s':>7} {'max |db| vs newton':>18}"
    )
    for p0 in p0s:
        ref = None
        for c in configs:
            fp, fr, bars, cpu, reasons = run_point(p0, c, seeds, edges, args.paths)
            if c == "newton-default":
                ref = bars
            diff = ""
            if ref is not None and c != "newton-default":
                common = [k for k in bars if k in ref]
                if common:
                    diff = f"{max(abs(bars[k] - ref[k]) for k in common):.2e}"
            print(
                f"{p0:5.2f} {c:>15} {len(bars):6d} {fp:7d} {fr:10d} {cpu:7.1f} {diff:>18}",
                flush=True,
            )
            if args.verbose:
                for line in reasons:
                    print("      ", line, flush=True)


if __name__ == "__main__":
    main()

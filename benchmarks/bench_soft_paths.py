"""Where the evaluations of a whole-tissue T1 barrier go, stiff against soft tissues.

For a relaxed RSA tissue (``TissueSpec(N, seed=1)``, ``kappa = 1``, default preset) at each
``p0``: a few edges (drawn as ``benchmarks/bench_patch.py`` draws them), and for each the
barrier, its CPU time and evaluations, and its minimisations grouped by method and kind
(free: A, C and the saddle tests; constrained: the path's steps; pinned: the four-fold
state), with how many of them failed and why. Near the rigidity transition L-BFGS crawls
(free relaxations of thousands of evaluations) and a path whose relaxation fails is computed
again by the fallback minimisers (``T1Path(fallback=...)``). Nothing is asserted: this is a
measurement (docs/guide/performance.md, "Near the rigidity transition").

Usage::

    python benchmarks/bench_soft_paths.py [--cells 1024] [--p0 3.722,3.84] [--edges 4]
        [--methods lbfgs,plbfgs]
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np

from intercalate import topology as topo
from intercalate.minimize import Minimizer
from intercalate.presets import DEFAULT_PRESET, PRESETS
from intercalate.recipe import TissueSpec, model_for, relax
from intercalate.transition import T1Path


def _kind(kw: dict) -> str:
    if kw.get("constraint") is not None:
        return "constrained"
    return "pinned" if kw.get("pinned") else "free"


def measure(n: int, p0: float, n_edges: int, method: str = "lbfgs") -> tuple[list[str], dict]:
    """The table of one tissue, as lines, and the barriers by edge (NaN: not converged).

    ``method`` is the minimiser of the path (the default preset's otherwise, fallbacks
    included).
    """
    spec = TissueSpec(n, seed=1, params={"p0": p0, "kappa": 1.0})
    c0 = time.process_time()
    t = relax(spec).tissue
    c_relax = time.process_time() - c0
    model = model_for(spec)
    mini = PRESETS[DEFAULT_PRESET].minimizer(model)
    mini.method = method
    path = T1Path(model, minimizer=mini)
    rng = np.random.default_rng(1)
    allowed = topo.allowed_t1_edges(t.cells, t.edges)
    edges = sorted(rng.choice(allowed, n_edges, replace=False).tolist())
    calls: list[tuple] = []
    orig = Minimizer.minimize

    def minimize(mself, state, **kw):
        c = time.process_time()
        r = orig(mself, state, **kw)
        sec = time.process_time() - c
        calls.append((mself.method, _kind(kw), r.converged, r.evaluations, r.reason, sec))
        return r

    lines = [
        f"\n## N = {n}, p0 {p0} (seed 1), method {method}: relaxation (recipe.relax, cached "
        f"ones included) {c_relax:.1f} s CPU, {len(edges)} edges",
        "",
        "| edge | barrier | CPU s | evals | minimisations: method, kind: calls / evals / CPU s "
        "(failed) |",
        "|---:|---:|---:|---:|---|",
    ]
    cpu, ev, barriers = [], [], {}
    Minimizer.minimize = minimize
    try:
        for e in edges:
            calls.clear()
            c0 = time.process_time()
            r = path.run(t, e)
            cpu.append(time.process_time() - c0)
            ev.append(r.evaluations)
            groups: dict = defaultdict(lambda: [0, 0, 0, 0.0])
            for method, kind, ok, nev, _, sec in calls:
                g = groups[(method, kind)]
                g[0] += 1
                g[1] += nev
                g[2] += not ok
                g[3] += sec
            why = sorted({c[4].split(" (")[0] for c in calls if not c[2]})
            parts = [
                f"{m}, {k}: {c} / {v:,} / {sec:.1f}" + (f" ({f})" if f else "")
                for (m, k), (c, v, f, sec) in groups.items()
            ]
            tail = f"; failed: {', '.join(why)}" if why else ""
            barriers[e] = r.barrier if r.converged else float("nan")
            value = f"{r.barrier:.4g}" if r.converged else "not converged"
            lines.append(
                f"| {e} | {value} | {cpu[-1]:.1f} | {r.evaluations:,} | {'; '.join(parts)}{tail} |"
            )
    finally:
        Minimizer.minimize = orig
    lines.append(f"\nmean {np.mean(cpu):.2f} s CPU and {np.mean(ev):,.0f} evaluations per barrier")
    return lines, barriers


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=1024)
    ap.add_argument("--p0", default="3.722,3.84")
    ap.add_argument("--edges", type=int, default=4)
    ap.add_argument("--methods", default="lbfgs", help="minimisers of the path, e.g. lbfgs,plbfgs")
    args = ap.parse_args(argv)
    methods = args.methods.split(",")
    for p0 in (float(v) for v in args.p0.split(",")):
        first = None
        for method in methods:
            lines, barriers = measure(args.cells, p0, args.edges, method)
            print("\n".join(lines), flush=True)
            if first is None:
                first = barriers
                continue
            diff = max(abs(barriers[e] - first[e]) for e in first)
            print(f"largest barrier difference against {methods[0]}: {diff:.3g}", flush=True)


if __name__ == "__main__":
    main()

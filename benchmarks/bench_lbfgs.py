"""Time T1 barriers with the Python L-BFGS loop against the compiled one.

Runs ``T1Path(VertexModel(), K).run(tissue, edge)`` on a relaxed random tissue for a few
edges, once with ``Minimizer._lbfgs`` (the Python loop) and once with
:func:`intercalate._lbfgs_numba.numba_lbfgs` patched in, and prints a table: seconds per
barrier, evaluations per barrier, microseconds per evaluation (over the whole barrier and
inside the L-BFGS loop alone), and the ratio. The two must give the same barriers.

Usage::

    python benchmarks/bench_lbfgs.py [--cells 64] [--K 20] [--edges 4] [--repeat 1]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from intercalate import topology as topo
from intercalate._lbfgs_numba import numba_lbfgs
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Coordinates, Minimizer, State
from intercalate.transition import T1Path

PYTHON_LOOP = Minimizer._lbfgs


def _timed(loop, acc):
    """Wrap an L-BFGS loop so that it adds its time and evaluations to ``acc``."""

    def run(self, state, coords, protect):
        t0 = time.perf_counter()
        out = loop(self, state, coords, protect)
        acc["loop"] += time.perf_counter() - t0
        acc["loop_ev"] += out[4]
        return out

    return run


def _barrier(model, tissue, edge, K, loop):
    """One T1 barrier with ``loop`` as ``Minimizer._lbfgs``; (result, timings)."""
    acc = {"loop": 0.0, "loop_ev": 0}
    Minimizer._lbfgs = _timed(loop, acc)
    try:
        t0 = time.perf_counter()
        res = T1Path(model, K=K).run(tissue, edge)
        acc["total"] = time.perf_counter() - t0
    finally:
        Minimizer._lbfgs = PYTHON_LOOP
    return res, acc


def _edges(tissue, n):
    """``n`` edges spread over the tissue on which a T1 is allowed."""
    out = []
    cells = tissue.cells
    for e in np.linspace(0, tissue.n_edges - 1, 4 * n).astype(int):
        a, b = (int(v) for v in tissue.edges[e])
        r = topo.t1_roles(cells, a, b)
        if min(len(cells[r["E1"]]), len(cells[r["E2"]])) <= 3:
            continue
        if topo.cells_share_edge(cells, r["S1"], r["S2"]):
            continue
        out.append(int(e))
        if len(out) == n:
            break
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=64)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--K", type=int, default=20)
    ap.add_argument("--edges", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=1, help="best of this many runs per edge")
    args = ap.parse_args(argv)

    model = VertexModel()
    tissue = Minimizer(model).relax(voronoi_tissue(args.cells, seed=args.seed)).raise_if_failed()
    tissue = tissue.tissue
    edges = _edges(tissue, args.edges)

    # load (or compile) the compiled loop once, outside the timings
    t0 = time.perf_counter()
    st = State.from_tissue(tissue)
    numba_lbfgs(Minimizer(model), st, Coordinates(st, None), set())
    t_load = time.perf_counter() - t0

    rows = {"python": [], "numba": []}
    barriers = {"python": [], "numba": []}
    for e in edges:
        for name, loop in (("python", PYTHON_LOOP), ("numba", numba_lbfgs)):
            best = None
            for _ in range(args.repeat):
                res, acc = _barrier(model, tissue, e, args.K, loop)
                if best is None or acc["total"] < best[1]["total"]:
                    best = (res, acc)
            res, acc = best
            rows[name].append((acc["total"], acc["loop"], res.evaluations, acc["loop_ev"]))
            barriers[name].append(res.barrier)

    print(
        f"T1 barriers: {args.cells}-cell relaxed RSA tissue (seed {args.seed}), K={args.K}, "
        f"edges {edges}, best of {args.repeat}"
    )
    print(f"numba loop: first call (cache load or compile) {t_load:.2f} s, not counted\n")
    head = (
        f"{'L-BFGS loop':<12}{'s/barrier':>11}{'evals/barrier':>15}{'us/eval':>10}"
        f"{'loop us/eval':>14}{'loop share':>12}"
    )
    print(head)
    print("-" * len(head))
    mean = {}
    for name, r in rows.items():
        tot, loop, ev, loop_ev = (float(np.mean(c)) for c in zip(*r, strict=True))
        mean[name] = (tot, loop)
        print(
            f"{name:<12}{tot:>11.3f}{ev:>15.0f}{1e6 * tot / ev:>10.1f}"
            f"{1e6 * loop / loop_ev:>14.1f}{loop / tot:>12.0%}"
        )
    print("-" * len(head))
    (tp, lp), (tn, ln) = mean["python"], mean["numba"]
    print(f"{'ratio py/nb':<12}{tp / tn:>11.2f}{'':>15}{tp / tn:>10.2f}{lp / ln:>14.2f}")
    diff = np.max(np.abs(np.subtract(barriers["python"], barriers["numba"])))
    print(
        f"\nbarriers {', '.join(f'{b:.6f}' for b in barriers['numba'])}; "
        f"max |python - numba| = {diff:.1e}"
    )


if __name__ == "__main__":
    main()

"""``intercalate barrier``: the T1 barrier of one edge of one tissue (the recipe, default
preset unless told otherwise); writes ``trace.csv`` (:func:`intercalate.io.csv.write`) and
``barrier.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from .options import accuracy_of, model_args, path_args, spec_of, tissue_args

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``barrier`` subcommand to an ``argparse`` subparsers object."""
    p = sub.add_parser("barrier", help="the T1 barrier of one edge of one tissue")
    tissue_args(p)
    model_args(p)
    path_args(p)
    p.add_argument(
        "--edge",
        default="median",
        help="edge index, 'i,j' (the cells sharing it), shortest, longest or median",
    )
    p.add_argument(
        "-o",
        "--out",
        default="out",
        help="output folder for trace.csv and barrier.json (default ./out)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Relax the tissue, run the T1 path of one edge, write trace.csv and barrier.json."""
    from ..io.csv import write as write_trace
    from ..recipe import model_for, relax, select_edges
    from ..task import SurveySettings

    t0 = time.perf_counter()
    spec, acc = spec_of(args), accuracy_of(args)
    relaxed = relax(spec, acc)
    tissue = relaxed.tissue
    edge = select_edges(tissue, args.edge, single=True)[0]
    path = SurveySettings(acc, passive_t1=args.passive_t1).path(model_for(spec))
    res = path.run(tissue, edge)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_trace(out / "trace.csv", res)
    summary = res.summary()
    summary.update(
        edge=edge,
        n_cells=tissue.n_cells,
        seed=getattr(args, "seed", None),
        kappa=args.kappa,
        p0=args.p0,
        K=acc.K,
        accuracy=acc.to_dict(),
        accuracy_name=acc.name,
        relax_passive_t1=relaxed.passive_t1,
        total_seconds=time.perf_counter() - t0,
    )
    (out / "barrier.json").write_text(json.dumps(summary, indent=2, default=float))
    print(
        f"tissue: {tissue.n_cells} cells (seed {args.seed}), relaxed with "
        f"{relaxed.passive_t1} passive T1s, U = {relaxed.energy:.10f}; accuracy {acc.name} "
        f"(K = {acc.K}, tolerance {acc.tolerance:g})"
    )
    r = res.roles
    print(
        f"edge {edge}: cells E1={r['E1']} E2={r['E2']} -> S1={r['S1']} S2={r['S2']}, "
        f"L = {res.L:.6f}, Q_S = {res.q_s}"
    )
    print(f"barrier (saddle)    du = {res.barrier:.10f}  at l = {res.barrier_length:+.4f}")
    if res.floppy:
        print("floppy tissue (U_A = 0 to tolerance): barriers below 10 * ftol are reported as 0")
    print(
        f"forced protocol max du = {res.protocol_barrier:.10f}  at l = {res.protocol_length:+.4f}"
    )
    print(
        f"C is {'a new stable state' if res.c_stable else 'not stable (new edge collapsed)'}; "
        f"U_C - U_A = {res.u_c - res.u_a:+.10f}; other edges closed: {len(res.collapsed)}"
    )
    print(
        f"converged: {res.converged} ({res.reason}); {res.evaluations} energy evaluations, "
        f"{res.seconds:.2f} s"
    )
    print(f"wrote {out / 'trace.csv'} (energy trace) and {out / 'barrier.json'} (summary)")
    return 0 if res.converged else 1

"""``intercalate rosette``: rosette (two edges into one five-fold vertex) against T1
barriers, as a table (:mod:`intercalate.pathways`)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

__all__ = ["add_arguments", "main", "register", "run_from_args"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``rosette`` subcommand to an ``argparse`` subparsers object."""
    p = sub.add_parser("rosette", help="rosette against T1 barriers, as a table")
    add_arguments(p)
    p.set_defaults(func=run_from_args)


def main(argv: Sequence[str] | None = None) -> int:
    """``intercalate rosette``: rosette versus T1 barriers, as a table."""
    ap = argparse.ArgumentParser(prog="intercalate rosette", description=main.__doc__)
    add_arguments(ap)
    return run_from_args(ap.parse_args(argv))


def add_arguments(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The options of ``intercalate rosette``."""
    ap.add_argument("--honeycomb", action="store_true", help="a 4x4 honeycomb")
    ap.add_argument("--cells", type=int, default=64)
    ap.add_argument("--seeds", default="1", help="comma-separated seeds")
    ap.add_argument("--first-edges", type=int, default=6, help="first edges per tissue")
    ap.add_argument("--p0", type=float, default=3.722)
    ap.add_argument("--kappa", type=float, default=1.0)
    ap.add_argument("-K", type=int, default=20)
    return ap


def run_from_args(args: argparse.Namespace) -> int:
    """Print the rosette table; the exit code."""
    from ..energy import VertexModel
    from ..generate import honeycomb, voronoi_tissue
    from ..minimize import Minimizer
    from ..pathways import rosette_table

    model = VertexModel(kappa=args.kappa, p0=args.p0)
    tissues = []
    if args.honeycomb:
        h = honeycomb(4, 4)
        d = h.edge_vectors()
        vertical = [k for k in range(h.n_edges) if abs(d[k, 0]) < 1e-12]
        tissues.append(("honeycomb 4x4", h, vertical[:1]))
    else:
        for s in (int(x) for x in args.seeds.split(",")):
            res = Minimizer(model).relax(voronoi_tissue(args.cells, seed=s))
            if not res.converged:
                continue
            t = res.tissue
            rng = np.random.default_rng([s, 11])
            tissues.append(
                (f"N{args.cells} seed {s}", t, rng.permutation(t.n_edges)[: args.first_edges])
            )
    n_ge = n_all = 0
    print(
        f"{'tissue':<16} {'e1':>4} {'e2':>4} {'T1(e1)':>9} {'T1(e2)':>9} {'rosette':>9} "
        f"{'ratio':>6} {'U4-UA':>9} {'U5-UA':>9}"
    )
    for name, t, firsts in tissues:
        for r in rosette_table(t, model, firsts, K=args.K):
            if "error" in r or not np.isfinite(r.get("t1_e2", np.nan)):
                continue
            n_all += 1
            big = max(r["t1_e1"], r["t1_e2"])
            n_ge += r["barrier"] >= big
            print(
                f"{name:<16} {r['e1']:>4} {r['e2']:>4} {r['t1_e1']:>9.4f} {r['t1_e2']:>9.4f} "
                f"{r['barrier']:>9.4f} {r['barrier'] / big:>6.2f} {r['u_four'] - r['u_a']:>9.4f} "
                f"{r['u_five'] - r['u_a']:>9.4f}"
            )
    print(f"rosette barrier >= max(T1(e1), T1(e2)) in {n_ge} of {n_all} rosettes")
    return 0

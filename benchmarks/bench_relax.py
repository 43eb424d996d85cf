"""Generating and relaxing a large tissue: L-BFGS alone against the recipe's two stages.

Run: ``python benchmarks/bench_relax.py [--cells 1024,2048,4096] [--seed 1]``. Prints one
table; asserts nothing.

For each N, an RSA tissue of the default recipe (``kappa`` 1, ``p0`` 3.722, passive T1s),
the CPU time (this process) of its generation and of its relaxation to the default preset's
tolerance by L-BFGS alone, then of :func:`intercalate.recipe.relax` of the same spec
(generation included), which above ``TWO_STAGE_CELLS`` relaxes in two stages (L-BFGS to a
largest force of ``TWO_STAGE_FORCE``, then the preconditioned L-BFGS), with their
iterations, passive T1s and energies; the speed-up is (generation + L-BFGS alone) over
``recipe.relax``. A glassy landscape has many minima: the two may end in different ones.
"""

from __future__ import annotations

import argparse
import time

from intercalate.presets import PRESETS
from intercalate.recipe import TissueSpec, initial_tissue, model_for, relax


def relax_both(n: int, seed: int) -> dict:
    """Generation and both relaxations of one tissue; CPU seconds, iterations, energies."""
    spec = TissueSpec(n, seed=seed)
    model = model_for(spec)
    acc = PRESETS["default"]
    c0 = time.process_time()
    start = initial_tissue(spec)
    out = {"n": n, "generate": time.process_time() - c0}
    c0 = time.process_time()
    alone = acc.minimizer(model, topology=spec.relax).relax(start)
    out["alone"] = (time.process_time() - c0, alone.iterations, alone.passive_t1, alone.energy)
    c0 = time.process_time()
    two = relax(spec)  # the recipe's own two stages (above TWO_STAGE_CELLS)
    out["two"] = (time.process_time() - c0, two.iterations, two.passive_t1, two.energy)
    out["method"] = two.method
    out["converged"] = alone.converged
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", default="1024,2048,4096")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    relax_both(64, args.seed + 1000)  # warm up: imports and compiled code loaded, not timed
    print(f"RSA tissue seed {args.seed}, default preset (ftol 1e-9), CPU s of one process")
    print(
        "| N | generate s | L-BFGS alone s | its | T1s | energy "
        "| recipe.relax s (generation included) | its | T1s | energy | speed-up |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n in (int(v) for v in args.cells.split(",")):
        r = relax_both(n, args.seed)
        (ta, ia, pa, ea), (tb, ib, pb, eb) = r["alone"], r["two"]
        flag = "" if r["converged"] else " (L-BFGS alone did not converge)"
        flag += "" if r["method"] == "lbfgs+plbfgs" else f" (the recipe: {r['method']})"
        print(
            f"| {n} | {r['generate']:.2f} | {ta:.2f} | {ia:,} | {pa} | {ea:.8f} "
            f"| {tb:.2f} | {ib:,} | {pb} | {eb:.8f} | {(r['generate'] + ta) / tb:.1f}{flag} |",
            flush=True,
        )


if __name__ == "__main__":
    main()

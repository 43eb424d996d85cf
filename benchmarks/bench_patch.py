"""Accuracy and cost of T1 barriers on local patches (:mod:`intercalate.patch`).

For relaxed RSA tissues (``recipe.relax(TissueSpec(N, seed))``, default preset, ``kappa = 1``,
``p0 = 3.722`` unless ``--p0``) of each size, a few random edges whose T1 is allowed: the
full barrier (``T1Path`` at the default preset on the whole tissue), then for each ring count
``R``:

* ``err``: the patch barrier's relative excess over the full barrier, mean and max;
* ``est/err``: the far-field estimate (:class:`~intercalate.patch.FarField`) over the true
  excess, min and max (1 is exact; below 1 the estimate would trust a patch too early);
* ``dR/err``: the same for the ring difference ``B(R-1) - B(R)`` as the estimate of
  ``B(R)``'s excess;
* ``corr``: relative error of the corrected barrier ``B(R) - estimate``, mean and max of
  its absolute value;
* CPU seconds (``time.process_time``) and energy evaluations per patch barrier, cells of the
  patch; ``not ok``: patch paths not converged or with a rim event; ``delicate``: patch
  paths whose outcome hangs on a topological decision (:func:`~intercalate.patch.delicate_path`,
  which ``local_barrier`` confirms by a second patch).

Then :func:`~intercalate.patch.local_barrier` itself at ``rtol = 1e-2`` and ``1e-3``, with
the corrected barrier of two patches (``correct=True``, the default) and with the patch
barrier alone (starting at 3 rings, up to 12, then the whole tissue), one
:class:`~intercalate.patch.TissueTables` per tissue: mean rings, whole-tissue fallbacks,
CPU per barrier (the tables' one-off cost is printed apart), and its true error. Barriers
below ``1e-3`` are left out of the relative statistics. Nothing is asserted: this is a
measurement.

Usage::

    python benchmarks/bench_patch.py [--sizes 256=20,1024=20,4096=6] [--rings 1-6] [--seed 1]
        [--p0 3.722]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from intercalate import topology as topo
from intercalate.energy import VertexModel
from intercalate.patch import TissueTables, delicate_path, local_barrier, patch_barrier
from intercalate.recipe import TissueSpec, model_for, relax
from intercalate.transition import T1Path


def _allowed(t) -> list[int]:
    return topo.allowed_t1_edges(t.cells, t.edges)


def _stats(v) -> str:
    v = np.asarray([x for x in v if np.isfinite(x)])
    if not len(v):
        return "-"
    return f"{v.mean():.4f} / {v.max():.4f}"


def _range(v) -> str:
    v = np.asarray([x for x in v if np.isfinite(x)])
    return f"{v.min():.2f}-{v.max():.2f}" if len(v) else "-"


def measure(n: int, n_edges: int, rings: list[int], seed: int, p0: float = 3.722) -> None:
    """Print the tables of one tissue size."""
    spec = TissueSpec(n, seed=seed, params={"p0": p0, "kappa": 1.0})
    c0 = time.process_time()
    t = relax(spec).tissue
    c_relax = time.process_time() - c0
    model = model_for(spec)
    assert isinstance(model, VertexModel)
    path = T1Path(model)
    c0 = time.process_time()
    tables = TissueTables(t, model)
    ff = tables.far_field
    c_ff = time.process_time() - c0
    rng = np.random.default_rng(seed)
    edges = sorted(rng.choice(_allowed(t), n_edges, replace=False).tolist())
    print(
        f"\n## N = {n} (seed {seed}, p0 {p0}, {t.n_edges} edges, {len(edges)} sampled): relax "
        f"{c_relax:.1f} s CPU, TissueTables (graph, FarField factorisation) {c_ff:.2f} s CPU"
    )
    full, fcpu, fev = {}, [], []
    for e in edges:
        c0 = time.process_time()
        r = path.run(t, e)
        fcpu.append(time.process_time() - c0)
        fev.append(r.evaluations)
        full[e] = r.barrier if r.converged else np.nan
    big = [e for e in edges if full[e] > 1e-3]
    print(
        f"full T1Path: {np.mean(fcpu):.3f} s CPU and {np.mean(fev):.0f} evaluations per "
        f"barrier; {len(big)} of {len(edges)} barriers above 1e-3, "
        f"mean {np.nanmean(list(full.values())):.4f}"
    )
    print(
        "\n| R | cells | whole | err mean / max | est/err | dR/err | corr mean / max "
        "| CPU s | evals | not ok | delicate |"
    )
    print("|---:|---:|---:|---|---|---|---|---:|---:|---:|---:|")
    prev: dict = {}
    for R in rings:
        err, ratio, dratio, corr, cpu, ev, cells = [], [], [], [], [], [], []
        whole = bad = delicate = 0
        cur = {}
        for e in edges:
            pb = patch_barrier(t, e, R, path, tables=tables)
            cpu.append(pb.cpu_seconds)
            ev.append(pb.result.evaluations)
            cells.append(pb.patch.n_cells)
            whole += pb.patch.whole
            bad += not pb.ok
            delicate += delicate_path(pb.result)
            cur[e] = pb.barrier
            if e not in big or pb.patch.whole:
                continue
            est = ff.energy(pb.rim_vertices, pb.rim_forces)
            ex = pb.barrier - full[e]
            err.append(ex / full[e])
            ratio.append(est / ex if ex > 0 else np.nan)
            if e in prev:
                dratio.append((prev[e] - pb.barrier) / ex if ex > 0 else np.nan)
            corr.append(abs(pb.barrier - est - full[e]) / full[e])
        prev = cur
        print(
            f"| {R} | {np.mean(cells):.0f} | {whole} | {_stats(err)} | {_range(ratio)} "
            f"| {_range(dratio)} | {_stats(corr)} | {np.mean(cpu):.3f} | {np.mean(ev):.0f} "
            f"| {bad} | {delicate} |"
        )
    print(
        "\n| local_barrier | rtol | mean rings | whole | trusted | err mean / max "
        "| err/rtol max | CPU s | evals |"
    )
    print("|---|---:|---:|---:|---:|---|---:|---:|---:|")
    for correct in (True, False):
        for rtol in (1e-2, 1e-3):
            rs = [
                local_barrier(t, model, e, rtol=rtol, correct=correct, tables=tables) for e in edges
            ]
            errs = [
                abs(r.barrier - full[e]) / full[e]
                for r, e in zip(rs, edges, strict=True)
                if e in big
            ]
            print(
                f"| {'corrected' if correct else 'patch'} | {rtol:g} "
                f"| {np.mean([r.rings for r in rs]):.1f} | {sum(r.whole for r in rs)} "
                f"| {sum(r.trusted for r in rs)} | {_stats(errs)} | {max(errs) / rtol:.2f} "
                f"| {np.mean([r.cpu_seconds for r in rs]):.3f} "
                f"| {np.mean([r.evaluations for r in rs]):.0f} |",
                flush=True,
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="256=20,1024=20,4096=6")
    ap.add_argument("--rings", default="1-6")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--p0", type=float, default=3.722, help="target shape index")
    args = ap.parse_args()
    lo, _, hi = args.rings.partition("-")
    rings = list(range(int(lo), int(hi or lo) + 1))
    for item in args.sizes.split(","):
        n, _, k = item.partition("=")
        measure(int(n), int(k or 20), rings, args.seed, args.p0)


if __name__ == "__main__":
    main()

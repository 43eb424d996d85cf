"""Survey-level view of the accuracy presets: how ``c`` and ``<du>`` move between them.

Every edge of the first ``--tissues`` relaxed 64-cell tissues of the paper's survey (RSA,
seeds 1, 2, ..., ``kappa = 1``, ``p0 = 3.722``) is run at each preset (``fast``,
``default``, ``precise``), and, when ``--store`` names a survey store holding them, the rows
of the reference protocol (``K = 20``, ``1e-9``, plain: what ``intercalate survey`` computed
before the presets) are read back for the same tissues. For each: the time per barrier, the
mean barrier ``<du>``, the tail constant ``c`` with its bootstrap interval (automatic
threshold), ``c`` at the threshold chosen for ``precise`` (so that only the barriers
differ), and the per-edge difference from ``precise``.

Usage::

    python benchmarks/bench_presets_survey.py [--tissues 20] [-j 2] \\
        [--store out/surveys/paper60.sqlite]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sqlite3
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import bench_accuracy as acc  # noqa: E402

from intercalate.analysis.barriers import bootstrap_tail, fit_exponential_tail  # noqa: E402
from intercalate.presets import PRESETS  # noqa: E402
from intercalate.recipe import model_for, relax  # noqa: E402
from intercalate.survey.store import TissueSpec  # noqa: E402
from intercalate.topology import TopologyError  # noqa: E402


def _tissue(args):
    """All barriers of one tissue at one preset: (barrier, CPU seconds, converged) per edge."""
    name, seed, n_edges = args
    spec = TissueSpec(64, seed=seed, method="rsa")
    t = relax(spec).tissue
    path = PRESETS[name].t1_path(model_for(spec))
    out = []
    for e in range(t.n_edges if n_edges is None else n_edges):
        t0 = time.process_time()
        try:
            r = path.run(t, e)
        except TopologyError:
            out.append((np.nan, 0.0, False))
            continue
        out.append((r.barrier if r.converged else np.nan, time.process_time() - t0, r.converged))
    return out


def _from_store(store: Path, seeds) -> np.ndarray | None:
    """Barriers of the reference protocol (K=20, 1e-9, L-BFGS) from a survey store."""
    con = sqlite3.connect(f"file:{store}?mode=ro", uri=True)
    try:
        keys = {}
        for key, spec in con.execute("SELECT tissue_key, spec FROM tissues"):
            s = json.loads(spec)
            if s["n_cells"] == 64 and s["method"] == "rsa" and not s["params"]:
                keys[s["seed"]] = key
        sk = [
            k
            for k, st in con.execute("SELECT settings_key, settings FROM settings")
            if json.loads(st)["K"] == 20 and json.loads(st)["tolerance"] == 1e-9
        ]
        if not sk or any(s not in keys for s in seeds):
            return None
        out = []
        for s in seeds:
            rows = con.execute(
                "SELECT edge_id, barrier, status FROM transitions WHERE tissue_key = ? AND "
                "settings_key = ? ORDER BY edge_id",
                (keys[s], sk[0]),
            ).fetchall()
            if len(rows) != 192:
                return None
            out += [b if st != "failed" and b is not None else np.nan for _, b, st in rows]
        return np.asarray(out, dtype=float)
    finally:
        con.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tissues", type=int, default=20)
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("--store", default="out/surveys/paper60.sqlite")
    ap.add_argument("--out", default="out/bench")
    args = ap.parse_args(argv)
    seeds = list(range(1, args.tissues + 1))
    res = {}
    ctx = mp.get_context("forkserver")
    with ctx.Pool(args.jobs) as pool:
        pool.map(_tissue, [("fast", 1, 1)] * args.jobs)  # load the compiled code
        for name in PRESETS:
            t0 = time.perf_counter()
            parts = pool.map(_tissue, [(name, s, None) for s in seeds], chunksize=1)
            wall = time.perf_counter() - t0
            rows = [r for p in parts for r in p]
            res[name] = {
                "du": np.array([r[0] for r in rows]),
                "seconds": float(np.mean([r[1] for r in rows if r[2]])),
                "wall": wall,
                "failed": sum(1 for r in rows if not r[2]),
            }
    store = Path(args.store)
    ref = _from_store(store, seeds) if store.exists() else None
    if ref is not None:
        res["plain K=20, 1e-9 (survey store)"] = {
            "du": ref,
            "seconds": np.nan,
            "wall": np.nan,
            "failed": int(np.isnan(ref).sum()),
        }
    prec = res["precise"]["du"]
    ok = np.isfinite(prec)
    u_fix = fit_exponential_tail(prec[ok]).u_min
    lines = [
        f"{len(seeds)} tissues (seeds 1-{seeds[-1]}), {len(prec)} edges; machine: "
        f"{acc.machine()}; {args.jobs} processes. c at a fixed threshold uses u_min = "
        f"{u_fix:.4f} (the automatic choice for precise).",
        "",
        "| barriers from | CPU s/barrier | wall (s) | failed | <du> | c [95% CI] (auto threshold) "
        "| c (fixed threshold) | mean abs(du - du_precise) | max abs(du - du_precise) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, r in res.items():
        du = r["du"]
        both = np.isfinite(du) & ok
        use = np.isfinite(du)
        fit = fit_exponential_tail(du[use])
        boot = bootstrap_tail(du[use], n_boot=1000, seed=1)
        fix = fit_exponential_tail(du[use], u_min=u_fix)
        d = np.abs(du[both] - prec[both])
        label = f"preset {name}" if name in PRESETS else name
        lines.append(
            f"| {label} | {r['seconds']:.4f} | {r['wall']:.0f} | {r['failed']} | {fit.mean:.5f} "
            f"| {fit.c:.4f} [{boot.c_ci[0]:.3f}, {boot.c_ci[1]:.3f}] | {fix.c:.4f} "
            f"| {d.mean():.1e} | {d.max():.1e} |"
        )
    table = "\n".join(lines)
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "presets_survey.md").write_text(table + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

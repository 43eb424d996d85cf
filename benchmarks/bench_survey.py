"""Survey benchmark: the paper's six-tissue barrier survey, with 1, 2, ... processes.

Run: ``.venv/bin/python benchmarks/bench_survey.py [--jobs 1,2] [--sixty] [--tissues N]``.
Prints a table; asserts nothing.

Each run is the full survey of every edge of the paper's relaxed 64-cell tissues (RSA
Voronoi, ``kappa = 1``, ``p0 = 3.722``, ``K = 20``: the default :class:`SurveySettings`), into
a fresh store, on ``ProcessExecutor(n)``. Each ``n`` runs in a fresh Python process
(``bench(n)`` through ``-c``), so that no per-process tissue cache carries over and start-up
(imports, worker start, numba cache load, tissue relaxation) is in the time. ``--sixty`` also
runs the 60-tissue survey (about 10 min per run on 2 cores). The speed-up is against ``n = 1``
of the same size, and the efficiency is the speed-up over ``n``. The 1-minute load average
before and after each run is printed too: other jobs on the machine slow the runs down.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time


def bench(n_jobs: int, n_tissues: int, store: str) -> dict:
    """One survey of ``n_tissues`` paper tissues on ``n_jobs`` processes, into ``store``."""
    t0 = time.perf_counter()
    from intercalate.analysis.paper import paper_specs
    from intercalate.survey import ProcessExecutor, survey

    t_import = time.perf_counter() - t0
    with ProcessExecutor(n_jobs) as ex:
        table = survey(paper_specs(n_tissues), store=store, executor=ex, progress=False)
    s = table.summary
    return {
        "jobs": n_jobs,
        "tissues": n_tissues,
        "rows": int(table.n_rows),
        "ok": int(s.ok),
        "failed": int(s.failed),
        "computed": int(s.computed),
        "seconds": time.perf_counter() - t0,
        "import_seconds": t_import,
        "summary": str(s),
    }


def run_fresh(n_jobs: int, n_tissues: int) -> dict:
    """``bench`` in a new interpreter with a new store; returns its result."""
    with tempfile.TemporaryDirectory() as d:
        store = os.path.join(d, "bench.sqlite")
        code = (
            "import json, sys; sys.path.insert(0, sys.argv[1]); from bench_survey import bench; "
            "print(json.dumps(bench(int(sys.argv[2]), int(sys.argv[3]), sys.argv[4])))"
        )
        here = os.path.dirname(os.path.abspath(__file__))
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        out = subprocess.run(
            [sys.executable, "-c", code, here, str(n_jobs), str(n_tissues), store],
            capture_output=True,
            text=True,
            check=True,
        )
        wall = time.perf_counter() - t0
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res["wall_seconds"] = wall
    res["load"] = (load0, os.getloadavg()[0])
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", default="1,2", help="comma-separated process counts (1,2)")
    ap.add_argument("--tissues", type=int, default=6, help="tissues of the main survey (6)")
    ap.add_argument("--sixty", action="store_true", help="also the 60-tissue survey")
    args = ap.parse_args(argv)
    jobs = [int(j) for j in args.jobs.split(",")]
    sizes = [args.tissues] + ([60] if args.sixty else [])
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"python {platform.python_version()}"
    )
    results = []
    for n_t in sizes:
        for j in jobs:
            r = run_fresh(j, n_t)
            results.append(r)
            print(f"  {n_t} tissues, {j} process(es): {r['wall_seconds']:.1f} s", flush=True)
    print()
    print("| tissues | processes | transitions | ok / failed | wall time (s) | transitions/s "
          "| speed-up | efficiency | load before / after |")  # fmt: skip
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        base = next(b for b in results if b["tissues"] == r["tissues"] and b["jobs"] == jobs[0])
        speed = base["wall_seconds"] / r["wall_seconds"] * jobs[0]
        print(
            f"| {r['tissues']} | {r['jobs']} | {r['rows']} | {r['ok']} / {r['failed']} "
            f"| {r['wall_seconds']:.1f} | {r['rows'] / r['wall_seconds']:.1f} "
            f"| {speed:.2f} | {speed / r['jobs']:.2f} | {r['load'][0]:.1f} / {r['load'][1]:.1f} |"
        )
    print()
    for r in results:
        print(r["summary"])


if __name__ == "__main__":
    main()

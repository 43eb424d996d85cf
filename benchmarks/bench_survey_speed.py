"""Cost per barrier of the paper's survey at the default preset, before and after a change.

Two source trees are measured in one run, each in its own process: this checkout's ``src``
("after") and ``git archive REF src`` of a reference commit ("before", default the commit
where this branch left ``main``).
For each tree:

* **speed**: 60 barriers of seed 1 (edges 1-60 of the relaxed 64-cell RSA tissue, default
  preset, edge 0 run first as a warm-up), CPU time (``time.process_time``) unprofiled, in
  ``--rounds`` fresh processes per tree, the trees alternating (the median is quoted: the
  load of a shared machine drifts), then once more under ``cProfile`` with a CPU-time clock
  for the split by component (profiling inflates the Python-heavy parts);
* **results**: every edge of seeds 1 and 2 (``--seeds``): barrier, protocol barrier, U_A,
  U_C, convergence, and every certificate of the path (``(kind, index)``, in order).

The table gives ms CPU per barrier for each component and tree, their ratio, and the
largest ``|delta barrier|`` (and of the other energies) over all edges, with the number of
paths whose certificates differ. Nothing is asserted: this is a measurement.

Usage::

    python benchmarks/bench_survey_speed.py [--before REF] [--seeds 1,2] [--edges 60] \\
        [--reuse-before]
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

#: Components of the profile: (label, file name, function name); cumulative CPU time.
COMPONENTS = (
    ("T1Path.run (total, profiled)", "transition.py", "run"),
    ("Minimizer.minimize", "minimize.py", "minimize"),
    ("compiled L-BFGS loop", "_lbfgs_numba.py", "_lbfgs_loop"),
    ("stability.certify", "stability.py", "certify"),
    ("  reduced_hessian_of", "stability.py", "reduced_hessian_of"),
    ("  factor_with_inertia", "newton.py", "factor_with_inertia"),
    ("hessian_index (barrier state)", "stability.py", "hessian_index"),
    ("split tests (try_splits)", "workstate.py", "try_splits"),
    ("State/Coordinates __init__", "workstate.py", "__init__"),
    ("warm starts (extrapolate)", "pathsteps.py", "extrapolate"),
    ("T1Run.__init__", "transition_run.py", "__init__"),
    ("flip (split_for)", "pathsteps.py", "split_for"),
    ("minimum_image", "geometry.py", "minimum_image"),
)


# --------------------------------------------------------------------------- worker
def _worker(out: str, seeds: list[int], n_edges: int, speed_only: bool = False) -> None:
    """Measure the tree on ``sys.path`` and write the numbers to ``out`` (JSON); with
    ``speed_only``, the unprofiled time alone."""
    from intercalate import stability
    from intercalate.presets import PRESETS
    from intercalate.recipe import TissueSpec, model_for, relax
    from intercalate.topology import TopologyError

    certs: list = []
    original = stability.certify

    def recording(*args, **kwargs):
        c = original(*args, **kwargs)
        certs.append((c.kind, int(c.index)))
        return c

    stability.certify = recording

    def path_of(seed):
        spec = TissueSpec(n_cells=64, seed=seed)
        return relax(spec).tissue, PRESETS["default"].t1_path(model_for(spec))

    # speed: 60 barriers of seed 1
    t, path = path_of(1)
    path.run(t, 0)
    edges = list(range(1, n_edges + 1))
    t0 = time.process_time()
    for e in edges:
        path.run(t, e)
    total = time.process_time() - t0
    if speed_only:
        Path(out).write_text(json.dumps({"ms_per_barrier": 1e3 * total / len(edges)}))
        return
    prof = cProfile.Profile(time.process_time)
    prof.enable()
    for e in edges:
        path.run(t, e)
    prof.disable()
    stats = pstats.Stats(prof).stats
    comp = {}
    for label, fname, func in COMPONENTS:
        cum = sum(
            v[3] for (f, _, name), v in stats.items() if name == func and f.endswith(os.sep + fname)
        )
        comp[label] = 1e3 * cum / len(edges)

    # results: every edge of every seed
    rows = []
    for seed in seeds:
        t, path = path_of(seed)
        for e in range(t.n_edges):
            certs.clear()
            try:
                r = path.run(t, e)
            except TopologyError:
                rows.append([seed, e, None])
                continue
            rows.append(
                [
                    seed,
                    e,
                    [r.barrier, r.protocol_barrier, r.u_a, r.u_c],
                    bool(r.converged),
                    r.barrier_index,
                    list(certs),
                ]
            )
    Path(out).write_text(
        json.dumps({"ms_per_barrier": 1e3 * total / len(edges), "components": comp, "rows": rows})
    )


# --------------------------------------------------------------------------- driver
def _tree_of(ref: str) -> Path:
    """``src`` of commit ``ref`` extracted once into a temporary directory (kept for reuse)."""
    sha = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", ref], capture_output=True, text=True, check=True
    ).stdout.strip()
    dest = Path(tempfile.gettempdir()) / f"intercalate-bench-{sha[:12]}"
    if not (dest / "src" / "intercalate").is_dir():
        dest.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", sha, "src"], capture_output=True, check=True
        ).stdout
        tar = dest / "src.tar"
        tar.write_bytes(archive)
        with tarfile.open(tar) as f:
            f.extractall(dest, filter="data")
        tar.unlink()
    return dest / "src"


def _measure(src: Path, seeds: list[int], n_edges: int, speed_only: bool = False) -> dict:
    """Run a worker on the tree ``src`` (a fresh process) and read its numbers."""
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = f.name
    env = dict(os.environ, PYTHONPATH=str(src))
    cmd = [sys.executable, __file__, "--worker", out, "--seeds", ",".join(map(str, seeds))]
    cmd += ["--edges", str(n_edges)] + (["--speed-only"] if speed_only else [])
    subprocess.run(cmd, env=env, check=True)
    data = json.loads(Path(out).read_text())
    os.unlink(out)
    return data


def _compare(before: dict, after: dict) -> tuple[np.ndarray, int, int, int]:
    """Largest |delta| of (barrier, protocol barrier, U_A, U_C); paths whose certificates,
    convergence or barrier index differ; paths compared."""
    worst = np.zeros(4)
    cert_diff = other_diff = n = 0
    for rb, ra in zip(before["rows"], after["rows"], strict=True):
        if rb[2] is None or ra[2] is None:
            other_diff += (rb[2] is None) != (ra[2] is None)
            continue
        n += 1
        worst = np.maximum(worst, np.abs(np.subtract(rb[2], ra[2])))
        cert_diff += rb[5] != ra[5]
        other_diff += rb[3] != ra[3] or rb[4] != ra[4]
    return worst, cert_diff, other_diff, n


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--before",
        default=None,
        help="reference commit (default: where this branch left main, git merge-base HEAD main)",
    )
    ap.add_argument("--seeds", default="1,2", help="tissues whose every edge is compared")
    ap.add_argument("--edges", type=int, default=60, help="barriers timed (seed 1)")
    ap.add_argument(
        "--reuse-before",
        action="store_true",
        help="reuse the reference tree's last numbers (while iterating; quote a fresh run)",
    )
    ap.add_argument(
        "--rounds",
        type=int,
        default=3,
        help="timings of each tree, alternating (the median is quoted)",
    )
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--speed-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",") if s]
    if args.worker:
        _worker(args.worker, seeds, args.edges, args.speed_only)
        return
    if args.before is None:
        args.before = subprocess.run(
            ["git", "-C", str(ROOT), "merge-base", "HEAD", "main"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    print(f"before: {args.before}; load average: {os.getloadavg()}")
    src = _tree_of(args.before)
    # the unprofiled time, the two trees alternating (the machine's load drifts)
    times: dict = {"before": [], "after": []}
    for _ in range(args.rounds):
        for name, tree in (("before", src), ("after", ROOT / "src")):
            times[name].append(_measure(tree, seeds, args.edges, True)["ms_per_barrier"])
    saved = src.parent / f"before-{args.seeds}-{args.edges}.json"
    if args.reuse_before and saved.is_file():
        before = json.loads(saved.read_text())
    else:
        before = _measure(src, seeds, args.edges)
        saved.write_text(json.dumps(before))
    after = _measure(ROOT / "src", seeds, args.edges)
    print(f"load average after:  {os.getloadavg()}")
    print(f"\nms CPU per barrier, {args.edges} barriers of seed 1 (default preset, 64 cells)")
    for name, ts in times.items():
        print(f"  {name}: unprofiled runs " + ", ".join(f"{t:.1f}" for t in ts) + " ms")
    print(f"{'component':38s} {'before':>9s} {'after':>9s} {'ratio':>7s}")
    rows = [
        (
            "TOTAL (unprofiled, median)",
            float(np.median(times["before"])),
            float(np.median(times["after"])),
        )
    ]
    rows += [
        ("TOTAL (unprofiled, with the profile)", before["ms_per_barrier"], after["ms_per_barrier"])
    ]
    rows += [(k, before["components"][k], after["components"][k]) for k, *_ in COMPONENTS]
    for label, b, a in rows:
        ratio = f"{b / a:7.2f}" if a > 0 else "      -"
        print(f"{label:38s} {b:9.2f} {a:9.2f} {ratio}")
    worst, cert_diff, other_diff, n = _compare(before, after)
    print(f"\nevery edge of seeds {args.seeds}: {n} paths compared")
    for name, w in zip(("barrier", "protocol barrier", "U_A", "U_C"), worst, strict=True):
        print(f"  max |delta {name}| = {w:.3g}")
    print(f"  paths whose certificates (kind, index) differ: {cert_diff}")
    print(f"  paths whose convergence or barrier index differ: {other_diff}")


if __name__ == "__main__":
    main()

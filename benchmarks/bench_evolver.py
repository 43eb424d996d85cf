"""Side by side with Surface Evolver: the same tissue, energy, relaxation and T1 barriers.

Run: ``.venv/bin/python benchmarks/bench_evolver.py [--quick] [--evolver PATH]``.

Installs nothing. Uses the ``evolver`` binary when it is on PATH (or given by ``--evolver``;
on Debian ``apt-get install evolver-nox``); without it, it says so and stops (exit 0).
Prints a table; asserts nothing. ``docs/guide/evolver.md`` explains every step.

1. **Energy**: a 64-cell Voronoi tissue written by :func:`intercalate.io.evolver.write_evolver`
   (string model on the torus, one ``edge_torus_area`` and one ``edge_length`` method
   instance per cell, an ``ENERGY FUNCTION`` quantity per cell); Evolver's
   ``total_energy`` against :meth:`VertexModel.energy`.
2. **Relaxation** of that tissue at fixed topology: here ``Minimizer(model,
   topology="fixed")``; there conjugate gradient (``g``) to an energy change below
   ``--etol`` per 20 iterations, then ``--polish`` ``hessian_seek`` steps (none by default:
   Evolver 2.70's Hessian of ``FUNCTION`` quantities leaves out the ``f'' grad m grad m^T``
   term, so its Newton steps do not speed up this energy; see the doc).
3. **T1 barriers** of a few edges of the relaxed tissue (``T1Path(model, K)``), by the same
   protocol in Evolver: the edge's length is held by a ``FIXED`` quantity
   (``fixed_edge``) whose target is stepped from ``L`` to ``L/K``, relaxing at each step;
   at ``l = 0`` the edge is merged into a four-fold vertex (a new datafile written from
   Evolver's vertex positions, relaxed by Evolver); the vertex is split the other way and
   the new edge, carrying ``fixed_edge``, is grown from ``L/K`` to ``L``; then the
   constraint is released (``unfix fixed_edge``) and Evolver relaxes into C.
   Evolver's saddle barrier is its maximum over the same states as ours (``saddle_step``).

Times are wall-clock: for Evolver the whole ``evolver`` processes (start, reading the
datafile, iterating, printing), run once; for us ``T1Result.seconds`` (numba compiled
beforehand), the median of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from intercalate import topology as topo
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.geometry import minimum_image
from intercalate.io.evolver import FIXED_EDGE, write_evolver
from intercalate.minimize import Minimizer
from intercalate.tissue import Tissue
from intercalate.transition import T1Path

# Evolver's command language. ``relax``: conjugate gradient in chunks of 20 iterations until
# the energy changes by less than ``etol`` over a chunk (at most ``gmax`` iterations), then
# ``polish`` hessian_seek steps (Newton direction with a line search).
PRELUDE = """\
quietgo on;
conj_grad on;
etol := {etol!r};
gmax := {gmax:d};
npolish := {polish:d};
ng := 0;
nfail := 0;
relax := {{ local e0; local np; local n0; n0 := ng; \
do {{ e0 := total_energy; g 20; ng += 20 }} \
while (abs(e0 - total_energy) > etol and ng - n0 < gmax); \
if ng - n0 >= gmax then nfail += 1; \
np := 0; while np < npolish do {{ hessian_seek; np += 1 }} }}
"""

VERTICES = 'foreach vertex vv do printf "V %d %.17g %.17g\\n", vv.id, vv.x, vv.y;\n'


def run_evolver(exe: str, datafile: str, commands: str) -> tuple[str, float, float]:
    """Run ``evolver -x -i datafile`` with ``commands`` on stdin.

    Returns (stdout, wall seconds, CPU seconds of the evolver process).
    """
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(
        [exe, "-x", "-i", datafile],
        input=commands + "\nq\nq\n",
        capture_output=True,
        text=True,
        timeout=600,
    )
    dt = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if p.returncode != 0 or "ERROR" in p.stdout:
        err = [ln for ln in p.stdout.splitlines() if "ERROR" in ln or "error" in ln]
        raise RuntimeError(f"evolver failed on {datafile}: {err[:3] or p.stderr[-500:]}")
    return p.stdout, dt, cpu


def tagged(out: str, tag: str) -> list[list[str]]:
    """The fields of the output lines that start with ``tag``."""
    return [ln.split()[1:] for ln in out.splitlines() if ln.startswith(tag + " ")]


def vertex_positions(out: str, n: int) -> np.ndarray:
    x = np.full((n, 2), np.nan)
    for f in tagged(out, "V"):
        x[int(f[0]) - 1] = float(f[1]), float(f[2])
    if np.isnan(x).any():
        raise RuntimeError("evolver did not list every vertex")
    return x


def centroid(tissue: Tissue, c: int) -> np.ndarray:
    return tissue.centroids()[c]


# ------------------------------------------------------------------ the Evolver T1 path
def evolver_t1(exe, prelude, tissue: Tissue, model, edge: int, K: int, work: str) -> dict:
    """The shrink-merge-split-grow-release protocol in Evolver; energies and times."""
    a, b = (int(v) for v in tissue.edges[edge])
    roles = topo.t1_roles(tissue.cells, a, b)
    e1, e2, s1, s2 = roles["E1"], roles["E2"], roles["S1"], roles["S2"]
    seconds, cpus = [], []
    # --- A and the shrinking half
    fa = os.path.join(work, f"t1_{edge}_shrink.fe")
    write_evolver(fa, tissue, model, fixed_edge=edge, title=f"T1 of edge {edge}: shrink")
    cmd = (
        prelude
        + f"""\
unfix {FIXED_EDGE};
relax;
printf "A %.17g %.17g\\n", total_energy, {FIXED_EDGE}.value;
ll := {FIXED_EDGE}.value;
{FIXED_EDGE}.target := ll;
fix {FIXED_EDGE};
kstep := 1;
while kstep < {K} do {{ {FIXED_EDGE}.target := ll*(1 - kstep/{K}); relax; \
printf "S %.17g %.17g\\n", total_energy, {FIXED_EDGE}.value; kstep += 1 }};
printf "NG %d %d\\n", ng, nfail;
"""
        + VERTICES
    )
    out, dt, cpu = run_evolver(exe, fa, cmd)
    seconds.append(dt)
    cpus.append(cpu)
    ua, L = (float(v) for v in tagged(out, "A")[0])
    shrink = [(float(f[0]), float(f[1])) for f in tagged(out, "S")]
    iters = int(tagged(out, "NG")[0][0])
    fails = int(tagged(out, "NG")[0][1])
    x = vertex_positions(out, tissue.n_vertices)
    # --- the four-fold vertex: merge a and b at their midpoint
    d = minimum_image(x[b] - x[a], tissue.box)
    x[a] = x[a] + 0.5 * d
    merged = topo.merge_edge(tissue.cells, a, b)
    cells, keep = topo.compact(merged, len(x))
    four = Tissue(x[keep], cells, tissue.box)
    fb = os.path.join(work, f"t1_{edge}_fourfold.fe")
    write_evolver(fb, four, model, title=f"T1 of edge {edge}: four-fold vertex")
    out, dt, cpu = run_evolver(
        exe,
        fb,
        prelude
        + 'relax;\nprintf "F %.17g\\n", total_energy;\nprintf "NG %d %d\\n", ng, nfail;\n'
        + VERTICES,
    )
    seconds.append(dt)
    cpus.append(cpu)
    u0 = float(tagged(out, "F")[0][0])
    iters += int(tagged(out, "NG")[0][0])
    fails += int(tagged(out, "NG")[0][1])
    x4 = vertex_positions(out, four.n_vertices)
    # --- split the other way: S1 and S2 share a new edge of length L/K
    common = (
        set(four.cells[e1].tolist())
        & set(four.cells[e2].tolist())
        & set(four.cells[s1].tolist())
        & set(four.cells[s2].tolist())
    )
    v = int(common.pop())
    new = four.n_vertices
    grown = None
    for pair in ((s1, s2), (s2, s1)):
        split = topo.split_vertex(four.cells, v, new, pair)
        e_new = e1 if new in split[e1] else e2
        e_old = e2 if e_new == e1 else e1
        t4 = Tissue(x4, four.cells, four.box, validate=False)
        u = minimum_image(centroid(t4, e_new) - centroid(t4, e_old), four.box)
        u = u / np.linalg.norm(u)
        xs = np.vstack([x4, x4[v]])
        xs[v] = x4[v] - 0.5 * (L / K) * u
        xs[new] = x4[v] + 0.5 * (L / K) * u
        try:
            grown = Tissue(xs, split, four.box)
            break
        except topo.TopologyError:
            continue
    if grown is None:
        raise RuntimeError(f"could not split the four-fold vertex of edge {edge}")
    fc = os.path.join(work, f"t1_{edge}_grow.fe")
    write_evolver(
        fc, grown, model, fixed_edge=(s1, s2), fixed_length=L / K, title=f"T1 of edge {edge}: grow"
    )
    cmd = (
        prelude
        + f"""\
ll := {L!r};
kstep := 1;
while kstep <= {K} do {{ {FIXED_EDGE}.target := ll*kstep/{K}; relax; \
printf "G %.17g %.17g\\n", total_energy, {FIXED_EDGE}.value; kstep += 1 }};
unfix {FIXED_EDGE};
relax;
printf "C %.17g %.17g\\n", total_energy, {FIXED_EDGE}.value;
printf "NG %d %d\\n", ng, nfail;
"""
    )
    out, dt, cpu = run_evolver(exe, fc, cmd)
    seconds.append(dt)
    cpus.append(cpu)
    grow = [(float(f[0]), float(f[1])) for f in tagged(out, "G")]
    uc, lc = (float(v) for v in tagged(out, "C")[0])
    iters += int(tagged(out, "NG")[0][0])
    fails += int(tagged(out, "NG")[0][1])
    energies = np.array([ua] + [e for e, _ in shrink] + [u0] + [e for e, _ in grow])
    lengths = np.array([-L] + [-ln for _, ln in shrink] + [0.0] + [ln for _, ln in grow])
    return {
        "energies": energies,
        "lengths": lengths,
        "u_a": ua,
        "u_c": uc,
        "L": L,
        "c_edge": lc,
        "seconds": seconds,
        "cpu": cpus,
        "iterations": iters,
        "unconverged": fails,
    }


# ------------------------------------------------------------------------------ main
def main(argv=None):
    """Parse the options, run the comparison, print the tables; returns the exit code."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--evolver", default=None, help="the evolver binary (default: on PATH)")
    ap.add_argument("--cells", type=int, default=64)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--p0", type=float, default=3.722)
    ap.add_argument("--kappa", type=float, default=1.0)
    ap.add_argument("-K", type=int, default=20, help="steps from L to 0 (and back)")
    ap.add_argument("--edges", type=int, default=3, help="number of T1 edges")
    ap.add_argument(
        "--etol",
        type=float,
        default=1e-14,
        help="Evolver: energy change per 20 iterations that stops g",
    )
    ap.add_argument("--polish", type=int, default=0, help="Evolver: hessian_seek steps after g")
    ap.add_argument("--gmax", type=int, default=20000)
    ap.add_argument(
        "--ftol", type=float, default=1e-9, help="intercalate: force tolerance (default 1e-9)"
    )
    ap.add_argument("--repeat", type=int, default=3, help="intercalate: timed runs (median)")
    ap.add_argument("--quick", action="store_true", help="K = 10 and 2 edges")
    ap.add_argument("--keep", default=None, help="keep the datafiles in this folder")
    args = ap.parse_args(argv)
    if args.quick:
        args.K, args.edges = 10, 2
    exe = args.evolver or shutil.which("evolver")
    if exe is None:
        print(
            "Surface Evolver (`evolver`) is not on PATH: nothing to compare "
            "(Debian: apt-get install evolver-nox). Skipped."
        )
        return 0
    version = subprocess.run([exe, "-V"], capture_output=True, text=True).stdout
    version = next((ln.strip() for ln in version.splitlines() if "Version" in ln), "?")
    cpu = platform.processor() or platform.machine()
    if os.path.exists("/proc/cpuinfo"):
        with open("/proc/cpuinfo") as f:
            m = re.search(r"model name\s*:\s*(.*)", f.read())
            cpu = m.group(1) if m else cpu
    print(
        f"machine: {cpu}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}; python "
        f"{platform.python_version()}; {version}"
    )
    model = VertexModel(kappa=args.kappa, p0=args.p0)
    prelude = PRELUDE.format(etol=args.etol, gmax=args.gmax, polish=args.polish)
    work = args.keep or tempfile.mkdtemp(prefix="bench_evolver_")
    os.makedirs(work, exist_ok=True)
    try:
        return compare(args, exe, model, prelude, work)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)


def compare(args, exe: str, model: VertexModel, prelude: str, work: str) -> int:
    """Steps 1-3 of the module docstring; datafiles go to ``work``."""
    print(
        f"tissue: voronoi_tissue({args.cells}, seed={args.seed}), kappa={args.kappa}, "
        f"p0={args.p0}, K={args.K}; here ftol={args.ftol:g}; Evolver relax: cg to "
        f"dE < {args.etol:g} per 20 iterations + {args.polish} hessian_seek"
        + (f"; files in {work}" if args.keep else "")
    )

    # --- 1. the energy of the same tissue
    t = voronoi_tissue(args.cells, seed=args.seed)
    f0 = os.path.join(work, "voronoi.fe")
    write_evolver(f0, t, model, title=f"voronoi_tissue({args.cells}, seed={args.seed})")
    out, dt_load, _ = run_evolver(exe, f0, 'printf "E %.17g\\n", total_energy;')
    e_here, e_there = model.energy(t), float(tagged(out, "E")[0][0])

    # --- 2. relaxation at fixed topology
    mini = Minimizer(model, topology="fixed", ftol=args.ftol)
    mini.relax(voronoi_tissue(16, seed=0))  # compile the kernel first
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = mini.relax(t)
        times.append(time.perf_counter() - t0)
    dt_here = float(np.median(times))
    out, dt_there, _ = run_evolver(
        exe,
        f0,
        prelude
        + 'relax;\nprintf "E %.17g\\n", total_energy;\nprintf "NG %d %d\\n", ng, nfail;\n'
        + VERTICES,
    )
    r_there = float(tagged(out, "E")[0][0])
    if int(tagged(out, "NG")[0][1]):
        print(f"warning: Evolver's relaxation hit gmax = {args.gmax} iterations")
    x_there = vertex_positions(out, t.n_vertices)
    dx = minimum_image(x_there - res.state.x[: t.n_vertices], t.box)
    dx -= dx.mean(axis=0)

    print()
    print(
        "| quantity | intercalate | Surface Evolver | difference | time here (s) "
        "| time Evolver (s) | ratio |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|")
    print(
        f"| energy of the Voronoi tissue | {e_here:.12f} | {e_there:.12f} | "
        f"{e_there - e_here:+.1e} | | {dt_load:.3f} (load) | |"
    )
    print(
        f"| relaxed energy (fixed topology) | {res.energy:.12f} | {r_there:.12f} | "
        f"{r_there - res.energy:+.1e} | {dt_here:.3f} | {dt_there:.3f} | "
        f"{dt_there / dt_here:.0f} |"
    )
    print(f"| relaxed vertices, max distance | | | {np.abs(dx).max():.1e} | | | |")
    if res.events:
        print(f"| (our relaxation had {len(res.events)} topological events) | | | | | | |")

    # --- 3. T1 barriers
    relaxed = res.tissue
    path = T1Path(model, K=args.K, minimizer=mini)
    path.run(relaxed, 0)  # warm-up
    ends = relaxed.edge_end_cells()
    cand = [k for k in range(relaxed.n_edges) if np.all(ends[k] >= 0)]
    picks = []
    for k in np.array(cand)[np.linspace(0, len(cand) - 1, 4 * args.edges).astype(int)]:
        if len(picks) == args.edges:
            break
        try:
            r = path.run(relaxed, int(k))
        except topo.TopologyError:
            continue
        if r.converged and not r.events and r.c_stable:
            picks.append((int(k), r))
    rows, cpu_here = [], {}
    for k, r in picks:
        # our time: the median of --repeat runs (the machine is shared; Evolver runs once)
        walls, cpus = [r.seconds], []
        for _ in range(max(args.repeat - 1, 1)):
            c0 = time.process_time()
            walls.append(path.run(relaxed, k).seconds)
            cpus.append(time.process_time() - c0)
        r.seconds = float(np.median(walls))
        cpu_here[k] = float(np.median(cpus))
        ev = evolver_t1(exe, prelude, relaxed, model, k, args.K, work)
        if ev["unconverged"]:
            print(f"warning: edge {k}: {ev['unconverged']} Evolver relaxations hit gmax")
        upto = r.saddle_step if r.saddle_step is not None else r.flip_index
        b_there = float(np.max(ev["energies"][: upto + 1]) - ev["u_a"])
        pb_there = float(np.max(ev["energies"]) - ev["u_a"])
        dmax = float(np.max(np.abs(ev["energies"] - r.energies)))
        rows.append((k, r, ev, b_there, pb_there, dmax))
    print()
    print(f"T1 paths (K = {args.K}, {2 * args.K + 1} constrained states each):")
    print()
    print(
        "| edge | L | U_A here | U_A Evolver | barrier here | barrier Evolver | difference "
        "| max abs dE on path | U_C difference | s here | s Evolver | ratio |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    ratios = []
    for k, r, ev, b_there, _, dmax in rows:
        s_there = sum(ev["seconds"])
        ratios.append(s_there / r.seconds)
        print(
            f"| {k} | {r.L:.4f} | {r.u_a:.12f} | {ev['u_a']:.12f} | {r.barrier:.12f} | "
            f"{b_there:.12f} | {b_there - r.barrier:+.1e} | {dmax:.1e} | "
            f"{ev['u_c'] - r.u_c:+.1e} | {r.seconds:.3f} | {s_there:.2f} | "
            f"{s_there / r.seconds:.0f} |"
        )
    if rows:
        t_here = np.median([r.seconds for _, r, *_ in rows])
        t_there = np.median([sum(ev["seconds"]) for _, _, ev, *_ in rows])
        print()
        print(
            f"median seconds per barrier: here {t_here:.3f}, Evolver {t_there:.2f}; "
            f"ratio {t_there / t_here:.0f} (per edge {', '.join(f'{q:.0f}' for q in ratios)})"
        )
        c_here = np.median([cpu_here[k] for k, *_ in rows])
        c_there = np.median([sum(ev["cpu"]) for _, _, ev, *_ in rows])
        print(
            f"median CPU seconds per barrier: here {c_here:.3f}, Evolver {c_there:.2f}; "
            f"ratio {c_there / c_here:.0f} (per edge "
            + ", ".join(f"{sum(ev['cpu']) / cpu_here[k]:.0f}" for k, _, ev, *_ in rows)
            + ")"
        )
        print(
            "Evolver seconds per phase (shrink, four-fold, grow+release), iterations: "
            + "; ".join(
                f"edge {k}: {', '.join(f'{s:.2f}' for s in ev['seconds'])}, {ev['iterations']}"
                for k, _, ev, *_ in rows
            )
        )
        print(
            "protocol barriers (max over the whole forced path): "
            + "; ".join(
                f"edge {k}: {r.protocol_barrier:.10f} here, {pb:.10f} Evolver"
                for k, r, _, _, pb, _ in rows
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

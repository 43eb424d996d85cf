"""Steps per second of the dynamics integrator against tissue size.

Runs Brownian and active dynamics of relaxed periodic Voronoi tissues (p0 = 3.7, kappa = 1)
for N = 64, 400, 1024 cells at a low and a moderate temperature, and prints steps per second,
the cost per step per cell, and the fitted exponent of step cost against N.

Usage::

    python benchmarks/bench_dynamics.py [--steps 20000] [--sizes 64 400 1024]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from intercalate.dynamics import Dynamics
from intercalate.energy import VertexModel, energy_gradient_geometry
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer


def numpy_steps_per_second(model, tissue, steps: int, T: float = 1e-3, dt: float = 0.01) -> float:
    """The same Euler-Maruyama step with the numpy reference kernel, in a Python loop
    (no topology handling): what the compiled kernel is measured against."""
    from intercalate.minimize import State

    st = State.from_tissue(tissue)
    x = st.x.copy()
    rng = np.random.default_rng(0)
    amp = np.sqrt(2 * T * dt)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, g, _, _, _, _ = energy_gradient_geometry(model, x, st.corners, st.box)
        x = x - dt * g + amp * rng.standard_normal(x.shape)
    return steps / (time.perf_counter() - t0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 400, 1024])
    ap.add_argument("--dt", type=float, default=0.01)
    args = ap.parse_args(argv)
    model = VertexModel(kappa=1.0, p0=3.7)
    cases = [
        ("brownian", dict(T=1e-3)),
        ("brownian", dict(T=1e-2)),
        ("active", dict(T=0.0, v0=0.1, Dr=1.0)),
    ]
    # compile once outside the timings
    Dynamics(model, voronoi_tissue(16, seed=0), T=1e-3).run(20)
    rows = []
    for n in args.sizes:
        tissue = Minimizer(model).relax(voronoi_tissue(n, seed=1)).tissue
        for name, kw in cases:
            sim = Dynamics(model, tissue, dt=args.dt, seed=2, sample_every=100, **kw)
            sim.run(200)
            t0 = time.perf_counter()
            sim.run(args.steps)
            el = time.perf_counter() - t0
            rows.append(
                (
                    n,
                    name,
                    kw.get("T", 0.0),
                    kw.get("v0", 0.0),
                    args.steps / el,
                    sim.merges,
                    len(sim.t1_events),
                )
            )
    print(
        f"{'N':>6} {'kind':>9} {'T':>7} {'v0':>5} {'steps/s':>10} {'us/step/cell':>13}"
        f" {'merges':>7} {'T1s':>5}"
    )
    for n, name, T, v0, sps, mg, t1 in rows:
        print(
            f"{n:6d} {name:>9} {T:7.0e} {v0:5.2f} {sps:10.0f} {1e6 / sps / n:13.3f} {mg:7d} {t1:5d}"
        )
    for n in args.sizes:
        tissue = Minimizer(model).relax(voronoi_tissue(n, seed=1)).tissue
        ref = numpy_steps_per_second(model, tissue, max(200, args.steps // 20))
        sel = [r for r in rows if r[0] == n and r[1] == "brownian" and r[2] == 1e-3]
        print(
            f"N = {n}: numpy reference step {ref:.0f} steps/s; compiled kernel "
            f"{sel[0][4]:.0f} steps/s ({sel[0][4] / ref:.1f}x)"
        )
    for name, T in sorted({(r[1], r[2]) for r in rows}):
        sel = [r for r in rows if r[1] == name and r[2] == T]
        if len(sel) >= 2:
            ns = np.array([r[0] for r in sel], float)
            cost = 1.0 / np.array([r[4] for r in sel])
            slope = np.polyfit(np.log(ns), np.log(cost), 1)[0]
            print(f"step cost ~ N^{slope:.2f} ({name}, T = {T:g})")
    sel = [r for r in rows if r[0] == 400 and r[1] == "brownian" and r[2] == 1e-3]
    if sel:
        print(
            "a million steps of the 400-cell tissue (T = 1e-3): "
            f"{1e6 / sel[0][4] / 60:.1f} min on one core"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

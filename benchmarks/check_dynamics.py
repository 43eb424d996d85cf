"""Does the tissue move as its barriers say? The three checks of the dynamics.

Parts (run one or all; each prints a table and writes ``<out>/<part>.json``)::

    kramers   one relaxed 16-cell tissue, every edge's barrier by T1Path; Brownian escape
              runs at three low temperatures; per-edge T1 rates against exp(-du/T)
    trap      neighbour-persistence (caging) time of a 64-cell tissue at several T against
              the trap model (and its SGR extension for the active runs) built from the
              barriers of the same tissue
    rigidity  tau_alpha and the mean shape index against p0 at fixed T (64 cells)

Usage::

    python benchmarks/check_dynamics.py [kramers|trap|rigidity|all] [--out DIR] [--quick]

Sized for minutes on one core. Figures: ``python benchmarks/check_dynamics.py figures``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from intercalate.analysis.sgr import SGRModel
from intercalate.analysis.trap import EmpiricalBarriers, TrapModel
from intercalate.dynamics import Dynamics
from intercalate.dynamics import kramers as kr
from intercalate.dynamics.caging import (
    cell_trap_caging_time,
    committed,
    persistence,
    persistence_time,
)
from intercalate.dynamics.observables import (
    alpha2,
    log_lags,
    mean_shape_index,
    msd,
    self_intermediate,
    t1_rate,
    tau_alpha,
)
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.transition import T1Path

P0 = 3.7
KAPPA = 1.0
Q = 2 * np.pi  # wavenumber of F_s: a cell diameter (lengths in sqrt(A0))


def _row(*cells) -> None:
    """Print one Markdown table row."""
    print("| " + " | ".join(str(c) for c in cells) + " |")


def _header(*cells) -> None:
    _row(*cells)
    _row(*["---"] * len(cells))


def _relaxed(n, seed, p0=P0):
    model = VertexModel(kappa=KAPPA, p0=p0)
    res = Minimizer(model).relax(voronoi_tissue(n, seed=seed))
    res.raise_if_failed()
    return model, res.tissue


def _barriers(model, tissue, K=10):
    path = T1Path(model, K=K)
    out = []
    for e in range(tissue.n_edges):
        r = path.run(tissue, e)
        out.append((r.barrier, r.converged, r.c_stable))
    b = np.array([o[0] for o in out])
    return b, np.array([o[1] for o in out]), np.array([o[2] for o in out])


def _dump(out, name, data):
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, f"{name}.json")

    def conv(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, (np.floating, np.integer)):
            return v.item()
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [conv(x) for x in v]
        return v

    with open(path, "w") as f:
        json.dump(conv(data), f, indent=1)
    return path


# --------------------------------------------------------------------------- kramers
def kramers(out, quick=False):
    t0 = time.time()
    model, tissue = _relaxed(16, seed=5)
    du, conv, c_stable = _barriers(model, tissue)
    pairs = [tuple(sorted(map(int, p))) for p in tissue.edge_cells]
    temps = [0.007, 0.01, 0.014, 0.02]
    n_runs = 300 if quick else 4000
    rows, rates, counts = [], [], []
    for i, T in enumerate(temps):
        runs = kr.escape_runs(model, tissue, T, n_runs=n_runs, t_max=400.0, seed=100 + i)
        er = kr.edge_rates(runs, pairs)
        rates.append(er["rate"])
        counts.append(er["counts"])
        fits = {}
        for label, sel in (("all", du >= 0), ("du>=2T", du >= 2 * T)):
            c = np.where(sel, er["counts"], 0)
            try:
                fits[label] = kr.arrhenius_across_edges(du, er["rate"], c, T)
            except ValueError as exc:
                fits[label] = {"error": str(exc)}
        rows.append(
            {
                "T": T,
                "runs": n_runs,
                "escaped": int(runs["escaped"].sum()),
                "exposure": er["exposure"],
                "unassigned": er["unassigned"],
                "counts": er["counts"],
                "rate": er["rate"],
                "lo": er["lo"],
                "hi": er["hi"],
                "fits": fits,
            }
        )
    per_edge = kr.arrhenius_per_edge(temps, np.array(rates), np.array(counts))
    data = {
        "p0": P0,
        "kappa": KAPPA,
        "n_cells": 16,
        "dt": 0.01,
        "barriers": du,
        "barrier_converged": conv,
        "c_stable": c_stable,
        "temperatures": temps,
        "rows": rows,
        "per_edge": per_edge,
        "seconds": time.time() - t0,
    }
    print(f"## Kramers (16 cells, p0 = {P0}, {len(du)} edges, ", end="")
    print(f"barriers {du.min():.4f}..{du.max():.4f})")
    _header(
        "T",
        "runs",
        "escapes",
        "edges with >= 3",
        "slope (all)",
        "prefactor (all)",
        "slope (du >= 2T)",
        "prefactor (du >= 2T)",
    )
    for r in rows:
        cells = []
        for label in ("all", "du>=2T"):
            f = r["fits"][label]
            if "error" in f:
                cells += ["n/a", "n/a"]
            else:
                si, pi = f["slope_interval"], f["prefactor_interval"]
                cells += [
                    f"{f['slope']:.2f} [{si[0]:.2f}, {si[1]:.2f}]",
                    f"{f['prefactor']:.3g} [{pi[0]:.3g}, {pi[1]:.3g}]",
                ]
        print(
            f"| {r['T']} | {r['runs']} | {r['escaped']} | {int(np.sum(r['counts'] >= 3))} | "
            + " | ".join(cells)
            + " |"
        )
    ok = np.isfinite(per_edge["barrier"])
    if ok.any():
        print()
        print("Per-edge Arrhenius barrier (from the temperatures) against the T1Path barrier:")
        print("| edge | du (T1Path) | du (Arrhenius) | +- se | prefactor | temperatures |")
        print("|---|---|---|---|---|---|")
        for e in np.flatnonzero(ok):
            _row(
                e,
                f"{du[e]:.4f}",
                f"{per_edge['barrier'][e]:.4f}",
                f"{per_edge['barrier_se'][e]:.4f}",
                f"{per_edge['prefactor'][e]:.3g}",
                per_edge["n_temperatures"][e],
            )
    print(f"({data['seconds']:.0f} s)")
    return _dump(out, "kramers", data)


# --------------------------------------------------------------------------- dynamics runs
def _measure(model, tissue, steps, sample_every=50, min_dwell=1.0, **kw):
    """One run: F_s, tau_alpha, MSD, alpha2, shape, T1 rate, neighbour persistence."""
    sim = Dynamics(model, tissue, sample_every=sample_every, adaptive=True, **kw)
    burn = steps // 10
    sim.run(burn)
    sim.take_samples()
    n_t1_burn = len(sim.t1_events)
    t_start = sim.t
    sim.run(steps)
    s = sim.take_samples()
    t = s["t"] - s["t"][0]
    lags = log_lags(len(t), per_decade=6)
    tl = t[lags]
    fs = self_intermediate(s["centres"], Q, lags)
    ta = tau_alpha(tl, fs)
    tab = sim.t1_array()[n_t1_burn:]
    tab_c = committed(tab, min_dwell)
    span = sim.t - t_start
    plags = np.concatenate([[0.0], np.logspace(-1, np.log10(0.9 * span), 40)])
    pc = persistence(tab_c, tissue.n_cells, t_start, sim.t, plags)
    tau_c, reached_c = persistence_time(plags, pc)
    return {
        "lag_t": tl,
        "msd": msd(s["centres"], lags),
        "alpha2": alpha2(s["centres"], lags),
        "fs": fs,
        "tau_alpha": ta.tau,
        "tau_alpha_reached": ta.reached,
        "shape_index": mean_shape_index(s["shape"]),
        "t1": t1_rate(tab, span, tissue.n_cells),
        "t1_committed": t1_rate(tab_c, span, tissue.n_cells),
        "persistence_lags": plags,
        "persistence": pc,
        "tau_cage": tau_c,
        "tau_cage_reached": reached_c,
        "duration": span,
        "merges": sim.merges,
        "refined_steps": sim.refined_steps,
    }


def _omega0(out):
    path = os.path.join(out, "kramers.json")
    if not os.path.exists(path):
        return 1.0, "omega0 = 1 (no kramers.json: run the kramers part first)"
    with open(path) as f:
        k = json.load(f)
    row = next(r for r in k["rows"] if abs(r["T"] - 0.01) < 1e-12)
    fit = row["fits"]["all"]
    return float(fit["prefactor"]), f"omega0 = {fit['prefactor']:.3g} (Kramers fit at T = 0.01)"


# --------------------------------------------------------------------------- trap
def trap(out, quick=False):
    t0 = time.time()
    model, tissue = _relaxed(64, seed=1)
    du, conv, c_stable = _barriers(model, tissue, K=8)
    omega0, note = _omega0(out)
    rho = EmpiricalBarriers(du)
    eps0 = float(du.mean())
    temps = [0.01, 0.015, 0.02, 0.03, 0.04]
    steps = 20000 if quick else 80000
    rows = []
    for i, T in enumerate(temps):
        m = _measure(model, tissue, steps, T=T, dt=0.01, seed=200 + i)
        trap_edge = TrapModel(T, rho, omega0).caging_time()
        trap_cell = cell_trap_caging_time(du, tissue.edge_cells, tissue.n_cells, T, omega0)
        rows.append({"T": T, "x": T / eps0, "trap_edge": trap_edge, "trap_cell": trap_cell, **m})
    # active: T = 0, self-propulsion; mapped to SGR with eps = v0^2/(2 mu Dr), b = v0^2/mu
    active = []
    Dr, mu = 1.0, 1.0
    for i, v0 in enumerate([0.1, 0.3]):
        m = _measure(model, tissue, steps, T=0.0, v0=v0, Dr=Dr, mu=mu, dt=0.01, seed=300 + i)
        eps, b = v0**2 / (2 * mu * Dr), v0**2 / mu
        active.append(
            {
                "v0": v0,
                "Dr": Dr,
                "eps": eps,
                "b": b,
                "sgr": SGRModel(eps, b, rho, omega0).caging_time(),
                "trap_edge": TrapModel(eps, rho, omega0).caging_time(),
                **m,
            }
        )
    data = {
        "p0": P0,
        "n_cells": 64,
        "barriers": du,
        "barrier_converged": conv,
        "eps0_mean": eps0,
        "omega0": omega0,
        "omega0_note": note,
        "thermal": rows,
        "active": active,
        "seconds": time.time() - t0,
    }
    print(f"## Trap model (64 cells, p0 = {P0}; {len(du)} barriers, mean {eps0:.4f}; {note})")
    _header(
        "T",
        "x = T/eps0",
        "tau_cage (dynamics)",
        "trap, edge traps",
        "trap, cell traps",
        "tau_alpha (F_s)",
        "T1/cell/time (committed)",
    )
    for r in rows:
        tc = f"{r['tau_cage']:.3g}" + ("" if r["tau_cage_reached"] else " (>)")
        tq = f"{r['tau_alpha']:.3g}" + ("" if r["tau_alpha_reached"] else " (>)")
        _row(
            r["T"],
            f"{r['x']:.3f}",
            tc,
            f"{r['trap_edge']:.3g}",
            f"{r['trap_cell']:.3g}",
            tq,
            f"{r['t1_committed']['rate_per_cell']:.3g}",
        )
    print()
    _header(
        "v0 (Dr = 1, T = 0)",
        "eps = v0^2/(2 mu Dr)",
        "b = v0^2/mu",
        "tau_cage (dynamics)",
        "SGR",
        "trap (b = 0)",
        "tau_alpha",
    )
    for r in active:
        tc = f"{r['tau_cage']:.3g}" + ("" if r["tau_cage_reached"] else " (>)")
        tq = f"{r['tau_alpha']:.3g}" + ("" if r["tau_alpha_reached"] else " (>)")
        _row(
            r["v0"],
            f"{r['eps']:.4f}",
            f"{r['b']:.3f}",
            tc,
            f"{r['sgr']:.3g}",
            f"{r['trap_edge']:.3g}",
            tq,
        )
    print(f"((>) = not reached within the run: a lower bound; {data['seconds']:.0f} s)")
    return _dump(out, "trap", data)


# --------------------------------------------------------------------------- rigidity
def rigidity(out, quick=False):
    t0 = time.time()
    T = 0.01
    steps = 20000 if quick else 100000
    rows = []
    for i, p0 in enumerate([3.6, 3.7, 3.75, 3.8, 3.85, 3.9, 3.95]):
        model, tissue = _relaxed(64, seed=1, p0=p0)
        m = _measure(model, tissue, steps, T=T, dt=0.01, seed=400 + i)
        rows.append({"p0": p0, **m})
    data = {"T": T, "n_cells": 64, "rows": rows, "p0_star": 3.86, "seconds": time.time() - t0}
    print(f"## Rigidity (64 cells, T = {T}, {steps} steps of dt = 0.01; p0* = 3.86)")
    _header(
        "p0",
        "mean shape index",
        "tau_alpha (F_s, q = 2 pi)",
        "tau_cage",
        "T1/cell/time (committed)",
        "MSD at the longest lag",
    )
    for r in rows:
        tq = f"{r['tau_alpha']:.3g}" + ("" if r["tau_alpha_reached"] else " (>)")
        tc = f"{r['tau_cage']:.3g}" + ("" if r["tau_cage_reached"] else " (>)")
        print(
            f"| {r['p0']} | {r['shape_index']:.3f} | {tq} | {tc} | "
            f"{r['t1_committed']['rate_per_cell']:.3g} | {r['msd'][-1]:.3g} |"
        )
    print(f"((>) = not reached within the run: a lower bound; {data['seconds']:.0f} s)")
    return _dump(out, "rigidity", data)


# --------------------------------------------------------------------------- figures
def figures(out, quick=False):
    """PNG figures from the JSON of the other parts (whichever exist) into ``out``."""
    from intercalate.render import dynamics as rd

    made = []

    def load(name):
        path = os.path.join(out, f"{name}.json")
        if not os.path.exists(path):
            return None
        with open(path) as f:
            return json.load(f)

    k, t, r = load("kramers"), load("trap"), load("rigidity")
    if k:
        rd.figure_kramers(k).savefig(os.path.join(out, "dynamics_kramers.png"), dpi=130)
        made.append("dynamics_kramers.png")
    if t:
        rd.figure_trap(t).savefig(os.path.join(out, "dynamics_trap.png"), dpi=130)
        runs = t["thermal"] + t["active"]
        labels = [f"T = {x['T']}" for x in t["thermal"]] + [f"v0 = {x['v0']}" for x in t["active"]]
        rd.figure_observables(runs, labels).savefig(
            os.path.join(out, "dynamics_observables_T.png"), dpi=130
        )
        made += ["dynamics_trap.png", "dynamics_observables_T.png"]
    if r:
        rd.figure_rigidity(r).savefig(os.path.join(out, "dynamics_rigidity.png"), dpi=130)
        rd.figure_observables(r["rows"], [f"p0 = {x['p0']}" for x in r["rows"]]).savefig(
            os.path.join(out, "dynamics_observables_p0.png"), dpi=130
        )
        made += ["dynamics_rigidity.png", "dynamics_observables_p0.png"]
    print("figures:", ", ".join(made) or "none (run the other parts first)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("part", choices=["kramers", "trap", "rigidity", "all", "figures"])
    ap.add_argument("--out", default="dynamics_checks")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    parts = ["kramers", "rigidity", "trap", "figures"] if args.part == "all" else [args.part]
    for p in parts:
        globals()[p](args.out, args.quick)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Accuracy against time of the T1 barrier: error against a converged reference, and cost.

On a fixed set of barriers (3 relaxed 64-cell tissues, ``kappa = 1``, ``p0 = 3.722``, seeds
1001-1003, 10 edges each drawn with a fixed seed among the edges a T1 is allowed on), every
setting of a grid is run and compared with a converged reference:

* ``K`` (path steps), the minimiser (``lbfgs``, ``fire``, ``newton``, ``plbfgs``) and its force
  tolerance ``ftol``;
* the options of :class:`intercalate.transition.T1Path`, in four families:

  ``plain``
      the reference protocol (the ``T1Path`` defaults): each path step starts from the
      previous relaxed state; the saddle test compares vertex ids;
  ``match``
      the same with ``match_by_cells=True`` (the saddle test matches vertices by the cells
      around them, so that C with renumbered vertices is recognised as C);
  ``fast``
      ``match`` with ``warm_start="linear"`` (each step starts from the linear extrapolation
      of the two previous relaxed states) and ``path_ftol=1e-5`` (the path steps are relaxed
      to 1e-5, and the states that can be the maximum, the end of the path and the states
      released in the saddle test are polished to ``ftol``);
  ``fast+refine``
      ``fast`` with 12 bisections of the length at which a released state starts to fall
      into C, when that is after the flip.

The reference is ``K = 160``, ``ftol = 1e-10``, ``match`` with 24 saddle bisections; it is
checked against ``K = 320``, ``K = 80`` and ``ftol = 1e-11`` (the table's first lines). The
error of a setting is the largest (and the mean) ``|barrier - reference|`` over the set; its
cost is the mean CPU time per barrier (``time.process_time`` of the worker process, one
worker per core, ``-j``: on an idle machine the same as the wall time, on a shared one not
inflated by the other jobs) and the mean number of energy+gradient evaluations.

Usage::

    python benchmarks/bench_accuracy.py [--quick] [-j 2] [--out out/bench] [--methods newton]

Prints a Markdown table and writes ``OUT/accuracy.md``, ``OUT/accuracy.json`` and
``OUT/pareto.png`` (error against time per barrier, log-log, Pareto front and presets marked).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import platform
import subprocess
import time
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from intercalate import topology as topo
from intercalate.minimize import Minimizer
from intercalate.presets import PRESETS
from intercalate.recipe import model_for, relax
from intercalate.survey.store import TissueSpec
from intercalate.transition import T1Path

SEEDS = (1001, 1002, 1003)
EDGES_PER_TISSUE = 10
EDGE_SEED = 8
FAST_PATH_FTOL = 1e-5
GRID_REFINE = 12
REF = {"K": 160, "ftol": 1e-10, "refine": 24}


def relaxed_tissue(spec):
    """The relaxed tissue of a spec (the recipe's, default preset)."""
    return relax(spec).tissue


@dataclass(frozen=True)
class Setting:
    """One point of the grid: T1Path and Minimizer options."""

    family: str
    method: str
    K: int
    ftol: float
    warm_start: str = "previous"
    path_ftol: float | None = None
    refine: int = 0
    match: bool = False
    label: str = ""

    @property
    def name(self) -> str:
        return self.label or f"{self.family} {self.method} K={self.K} ftol={self.ftol:.0e}"

    def path(self, model) -> T1Path:
        mini = Minimizer(model, self.method, ftol=self.ftol, topology="fixed")
        return T1Path(
            model,
            K=self.K,
            minimizer=mini,
            warm_start=self.warm_start,
            path_ftol=self.path_ftol,
            refine_saddle=self.refine,
            match_by_cells=self.match,
        )


#: the families of the grid: (warm start, loose path, saddle bisections, match by cells)
FAMILIES = {
    "plain": ("previous", False, 0, False),
    "match": ("previous", False, 0, True),
    "fast": ("linear", True, 0, True),
    "fast+refine": ("linear", True, GRID_REFINE, True),
}


def family_setting(family: str, method: str, K: int, ftol: float) -> Setting:
    warm, loose, refine, match = FAMILIES[family]
    return Setting(
        family,
        method,
        K,
        ftol,
        warm_start=warm,
        path_ftol=max(FAST_PATH_FTOL, ftol) if loose else None,
        refine=refine,
        match=match,
    )


def preset_setting(name: str) -> Setting:
    p = PRESETS[name]
    return Setting(
        "preset",
        p.method,
        p.K,
        p.tolerance,
        warm_start=p.warm_start,
        path_ftol=p.path_ftol,
        refine=p.refine_saddle,
        match=p.match_by_cells,
        label=f"preset {name}",
    )


def grid(quick: bool) -> list[Setting]:
    Ks = (2, 5, 10, 20, 40) if quick else (2, 3, 5, 10, 20, 40, 80)
    ftols = (1e-6, 1e-8, 1e-10) if quick else (1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
    out = []
    for K in Ks:
        for ftol in ftols:
            for fam in FAMILIES:
                out.append(family_setting(fam, "lbfgs", K, ftol))
    # FIRE has no compiled stretch here: a coarser grid
    for K in (5, 10) if quick else (5, 10, 20):
        for ftol in (1e-6, 1e-8) if quick else (1e-6, 1e-8, 1e-10):
            out.append(family_setting("plain", "fire", K, ftol))
            out.append(family_setting("fast", "fire", K, ftol))
    # exact-Hessian Newton (quadratic convergence: few, costlier iterations)
    for K in (2, 5, 10) if quick else (2, 5, 10, 20):
        for ftol in (1e-6, 1e-10) if quick else (1e-6, 1e-8, 1e-10):
            for fam in ("match", "fast", "fast+refine"):
                out.append(family_setting(fam, "newton", K, ftol))
    # L-BFGS preconditioned by the exact Hessian (compiled loop): few evaluations, each with a
    # solve by a sparse factor
    for K in (2, 5, 10) if quick else (2, 5, 10, 20):
        for ftol in (1e-6, 1e-10) if quick else (1e-6, 1e-8, 1e-10):
            for fam in ("match", "fast", "fast+refine"):
                out.append(family_setting(fam, "plbfgs", K, ftol))
    for name in PRESETS:
        out.append(preset_setting(name))
    return out


# --------------------------------------------------------------------------- the fixed set
def spec(seed: int) -> TissueSpec:
    return TissueSpec(64, seed=seed, method="rsa")


@lru_cache(maxsize=8)
def tissue_edges(seed: int) -> tuple:
    """The relaxed tissue of a seed and its edges of the set (T1 allowed), fixed by a seed."""
    t = relaxed_tissue(spec(seed))
    cells = t.cells
    ok = []
    for e in range(t.n_edges):
        a, b = (int(v) for v in t.edges[e])
        try:
            r = topo.t1_roles(cells, a, b)
        except topo.TopologyError:
            continue
        if min(len(cells[r["E1"]]), len(cells[r["E2"]])) <= 3:
            continue
        if topo.cells_share_edge(cells, r["S1"], r["S2"]):
            continue
        ok.append(e)
    rng = np.random.default_rng([EDGE_SEED, seed])
    return t, tuple(int(e) for e in sorted(rng.choice(ok, EDGES_PER_TISSUE, replace=False)))


def run_setting(args) -> dict:
    """Run one setting on one tissue's edges of the set (in a worker process)."""
    setting, seed = args
    model = model_for(spec(seed))
    tissue, edges = tissue_edges(seed)
    path = setting.path(model)
    out = {"barrier": [], "seconds": [], "evaluations": [], "converged": [], "post_flip": []}
    for e in edges:
        t0 = time.process_time()
        r = path.run(tissue, e)
        out["seconds"].append(time.process_time() - t0)
        out["barrier"].append(r.barrier)
        out["evaluations"].append(r.evaluations)
        out["converged"].append(bool(r.converged))
        out["post_flip"].append(bool(r.barrier_length > 0))
    return out


def _warm(_=None):
    """Load the compiled loops and build the tissues before any timing."""
    t, edges = tissue_edges(SEEDS[0])
    model = model_for(spec(SEEDS[0]))
    T1Path(model, K=2).run(t, edges[0])
    for s in SEEDS:
        tissue_edges(s)


def run_all(settings: list[Setting], jobs: int) -> list[dict]:
    """Each setting on every tissue of the set; results concatenated over tissues, in order."""
    tasks = [(s, seed) for s in settings for seed in SEEDS]
    if jobs <= 1:
        _warm()
        parts = [run_setting(t) for t in tasks]
    else:
        ctx = mp.get_context("forkserver")
        with ctx.Pool(jobs, initializer=_warm) as pool:
            parts = pool.map(run_setting, tasks, chunksize=1)
    out = []
    for i in range(len(settings)):
        chunk = parts[i * len(SEEDS) : (i + 1) * len(SEEDS)]
        out.append({k: sum((c[k] for c in chunk), []) for k in chunk[0]})
    return out


# --------------------------------------------------------------------------- analysis
def pareto_front(points):
    """Indices of the points (time, error) that no other point beats in both."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], np.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def machine() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        model = next(
            (ln.split(":", 1)[1].strip() for ln in out.splitlines() if "Model name" in ln), ""
        )
    except OSError:
        model = ""
    return f"{model or platform.processor() or platform.machine()}, {mp.cpu_count()} cores"


def plot(rows, front, path: Path, floor: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    styles = {
        ("lbfgs", "plain"): ("o", "C0"),
        ("lbfgs", "match"): ("s", "C1"),
        ("lbfgs", "fast"): ("^", "C2"),
        ("lbfgs", "fast+refine"): ("D", "C3"),
        ("fire", "plain"): ("v", "C4"),
        ("fire", "fast"): ("P", "C5"),
        ("newton", "match"): ("x", "C6"),
        ("newton", "fast"): ("X", "C7"),
        ("newton", "fast+refine"): ("*", "C8"),
        ("plbfgs", "match"): ("<", "C9"),
        ("plbfgs", "fast"): (">", "C9"),
        ("plbfgs", "fast+refine"): ("h", "C9"),
    }
    for (method, fam), (m, c) in styles.items():
        sel = [r for r in rows if r["method"] == method and r["family"] == fam and not r["preset"]]
        if sel:
            ax.scatter(
                [r["seconds"] for r in sel],
                [max(r["max_error"], floor) for r in sel],
                marker=m,
                color=c,
                s=22,
                alpha=0.75,
                label=f"{method} {fam}",
            )
    fr = sorted((rows[i] for i in front), key=lambda r: r["seconds"])
    ax.step(
        [r["seconds"] for r in fr],
        [max(r["max_error"], floor) for r in fr],
        where="post",
        color="k",
        lw=1,
        label="Pareto front",
    )
    offsets = {"fast": (-10, 14), "default": (-14, -22), "precise": (10, 10)}
    for r in rows:
        if r["preset"]:
            xy = (r["seconds"], max(r["max_error"], floor))
            ax.scatter(*xy, marker="*", s=260, color="gold", edgecolor="k", zorder=5)
            ax.annotate(
                r["preset"],
                xy,
                xytext=offsets.get(r["preset"], (8, 6)),
                textcoords="offset points",
                fontsize=10,
                weight="bold",
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("CPU time per barrier (s), 64-cell tissue")
    ax.set_ylabel("largest |barrier - reference| over the set")
    ax.set_title("T1 barrier: error against cost (30 barriers, 3 tissues)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="center right", framealpha=0.9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller grid and reference K = 80")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--out", default="out/bench", help="output directory")
    ap.add_argument(
        "--methods", default="", help="only these minimisers' grid points (e.g. newton)"
    )
    ap.add_argument(
        "--replot", action="store_true", help="redraw OUT/pareto.png from OUT/accuracy.json"
    )
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.replot:
        data = json.loads((out / "accuracy.json").read_text())
        grid_rows = [r for r in data["rows"] if not r["label"].startswith("reference")]
        front = [i for i, r in enumerate(grid_rows) if r.get("pareto")]
        plot(grid_rows, front, out / "pareto.png", 1e-16)
        print(f"wrote {out / 'pareto.png'}")
        return 0
    t_all = time.perf_counter()

    refK = 80 if args.quick else REF["K"]
    ref = Setting(
        "reference",
        "lbfgs",
        refK,
        REF["ftol"],
        refine=REF["refine"],
        match=True,
        label="reference",
    )
    checks = [
        Setting(
            "reference",
            "lbfgs",
            2 * refK,
            REF["ftol"],
            refine=REF["refine"],
            match=True,
            label=f"reference check K={2 * refK}",
        ),
        Setting(
            "reference",
            "lbfgs",
            refK // 2,
            REF["ftol"],
            refine=REF["refine"],
            match=True,
            label=f"reference check K={refK // 2}",
        ),
        Setting(
            "reference",
            "lbfgs",
            refK,
            REF["ftol"] / 10,
            refine=REF["refine"],
            match=True,
            label=f"reference check ftol={REF['ftol'] / 10:.0e}",
        ),
    ]
    settings = grid(args.quick)
    if args.methods:
        keep = set(args.methods.split(","))
        settings = [st for st in settings if st.method in keep or st.family == "preset"]
    results = run_all([ref, *checks, *settings], args.jobs)
    b_ref = np.asarray(results[0]["barrier"])

    rows = []
    for s, res in zip([ref, *checks, *settings], results, strict=True):
        err = np.abs(np.asarray(res["barrier"]) - b_ref)
        rows.append(
            {
                **asdict(s),
                "name": s.name,
                "preset": s.label.removeprefix("preset ") if s.label.startswith("preset") else "",
                "max_error": float(err.max()),
                "mean_error": float(err.mean()),
                "seconds": float(np.mean(res["seconds"])),
                "evaluations": float(np.mean(res["evaluations"])),
                "failed": int(len(err) - sum(res["converged"])),
                "barriers": res["barrier"],
            }
        )
    grid_rows = rows[1 + len(checks) :]
    pts = [(r["seconds"], max(r["max_error"], 1e-16)) for r in grid_rows]
    front = [i + 1 + len(checks) for i in pareto_front(pts)]
    for i in front:
        rows[i]["pareto"] = True

    n_post = int(sum(results[0]["post_flip"]))
    plain20 = next(
        (
            res
            for s, res in zip(settings, results[1 + len(checks) :], strict=True)
            if s.family == "plain" and s.method == "lbfgs" and s.K == 20 and s.ftol == 1e-9
        ),
        None,
    )
    n_post_plain = "?" if plain20 is None else int(sum(plain20["post_flip"]))
    lines = [
        f"Fixed set: {len(b_ref)} barriers ({len(SEEDS)} relaxed 64-cell RSA tissues, seeds "
        f"{SEEDS[0]}-{SEEDS[-1]}, kappa 1, p0 3.722; {EDGES_PER_TISSUE} edges each, edge seed "
        f"{EDGE_SEED}); {n_post} of them have their maximum after the flip (with the plain "
        f"protocol at K=20, 1e-9: {n_post_plain}).",
        f"Reference: K={refK}, ftol={REF['ftol']:.0e}, L-BFGS, {REF['refine']} saddle "
        f"bisections. Machine: {machine()}; {args.jobs} worker processes.",
        "",
        "| setting | method | K | ftol | warm start | path ftol | saddle bisections "
        "| match by cells | max error | mean error | CPU s/barrier | evals/barrier | failed "
        "| Pareto |",
        "|---|---|---:|---:|---|---:|---:|:-:|---:|---:|---:|---:|---:|:-:|",
    ]
    for r in rows:
        pf = "-" if r["path_ftol"] is None else f"{r['path_ftol']:.0e}"
        lines.append(
            f"| {r['label'] or r['family']} | {r['method']} | {r['K']} | {r['ftol']:.0e} | "
            f"{r['warm_start']} | {pf} | {r['refine']} | {'yes' if r['match'] else 'no'} | "
            f"{r['max_error']:.1e} | "
            f"{r['mean_error']:.1e} | {r['seconds']:.4f} | {r['evaluations']:,.0f} | "
            f"{r['failed']} | {'*' if r.get('pareto') else ''} |"
        )
    table = "\n".join(lines)
    print(table)
    out.mkdir(parents=True, exist_ok=True)
    (out / "accuracy.md").write_text(table + "\n")
    (out / "accuracy.json").write_text(
        json.dumps(
            {"machine": machine(), "jobs": args.jobs, "reference": b_ref.tolist(), "rows": rows},
            indent=1,
        )
    )
    plot(grid_rows, [i - 1 - len(checks) for i in front], out / "pareto.png", 1e-16)
    print(
        f"\nwrote {out / 'accuracy.md'}, {out / 'accuracy.json'}, {out / 'pareto.png'} "
        f"in {time.perf_counter() - t_all:.0f} s"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

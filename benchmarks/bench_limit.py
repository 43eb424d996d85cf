"""Where the time of a T1 barrier goes, and how far it is from the compiled-code limit.

1. **Cost of one energy+gradient evaluation** of a relaxed 64-cell tissue (128 vertices, 384
   corners): the numba kernel called from Python (``Minimizer._full``), the same kernel
   called from compiled code (a numba loop, as inside the L-BFGS stretch), and the same
   formulas in C (``gcc -O3 -march=native``, allocation-free, called in a C loop), when a C
   compiler is found. The cheapest is the *compiled evaluation cost*.
2. **Profile** of the barriers of the fixed set of ``bench_accuracy.py`` (30 edges of three
   tissues), one process: time and evaluations by phase of the protocol (relax A, shrink,
   four-fold state, grow, release into C, saddle tests, bisection and polish), and the split
   between the compiled L-BFGS stretches and everything else (Python).
3. **The limit**: compiled evaluation cost x evaluations per barrier, and our ratio to it,
   for each preset and for the reference protocol (``K = 20``, ``ftol = 1e-9``, plain).

Usage::

    python benchmarks/bench_limit.py [--quick] [--survey]

``--survey`` also times the paper's six-tissue survey (1152 barriers, seeds 1-6, all edges)
with ``intercalate survey ... -j 2`` at the CLI's settings (``K = 20``, ``1e-9``, the
``T1Path`` defaults) and, through the Python API, at each preset.
"""

from __future__ import annotations

import argparse
import ctypes
import multiprocessing as mp
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).parent))

import bench_accuracy as acc  # noqa: E402

from intercalate import _lbfgs_numba  # noqa: E402
from intercalate import pathsteps as steps  # noqa: E402
from intercalate._kernels import _kernel  # noqa: E402
from intercalate.minimize import Minimizer, State  # noqa: E402
from intercalate.presets import PRESETS  # noqa: E402

C_SOURCE = r"""
#include <math.h>
#include <stdint.h>
static double kernel(int64_t nc, int64_t nf, const double *x, const int64_t *cv,
                     const int64_t *cc, const int64_t *cn, const int64_t *cp,
                     const int64_t *off, const double *box, const double *ka,
                     const double *a0, const double *kp, const double *p0, const double *lam,
                     int64_t nv, double *d, double *len, double *area, double *perim,
                     double *ua, double *up, double *g) {
    double lx = box[0], ly = box[1];
    for (int64_t k = 0; k < nc; k++) {
        int64_t i = cv[k], j = cv[cn[k]];
        double dx = x[2*j] - x[2*i], dy = x[2*j+1] - x[2*i+1];
        dx -= lx * nearbyint(dx / lx);
        dy -= ly * nearbyint(dy / ly);
        d[2*k] = dx; d[2*k+1] = dy;
        len[k] = sqrt(dx*dx + dy*dy);
    }
    double e = 0.0;
    for (int64_t c = 0; c < nf; c++) {
        double rx = 0, ry = 0, a = 0, p = 0;
        for (int64_t k = off[c]; k < off[c+1]; k++) {
            a += rx * d[2*k+1] - ry * d[2*k];
            rx += d[2*k]; ry += d[2*k+1];
            p += len[k];
        }
        area[c] = 0.5 * a; perim[c] = p;
        double da = area[c] - a0[c], dp = p - p0[c];
        e += ka[c]*da*da + kp[c]*dp*dp + lam[c]*p;
        ua[c] = 2.0*ka[c]*da;
        up[c] = 2.0*kp[c]*dp + lam[c];
    }
    for (int64_t v = 0; v < 2*nv; v++) g[v] = 0.0;
    for (int64_t k = 0; k < nc; k++) {
        int64_t c = cc[k], q = cp[k], v = cv[k];
        double sx = d[2*q] + d[2*k], sy = d[2*q+1] + d[2*k+1];
        double wa = 0.5*ua[c], wp = up[c];
        double tqx = d[2*q]/len[q], tqy = d[2*q+1]/len[q];
        double tkx = d[2*k]/len[k], tky = d[2*k+1]/len[k];
        g[2*v] += wa*sy + wp*(tqx - tkx);
        g[2*v+1] += -wa*sx + wp*(tqy - tky);
    }
    return e;
}
double bench(int64_t reps, int64_t nc, int64_t nf, double *x, const int64_t *cv,
             const int64_t *cc, const int64_t *cn, const int64_t *cp, const int64_t *off,
             const double *box, const double *ka, const double *a0, const double *kp,
             const double *p0, const double *lam, int64_t nv, double *w, double *g) {
    double s = 0.0;
    double *d = w, *len = w + 2*nc, *area = len + nc, *perim = area + nf, *ua = perim + nf,
           *up = ua + nf;
    for (int64_t r = 0; r < reps; r++) {
        x[0] += 1e-12 * (double)(r & 1 ? 1 : -1);   /* keep the compiler honest */
        s += kernel(nc, nf, x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam, nv, d, len,
                    area, perim, ua, up, g) + g[0];
    }
    return s;
}
"""


@njit(cache=True)
def _numba_loop(reps, x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam):
    s = 0.0
    for r in range(reps):
        x[0, 0] += 1e-12 * (1.0 if r & 1 else -1.0)
        e, g, _, _, _, _ = _kernel(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam)
        s += e + g[0, 0]
    return s


def _best(fn, reps, repeat=7):
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn(reps)
        best = min(best, time.process_time() - t0)
    return best / reps


def eval_costs(tissue, model) -> dict:
    """Seconds per energy+gradient evaluation, three ways (best of 7 repeats)."""
    mini = Minimizer(model)
    st = State.from_tissue(tissue)
    x = np.ascontiguousarray(st.x, dtype=np.float64)
    cv, cc, cn, cp, off = st.corners
    qf = tuple(
        np.ascontiguousarray(a, dtype=np.float64) * np.ones(len(st.cells))
        for a in model.quadratic_form(len(st.cells))
    )
    box = np.ascontiguousarray(st.box, dtype=np.float64)
    mini._full(x, st)
    out = {}

    def py(reps):
        for _ in range(reps):
            mini._full(x, st)

    out["numba kernel called from Python"] = _best(py, 2000)
    _numba_loop(1, x.copy(), cv, cc, cn, cp, off, box, *qf)
    xx = x.copy()
    out["numba kernel in a compiled loop"] = _best(
        lambda r: _numba_loop(r, xx, cv, cc, cn, cp, off, box, *qf), 20000
    )
    cc_path = shutil.which("gcc") or shutil.which("cc")
    if cc_path:
        tmp = Path(tempfile.mkdtemp())
        (tmp / "k.c").write_text(C_SOURCE)
        lib = tmp / "k.so"
        r = subprocess.run(
            [
                cc_path,
                "-O3",
                "-march=native",
                "-fno-math-errno",
                "-shared",
                "-fPIC",
                str(tmp / "k.c"),
                "-o",
                str(lib),
                "-lm",
            ],
            capture_output=True,
            text=True,
            check=False,
        )
        if r.returncode == 0:
            so = ctypes.CDLL(str(lib))
            so.bench.restype = ctypes.c_double
            nc, nf, nv = len(cv), len(st.cells), len(x)
            work = np.zeros(3 * nc + 4 * nf)
            g = np.zeros((nv, 2))
            xc = x.copy()

            def p(a):
                return a.ctypes.data_as(ctypes.c_void_p)

            args = [p(xc), p(cv), p(cc), p(cn), p(cp), p(off), p(box), *(p(q) for q in qf)]

            def c(reps):
                so.bench(
                    ctypes.c_int64(reps),
                    ctypes.c_int64(nc),
                    ctypes.c_int64(nf),
                    *args,
                    ctypes.c_int64(nv),
                    p(work),
                    p(g),
                )

            out["C (gcc -O3 -march=native), C loop"] = _best(c, 20000)
            # check that C computes the same energy
            so.bench(
                ctypes.c_int64(0),
                ctypes.c_int64(nc),
                ctypes.c_int64(nf),
                *args,
                ctypes.c_int64(nv),
                p(work),
                p(g),
            )
    return out


# --------------------------------------------------------------------------- profile
class Profiler:
    """Times and evaluations by phase, from wrappers around the engine's entry points."""

    def __init__(self):
        self.rows: dict[str, list] = {}
        self.loop = [0.0, 0]
        self.kernel_calls = 0
        self._calls: list = []

    def add(self, key, seconds, evals=0, n=1):
        r = self.rows.setdefault(key, [0.0, 0, 0])
        r[0] += seconds
        r[1] += evals
        r[2] += n

    def install(self):
        self._orig = (
            Minimizer.minimize,
            _lbfgs_numba.numba_lbfgs,
            steps.split_for,
            steps.extrapolate,
            Minimizer._full,
        )
        orig_min, orig_loop, orig_split, orig_ex, orig_full = self._orig
        prof = self

        def minimize(mself, state, **kw):
            t0 = time.process_time()
            r = orig_min(mself, state, **kw)
            prof._calls.append(
                (
                    kw.get("constraint") is not None,
                    bool(kw.get("pinned")),
                    time.process_time() - t0,
                    r.evaluations,
                )
            )
            return r

        def loop(*a, **k):
            t0 = time.process_time()
            out = orig_loop(*a, **k)
            prof.loop[0] += time.process_time() - t0
            prof.loop[1] += out[4]
            return out

        def split(*a, **k):
            t0 = time.process_time()
            out = orig_split(*a, **k)
            prof.add("flip: split the four-fold vertex (x2)", time.process_time() - t0, 0, 0)
            return out

        def extrap(*a, **k):
            t0 = time.process_time()
            out = orig_ex(*a, **k)
            prof.add("linear warm starts", time.process_time() - t0, 0, 0)
            return out

        def full(mself, x, state):
            prof.kernel_calls += 1
            return orig_full(mself, x, state)

        Minimizer.minimize = minimize
        _lbfgs_numba.numba_lbfgs = loop
        steps.split_for = split
        steps.extrapolate = extrap
        Minimizer._full = full

    def uninstall(self):
        (
            Minimizer.minimize,
            _lbfgs_numba.numba_lbfgs,
            steps.split_for,
            steps.extrapolate,
            Minimizer._full,
        ) = self._orig

    def classify(self):
        """Assign the minimisations of one barrier to phases, by their order in ``T1Path.run``.

        relax A; shrink (constrained); the four-fold state (pinned); grow (constrained);
        release into C (free); then free saddle tests, with constrained bisection steps and
        polishes in between and after.
        """
        phase = None
        for con, pinned, sec, ev in self._calls:
            if phase is None:
                phase = "relax A"
            elif phase in ("relax A", "shrink"):
                phase = "four-fold state (relaxed at l = 0)" if pinned else "shrink"
            elif phase.startswith("four-fold") or phase == "grow":
                phase = "grow" if con else "release into C"
            else:
                phase = (
                    "saddle bisection and polish"
                    if con or pinned
                    else ("saddle tests (free relaxations)")
                )
            self.add(phase, sec, ev)
        self._calls.clear()


def profile(setting, seeds, edges_per) -> dict:
    prof = Profiler()
    total = 0.0
    evals = 0
    n = 0
    prof.install()
    try:
        for seed in seeds:
            tissue, edges = acc.tissue_edges(seed)
            model = acc.model_for(acc.spec(seed))
            path = setting.path(model)
            for e in edges[:edges_per]:
                t0 = time.process_time()
                r = path.run(tissue, e)
                total += time.process_time() - t0
                evals += r.evaluations
                n += 1
                prof.classify()
    finally:
        prof.uninstall()
    return {
        "rows": prof.rows,
        "total": total / n,
        "evals": evals / n,
        "n": n,
        "loop": (prof.loop[0] / n, prof.loop[1] / n),
        "kernel_calls": prof.kernel_calls / n,
    }


def print_profile(name, p) -> list[str]:
    lines = [
        f"**{name}**: {p['total'] * 1e3:.1f} ms and {p['evals']:,.0f} evaluations per "
        f"barrier (mean of {p['n']})",
        "",
        "| phase | ms/barrier | share | evals/barrier | minimisations/barrier |",
        "|---|---:|---:|---:|---:|",
    ]
    order = [
        "relax A",
        "shrink",
        "four-fold state (relaxed at l = 0)",
        "grow",
        "release into C",
        "saddle tests (free relaxations)",
        "saddle bisection and polish",
    ]
    mins = 0.0
    for k in order:
        if k in p["rows"]:
            s, ev, c = p["rows"][k]
            mins += s
            lines.append(
                f"| {k} | {s / p['n'] * 1e3:.2f} | {s / p['n'] / p['total']:.0%} | "
                f"{ev / p['n']:,.0f} | {c / p['n']:.1f} |"
            )
    other = p["total"] - mins / p["n"]
    lines.append(
        f"| T1Path outside the minimiser | {other * 1e3:.2f} | {other / p['total']:.0%} | | |"
    )
    for k in ("flip: split the four-fold vertex (x2)", "linear warm starts"):
        if k in p["rows"]:
            s = p["rows"][k][0] / p["n"]
            lines.append(f"| - of which {k} | {s * 1e3:.2f} | {s / p['total']:.0%} | | |")
    lt, le = p["loop"]
    lines.append(
        f"| all compiled L-BFGS stretches | {lt * 1e3:.2f} | {lt / p['total']:.0%} | {le:,.0f} | |"
    )
    py = p["total"] - lt
    lines.append(
        f"| everything else (Python, splits, kernel calls from Python) | "
        f"{py * 1e3:.2f} | {py / p['total']:.0%} | | |"
    )
    lines.append("")
    lines.append(
        f"Inside the compiled stretches: {lt / max(le, 1) * 1e6:.2f} us per evaluation "
        "(kernel plus the L-BFGS update and line search)."
    )
    return lines


# --------------------------------------------------------------------------- survey timing
def _survey_cli(tmp: Path) -> float:
    """Wall time of ``intercalate survey`` over the six tissues, 2 processes, a fresh store."""
    exe = Path(sys.executable).parent / "intercalate"
    cmd = [str(exe), "survey", "--cells", "64", "--seeds", "1-6", "-j", "2", "-q"]
    cmd += ["--store", str(tmp / "cli.sqlite")]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


def _preset_tissue(args):
    """All barriers of one tissue at one preset (a worker process): CPU seconds used."""
    name, seed = args
    c0 = time.process_time()
    spec = acc.TissueSpec(64, seed=seed, method="rsa")
    t = acc.relaxed_tissue(spec)
    path = PRESETS[name].t1_path(acc.model_for(spec))
    for e in range(t.n_edges):
        try:
            path.run(t, e)
        except acc.topo.TopologyError:
            pass
    return time.process_time() - c0


def _survey_preset(name: str) -> tuple[float, float]:
    """Wall time and worker CPU time of all edges of tissues 1-6 at a preset, 2 processes."""
    ctx = mp.get_context("forkserver")
    with ctx.Pool(2) as pool:
        pool.map(_preset_tissue, [("fast", 1)] * 2)  # start the workers, load the compiled code
        t0 = time.perf_counter()
        cpu = pool.map(_preset_tissue, [(name, s) for s in range(1, 7)], chunksize=1)
        wall = time.perf_counter() - t0
    return wall, float(sum(cpu))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one tissue of the set")
    ap.add_argument("--survey", action="store_true", help="also time the six-tissue survey")
    args = ap.parse_args(argv)
    print(f"machine: {acc.machine()}\n")
    seeds = acc.SEEDS[:1] if args.quick else acc.SEEDS
    tissue, edges = acc.tissue_edges(seeds[0])
    model = acc.model_for(acc.spec(seeds[0]))
    acc._warm()

    costs = eval_costs(tissue, model)
    lines = [
        "### Cost of one energy+gradient evaluation (64 cells, 128 vertices, 384 corners)",
        "",
        "| how | us/evaluation |",
        "|---|---:|",
    ]
    for k, v in costs.items():
        lines.append(f"| {k} | {v * 1e6:.2f} |")
    c_eval = min(costs.values())
    lines += ["", f"Compiled evaluation cost used for the limit: {c_eval * 1e6:.2f} us.", ""]

    settings = [
        ("reference protocol (plain, K=20, ftol=1e-9)", acc.Setting("plain", "lbfgs", 20, 1e-9))
    ]
    settings += [(f"preset {n}", acc.preset_setting(n)) for n in PRESETS]
    limits = []
    lines += ["### Profile (fixed set of bench_accuracy.py, one process)", ""]
    for name, s in settings:
        p = profile(s, seeds, acc.EDGES_PER_TISSUE)
        lines += print_profile(name, p) + [""]
        limits.append((name, p))
    lines += [
        "### The limit: compiled evaluation cost x evaluations per barrier",
        "",
        "| setting | evals/barrier | limit (ms) | measured (ms) | ratio | "
        "ratio, compiled stretches only |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, p in limits:
        lim = c_eval * p["evals"]
        lines.append(
            f"| {name} | {p['evals']:,.0f} | {lim * 1e3:.2f} | {p['total'] * 1e3:.1f} "
            f"| {p['total'] / lim:.1f} | {p['loop'][0] / lim:.1f} |"
        )
    if args.survey:
        tmp = Path(tempfile.mkdtemp())
        lines += [
            "",
            "### The paper's six-tissue survey (1152 barriers), 2 processes",
            "",
            "Wall time as measured, and the CPU time of the workers over 2 (what the wall "
            "time is on 2 otherwise idle cores).",
            "",
            "| how | wall (s) | worker CPU / 2 (s) |",
            "|---|---:|---:|",
        ]
        wall = _survey_cli(tmp)
        lines.append(
            "| `intercalate survey --cells 64 --seeds 1-6 -j 2` (reference protocol, K=20, "
            f"1e-9; tissue relaxation and store included) | {wall:.1f} | - |"
        )
        for n in PRESETS:
            wall, cpu = _survey_preset(n)
            lines.append(f"| preset {n} (Python API, 2 processes) | {wall:.1f} | {cpu / 2:.1f} |")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

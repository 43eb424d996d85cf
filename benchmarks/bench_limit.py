"""Where the time of a T1 barrier goes, and how far it is from the compiled-code limit.

1. **Cost of one energy+gradient evaluation** of a relaxed 64-cell tissue (128 vertices, 384
   corners): the numba kernel called from Python (``Minimizer._full``), the same kernel
   called from compiled code (a numba loop, as inside the L-BFGS stretch), and the same
   formulas in C (``gcc -O3 -march=native``, allocation-free, called in a C loop), when a C
   compiler is found. The cheapest is the *compiled evaluation cost*.
2. **Cost of the second-order pieces** on the same tissue, in its certificate's coordinates
   (256 unknowns): one Hessian assembly as the package does it
   (``HessianAssembler.matrix``, numpy, the pattern reused), the whole reduced Hessian of a
   certificate (``stability.reduced_hessian_of``), the same assembly arithmetic compiled
   (numba, in a compiled loop; checked against the package's to 1e-12: the *compiled
   assembly cost*), one SuperLU factorisation with inertia of ``H_z + tol I``
   (``newton.factor_with_inertia``, as a certificate makes it: compiled C, so its time is
   the *factorisation cost* of the limit) and one solve with that factor.
3. **Profile** of the barriers of the fixed set of ``bench_accuracy.py`` (30 edges of three
   tissues), one process: time and evaluations by phase of the protocol (relax A, shrink,
   four-fold state, grow, release into C, saddle tests, bisection and polish), the split
   between the compiled L-BFGS stretches and everything else (Python), and the second-order
   work inside the phases (``counters.SecondOrderCounter``, shared with ``bench_core.py``):
   certificates, Hessian assemblies, factorisations, eigenpairs, calls and CPU per barrier.
4. **The limit**: compiled evaluation cost x evaluations per barrier (evaluations only, as
   before), and with the Hessian work counted: plus compiled assembly cost x assemblies plus
   factorisation cost x factorisations; our ratio to both, for each preset and for the
   reference protocol (``K = 20``, ``ftol = 1e-9``, plain). Eigenpair computations and
   solves are not in the limit (the presets make none on this set; the profile counts the
   eigenpairs).

Usage::

    python benchmarks/bench_limit.py [--quick] [--survey]

``--survey`` also times the paper's six-tissue survey (1152 barriers, seeds 1-6, all edges)
with ``intercalate survey ... -j 2`` at the CLI's settings (the default preset, as
``SurveySettings()``) and, through the Python API, at each preset.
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
import scipy.sparse as sp
from numba import njit

sys.path.insert(0, str(Path(__file__).parent))

import bench_accuracy as acc  # noqa: E402
from counters import SecondOrderCounter  # noqa: E402

from intercalate import _lbfgs_numba  # noqa: E402
from intercalate import pathsteps as steps  # noqa: E402
from intercalate._kernels import kernel  # noqa: E402
from intercalate.hessian import assembler_for  # noqa: E402
from intercalate.minimize import Coordinates, Minimizer, State  # noqa: E402
from intercalate.newton import factor_with_inertia  # noqa: E402
from intercalate.presets import PRESETS  # noqa: E402
from intercalate.stability import hessian_scale, reduced_hessian_of, zero_eigenvalue_tol  # noqa: E402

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
        e, g, _, _, _, _ = kernel(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam)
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


# --------------------------------------------------------------------------- second order
@njit(cache=True)
def _assemble(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam, pk, pl, pos1, pos2, data):
    """The values of the exact Hessian into ``data`` (the CSR data of the package's pattern).

    The arithmetic of :meth:`intercalate.hessian.HessianAssembler.matrix`, corner by corner:
    ``pos1[ab, p]`` is the data slot of the rank-one term ``ab`` of corner pair ``p``
    (``pk[p]``, ``pl[p]``: the two corners, of one cell), ``pos2[blk * 4 + ab, k]`` that of
    block ``blk`` (ii, jj, ij, ji) of corner ``k``'s outgoing edge.
    """
    nc = len(cv)
    nf = len(off) - 1
    d = np.empty((nc, 2))
    t = np.empty((nc, 2))
    length = np.empty(nc)
    for k in range(nc):
        i = cv[k]
        j = cv[cn[k]]
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        dx -= box[0] * np.round(dx / box[0])
        dy -= box[1] * np.round(dy / box[1])
        d[k, 0] = dx
        d[k, 1] = dy
        length[k] = np.sqrt(dx * dx + dy * dy)
        t[k, 0] = dx / length[k]
        t[k, 1] = dy / length[k]
    ua = np.empty(nf)
    up = np.empty(nf)
    for c in range(nf):
        rx = 0.0
        ry = 0.0
        a = 0.0
        p = 0.0
        for k in range(off[c], off[c + 1]):
            a += rx * d[k, 1] - ry * d[k, 0]
            rx += d[k, 0]
            ry += d[k, 1]
            p += length[k]
        ua[c] = 2.0 * ka[c] * (0.5 * a - a0[c])
        up[c] = 2.0 * kp[c] * (p - p0[c]) + lam[c]
    ga = np.empty((nc, 2))
    gp = np.empty((nc, 2))
    for k in range(nc):
        q = cp[k]
        ga[k, 0] = 0.5 * (d[q, 1] + d[k, 1])
        ga[k, 1] = -0.5 * (d[q, 0] + d[k, 0])
        gp[k, 0] = t[q, 0] - t[k, 0]
        gp[k, 1] = t[q, 1] - t[k, 1]
    data[:] = 0.0
    for p in range(len(pk)):
        k = pk[p]
        m = pl[p]
        c = cc[k]
        wa = 2.0 * ka[c]
        wp = 2.0 * kp[c]
        for a in range(2):
            for b in range(2):
                data[pos1[2 * a + b, p]] += wa * ga[k, a] * ga[m, b] + wp * gp[k, a] * gp[m, b]
    for k in range(nc):
        c = cc[k]
        w = up[c] / length[k]
        m00 = w * (1.0 - t[k, 0] ** 2)
        m01 = -w * t[k, 0] * t[k, 1]
        m11 = w * (1.0 - t[k, 1] ** 2)
        half = 0.5 * ua[c]
        mm = (m00, m01, m01, m11)
        for ab in range(4):
            data[pos2[ab, k]] += mm[ab]
            data[pos2[4 + ab, k]] += mm[ab]
        # ij: -M + d(dA/dr_i)/dr_j, ji: -M + its transpose; the area part is [[0, h], [-h, 0]]
        data[pos2[8, k]] -= m00
        data[pos2[9, k]] += -m01 + half
        data[pos2[10, k]] += -m01 - half
        data[pos2[11, k]] -= m11
        data[pos2[12, k]] -= m00
        data[pos2[13, k]] += -m01 - half
        data[pos2[14, k]] += -m01 + half
        data[pos2[15, k]] -= m11


@njit(cache=True)
def _assemble_loop(
    reps, x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam, pk, pl, pos1, pos2, data
):
    s = 0.0
    for r in range(reps):
        x[0, 0] += 1e-12 * (1.0 if r & 1 else -1.0)
        _assemble(x, cv, cc, cn, cp, off, box, ka, a0, kp, p0, lam, pk, pl, pos1, pos2, data)
        s += data[0]
    return s


def hessian_slots(corners: tuple, h) -> tuple[np.ndarray, ...]:
    """``(pk, pl, pos1, pos2)`` for :func:`_assemble`: every term's slot in ``h.data``.

    Built from the public corner arrays and the CSR pattern of the package's Hessian ``h``
    (rows sorted, columns sorted within a row), the same terms in the same layout as
    :class:`intercalate.hessian.HessianAssembler`.
    """
    cv, cc, cn, _, off = corners
    n = h.shape[0]
    rep = np.diff(off)[cc]
    pk = np.repeat(np.arange(len(cv)), rep)
    starts = np.cumsum(rep) - rep
    pl = off[cc[pk]] + np.arange(len(pk)) - np.repeat(starts, rep)
    vi, vl = cv[pk], cv[pl]
    i, j = cv, cv[cn]
    r1 = [2 * vi + a for a in (0, 1) for b in (0, 1)]
    c1 = [2 * vl + b for a in (0, 1) for b in (0, 1)]
    r2 = [2 * p + a for p, q in ((i, i), (j, j), (i, j), (j, i)) for a in (0, 1) for b in (0, 1)]
    c2 = [2 * q + b for p, q in ((i, i), (j, j), (i, j), (j, i)) for a in (0, 1) for b in (0, 1)]
    hc = h.tocsr()
    keys = np.repeat(np.arange(n), np.diff(hc.indptr)).astype(np.int64) * n + hc.indices
    assert np.all(np.diff(keys) > 0), "CSR pattern not sorted"

    def slots(rows, cols):
        k = np.asarray(rows, dtype=np.int64) * n + np.asarray(cols, dtype=np.int64)
        pos = np.searchsorted(keys, k)
        assert np.array_equal(keys[pos], k), "a term outside the package's pattern"
        return pos

    pos1 = slots(r1, c1)
    pos2 = slots(r2, c2)
    return (
        pk.astype(np.int64),
        pl.astype(np.int64),
        np.ascontiguousarray(pos1, dtype=np.int64),
        np.ascontiguousarray(pos2, dtype=np.int64),
    )


def second_order_costs(tissue, model) -> tuple[dict, dict]:
    """Seconds per Hessian assembly, sparse factorisation with inertia and solve (best of 7).

    On the relaxed tissue, in the coordinates of its certificate (free vertices, no
    constraint): the package's assembly (:meth:`HessianAssembler.matrix`, numpy, pattern
    reused) and the whole reduced Hessian of a certificate
    (:func:`intercalate.stability.reduced_hessian_of`: one evaluation, the assembly, the
    chain rule), the same assembly arithmetic compiled (numba, in a compiled loop, checked
    against the package's to 1e-12), SuperLU's factorisation with inertia of
    ``H_z + tol I`` as :func:`intercalate.stability.certify` makes it
    (:func:`intercalate.newton.factor_with_inertia`) and one solve with that factor.

    Returns
    -------
    costs : dict
        ``{how: seconds}``.
    info : dict
        ``unknowns``, ``nnz`` of ``H_z``, ``factor_nnz`` (L + U), ``negatives`` (pivots).
    """
    mini = Minimizer(model)
    st = State.from_tissue(tissue)
    coords = Coordinates(st, None)
    qf = tuple(
        np.ascontiguousarray(a, dtype=np.float64) * np.ones(len(st.cells))
        for a in model.quadratic_form(len(st.cells))
    )
    x = np.ascontiguousarray(st.x, dtype=np.float64)
    box = np.ascontiguousarray(st.box, dtype=np.float64)
    asm = assembler_for(st.corners, len(x))
    h = asm.matrix(model, x, box, qf)
    out = {}
    out["package assembly, HessianAssembler.matrix (numpy)"] = _best(
        lambda r: [asm.matrix(model, x, box, qf) for _ in range(r)], 200
    )
    out["package reduced Hessian of a certificate (evaluation, assembly, chain rule)"] = _best(
        lambda r: [reduced_hessian_of(mini, st, coords) for _ in range(r)], 200
    )
    cv, cc, cn, cp, off = (np.ascontiguousarray(a, dtype=np.int64) for a in st.corners)
    pk, pl, pos1, pos2 = hessian_slots(st.corners, h)
    pos1 = np.ascontiguousarray(pos1.reshape(4, -1))
    pos2 = np.ascontiguousarray(pos2.reshape(16, -1))
    data = np.zeros(h.nnz)
    _assemble(x, cv, cc, cn, cp, off, box, *qf, pk, pl, pos1, pos2, data)
    ref = h.tocsr().data
    err = float(np.max(np.abs(data - ref))) / max(float(np.max(np.abs(ref))), 1e-300)
    assert err < 1e-12, f"compiled assembly differs from the package's by {err:.1e}"
    xx = x.copy()
    out["numba assembly (same arithmetic and pattern) in a compiled loop"] = _best(
        lambda r: _assemble_loop(r, xx, cv, cc, cn, cp, off, box, *qf, pk, pl, pos1, pos2, data),
        2000,
    )
    hz, _, _ = reduced_hessian_of(mini, st, coords)
    n = hz.shape[0]
    shifted = (hz + zero_eigenvalue_tol(hessian_scale(hz), mini.ftol) * sp.identity(n)).tocsc()
    lu, neg = factor_with_inertia(shifted)
    out["SuperLU factorisation with inertia (factor_with_inertia)"] = _best(
        lambda r: [factor_with_inertia(shifted) for _ in range(r)], 50
    )
    b = np.random.default_rng(0).standard_normal(n)
    out["one solve with that factor (SuperLU.solve)"] = _best(
        lambda r: [lu.solve(b) for _ in range(r)], 2000
    )
    info = {"unknowns": n, "nnz": hz.nnz, "factor_nnz": lu.L.nnz + lu.U.nnz, "negatives": neg}
    return out, info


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
    """Time, evaluations and second-order work per barrier of the fixed set at ``setting``."""
    prof = Profiler()
    counter = SecondOrderCounter()
    total = 0.0
    evals = 0
    n = 0
    prof.install()
    counter.install()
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
        counter.uninstall()
        prof.uninstall()
    return {
        "rows": prof.rows,
        "total": total / n,
        "evals": evals / n,
        "n": n,
        "loop": (prof.loop[0] / n, prof.loop[1] / n),
        "kernel_calls": prof.kernel_calls / n,
        "second": {k: (c / n, t / n) for k, (c, t) in counter.snapshot().items()},
    }


#: Rows of the second-order work in the profile: counter name -> (phase-table label, label).
SECOND_ORDER_ROWS = {
    "certificates": (
        "in the phases above: certificates (reduced Hessian, factorisations, eigenpairs)",
        "certificates (`stability.certify`, cached ones included)",
    ),
    "outer": (
        "in the phases above: all second-order work (certificates, Hessians, "
        "factorisations, eigenpairs)",
        "all second-order work",
    ),
    "assemblies": ("", "Hessian assemblies (`HessianAssembler.matrix`)"),
    "factorisations": ("", "sparse factorisations with inertia (SuperLU)"),
    "eigen": ("", "lowest-eigenpair computations (`eigsh`)"),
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
    so = p["second"]
    for k in ("certificates", "outer"):
        label, s = SECOND_ORDER_ROWS[k][0], so[k][1]
        lines.append(f"| {label} | {s * 1e3:.2f} | {s / p['total']:.0%} | | |")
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
        "(kernel plus the L-BFGS update and line search). Second-order work per barrier "
        "(calls overlap: a certificate assembles and factorises):"
    )
    lines += [
        "",
        "| second-order work | calls/barrier | ms/barrier | ms/call |",
        "|---|---:|---:|---:|",
    ]
    for k, (_, label) in SECOND_ORDER_ROWS.items():
        if k == "outer":
            continue
        c, s = so[k]
        per = f"{s / c * 1e3:.3f}" if c else "-"
        lines.append(f"| {label} | {c:.2f} | {s * 1e3:.2f} | {per} |")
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

    so_costs, info = second_order_costs(tissue, model)
    lines += [
        "### Cost of the second-order pieces (the same tissue, the certificate's coordinates: "
        f"{info['unknowns']} unknowns, {info['nnz']:,} nonzeros in H_z, "
        f"{info['factor_nnz']:,} in L + U)",
        "",
        "| how | us/call |",
        "|---|---:|",
    ]
    for k, v in so_costs.items():
        lines.append(f"| {k} | {v * 1e6:.2f} |")
    c_asm = so_costs["numba assembly (same arithmetic and pattern) in a compiled loop"]
    c_fac = so_costs["SuperLU factorisation with inertia (factor_with_inertia)"]
    lines += [
        "",
        f"Compiled costs used for the limit: {c_asm * 1e6:.2f} us per Hessian assembly (numba), "
        f"{c_fac * 1e6:.2f} us per factorisation (SuperLU is compiled C: its time is its own "
        "limit).",
        "",
    ]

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
        "### The limit: compiled cost x work per barrier",
        "",
        "Evaluations only: compiled evaluation cost x evaluations. With the Hessian work: "
        "that, plus compiled assembly cost x Hessian assemblies, plus factorisation cost x "
        "factorisations (eigenpairs and solves not included). Compiled stretches only: the "
        "time of the compiled L-BFGS stretches over the evaluations-only limit; second-order "
        "work only: the CPU of all second-order work over its part of the limit.",
        "",
        "| setting | evals/barrier | Hessians/barrier | factorisations/barrier | "
        "limit, evals only (ms) | limit with Hessian work (ms) | measured (ms) | "
        "ratio, evals only | ratio with Hessian work | ratio, compiled stretches only | "
        "ratio, second-order work only |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, p in limits:
        n_asm = p["second"]["assemblies"][0]
        n_fac = p["second"]["factorisations"][0]
        lim = c_eval * p["evals"]
        lim2 = lim + c_asm * n_asm + c_fac * n_fac
        lines.append(
            f"| {name} | {p['evals']:,.0f} | {n_asm:.2f} | {n_fac:.2f} | {lim * 1e3:.2f} "
            f"| {lim2 * 1e3:.2f} | {p['total'] * 1e3:.1f} | {p['total'] / lim:.1f} "
            f"| {p['total'] / lim2:.1f} | {p['loop'][0] / lim:.1f} "
            f"| {p['second']['outer'][1] / max(lim2 - lim, 1e-300):.1f} |"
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
            "| `intercalate survey --cells 64 --seeds 1-6 -j 2` (the default preset; process "
            f"start, tissue relaxation and store included) | {wall:.1f} | - |"
        )
        for n in PRESETS:
            wall, cpu = _survey_preset(n)
            lines.append(f"| preset {n} (Python API, 2 processes) | {wall:.1f} | {cpu / 2:.1f} |")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

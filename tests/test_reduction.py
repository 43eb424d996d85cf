"""``intercalate.reduction``: dot products, and so relaxed tissues, that do not depend on the
number of BLAS threads."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from intercalate.reduction import BLAS_ONE_THREAD, DOT_BLOCK, fixed_dot


def test_fixed_dot_is_np_dot_up_to_the_one_thread_length_and_block_sums_above():
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 4096, BLAS_ONE_THREAD - 1, BLAS_ONE_THREAD):
        a, b = rng.standard_normal(n), rng.standard_normal(n)
        assert fixed_dot(a, b) == np.dot(a, b)
    for n in (BLAS_ONE_THREAD + 1, 3 * DOT_BLOCK, 50_000):
        a, b = rng.standard_normal(n), rng.standard_normal(n)
        blocks = 0.0
        for i in range(0, n, DOT_BLOCK):
            blocks += np.dot(a[i : i + DOT_BLOCK], b[i : i + DOT_BLOCK])
        assert fixed_dot(a, b) == blocks
        assert abs(fixed_dot(a, b) - np.dot(a, b)) <= 1e-12 * n


def test_the_compiled_fixed_dot_rounds_as_the_python_one():
    from intercalate._lbfgs_numba import fixed_dot as compiled

    rng = np.random.default_rng(1)
    for n in (3, 4096, BLAS_ONE_THREAD, BLAS_ONE_THREAD + 1, 40_000):
        a, b = rng.standard_normal(n), rng.standard_normal(n)
        assert compiled(a, b) == fixed_dot(a, b)


_PROBE = """
import hashlib, json, sys
import numpy as np
from intercalate import recipe
from intercalate.recipe import TissueSpec
rng = np.random.default_rng(0)
a, b = rng.standard_normal(20_000), rng.standard_normal(20_000)
rt = recipe.relax(TissueSpec(n_cells=2600, seed=2, params={"kappa": 1.0, "p0": 3.722}))
x = np.ascontiguousarray(rt.tissue.vertices)
json.dump({"np_dot": np.dot(a, b).hex(), "energy": rt.energy.hex(), "t1": rt.passive_t1,
           "iterations": rt.iterations, "x": hashlib.sha256(x.tobytes()).hexdigest()},
          sys.stdout)
"""


def test_a_large_tissue_relaxes_to_the_same_bits_on_one_and_on_two_blas_threads():
    # 2,600 cells: 10,400 reduced coordinates, above BLAS_ONE_THREAD. Before fixed_dot the
    # two runs ended in different minima (energy 17.854 with 20 passive T1s against 17.605
    # with 23).
    procs = []
    for threads in ("1", "2"):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads}
        procs.append(
            subprocess.Popen(
                [sys.executable, "-c", _PROBE], env=env, stdout=subprocess.PIPE, text=True
            )
        )
    one, two = (json.loads(p.communicate(timeout=300)[0]) for p in procs)
    # the two environments really round a long np.dot differently (else this test shows
    # nothing)
    assert one["np_dot"] != two["np_dot"], "OpenBLAS did not use two threads here"
    assert one["t1"] > 0
    for k in ("energy", "t1", "iterations", "x"):
        assert one[k] == two[k], k

"""intercalate.scene.stages.migration: the barrier model stage, and Fig. 4(a)'s trap-model
correlation, which depends on eps and eps0 only through x = eps/eps0."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate.scene.stages.base import Context, Result
from intercalate.scene.stages.migration import stage_barrier_model, stage_trap_correlation

CTX = Context(progress=False, log=lambda msg: None)


def test_exponential_barrier_model_needs_no_survey():
    r = stage_barrier_model({"barriers": "exponential", "eps0": "0.5"}, [], CTX)
    assert r.value == {"kind": "exponential", "eps0": 0.5} and type(r.value["eps0"]) is float
    assert r.files == {} and r.notes == []


def test_trap_correlation_is_a_function_of_x_alone_and_decays():
    from intercalate.analysis.trap import ExponentialBarriers, TrapModel

    params = {"t_range": [0.1, 100.0], "points": 6, "x": [2.0], "kmc": 0}
    r = stage_trap_correlation(params, [Result({"kind": "exponential", "eps0": 2.5})], CTX)
    v = r.value
    t = np.geomspace(0.1, 100.0, 6)
    np.testing.assert_allclose(v["t"], t)
    unit = TrapModel(2.0, ExponentialBarriers(1.0))  # the same x = eps/eps0 with eps0 = 1
    np.testing.assert_allclose(v["C"]["2.0"], unit.correlation(t), rtol=1e-10)
    assert v["tau"]["2.0"] == pytest.approx(unit.caging_time(), rel=1e-10)
    assert v["kind"] == "exponential"
    c = v["C"]["2.0"]
    assert np.all(np.diff(c) < 0) and 0 < c[-1] < c[0] <= 1
    assert r.files["figures/fig4a_trap_correlation.png"][:4] == b"\x89PNG"

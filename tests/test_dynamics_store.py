"""Tests of intercalate.dynamics.store: streaming and bitwise resumption."""

import os

import numpy as np
import pytest

from intercalate.dynamics import Dynamics
from intercalate.dynamics.store import TrajectoryStore, load_samples, load_t1, resume
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer

MODEL = VertexModel(kappa=1.0, p0=3.85)


@pytest.fixture(scope="module")
def start():
    return Minimizer(MODEL).relax(voronoi_tissue(16, seed=4)).tissue


def _settings():
    # hot and active enough for T1s, merges and splits inside the run
    return dict(T=0.01, dt=0.01, v0=0.1, Dr=0.5, seed=9, sample_every=7)


def test_interrupted_and_resumed_run_is_bitwise_the_same(start, tmp_path):
    whole = Dynamics(MODEL, start, **_settings())
    whole.run(2500, store=TrajectoryStore(tmp_path / "whole", flush_every=13))
    assert whole.merges > 0 and whole.t1_events

    first = Dynamics(MODEL, start, **_settings())
    first.run(1111, store=TrajectoryStore(tmp_path / "cut", flush_every=5))
    del first
    again = resume(tmp_path / "cut", MODEL)
    assert again.step == 1111
    again.run(1389, store=TrajectoryStore(tmp_path / "cut", flush_every=5))

    assert np.array_equal(again.state.x, whole.state.x)
    assert np.array_equal(again.theta, whole.theta)
    assert [c.tolist() for c in again.state.cells] == [c.tolist() for c in whole.state.cells]
    a, b = load_samples(tmp_path / "whole"), load_samples(tmp_path / "cut")
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    assert np.array_equal(load_t1(tmp_path / "whole"), load_t1(tmp_path / "cut"))
    # samples every 7 steps from step 0, once each
    assert np.array_equal(a["step"], np.arange(0, 2501, 7))


def test_keyboard_interrupt_writes_a_checkpoint(start, tmp_path):
    sim = Dynamics(MODEL, start, **_settings())
    store = TrajectoryStore(tmp_path, flush_every=1000)
    calls = {"n": 0}
    orig = store.sampled

    def interrupt(s):
        calls["n"] += 1
        orig(s)
        if calls["n"] == 30:
            raise KeyboardInterrupt

    store.sampled = interrupt
    with pytest.raises(KeyboardInterrupt):
        sim.run(1000, store=store)
    back = resume(tmp_path, MODEL)
    assert back.step == sim.step == 30 * 7
    ref = Dynamics(MODEL, start, **_settings())
    ref.run(400)
    back.run(400 - back.step)
    assert np.array_equal(back.state.x, ref.state.x)


def test_resume_refuses_another_model_and_missing_runs(start, tmp_path):
    sim = Dynamics(MODEL, start, T=0.001, seed=1)
    sim.run(20, store=TrajectoryStore(tmp_path))
    with pytest.raises(ValueError, match="not the one"):
        resume(tmp_path, VertexModel(kappa=1.0, p0=3.7))
    with pytest.raises(FileNotFoundError, match="no dynamics checkpoint"):
        resume(tmp_path / "nothing", MODEL)
    files = sorted(os.listdir(tmp_path))
    assert files == ["checkpoint.npz", "samples_000000.npz"]
    with np.load(tmp_path / "checkpoint.npz", allow_pickle=False) as z:
        assert all(z[k].dtype != object for k in z.files)

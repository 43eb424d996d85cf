"""intercalate.io.trajectory: a dynamics trajectory as a .pvd series of .vtu frames, and back."""

from __future__ import annotations

import numpy as np

from intercalate.dynamics import Dynamics
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.io import trajectory


def test_trajectory_round_trip_keeps_positions(tmp_path):
    m = VertexModel(p0=3.8)
    sim = Dynamics(m, voronoi_tissue(9, seed=1), T=0.01, seed=1)
    frames, times = [sim.tissue], [0.0]
    for _ in range(3):
        sim.run(50)
        frames.append(sim.tissue)
        times.append(sim.t)
    path = trajectory.write(tmp_path / "traj.pvd", frames, times, model=m)
    t2, f2 = trajectory.read(path)
    assert np.allclose(t2, times)
    for a, b in zip(frames, f2, strict=True):
        assert np.allclose(np.sort(a.areas()), np.sort(b.areas()), atol=1e-9)
        assert abs(m.energy(a) - m.energy(b)) < 1e-9

"""intercalate.io.trajectory: a dynamics trajectory as a .pvd series of .vtu frames, and back."""

from __future__ import annotations

import numpy as np
import pytest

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


def test_frames_are_named_after_the_collection_and_bad_input_is_refused(tmp_path):
    import xml.etree.ElementTree as ET

    t = voronoi_tissue(9, seed=2)
    p = trajectory.write(tmp_path / "new" / "run.pvd", [t, t], [0.0, 0.5])
    assert p == str(tmp_path / "new" / "run.pvd")
    ds = ET.parse(p).getroot().findall("./Collection/DataSet")
    assert [(float(d.get("timestep")), d.get("file")) for d in ds] == [
        (0.0, "run_0000.vtu"),
        (0.5, "run_0001.vtu"),
    ]
    times, frames = trajectory.read(p)
    np.testing.assert_array_equal(times, [0.0, 0.5])
    np.testing.assert_array_equal(frames[1].vertices, t.vertices)
    with pytest.raises(ValueError, match=r"\.pvd file, got '.*run\.vtu'"):
        trajectory.write(tmp_path / "run.vtu", [t], [0.0])
    with pytest.raises(ValueError, match="one time per frame"):
        trajectory.write(tmp_path / "a.pvd", [t, t], [0.0])
    with pytest.raises(ValueError, match="one time per frame"):
        trajectory.write(tmp_path / "b.pvd", [], [])
    with pytest.raises(ValueError, match="must increase"):
        trajectory.write(tmp_path / "c.pvd", [t, t], [1.0, 1.0])

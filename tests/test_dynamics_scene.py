"""The ``dynamics`` scene effect (runs only when asked), the trajectory export, and the
dynamics figures and movie."""

from __future__ import annotations

import json

import numpy as np

from intercalate.dynamics import Dynamics
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.io import trajectory
from intercalate.render import dynamics as rd
from intercalate.scene import Cache, parse_scene, plan, run_scene

SCENE = """
[scene]
name = "dyn"

[tissue]
cells = 9
seeds = [2]

[effects]
area_elasticity = true
perimeter_elasticity = {{ kappa = 1.0, p0 = 3.85 }}
{dyn}

[outputs]
{outputs}
"""


def test_scene_without_the_effect_plans_no_dynamics():
    p = plan(parse_scene(SCENE.format(dyn="", outputs="trace = true")), cache=False)
    assert "dynamics" not in [p.stages[i].kind for i in p.stages]


def test_dynamics_effect_runs_and_writes_observables_series_and_movie(tmp_path):
    dyn = "dynamics = { T = 0.02, steps = 600, sample_every = 5, frames = 3, seed = 4 }"
    scene = parse_scene(SCENE.format(dyn=dyn, outputs=""))
    p = plan(scene, cache=False)
    assert [p.stages[i].kind for i in p.stages] == ["tissue", "dynamics"]
    r = run_scene(scene, tmp_path / "out", cache=Cache(tmp_path / "c"), progress=False)
    assert r.exit_code == 0, r.failures
    d = r.out / "dynamics"
    obs = json.loads((d / "observables.json").read_text())
    assert obs["settings"]["T"] == 0.02 and len(obs["msd"]) == len(obs["lag_t"])
    assert np.all(np.diff(obs["msd"]) > 0)  # hot enough to diffuse
    times, frames = trajectory.read(d / "paraview" / "dynamics.pvd")
    assert len(frames) == 4 and np.all(np.diff(times) > 0)
    assert all(f.n_cells == 9 for f in frames)
    assert (d / "figures" / "observables.png").read_bytes()[:4] == b"\x89PNG"
    assert (d / "movie.gif").read_bytes()[:3] == b"GIF"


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


def test_figures_draw_from_the_check_dicts():
    lag = np.logspace(-1, 2, 8)
    run = {"lag_t": lag, "msd": lag * 0.01, "alpha2": 0 * lag, "fs": np.exp(-lag / 10)}
    fig = rd.figure_observables([run, run], ["a", "b"])
    assert len(fig.axes) == 3 and len(fig.axes[0].lines) == 2
    du = np.array([0.01, 0.02, 0.03, 0.2])
    rows = [
        {
            "T": T,
            "counts": np.array([50, 10, 3, 0]),
            "rate": np.exp(-du / T),
            "lo": 0.8 * np.exp(-du / T),
            "hi": 1.2 * np.exp(-du / T),
            "fits": {"all": {"prefactor": 1.0}},
        }
        for T in (0.01, 0.02)
    ]
    per = {"barrier": np.array([0.011, 0.019, np.nan, np.nan]), "barrier_se": np.full(4, 0.002)}
    fig = rd.figure_kramers({"barriers": du, "rows": rows, "per_edge": per})
    assert len(fig.axes) == 2

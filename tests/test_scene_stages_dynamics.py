"""intercalate.scene.stages.dynamics: the ``dynamics`` scene effect (runs only when asked), its
observables, series and movie. The trajectory export is in test_io_trajectory.py, the figures
in test_render_dynamics.py."""

from __future__ import annotations

import json

import numpy as np

from intercalate.io import trajectory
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

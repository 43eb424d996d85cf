"""
Dynamics: a solid and a fluid tissue at the same temperature
============================================================

Brownian dynamics (``intercalate.dynamics.Dynamics``) of one relaxed 64-cell tissue at
``T = 0.01``, below (p0 = 3.70) and above (p0 = 3.95) the rigidity transition p0* = 3.86:
mean squared displacement, non-Gaussian parameter and F_s(q = 2 pi, t) of the cell centres
(unwrapped across the box), then the fluid run exported as a ParaView series and rendered
off-screen as a movie. The checks against the barriers (Kramers, trap model, rigidity) are
``benchmarks/check_dynamics.py``; their numbers are in ``docs/guide/dynamics.md``.
"""

# %%
import os

import numpy as np

from intercalate.dynamics import Dynamics
from intercalate.dynamics import observables as ob
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.io import trajectory
from intercalate.minimize import Minimizer
from intercalate.render.dynamics import figure_observables, render_trajectory

OUT = os.environ.get("INTERCALATE_GALLERY_OUT", "out/gallery")
os.makedirs(OUT, exist_ok=True)
STEPS = int(os.environ.get("INTERCALATE_GALLERY_DYN_STEPS", "30000"))

# %%
runs, labels, frames = [], [], []
for p0 in (3.70, 3.95):
    model = VertexModel(kappa=1.0, p0=p0)
    tissue = Minimizer(model).relax(voronoi_tissue(64, seed=1)).tissue
    sim = Dynamics(model, tissue, T=0.01, dt=0.01, seed=1, sample_every=20, adaptive=True)
    sim.run(STEPS // 10)
    sim.take_samples()
    shots, times = [sim.tissue], [sim.t]
    for _ in range(20):
        sim.run(STEPS // 20)
        shots.append(sim.tissue)
        times.append(sim.t)
    s = sim.take_samples()
    lags = ob.log_lags(len(s["t"]), per_decade=6)
    lag_t = s["t"][lags] - s["t"][0]
    fs = ob.self_intermediate(s["centres"], 2 * np.pi, lags)
    runs.append(
        {
            "lag_t": lag_t,
            "msd": ob.msd(s["centres"], lags),
            "alpha2": ob.alpha2(s["centres"], lags),
            "fs": fs,
        }
    )
    tau = ob.tau_alpha(lag_t, fs)
    labels.append(f"p0 = {p0}: tau_alpha {'=' if tau.reached else '>'} {tau.tau:.3g}")
    frames.append((model, shots, times))
    print(
        labels[-1], f"T1s: {len(sim.t1_events)}, shape index {ob.mean_shape_index(s['shape']):.3f}"
    )

fig = figure_observables(runs, labels)
fig.savefig(os.path.join(OUT, "dynamics_observables.png"), dpi=130)

# %%
model, shots, times = frames[1]
pvd = trajectory.write(os.path.join(OUT, "dynamics", "fluid.pvd"), shots, times, model=model)
movie = render_trajectory(
    pvd, os.path.join(OUT, "dynamics_fluid.gif"), size=(480, 480), labels=False
)
print("ParaView:", pvd, " movie:", movie)

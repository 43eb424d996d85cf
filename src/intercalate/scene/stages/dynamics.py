"""The ``dynamics`` scene stage: a run of :class:`intercalate.dynamics.Dynamics` on the
scene's first relaxed tissue, its observables, figures, a ParaView series and a movie.

Enabled by ``[effects] dynamics = { T = ..., v0 = ..., ... }``; a scene without it never runs
it. Files (under ``dynamics/``)::

    dynamics/observables.json       MSD, alpha2, F_s (q = 2 pi), tau_alpha, T1 rate, shape
    dynamics/t1.csv                 every T1: step, t, lost pair, gained pair
    dynamics/figures/observables.png
    dynamics/paraview/dynamics.pvd  the frames as a time series (+ .vtu files)
    dynamics/movie.gif              the frames rendered off-screen (when ``movie``)
"""

from __future__ import annotations

import io
import json
import tempfile
from pathlib import Path

import numpy as np

from ...recipe import TissueSpec, model_for
from .base import Context, Result

__all__ = ["run_dynamics_stage"]

Q = 2.0 * np.pi


def _plain(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150)
    return buf.getvalue()


def _files_under(d, prefix: str) -> dict:
    return {
        f"{prefix}/{f.relative_to(d).as_posix()}": f.read_bytes()
        for f in sorted(Path(d).rglob("*"))
        if f.is_file()
    }


def run_dynamics_stage(params: dict, inputs: list[Result], ctx: Context) -> Result:
    """Run the dynamics the scene asks for (see the module docstring)."""
    from ...dynamics import Dynamics
    from ...dynamics import observables as ob
    from ...io import trajectory
    from ...render.dynamics import figure_observables

    tv = inputs[0].value
    model = model_for(TissueSpec.from_dict(tv["spec"]))
    tissue = tv["tissue"]
    p = dict(params)
    sim = Dynamics(
        model,
        tissue,
        T=p["T"],
        v0=p["v0"],
        Dr=p["Dr"],
        dt=p["dt"],
        seed=p["seed"],
        sample_every=p["sample_every"],
        adaptive=True,
    )
    sim.run(p["steps"] // 10)
    sim.take_samples()
    n_burn = len(sim.t1_events)
    t_start = sim.t
    frames, times = [sim.tissue], [sim.t]
    n_frames = max(int(p["frames"]), 1)
    per = max(p["steps"] // n_frames, 1)
    done = 0
    while done < p["steps"]:
        k = min(per, p["steps"] - done)
        sim.run(k)
        done += k
        if p["frames"]:
            frames.append(sim.tissue)
            times.append(sim.t)
    s = sim.take_samples()
    notes = []
    if len(s["t"]) < 3:
        raise ValueError("dynamics: too few samples (raise steps or lower sample_every)")
    lags = ob.log_lags(len(s["t"]), per_decade=6)
    lag_t = s["t"][lags] - s["t"][0]
    fs = ob.self_intermediate(s["centres"], Q, lags)
    ta = ob.tau_alpha(lag_t, fs)
    if not ta.reached:
        notes.append(f"dynamics: F_s did not reach 1/e within the run (tau_alpha > {ta.tau:.3g})")
    if sim.refined_steps:
        notes.append(f"dynamics: {sim.refined_steps} steps were refined (halved) for stability")
    table = sim.t1_array()[n_burn:]
    value = {
        "settings": {k: p[k] for k in ("T", "v0", "Dr", "dt", "steps", "seed")},
        "lag_t": lag_t,
        "msd": ob.msd(s["centres"], lags),
        "alpha2": ob.alpha2(s["centres"], lags),
        "fs": fs,
        "q": Q,
        "tau_alpha": ta.tau,
        "tau_alpha_reached": ta.reached,
        "shape_index": ob.mean_shape_index(s["shape"]),
        "t1": ob.t1_rate(table, sim.t - t_start, tissue.n_cells),
        "merges": sim.merges,
        "splits": sim.splits,
    }
    files = {"dynamics/observables.json": json.dumps(_plain(value), indent=1).encode()}
    rows = ["step,t,lost_i,lost_j,gained_k,gained_l"]
    rows += [
        ",".join(str(int(v)) if i != 1 else repr(float(v)) for i, v in enumerate(r)) for r in table
    ]
    files["dynamics/t1.csv"] = ("\n".join(rows) + "\n").encode()
    label = f"T = {p['T']:g}, v0 = {p['v0']:g}"
    files["dynamics/figures/observables.png"] = _png(figure_observables([value], [label], q=Q))
    if p["frames"]:
        with tempfile.TemporaryDirectory(prefix="intercalate-dynamics-") as d:
            pvd = trajectory.write(Path(d) / "pv" / "dynamics.pvd", frames, times, model=model)
            files.update(_files_under(Path(d) / "pv", "dynamics/paraview"))
            if p["movie"]:
                try:
                    from ...render.dynamics import render_trajectory

                    movie = Path(d) / "movie.gif"
                    render_trajectory(pvd, movie, size=(480, 480), labels=False)
                    files["dynamics/movie.gif"] = movie.read_bytes()
                except Exception as exc:  # noqa: BLE001 - an off-screen backend may be missing
                    notes.append(f"dynamics: movie not rendered ({type(exc).__name__}: {exc})")
    return Result(value, files=files, notes=notes)

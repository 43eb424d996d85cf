"""
A T1 transition of the default tissue: ParaView series, GIF, MP4 and the energy trace
=====================================================================================

The T1 of the paper scene (64 cells, RSA seed 1, relaxed at ``kappa = 1``, ``p0 = 3.722``; the
median-length edge, the default preset's path, ``K = 10`` steps each way), read from the scene
cache that ``make run`` fills (:func:`intercalate.scene.lookup.paper_result`); without it the
same path is computed here through the recipe (``intercalate.recipe.relax``,
``SurveySettings().path``), about a minute.
Every state of the path is exported through
meshio (a ``.vtu`` per state, a ``.pvd`` collection with the signed edge length as time, the
energy trace as CSV); everything drawn below is drawn from those files, so the path can be
re-rendered with other colours and sizes without simulating it again::

    python -m intercalate.render out/gallery/t1/t1.pvd -o other.mp4 --color-by energy

Outputs in ``out/gallery/``: ``t1/`` (open ``t1/t1.pvd`` in ParaView), ``t1_movie.gif``,
``t1_movie.mp4``, ``t1_frame.png`` (the barrier's frame) and ``t1_trace.png``.
Run with ``--readme`` to also refresh the frame shown in ``docs/guide/render.md``.
"""

# %%
import os
import shutil
import sys
import time
from pathlib import Path

from intercalate import io
from intercalate.recipe import SurveySettings, TissueSpec, model_for, relax, select_edges
from intercalate.render import plot_energy_trace, render_frame, render_path
from intercalate.scene.lookup import paper_result

OUT = Path(os.environ.get("INTERCALATE_OUT") or "out/gallery")
OUT.mkdir(parents=True, exist_ok=True)

# %%
# The path: the scene's, or relax, then shrink the edge to a four-fold vertex and grow the new
# edge
t0 = time.perf_counter()
cached = paper_result("path")
if cached is not None:
    spec, result = TissueSpec.from_dict(cached.value["spec"]), cached.value["result"]
else:
    spec = TissueSpec(64, seed=1)
    tissue = relax(spec).tissue
    edge = select_edges(tissue, "median", single=True)[0]
    result = SurveySettings().path(model_for(spec)).run(tissue, edge)
model = model_for(spec)
print(
    f"T1 of cells {result.roles}: barrier {result.barrier:.4f} at l = "
    f"{result.barrier_length:+.3f}, {len(result.states)} states, "
    f"{time.perf_counter() - t0:.1f} s"
)

# %%
# Out to ParaView: one .vtu per state, the .pvd collection, the energy CSV
files = io.write_path(OUT / "t1" / "t1.pvd", result, model)
print(f"ParaView series: {files.pvd} ({len(files.snapshots)} snapshots), {files.csv}")

# %%
# Rendered from the files: GIF and MP4, the energy trace to the right with a moving marker
t0 = time.perf_counter()
frames = render_path(files.pvd, OUT / "t1_movie.gif", fps=10, size=(960, 540))
render_path(files.pvd, OUT / "t1_movie.mp4", fps=10, size=(960, 540))
print(f"{len(frames)} frames to GIF and MP4 in {time.perf_counter() - t0:.1f} s")

# %%
# One frame (the barrier) and the Fig. 1-style energy trace
render_frame(files.pvd, path=OUT / "t1_frame.png", size=(960, 540))
plot_energy_trace(files.pvd, OUT / "t1_trace.png")

# %%
if "--readme" in sys.argv:
    dest = Path("docs/guide/t1_frame.png")
    shutil.copyfile(OUT / "t1_frame.png", dest)
    print(f"copied the frame to {dest}")

"""
Export to ParaView: a tissue and a T1 path as VTK files, read back exactly
=========================================================================

Every tissue goes out through meshio as a ``.vtu`` (cells written whole across the periodic
box, the box in the field data, the cell quantities as cell data), and a T1 path as one
``.vtu`` per state plus a ``.pvd`` collection whose time is the signed edge length. Open
``out/gallery/paraview/path.pvd`` in ParaView and press play. Reading a file back gives the
same periodic tissue, to the last bit, and so the same energy. The pictures below are
rendered off-screen from the files, with VTK (EGL, or OSMesa without a GPU).
"""

# %%
import os
from pathlib import Path

import numpy as np

import intercalate
from intercalate import io
from intercalate.analysis import figures
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.render import render_tissue
from intercalate.transition import T1Path

OUT = Path(os.environ.get("INTERCALATE_OUT") or "out/gallery") / "paraview"
OUT.mkdir(parents=True, exist_ok=True)
model = VertexModel(kappa=1.0, p0=3.722)
tissue = Minimizer(model).relax(voronoi_tissue(64, seed=2)).tissue

# %%
# One tissue, and back
# --------------------
path = io.write(OUT / "tissue.vtu", tissue, model=model)
back = intercalate.read(path)
e0, e1 = model.energy(tissue), model.energy(back)
same = np.array_equal(tissue.vertices, back.vertices) and np.array_equal(tissue.box, back.box)
print(f"{path}: {back.n_cells} cells; energy {e0:.15f} -> {e1:.15f}; identical: {same}")

# %%
# Coloured by any cell quantity
# -----------------------------
# The shape index ``p/sqrt(a)`` (the hexagon's 3.722 is the target ``p0``) and the cell energy.
fig = figures.new_figure((10.0, 4.8))
for ax, q in zip(fig.subplots(1, 2), ("shape_index", "energy"), strict=True):
    ax.imshow(render_tissue(path, color_by=q, size=(640, 640)))
    ax.set_axis_off()
print(figures.save_figure(fig, OUT.parent / "paraview_tissue.png"))

# %%
# A T1 path as a time series
# --------------------------
result = T1Path(model, K=10).run(tissue, 0)
files = io.write_path(OUT / "path.pvd", result, model)
series = io.read_path(files.pvd)
print(f"{files.pvd}: {len(files.snapshots)} snapshots, trace in {files.csv}")
print(
    f"barrier from the files: {series.energy_trace().barrier:.6f}, in memory {result.barrier:.6f}"
)

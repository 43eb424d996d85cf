"""
Fig. 1: a T1 transition and its energy trace
============================================

The T1 of Fig. 1 of the paper, on the default tissue (64 cells, RSA seed 1, relaxed at
``kappa = 1``, ``p0 = 3.722``): the edge between two cells is shrunk in ``K`` steps to a
four-fold vertex, the four cells are reconnected, and the new edge is grown back, with every
other vertex relaxed at every step (:class:`intercalate.transition.T1Path`). The energy
against the signed edge length is the trace of Fig. 1; its maximum on the way from the
relaxed start A to the first state that relaxes into the other side C is the barrier.

The path is exported through meshio (:func:`intercalate.io.write_path`) and the three states
are drawn off-screen from those files (:func:`intercalate.render.render_tissue`), so they can
be opened in ParaView as they are. Figures go to ``$INTERCALATE_OUT`` (default
``out/gallery``).
"""

# %%
import os
from pathlib import Path

import numpy as np

from intercalate import io
from intercalate.analysis import figures
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.render import plot_energy_trace, render_tissue
from intercalate.transition import T1Path

OUT = Path(os.environ.get("INTERCALATE_OUT") or "out/gallery")
OUT.mkdir(parents=True, exist_ok=True)
model = VertexModel(kappa=1.0, p0=3.722)
tissue = Minimizer(model).relax(voronoi_tissue(64, seed=1)).tissue

# %%
# The path
# --------
# The median-length edge of the tissue, as in the paper scene; ``K = 20`` steps each way.
lengths = tissue.edge_lengths()
edge = int(np.argsort(lengths)[len(lengths) // 2])
result = T1Path(model, K=20).run(tissue, edge)
print(
    f"edge {edge} (cells {result.roles}), length {lengths[edge]:.3f}: barrier "
    f"{result.barrier:.4f} at l = {result.barrier_length:+.3f}, whole forced path "
    f"{result.protocol_barrier:.4f}, Q_S = {result.q_s}, converged: {result.converged}"
)

# %%
# The energy trace (Fig. 1)
# -------------------------
# Negative lengths: the old edge shrinking; positive: the new edge growing. The marker is the
# barrier.
files = io.write_path(OUT / "fig1" / "fig1.pvd", result, model)
plot_energy_trace(files.pvd, OUT / "fig1_trace.png", title="Fig. 1: energy along the T1 path")

# %%
# The three states: relaxed start, four-fold vertex, the other side
# -----------------------------------------------------------------
# Drawn from the exported ``.vtu`` files; the four cells of the T1 are outlined.
trace = np.asarray(result.lengths)
picks = {"A (start)": 0, "four-fold vertex": int(np.argmin(np.abs(trace))), "C (end)": -1}
images = {
    name: render_tissue(files.snapshots[i], size=(520, 520), scalar_bar=False)
    for name, i in picks.items()
}
fig = figures.new_figure((10.5, 3.8))
for ax, (name, img) in zip(fig.subplots(1, 3), images.items(), strict=True):
    ax.imshow(img)
    ax.set_title(name, fontsize="medium")
    ax.set_axis_off()
print(figures.save_figure(fig, OUT / "fig1_states.png"))

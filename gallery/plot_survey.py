"""
A survey: every T1 barrier of two tissues, in parallel, resumable
=================================================================

:func:`intercalate.survey.survey` takes the T1 of many edges of many tissues, in worker
processes (or on a Dask cluster, ``executor="dask"``), and writes one row per transition to a
SQLite store as it goes: stop it and run it again, and it computes only what the store lacks.
Here: every edge of two relaxed 64-cell tissues (384 barriers) with ``K = 5`` steps and a
force tolerance of ``1e-7`` (those of the ``fast`` preset): about 8 s of CPU time in all. The
paper's survey (six tissues) is the same call; ``make run`` computes it into the scene cache.

In a script of your own, guard the call with ``if __name__ == "__main__":`` (local worker
processes re-import the main module)::

    table = survey(specs, None, settings, store="mine.sqlite", n_jobs=2)

A gallery script has no such guard, so it goes through
:func:`intercalate.analysis.paper.survey_table`, which reads the table from the store and
computes what the store lacks with the same survey, in this process (``executor="serial"``).
"""

# %%
import os
import time
from pathlib import Path

import numpy as np

from intercalate.analysis import survey_arrays
from intercalate.analysis.paper import paper_specs, survey_table
from intercalate.render.figures import barriers as figures
from intercalate.survey import SurveySettings

OUT = Path(os.environ.get("INTERCALATE_OUT") or "out/gallery")
OUT.mkdir(parents=True, exist_ok=True)
store = OUT / "survey_demo.sqlite"
specs = paper_specs(2)  # RSA tissues of 64 cells, seeds 1 and 2, kappa 1, p0 3.722
settings = SurveySettings(K=5, tolerance=1e-7)  # the steps and tolerance of the fast preset

# %%
# Run it, and run it again
# ------------------------
# The second call finds every row in the store and starts no worker.
for attempt in ("first", "second"):
    t0 = time.perf_counter()
    table = survey_table(specs, store, settings, progress=False)
    print(f"{attempt} call: {len(table['barrier'])} rows in {time.perf_counter() - t0:.1f} s")

# %%
# The table
# ---------
# One column per field, one row per transition; ``status`` says whether each one is usable.
print(sorted(table)[:12], "...")
a = survey_arrays(table)
status, counts = np.unique(np.asarray(table["status"]).astype(str), return_counts=True)
print(dict(zip(status.tolist(), counts.tolist(), strict=True)))
print(f"mean barrier {a['du'][a['valid']].mean():.4f} over {a['valid'].sum()} valid paths")

# %%
# Barriers against edge length
# ----------------------------
# Short edges have small barriers: ``du`` grows about as ``L**2``.
fig = figures.new_figure((5.0, 4.0))
ax = fig.add_subplot()
ok = a["valid"]
ax.loglog(a["L"][ok], a["du"][ok], "o", ms=4, alpha=0.7)
ax.set_xlabel("edge length L")
ax.set_ylabel(figures.DU_LABEL)
ax.set_title("2 tissues, every edge (K = 5, ftol 1e-7)", fontsize="medium")
print(figures.save_figure(fig, OUT / "survey_du_vs_length.png"))

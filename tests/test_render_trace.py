"""intercalate.render.trace: the energy trace figure of a path (Fig. 1), from CSV, .pvd, result."""

from __future__ import annotations

import numpy as np

from intercalate import render as R


def test_energy_trace_figure(exported, tmp_path):
    res, files = exported
    fig = R.plot_energy_trace(files.csv, tmp_path / "trace.png")
    assert (tmp_path / "trace.png").stat().st_size > 5000
    ax = fig.axes[0]
    line = next(ln for ln in ax.get_lines() if len(ln.get_xdata()) == len(res.states))
    np.testing.assert_allclose(line.get_xdata(), res.lengths)
    np.testing.assert_allclose(line.get_ydata(), res.energies - res.u_a)
    assert any(
        np.allclose(ln.get_ydata(), res.barrier)
        for ln in ax.get_lines()
        if len(ln.get_ydata()) == 2
    )
    assert any("Delta E" in t.get_text() for t in ax.texts)
    # the same figure from the .pvd and from the result
    R.plot_energy_trace(files.pvd, tmp_path / "trace.pdf")
    R.plot_energy_trace(res)
    assert (tmp_path / "trace.pdf").read_bytes()[:4] == b"%PDF"

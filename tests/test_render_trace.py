"""intercalate.render.trace: the energy trace figure of a path (Fig. 1), from CSV, .pvd, result."""

from __future__ import annotations

import numpy as np
import pytest

from intercalate import render as R
from intercalate.io.csv import EnergyTrace, write
from intercalate.render.figures.common import new_figure
from intercalate.render.trace import TracePanel, draw_trace, load_trace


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


def _trace():
    return EnergyTrace([-0.3, -0.1, 0.0, 0.2], [1.0, 1.5, 1.25, 0.9], summary={"u_c": 0.8})


def test_load_trace_takes_a_trace_a_csv_and_refuses_anything_else(tmp_path):
    tr = _trace()
    assert load_trace(tr) is tr
    back = load_trace(write(tmp_path / "t.csv", tr))
    np.testing.assert_array_equal(back.energy, tr.energy)
    with pytest.raises(TypeError, match="no energy trace in a dict"):
        load_trace({"energy": [1.0]})


def test_draw_trace_marks_the_barrier_and_the_final_state():
    tr = _trace()
    ax = draw_trace(new_figure().subplots(), tr)
    curve = next(ln for ln in ax.get_lines() if len(ln.get_xdata()) == 4)
    np.testing.assert_allclose(curve.get_ydata(), [0.0, 0.5, 0.25, -0.1])
    flat = [
        float(np.asarray(ln.get_ydata())[0]) for ln in ax.get_lines() if len(ln.get_ydata()) == 2
    ]
    assert 0.5 in flat  # the barrier line
    assert any(abs(y - (0.8 - 1.0)) < 1e-12 for y in flat)  # U_C - U_A
    texts = [t.get_text() for t in ax.texts]
    assert "  $\\Delta E$ = 0.5" in texts and "C " in texts and "A" in texts
    lo, hi = ax.get_ylim()
    assert lo < -0.2 and hi > 0.5  # everything drawn is inside the axes


def test_trace_panel_images_have_the_size_and_the_marker_moves():
    panel = TracePanel(_trace(), size=(160, 120))
    none, first, last = panel.image(None), panel.image(0), panel.image(3)
    assert none.shape == first.shape == (120, 160, 3) and none.dtype == np.uint8
    assert np.any(first != none) and np.any(first != last)
    assert np.array_equal(panel.image(3), last)  # the same frame twice is the same image

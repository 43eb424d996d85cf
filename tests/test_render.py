"""The render package (``intercalate.render``): its names are its submodules' objects, imported
on first use (``import intercalate.render`` loads neither pyvista nor matplotlib), and
:func:`render_frame` composes one frame of an exported path. The tissue renderer, the backend,
movies and the trace have their own files (test_render_tissue.py, test_render_*.py)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from render_conftest_helpers import read_png

from intercalate import io
from intercalate import render as R

SMALL = (120, 90)


def test_the_names_are_the_submodules_objects():
    from intercalate.render import backend, movie, tissue, trace

    assert R.render_tissue is tissue.render_tissue and R.save_png is tissue.save_png
    assert R.render_path is movie.render_path and R.PathFrames is movie.PathFrames
    assert R.plot_energy_trace is trace.plot_energy_trace
    assert R.ensure_offscreen is backend.ensure_offscreen
    assert R.tissue is tissue
    for name in R.__all__:
        assert getattr(R, name).__module__.startswith("intercalate.render"), name
    with pytest.raises(AttributeError, match="has no attribute 'render_everything'"):
        R.render_everything  # noqa: B018


def test_importing_the_package_loads_no_renderer():
    code = (
        "import sys, intercalate.render; "
        "print(sorted(m for m in ('pyvista', 'vtk', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_render_frame_defaults_to_the_barrier_and_writes_the_png(exported, tmp_path):
    _, files = exported
    series = io.read_path(files.pvd)
    barrier = series.energy_trace().barrier_index
    img = R.render_frame(files.pvd, path=tmp_path / "f.png", size=SMALL)
    assert img.shape == (SMALL[1], SMALL[0], 3) and img.dtype == np.uint8
    np.testing.assert_array_equal(read_png(tmp_path / "f.png"), img)
    np.testing.assert_array_equal(R.render_frame(series, barrier, size=SMALL), img)
    first = R.render_frame(series, 0 if barrier else len(series) - 1, size=SMALL)
    assert np.mean(np.abs(first.astype(float) - img)) > 0.5  # another frame, another image

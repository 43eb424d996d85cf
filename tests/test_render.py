"""Off-screen rendering: the backend set-up, PNGs of tissues, GIF/MP4 of paths, the trace.

Every test renders for real (EGL, else OSMesa); none is skipped on a machine without the
libraries: CI must have them (`.ci/system-deps.sh`).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from render_conftest_helpers import (
    REFERENCE_DIR,
    REFERENCE_MEAN_TOLERANCE,
    REFERENCE_SIZE,
    REFERENCE_TOLERANCE,
    SCENES,
    image_error,
    read_png,
    reference_path,
    render_scene,
    t1_path,
)

from intercalate import io
from intercalate import render as R
from intercalate.generate import voronoi_tissue
from intercalate.render import backend
from intercalate.render.tissue import clip_polygon, clip_segments, periodic_polygons

SMALL = (200, 160)


def _env(**changes):
    env = dict(os.environ)
    for k, v in changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return env


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    model, _, res = t1_path()
    d = tmp_path_factory.mktemp("render")
    files = io.write_path(d / "t1.pvd", res, model)
    return res, files


def assert_not_blank(img):
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.std() > 20
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20


# ----------------------------------------------------------------------------- backend
def test_backend_is_usable_here():
    info = backend.ensure_offscreen()
    assert info.window_class in ("vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow")
    assert os.environ["VTK_DEFAULT_OPENGL_WINDOW"] == info.window_class
    text, works = backend.report(run_probe=False)
    assert "libegl1" in text and "libosmesa6" in text


def test_forced_bad_backend_is_a_clear_error_not_a_segfault(exported, tmp_path):
    _, files = exported
    # the X window with no display: VTK alone would fall back or crash
    cp = subprocess.run(
        [
            sys.executable,
            "-m",
            "intercalate.render",
            files.snapshots[0],
            "-o",
            str(tmp_path / "x.png"),
            "--backend",
            "x",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(DISPLAY=None),
    )
    assert cp.returncode == 1, (cp.returncode, cp.stderr)
    assert "off-screen rendering is not available" in cp.stderr
    assert "x (vtkXOpenGLRenderWindow)" in cp.stderr
    assert not (tmp_path / "x.png").exists()


def test_broken_egl_names_the_packages(tmp_path):
    # glvnd finds no EGL vendor library: what a machine without libegl-mesa0 looks like
    code = (
        "from intercalate.render import backend\n"
        "try:\n"
        "    backend.ensure_offscreen()\n"
        "except backend.RenderBackendError as e:\n"
        "    print(e)\n"
        "    raise SystemExit(3)\n"
    )
    cp = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(__EGL_VENDOR_LIBRARY_DIRS="/nonexistent", INTERCALATE_RENDER_BACKEND="egl"),
    )
    assert cp.returncode == 3, (cp.returncode, cp.stdout, cp.stderr)
    assert "egl (vtkEGLRenderWindow)" in cp.stdout
    assert "libegl1" in cp.stdout and "libegl-mesa0" in cp.stdout


def test_unknown_backend_name():
    with pytest.raises(backend.RenderBackendError, match="unknown render backend"):
        backend.ensure_offscreen("vulkan")


# ----------------------------------------------------------------------------- geometry
def test_clipping():
    sq = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    c = clip_polygon(sq, (2.0, 2.0))
    assert len(c) == 4 and np.allclose(np.sort(c, axis=0), [[0, 0], [0, 0], [1, 1], [1, 1]])
    a, b = clip_segments(
        np.array([[-1.0, 0.5], [3.0, 3.0]]), np.array([[1.0, 0.5], [4.0, 4.0]]), (2.0, 2.0)
    )
    assert len(a) == 1 and np.allclose(a[0], [0, 0.5]) and np.allclose(b[0], [1, 0.5])
    t = voronoi_tissue(49, seed=3)
    pieces, owner = periodic_polygons(t.unwrapped_polygons(), t.box)
    area = sum(
        0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(np.roll(p[:, 0], -1), p[:, 1]))
        for p in pieces
    )
    assert area == pytest.approx(t.box.prod(), rel=1e-10)  # the images tile the box exactly
    assert set(owner.tolist()) == set(range(t.n_cells))


# ----------------------------------------------------------------------------- tissue PNGs
def test_tissue_png_size_not_blank_and_colouring_matters(exported, tmp_path):
    _, files = exported
    snap = files.snapshots[1]
    a = R.render_tissue(snap, tmp_path / "a.png", size=SMALL, color_by="shape_index")
    assert a.shape == (SMALL[1], SMALL[0], 3)
    assert_not_blank(a)
    assert read_png(tmp_path / "a.png").shape == a.shape
    b = R.render_tissue(snap, size=SMALL, color_by="area")
    c = R.render_tissue(snap, size=SMALL, color_by="shape_index", cmap="magma")
    d = R.render_tissue(snap, size=SMALL, color_by="role")
    for other in (b, c, d):
        assert np.mean(np.abs(a.astype(float) - other)) > 5
    again = R.render_tissue(snap, size=SMALL, color_by="shape_index")
    np.testing.assert_array_equal(a, again)  # deterministic
    big = R.render_tissue(snap, size=(320, 240), color_by=None, periodic=False)
    assert big.shape == (240, 320, 3)
    assert_not_blank(big)


def test_tissue_object_and_its_file_render_the_same(tmp_path):
    model, relaxed, res = t1_path()
    p = io.write(tmp_path / "a.vtu", relaxed, model=model, roles=res.roles)
    from_file = R.render_tissue(p, size=SMALL, color_by="energy")
    from_obj = R.render_tissue(relaxed, size=SMALL, color_by="energy", model=model, roles=res.roles)
    np.testing.assert_array_equal(from_file, from_obj)


def test_transition_is_highlighted(exported):
    _, files = exported
    snap = io.read_snapshot(files.snapshots[0])
    plain = R.render_tissue(snap, size=SMALL, show_roles=False, show_edge=False, labels=False)
    marked = R.render_tissue(snap, size=SMALL)
    assert np.mean(np.any(plain != marked, axis=2)) > 0.005
    red = (marked[:, :, 0] > 230) & (marked[:, :, 1] < 60) & (marked[:, :, 2] < 60)
    assert red.sum() > 3  # the shrinking edge, in the highlight colour


def test_unknown_quantity_is_a_clear_error(exported):
    _, files = exported
    with pytest.raises(KeyError, match="no cell quantity 'pressure'.*shape_index"):
        R.render_tissue(files.snapshots[0], size=SMALL, color_by="pressure")


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_matches_reference_image(scene):
    ref = read_png(reference_path(scene))
    img = render_scene(scene)
    assert img.shape == ref.shape == (REFERENCE_SIZE[1], REFERENCE_SIZE[0], 3)
    err, mad = image_error(ref, img)
    assert err <= REFERENCE_TOLERANCE and mad <= REFERENCE_MEAN_TOLERANCE, (
        f"{scene}: image error {err:.1f} (tolerance {REFERENCE_TOLERANCE}), mean abs "
        f"difference {mad:.2f}; if the change is intended, run "
        "`python tests/regenerate_references.py` and look at the new images"
    )


def test_reference_check_catches_a_change():
    ref = read_png(reference_path("voronoi16_shape_index"))
    other = R.render_tissue(REFERENCE_DIR / "voronoi16.vtu", size=REFERENCE_SIZE, color_by="area")
    err, mad = image_error(ref, other)
    assert err > REFERENCE_TOLERANCE and mad > REFERENCE_MEAN_TOLERANCE


# ----------------------------------------------------------------------------- movies
def test_gif_and_mp4_of_a_path(exported, tmp_path):
    import imageio.v2 as iio

    res, files = exported
    n = len(res.states)
    size = (300, 150)
    frames = R.render_path(files.pvd, tmp_path / "p.gif", fps=5, size=size, color_by="energy")
    assert len(frames) == n
    assert all(f.shape == (150, 300, 3) for f in frames)
    gif = iio.mimread(tmp_path / "p.gif")
    assert len(gif) == n and gif[0].shape[:2] == (150, 300)
    # the marker moves: the trace panel changes from frame to frame
    panel = [f[:, 170:] for f in frames]
    assert all(np.any(panel[i] != panel[i + 1]) for i in range(n - 1))
    R.render_path(files.pvd, tmp_path / "p.mp4", fps=5, size=(301, 201), layout="below")
    reader = iio.get_reader(tmp_path / "p.mp4")
    meta = reader.get_meta_data()
    assert meta["size"] == (302, 202)  # padded to even sizes for H.264
    assert meta["fps"] == 5
    assert sum(1 for _ in reader) == n
    reader.close()


def test_movie_straight_from_a_result(tmp_path):
    model, _, res = t1_path()
    frames = R.render_path(
        res,
        model=model,
        size=(200, 120),
        layout="none",
        frames=[0, res.flip_index],
        frames_dir=tmp_path / "frames",
        export_to=tmp_path / "series",
    )
    assert len(frames) == 2 and frames[0].shape == (120, 200, 3)
    assert (tmp_path / "series" / "t1.pvd").exists()  # drawn from the exported files
    assert sorted(p.name for p in (tmp_path / "frames").iterdir()) == [
        "frame_0000.png",
        "frame_0001.png",
    ]
    assert np.any(frames[0] != frames[1])


def test_bad_movie_arguments(exported, tmp_path):
    _, files = exported
    with pytest.raises(ValueError, match="layout"):
        R.render_path(files.pvd, layout="left", size=(100, 100))
    with pytest.raises(ValueError, match="movie format"):
        R.render_path(files.pvd, tmp_path / "x.avi2", size=(100, 100), layout="none", frames=[0])


# ----------------------------------------------------------------------------- trace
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


# ----------------------------------------------------------------------------- command line


def test_rerender_without_the_simulation(exported, tmp_path):
    """A path written once is re-rendered from its files alone, in a fresh process."""
    _, files = exported
    code = (
        "import sys\nfrom intercalate.render import render_path\n"
        "f = render_path(sys.argv[1], sys.argv[2], size=(160, 90), layout='right', "
        "cmap='plasma', color_by='area')\nprint(len(f))\n"
    )
    cp = subprocess.run(
        [sys.executable, "-c", code, files.pvd, str(tmp_path / "r.gif")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert cp.returncode == 0, cp.stderr
    assert int(cp.stdout.split()[-1]) == len(files.snapshots)
    assert Path(tmp_path / "r.gif").stat().st_size > 1000


def test_one_colour_range_for_every_frame_of_a_path(tmp_path):
    from render_conftest_helpers import t1_path

    from intercalate import io as tio
    from intercalate.render.movie import global_clim

    model, _, res = t1_path()
    series = tio.read_path(tio.write_path(tmp_path / "p.pvd", res, model).pvd)
    lo, hi = global_clim(series, "shape_index")
    per = [
        (float(s.cell_values("shape_index").min()), float(s.cell_values("shape_index").max()))
        for s in series
    ]
    assert lo == min(a for a, _ in per) and hi == max(b for _, b in per)
    assert any(a > lo or b < hi for a, b in per)  # a frame's own range would differ
    assert global_clim(series, "role") is None

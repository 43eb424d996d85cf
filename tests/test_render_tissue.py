"""Off-screen rendering of tissues (``intercalate.render.tissue``): clipping, PNGs, the
reference images. The package, the backend, movies and the trace have their own files
(test_render.py, test_render_*.py).

Every test renders for real (EGL, else OSMesa); none is skipped on a machine without the
libraries: CI must have them (`.ci/system-deps.sh`).
"""

from __future__ import annotations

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
from intercalate.render.tissue import clip_polygon, clip_segments, periodic_polygons

SMALL = (200, 160)


def assert_not_blank(img):
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.std() > 20
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20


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

"""intercalate.render.movie: GIF/MP4 of a path (from its files or straight from a result), one
colour range for every frame."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from render_conftest_helpers import t1_path

from intercalate import render as R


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


@pytest.mark.parametrize(
    ("layout", "tissue", "trace"),
    [
        ("right", (168, 100), (132, 100)),
        ("below", (300, 66), (300, 34)),
        ("none", (300, 100), None),
    ],
)
def test_frame_layout_splits_the_frame_without_losing_pixels(layout, tissue, trace):
    from intercalate.render.movie import frame_layout

    assert frame_layout((300, 100), layout) == (tissue, trace)  # 0.56 of the width, 0.66 of h
    assert frame_layout((300.0, 100.0), layout) == (tissue, trace)


def test_unknown_layout_names_the_choices():
    from intercalate.render.movie import frame_layout

    with pytest.raises(ValueError, match="layout must be one of right, below, none, got 'left'"):
        frame_layout((10, 10), "left")


def test_write_movie_gif_round_trip_and_unknown_format(tmp_path):
    import imageio.v2 as iio

    from intercalate.render.movie import write_movie

    rng = np.random.default_rng(0)
    frames = [np.full((24, 32, 3), v, dtype=np.uint8) for v in (0, 128, 255)]
    frames[1][5:10, 5:10] = rng.integers(0, 255, (5, 5, 3), dtype=np.uint8)
    p = write_movie(tmp_path / "sub" / "m.gif", iter(frames), fps=4)
    assert p == str(tmp_path / "sub" / "m.gif")
    back = iio.mimread(p)
    assert len(back) == 3 and all(f.shape[:2] == (24, 32) for f in back)
    assert back[0][..., :3].max() == 0 and back[2][..., :3].min() == 255
    with pytest.raises(ValueError, match=r"unknown movie format '\.avi'"):
        write_movie(tmp_path / "m.avi", frames)

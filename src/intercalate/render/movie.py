"""A T1 path to a GIF or MP4: each frame is the tissue (pyvista) beside or above the energy
trace (matplotlib) with a marker moving along it.

The frames are drawn from the exported series (``.pvd`` + ``.vtu`` + energy CSV written by
:func:`intercalate.io.write_path`), so a path is re-rendered with other colours, sizes or
formats without simulating it again. A ``T1Result`` passed in is exported first (to a
temporary folder, or to ``export_to``) and rendered from there.

GIFs are written with Pillow (through imageio), MP4s with imageio-ffmpeg (H.264, yuv420p;
frame sizes are padded to even numbers, which H.264 needs).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import io as tio
from .tissue import Style, TissueScene, save_png
from .trace import TracePanel

if TYPE_CHECKING:
    from ..energy import VertexModel
    from ..transition import T1Result

__all__ = ["render_path", "PathFrames", "frame_layout", "global_clim", "write_movie", "LAYOUTS"]

LAYOUTS = ("right", "below", "none")
DEFAULT_SIZES = {"right": (960, 540), "below": (600, 840), "none": (600, 600)}


def frame_layout(
    size: Sequence[int], layout: str
) -> tuple[tuple[int, int], tuple[int, int] | None]:
    """Sizes of the tissue and trace panels inside a frame of ``size``."""
    w, h = int(size[0]), int(size[1])
    if layout == "right":
        tw = int(round(w * 0.56))
        return (tw, h), (w - tw, h)
    if layout == "below":
        th = int(round(h * 0.66))
        return (w, th), (w, h - th)
    if layout == "none":
        return (w, h), None
    raise ValueError(f"layout must be one of {', '.join(LAYOUTS)}, got {layout!r}")


def _as_series(source, model=None, export_to=None, time="length"):
    if isinstance(source, tio.PathSeries):
        return source, None
    if isinstance(source, (str, os.PathLike)):
        return tio.read_path(source), None
    if hasattr(source, "states") and hasattr(source, "lengths"):
        tmp = None
        if export_to is None:
            tmp = tempfile.TemporaryDirectory(prefix="intercalate-path-")
            export_to = tmp.name
        files = tio.write_path(
            export_to
            if os.fspath(export_to).endswith(".pvd")
            else os.path.join(export_to, "t1.pvd"),
            source,
            model,
            time=time,
        )
        return tio.read_path(files.pvd), tmp
    raise TypeError(
        f"cannot render a path from a {type(source).__name__}: give a .pvd, a "
        "PathSeries or a T1Result"
    )


def global_clim(series: tio.PathSeries, color_by: str | None) -> tuple[float, float] | None:
    """The colour range of ``color_by`` over every snapshot of a path (None if constant or
    categorical): one range for all frames, so that colours compare across them."""
    if not color_by or color_by in ("role", "cell_id"):
        return None
    lo, hi = np.inf, -np.inf
    for s in series:
        v = np.asarray(s.cell_values(color_by), dtype=float)
        if v.ndim > 1:
            v = np.linalg.norm(v, axis=1)
        lo, hi = min(lo, float(v.min())), max(hi, float(v.max()))
    return (lo, hi) if np.isfinite(lo) and hi > lo else None


class PathFrames:
    """Composed frames of a path, one at a time (keeps the plotter and figure open).

    Parameters
    ----------
    series : PathSeries
    size : (width, height) of the whole frame
    layout : "right", "below" or "none" (tissue only)
    **style : fields of :class:`~intercalate.render.tissue.Style` (color_by, cmap, clim ...)
    """

    def __init__(self, series, size=None, layout: str = "right", *, backend=None, **style):
        self.series = series
        self.layout = layout
        size = size or DEFAULT_SIZES.get(layout, (960, 540))
        w, h = int(size[0]), int(size[1])
        self.size = (w + (w % 2), h + (h % 2))
        tsize, psize = frame_layout(self.size, layout)
        st = Style(**style)
        if st.clim is None:
            st = replace(st, clim=global_clim(series, st.color_by))
        self.style = replace(st, size=tsize)
        self.scene = TissueScene(tsize, backend=backend)
        self.panel = TracePanel(series.energy_trace(), psize) if psize else None

    def __len__(self) -> int:
        return len(self.series)

    def frame(self, i: int) -> np.ndarray:
        """Frame ``i`` as an RGB image (height, width, 3)."""
        snap = self.series.snapshot(i)
        st = self.style
        if st.title is None and self.panel is None:
            ell = snap.signed_length
            st = replace(st, title=None if ell is None else f"l = {ell:+.3f}")
        tis = self.scene.draw(snap, st)
        if self.panel is None:
            out = tis
        elif self.layout == "right":
            out = np.concatenate([tis, self.panel.image(i)], axis=1)
        else:
            out = np.concatenate([tis, self.panel.image(i)], axis=0)
        w, h = self.size
        if out.shape[:2] != (h, w):
            pad = np.full((h, w, 3), 255, dtype=np.uint8)
            pad[: out.shape[0], : out.shape[1]] = out[:h, :w]
            out = pad
        return out

    def __iter__(self):
        return (self.frame(i) for i in range(len(self)))

    def close(self) -> None:
        """Close the tissue plotter (also on leaving a ``with`` block)."""
        self.scene.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def write_movie(
    path: str | os.PathLike[str], frames: Iterable[np.ndarray], fps: float = 8.0, *, loop: int = 0
) -> str:
    """Write RGB frames (an iterable of (h, w, 3) uint8) to ``.gif`` or ``.mp4``."""
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    try:
        import imageio.v2 as iio
    except ImportError as exc:  # pragma: no cover - a dependency of the movie extra
        raise RuntimeError(
            "writing movies needs imageio: pip install 'intercalate[movie]'"
        ) from exc
    if ext == ".gif":
        frames = list(frames)
        iio.mimwrite(path, frames, format="GIF", duration=1000.0 / fps, loop=loop)
    elif ext in (".mp4", ".m4v", ".mov", ".mkv", ".webm"):
        try:
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()
        except (ImportError, RuntimeError) as exc:
            raise RuntimeError(
                "writing MP4 needs imageio-ffmpeg (it ships an ffmpeg binary): "
                "pip install imageio-ffmpeg, or pip install 'intercalate[movie]'"
            ) from exc
        codec = {".webm": "libvpx-vp9"}.get(ext, "libx264")
        writer = iio.get_writer(
            path,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec=codec,
            pixelformat="yuv420p",
            macro_block_size=2,
            quality=8,
            ffmpeg_log_level="error",
        )
        try:
            for f in frames:
                writer.append_data(f)
        finally:
            writer.close()
    else:
        raise ValueError(f"unknown movie format {ext!r}: use .gif or .mp4")
    return path


def render_path(
    source: str | os.PathLike[str] | tio.PathSeries | T1Result,
    path: str | os.PathLike[str] | None = None,
    *,
    fps: float = 8.0,
    size: tuple[int, int] | None = None,
    layout: str = "right",
    model: VertexModel | None = None,
    export_to: str | os.PathLike[str] | None = None,
    frames_dir: str | os.PathLike[str] | None = None,
    frames: Iterable[int] | None = None,
    backend: str | None = None,
    **style: Any,
) -> list[np.ndarray]:
    """Render a T1 path to a GIF or MP4 (and/or PNG frames).

    Parameters
    ----------
    source : str, PathLike, PathSeries or T1Result
        The ``.pvd`` of an exported path (re-rendered without simulating), or a result
        (exported first, to ``export_to`` or a temporary folder; ``model`` adds energies).
    path : str or PathLike, optional
        ``.gif`` or ``.mp4``.
    fps : float, default 8
        Frame rate.
    size : (width, height), optional
        The whole frame (default 960 x 540 for ``layout="right"``, 600 x 840 ``"below"``).
    layout : {"right", "below", "none"}
        Where the energy trace goes (``"none"``: the tissue alone).
    frames_dir : str, optional
        Also write every frame as ``frame_0000.png`` there.
    frames : sequence of int, optional
        Only these snapshots (default all).
    **style
        :class:`~intercalate.render.tissue.Style` fields: ``color_by``, ``cmap``, ``clim``,
        ``periodic``, ``labels`` ... The colour limits default to the range over the whole
        path, so colours mean the same in every frame.

    Returns
    -------
    list of ndarray
        The frames.
    """
    series, tmp = _as_series(source, model, export_to)
    try:
        idx = list(range(len(series))) if frames is None else [int(i) for i in frames]
        with PathFrames(series, size, layout, backend=backend, **style) as pf:
            images = [pf.frame(i) for i in idx]
        if frames_dir is not None:
            for k, im in enumerate(images):
                save_png(os.path.join(os.fspath(frames_dir), f"frame_{k:04d}.png"), im)
        if path is not None:
            write_movie(path, images, fps)
        return images
    finally:
        if tmp is not None:
            tmp.cleanup()

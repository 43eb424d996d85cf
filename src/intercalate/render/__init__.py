"""Off-screen rendering of tissues and T1 paths (pyvista + matplotlib), from exported files.

* :func:`render_tissue` -- a tissue or snapshot (``.vtu``) to PNG, coloured by a cell
  quantity, with the box, the transition's four cells and the shrinking edge;
* :func:`render_path` -- a path (``.pvd`` series, or a ``T1Result`` exported first) to GIF or
  MP4, the energy trace beside or below with a moving marker;
* :func:`plot_energy_trace` -- the Fig. 1-style energy trace (matplotlib);
* :func:`ensure_offscreen` -- the off-screen set-up (EGL, else OSMesa), probed safely.

The renderer reads what :mod:`intercalate.io` wrote and never the other way round. The
command line (``intercalate render``) is :mod:`intercalate.cli.render`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import os

    import numpy as np

    from ..io import PathSeries

# Everything is imported on first use, so that `import intercalate.render` stays cheap and
# the backend check does not import its own module twice.
_LAZY = {
    "RenderBackendError": "backend",
    "ensure_offscreen": "backend",
    "PathFrames": "movie",
    "render_path": "movie",
    "write_movie": "movie",
    "Style": "tissue",
    "TissueScene": "tissue",
    "render_tissue": "tissue",
    "save_png": "tissue",
    "TracePanel": "trace",
    "plot_energy_trace": "trace",
}


def __getattr__(name):
    mod = _LAZY.get(name)
    if mod is None:
        if name in ("backend", "movie", "tissue", "trace"):
            return importlib.import_module(f"{__name__}.{name}")
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{mod}"), name)


__all__ = [
    "render_tissue",
    "render_path",
    "render_frame",
    "plot_energy_trace",
    "TissueScene",
    "PathFrames",
    "TracePanel",
    "Style",
    "write_movie",
    "save_png",
    "ensure_offscreen",
    "RenderBackendError",
]

MOVIE_EXTS = (".gif", ".mp4", ".m4v", ".mov", ".mkv", ".webm")
FIGURE_EXTS = (".pdf", ".svg", ".eps")


def render_frame(
    source: str | os.PathLike[str] | PathSeries,
    index: int | None = None,
    path: str | os.PathLike[str] | None = None,
    *,
    size: tuple[int, int] | None = None,
    layout: str = "right",
    backend: str | None = None,
    **style: Any,
) -> np.ndarray:
    """One composed frame (tissue + trace with its marker) of an exported path.

    ``index`` defaults to the barrier's snapshot. Returns the RGB image.
    """
    from .. import io as tio
    from .movie import PathFrames
    from .tissue import save_png

    series = source if isinstance(source, tio.PathSeries) else tio.read_path(source)
    if index is None:
        index = series.energy_trace().barrier_index
    with PathFrames(series, size, layout, backend=backend, **style) as pf:
        img = pf.frame(index)
    if path is not None:
        save_png(path, img)
    return img

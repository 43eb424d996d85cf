"""Shared set-up of the io and render tests (not a conftest: import it from the test files).

* :func:`t1_path` -- the relaxed 64-cell tissue and a short T1 path on it (K=4), built once
  per process;
* :func:`same_tissue` -- two tissues have the same cells, box and (exactly or to 1e-12)
  vertices;
* the image-regression scenes: small tissues stored as ``.vtu`` next to their reference PNGs
  in ``tests/reference_images/``, rendered at 200 x 200. The tissues are files, so the
  references do not move when the physics (generator, minimiser) changes;
* :func:`image_error` -- pyvista's image comparison (``compare_images``, VTK's
  ``vtkImageDifference``: the summed error of the pixels that differ by more than a
  threshold, tolerant to one-pixel shifts) and the plain mean absolute difference.

Regenerate the references with ``python tests/regenerate_references.py`` (see
docs/guide/render.md).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REFERENCE_DIR = HERE / "reference_images"
REFERENCE_SIZE = (200, 200)
#: pyvista's ``compare_images`` error above which a render no longer matches its reference
#: (pytest-pyvista's default failure threshold is 500).
REFERENCE_TOLERANCE = 500.0
#: mean absolute difference per channel (0-255) allowed as well.
REFERENCE_MEAN_TOLERANCE = 6.0


@functools.lru_cache(maxsize=1)
def t1_path(K: int = 4):
    """``(model, relaxed tissue, T1Result)`` of edge 0 of the 64-cell, seed-1 tissue."""
    from intercalate.energy import VertexModel
    from intercalate.generate import voronoi_tissue
    from intercalate.minimize import Minimizer
    from intercalate.transition import T1Path

    model = VertexModel(kappa=1.0, p0=3.722)
    relaxed = Minimizer(model).relax(voronoi_tissue(64, seed=1)).tissue
    res = T1Path(model, K=K).run(relaxed, 0)
    return model, relaxed, res


def same_tissue(a, b, *, exact=True):
    assert a.n_cells == b.n_cells
    assert a.n_vertices == b.n_vertices
    for ca, cb in zip(a.cells, b.cells, strict=True):
        np.testing.assert_array_equal(ca, cb)
    np.testing.assert_array_equal(a.box, b.box)
    if exact:
        np.testing.assert_array_equal(a.vertices, b.vertices)
    else:
        np.testing.assert_allclose(a.vertices, b.vertices, atol=1e-12)


def _roles_of_edge(tissue, k: int = 0) -> dict:
    from intercalate.topology import t1_roles

    a, b = (int(v) for v in tissue.edges[k])
    return t1_roles(tissue.cells, a, b)


def make_reference_tissues(directory: Path = REFERENCE_DIR) -> dict:
    """Write the scenes' input tissues (``.vtu``) into ``directory``; returns name -> path."""
    from intercalate import io
    from intercalate.energy import VertexModel
    from intercalate.generate import honeycomb, voronoi_tissue

    directory.mkdir(parents=True, exist_ok=True)
    model = VertexModel(kappa=1.0, p0=3.722)
    v = voronoi_tissue(16, seed=3)
    h = honeycomb(4, 4)
    out = {}
    out["voronoi16"] = io.write(
        directory / "voronoi16.vtu",
        v,
        model=model,
        roles=_roles_of_edge(v, 0),
        field_data={"signed_length": np.array([-0.3])},
    )
    out["honeycomb16"] = io.write(
        directory / "honeycomb16.vtu",
        h,
        model=model,
        roles=_roles_of_edge(h, 0),
        field_data={"signed_length": np.array([-0.3])},
    )
    return {k: Path(p) for k, p in out.items()}


#: name -> (input tissue, style keywords)
SCENES = {
    "voronoi16_shape_index": ("voronoi16", {"color_by": "shape_index"}),
    "voronoi16_neighbours_whole": (
        "voronoi16",
        {"color_by": "neighbour_count", "cmap": "coolwarm", "periodic": False},
    ),
    "honeycomb16_role": ("honeycomb16", {"color_by": "role", "scalar_bar": False}),
}


def render_scene(name: str, directory: Path = REFERENCE_DIR) -> np.ndarray:
    from intercalate.render import render_tissue

    src, style = SCENES[name]
    return render_tissue(directory / f"{src}.vtu", size=REFERENCE_SIZE, **style)


def reference_path(name: str, directory: Path = REFERENCE_DIR) -> Path:
    return directory / f"{name}.png"


def read_png(path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(os.fspath(path)).convert("RGB"))


def image_error(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """``(pyvista compare_images error, mean absolute difference)`` of two RGB images."""
    import pyvista as pv

    if a.shape != b.shape:
        return float("inf"), float("inf")
    err = float(pv.compare_images(np.ascontiguousarray(a), np.ascontiguousarray(b)))
    mad = float(np.mean(np.abs(a.astype(float) - b.astype(float))))
    return err, mad

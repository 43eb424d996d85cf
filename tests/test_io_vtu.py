"""intercalate.io.vtu: tissue -> .vtu -> tissue, exactly; array types as ParaView reads them."""

from __future__ import annotations

import re
from pathlib import Path

import meshio
import numpy as np
import pytest
import pyvista as pv
from render_conftest_helpers import same_tissue, t1_path

from intercalate import io
from intercalate.energy import VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.io import vtu

MODEL = VertexModel(kappa=1.0, p0=3.722)


@pytest.mark.parametrize(
    "make",
    [
        lambda: voronoi_tissue(64, seed=1),
        lambda: voronoi_tissue(100, seed=7, method="poisson"),
        lambda: voronoi_tissue(256, seed=3),
        lambda: honeycomb(4, 6),
    ],
    ids=["voronoi64", "poisson100", "voronoi256", "honeycomb"],
)
def test_vtu_round_trip_is_exact(tmp_path, make):
    t = make()
    p = io.write(tmp_path / "t.vtu", t, model=MODEL)
    r = io.read(p)
    same_tissue(t, r)
    assert abs(MODEL.energy(r) - MODEL.energy(t)) <= 1e-12
    r.check()


def test_relaxed_tissue_and_path_states_round_trip(tmp_path):
    model, relaxed, res = t1_path()
    r = io.read(io.write(tmp_path / "relaxed.vtu", relaxed, model=model))
    same_tissue(relaxed, r)
    assert model.energy(r) == pytest.approx(model.energy(relaxed), abs=1e-12)
    # the four-fold state (a merged vertex) too
    four = res.tissue(res.flip_index)
    r = io.read(io.write(tmp_path / "four.vtu", four, model=model, roles=res.roles))
    same_tissue(four, r)
    assert model.energy(r) == pytest.approx(res.energies[res.flip_index], abs=1e-12)


def test_cells_crossing_the_box_are_written_whole(tmp_path):
    t = voronoi_tissue(64, seed=2)
    m = meshio.read(io.write(tmp_path / "t.vtu", t))
    areas = []
    for block in m.cells:
        for row in block.data:
            xy = m.points[row, :2]
            x, y = xy[:, 0], xy[:, 1]
            areas.append(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))
    # every written polygon, taken as it is (no wrapping), has its cell's area
    np.testing.assert_allclose(areas, t.areas(), rtol=1e-12)
    assert np.any(m.points[:, :2] < 0) or np.any(m.points[:, :2] >= t.box)


def test_mixed_polygon_sizes_keep_cell_order(tmp_path):
    t = voronoi_tissue(64, seed=5)
    sizes = t.neighbour_counts()
    assert len(np.unique(sizes)) >= 3
    p = io.write(tmp_path / "t.vtu", t)
    m = meshio.read(p)
    # meshio keeps one block per run of equal sizes, in order
    got = np.concatenate([np.full(len(b.data), b.data.shape[1]) for b in m.cells])
    np.testing.assert_array_equal(got, sizes)
    # a code that regroups the cells into one block per size: cell_id restores the order
    by_size = {}
    for b, cid in zip(m.cells, m.cell_data["cell_id"], strict=True):
        by_size.setdefault(b.data.shape[1], []).append((b.data, cid))
    blocks, cids = [], []
    for n in sorted(by_size, reverse=True):
        blocks.append(meshio.CellBlock("polygon", np.concatenate([d for d, _ in by_size[n]])))
        cids.append(np.concatenate([c for _, c in by_size[n]]))
    regrouped = meshio.Mesh(m.points, blocks, point_data=m.point_data, cell_data={"cell_id": cids})
    meshio.write(tmp_path / "regrouped.vtu", regrouped)  # meshio drops the box...
    r = io.read(tmp_path / "regrouped.vtu", box=t.box)  # ...so it is given here
    same_tissue(t, r)


def test_integer_arrays_are_int64_and_paraview_reads_the_file(tmp_path):
    t = voronoi_tissue(36, seed=4)
    p = io.write(tmp_path / "t.vtu", t, model=MODEL, roles={"E1": 0, "E2": 1, "S1": 2, "S2": 3})
    text = Path(p).read_text(errors="replace")
    types = set(re.findall(r'type="(U?Int\d+)"', text))
    assert types <= {"Int64", "UInt8"}, types
    assert "Int32" not in types
    g = pv.read(p)  # VTK's own XML reader, as ParaView uses
    assert g.n_cells == t.n_cells
    np.testing.assert_array_equal(np.asarray(g.field_data["box"]), [t.box])  # one 2-tuple
    for name in ("cell_id", "neighbour_count", "role"):
        assert g.cell_data[name].dtype == np.int64
    for name in ("vertex_id", "coordination"):
        assert g.point_data[name].dtype == np.int64
    assert g.point_data["force"].shape == (g.n_points, 3)
    np.testing.assert_allclose(g.cell_data["area"], t.areas(), rtol=1e-14)


def test_read_without_vertex_ids_merges_points(tmp_path):
    t = voronoi_tissue(64, seed=6)
    m = io.to_meshio(t, model=MODEL)
    plain = meshio.Mesh(m.points, m.cells, field_data={"box": t.box})
    vtu.write_mesh(tmp_path / "plain.vtu", plain)
    r = io.read(tmp_path / "plain.vtu")
    assert r.n_vertices == t.n_vertices and r.n_cells == t.n_cells
    np.testing.assert_allclose(r.areas(), t.areas(), rtol=1e-12)
    assert MODEL.energy(r) == pytest.approx(MODEL.energy(t), abs=1e-12)
    r.check()

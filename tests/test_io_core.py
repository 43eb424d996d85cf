"""intercalate.io.core: the meshio mesh of a tissue (its arrays), and reading any polygon mesh
back into a periodic tissue, with clear errors for what is not a tiling."""

from __future__ import annotations

import meshio
import numpy as np
import pytest

from intercalate import io
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.io import vtu

MODEL = VertexModel(kappa=1.0, p0=3.722)


def test_arrays_written(tmp_path):
    t = voronoi_tissue(36, seed=4)
    a0 = np.linspace(0.9, 1.1, t.n_cells)
    model = VertexModel(kappa=0.5, p0=3.8, a0=a0)
    roles = {"E1": 3, "E2": 5, "S1": 7, "S2": 11}
    s = io.read_snapshot(
        io.write(
            tmp_path / "t.vtu",
            t,
            model=model,
            roles=roles,
            cell_data={"extra": np.arange(t.n_cells) * 2.0},
        )
    )
    cd, pd, fd = s.cell_data, s.point_data, s.field_data
    np.testing.assert_allclose(cd["area"], t.areas(), rtol=1e-14)
    np.testing.assert_allclose(cd["perimeter"], t.perimeters(), rtol=1e-14)
    np.testing.assert_allclose(cd["shape_index"], t.shape_indices(), rtol=1e-14)
    np.testing.assert_array_equal(cd["neighbour_count"], t.neighbour_counts())
    np.testing.assert_allclose(cd["cell_energy"], model.cell_energies(t), rtol=1e-13, atol=1e-15)
    assert "energy" not in cd  # a per-cell total, named as such
    np.testing.assert_array_equal(cd["preferred_area"], a0)
    np.testing.assert_array_equal(cd["extra"], np.arange(t.n_cells) * 2.0)
    expect = np.zeros(t.n_cells, dtype=np.int64)
    for name, c in roles.items():
        expect[c] = io.ROLE_CODES[name]
    np.testing.assert_array_equal(cd["role"], expect)
    assert s.roles == roles
    np.testing.assert_allclose(pd["force"][:, :2], model.forces(t), rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(pd["coordination"], t.vertex_degrees())
    np.testing.assert_array_equal(pd["vertex_id"], np.arange(t.n_vertices))
    assert fd["box"].shape == (1, 2)  # one (Lx, Ly) tuple
    np.testing.assert_array_equal(fd["box"][0], t.box)
    assert fd["kappa"][0] == 0.5 and fd["p0"][0] == 3.8
    assert fd["energy_total"][0] == pytest.approx(model.energy(t), rel=1e-13)


@pytest.mark.parametrize("ext", ["obj", "ply", "vtk"])
def test_other_meshio_formats_with_a_box(tmp_path, ext):
    t = voronoi_tissue(36, seed=8)
    p = io.write(tmp_path / f"t.{ext}", t, model=MODEL)
    with pytest.raises(io.TilingError, match="box"):
        io.read(p)
    r = io.read(p, box=t.box)
    assert r.n_cells == t.n_cells and r.n_vertices == t.n_vertices
    assert MODEL.energy(r) == pytest.approx(MODEL.energy(t), abs=1e-10)


def test_clockwise_polygons_are_turned(tmp_path):
    t = voronoi_tissue(25, seed=9)
    m = io.to_meshio(t)
    flipped = meshio.Mesh(
        m.points,
        [meshio.CellBlock("polygon", b.data[:, ::-1]) for b in m.cells],
        field_data={"box": t.box},
    )
    vtu.write_mesh(tmp_path / "cw.vtu", flipped)
    r = io.read(tmp_path / "cw.vtu")
    np.testing.assert_allclose(r.areas(), t.areas(), rtol=1e-12)
    with pytest.raises(io.TilingError, match="non-positive area"):
        io.read(tmp_path / "cw.vtu", orient=False)


def test_invalid_tilings_give_clear_errors(tmp_path):
    t = voronoi_tissue(25, seed=9)
    m = io.to_meshio(t)
    # a missing cell: a hole in the tiling
    keep = meshio.Mesh(
        m.points,
        [meshio.CellBlock("polygon", m.cells[0].data[1:])] + list(m.cells[1:]),
        field_data={"box": t.box},
    )
    vtu.write_mesh(tmp_path / "hole.vtu", keep)
    with pytest.raises(ValueError, match=r"hole\.vtu: not a valid periodic tiling"):
        io.read(tmp_path / "hole.vtu")
    # the wrong box
    vtu.write_mesh(
        tmp_path / "box.vtu", meshio.Mesh(m.points, m.cells, field_data={"box": t.box * 1.5})
    )
    with pytest.raises(io.TilingError, match="not a valid periodic tiling"):
        io.read(tmp_path / "box.vtu")
    # no box at all
    meshio.write(tmp_path / "nobox.vtu", meshio.Mesh(m.points, m.cells))
    with pytest.raises(io.TilingError, match="no 'box' field data"):
        io.read(tmp_path / "nobox.vtu")
    # not polygons
    tet = meshio.Mesh(
        np.random.default_rng(0).random((4, 3)),
        [("tetra", [[0, 1, 2, 3]])],
        field_data={"box": np.array([1.0, 1.0])},
    )
    vtu.write_mesh(tmp_path / "tet.vtu", tet)
    with pytest.raises(io.TilingError, match="tetra.*not a polygon"):
        io.read(tmp_path / "tet.vtu")
    # vertex ids that disagree with the coordinates
    moved = m.points.copy()
    moved[0, 0] += 0.25
    vtu.write_mesh(
        tmp_path / "moved.vtu",
        meshio.Mesh(moved, m.cells, point_data=m.point_data, field_data={"box": t.box}),
    )
    with pytest.raises(io.TilingError, match="vertex_id"):
        io.read(tmp_path / "moved.vtu")
    # not a file / not a mesh
    with pytest.raises(FileNotFoundError):
        io.read(tmp_path / "missing.vtu")
    (tmp_path / "junk.vtu").write_text("not xml")
    with pytest.raises(io.TilingError, match="junk.vtu"):
        io.read(tmp_path / "junk.vtu")
    with pytest.raises(ValueError, match="read_path"):
        io.read(tmp_path / "x.pvd")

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


def test_role_array_codes_the_four_cells_and_ignores_the_rest():
    from intercalate.io.core import ROLE_CODES, ROLE_NAMES, role_array

    got = role_array(6, {"E1": 4, "E2": 0, "S1": 2, "S2": None, "other": 5, "X": 1})
    assert got.dtype == np.int64
    np.testing.assert_array_equal(got, [2, 0, 3, 0, 1, 0])
    np.testing.assert_array_equal(role_array(3, None), [0, 0, 0])
    np.testing.assert_array_equal(role_array(3, {"E1": 3, "E2": -1}), [0, 0, 0])  # out of range
    assert {ROLE_NAMES[c] for c in ROLE_CODES.values()} == set(ROLE_CODES)


def test_snapshot_scalars_roles_and_cell_values():
    t = voronoi_tissue(16, seed=3)
    s = io.Snapshot(
        t,
        cell_data={"extra": np.arange(16.0)},
        field_data={"step": np.array([3.0]), "signed_length": np.array([-0.25]),
                    "t1_roles": np.array([[5, 6, 7, 8]]), "empty": np.array([])},
        source="x.vtu",
    )  # fmt: skip
    assert s.step == 3 and type(s.step) is int and s.signed_length == -0.25
    assert s.scalar("empty", "d") == "d" and s.scalar("missing") is None
    assert s.roles == {"E1": 5, "E2": 6, "S1": 7, "S2": 8}
    np.testing.assert_array_equal(s.cell_values("extra"), np.arange(16.0))
    np.testing.assert_allclose(s.cell_values("area"), t.areas())
    np.testing.assert_array_equal(s.cell_values("cell_id"), np.arange(16))
    np.testing.assert_allclose(s.cell_values("energy", model=MODEL), MODEL.cell_energies(t))
    assert s.cell_values("role")[[5, 6, 7, 8]].tolist() == [1, 2, 3, 4]
    with pytest.raises(KeyError, match=r"x\.vtu: no cell quantity 'pressure'; available: area"):
        s.cell_values("pressure")
    with pytest.raises(KeyError, match="'energy'"):
        s.cell_values("energy")  # no array and no model
    assert io.Snapshot(t, field_data={"t1_roles": np.array([1, 2])}).roles is None


def test_frame_centre_is_the_midpoint_of_the_shared_edge_and_centred_points_put_it_mid_box():
    from intercalate.io.core import centred_points, frame_centre

    t = voronoi_tissue(25, seed=9)
    u, v = (int(i) for i in t.edges[0])
    shared = [c for c in range(t.n_cells) if u in t.cells[c] and v in t.cells[c]]
    assert len(shared) == 2  # the two cells on either side of edge 0
    roles = {"E1": shared[0], "E2": shared[1]}  # frame_centre needs two cells sharing an edge
    mid = frame_centre(t, roles)
    d = t.vertices[v] - t.vertices[u]
    d -= np.round(d / t.box) * t.box
    expect = np.mod(t.vertices[u] + d / 2, t.box)
    np.testing.assert_allclose(mid, expect, atol=1e-12)
    pts, cv, off = centred_points(t, mid)
    assert len(off) == t.n_cells + 1 and off[-1] == len(pts) == len(cv)
    cents = np.array([pts[off[i] : off[i + 1]].mean(axis=0) for i in range(t.n_cells)])
    assert np.all(cents >= 0) and np.all(cents < t.box)  # every centroid inside the window
    areas = [
        0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(np.roll(p[:, 0], -1), p[:, 1]))
        for p in (pts[off[i] : off[i + 1]] for i in range(t.n_cells))
    ]
    np.testing.assert_allclose(areas, t.areas(), rtol=1e-12)  # whole polygons
    # the shared edge's two cells lie around the box centre
    for c in shared:
        assert np.linalg.norm(cents[c] - t.box / 2) < 1.5

"""Export and import: tissue -> vtu -> tissue, path -> pvd (+ CSV) -> series, other formats."""

from __future__ import annotations

import ast
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest
import pyvista as pv
from render_conftest_helpers import t1_path

from intercalate import io
from intercalate.energy import VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.io import csv as trace_csv
from intercalate.io import pvd, vtu
from intercalate.minimize import Minimizer
from intercalate.transition import T1Path

SRC = Path(__file__).resolve().parents[1] / "src" / "intercalate"
MODEL = VertexModel(kappa=1.0, p0=3.722)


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


@pytest.fixture(scope="module")
def path_files(tmp_path_factory):
    model, _, res = t1_path()
    out = tmp_path_factory.mktemp("path")
    files = io.write_path(out / "t1.pvd", res, model)
    return model, res, files


# ----------------------------------------------------------------------------- tissues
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


# ----------------------------------------------------------------------------- paths
def test_pvd_is_read_by_pyvista_with_steps_and_times(path_files):
    _, res, files = path_files
    reader = pv.get_reader(files.pvd)
    assert reader.number_time_points == len(res.states)
    np.testing.assert_allclose(reader.time_values, res.lengths, rtol=0, atol=1e-15)
    for i in (0, res.flip_index, len(res.states) - 1):
        reader.set_active_time_value(reader.time_values[i])
        mesh = reader.read()[0]
        assert mesh.n_cells == 64
        assert int(mesh.field_data["step"][0]) == i
        assert float(mesh.field_data["TimeValue"][0]) == pytest.approx(res.lengths[i])


def test_path_series_round_trip(path_files):
    model, res, files = path_files
    series = io.read_path(files.pvd)
    assert len(series) == len(res.states)
    np.testing.assert_array_equal(series.times, res.lengths)
    for i, snap in enumerate(series):
        same_tissue(res.tissue(i), snap.tissue)
        assert model.energy(snap.tissue) == pytest.approx(res.energies[i], abs=1e-12)
        assert snap.roles == res.roles
        assert snap.step == i
        assert snap.signed_length == res.lengths[i]
    tr = series.trace
    assert tr is not None
    np.testing.assert_array_equal(tr.signed_length, res.lengths)
    np.testing.assert_array_equal(tr.energy, res.energies)
    assert tr.barrier == res.barrier and tr.barrier_length == res.barrier_length
    assert tr.flip_index == res.flip_index
    assert tr.phase[0] == "A" and tr.phase[res.flip_index] == "fourfold"
    assert tr.files[0] == Path(files.snapshots[0]).name
    final = io.read(files.final)
    assert model.energy(final) == pytest.approx(res.u_c, abs=1e-12)


def test_trace_without_csv_is_rebuilt_from_snapshots(path_files, tmp_path):
    model, res, files = path_files
    import shutil

    d = tmp_path / "copy"
    shutil.copytree(Path(files.pvd).parent, d)
    (d / "t1_energy.csv").unlink()
    series = io.read_path(d / "t1.pvd")
    assert series.trace is None
    tr = series.energy_trace()
    np.testing.assert_array_equal(tr.energy, res.energies)
    assert tr.barrier == res.barrier


def test_step_time_and_csv_round_trip(tmp_path):
    model, _, res = t1_path()
    files = io.write_path(tmp_path / "steps", res, model, time="step", final=False)
    assert files.final is None
    assert Path(files.pvd).name == "t1.pvd"
    times, _ = pvd.read_collection(files.pvd)
    np.testing.assert_array_equal(times, np.arange(len(res.states)))
    tr = trace_csv.read(files.csv)
    again = trace_csv.read(trace_csv.write(tmp_path / "again.csv", tr))
    np.testing.assert_array_equal(again.energy, tr.energy)
    np.testing.assert_array_equal(again.signed_length, tr.signed_length)
    assert again.summary == tr.summary
    header = Path(files.csv).read_text().splitlines()[0]
    assert header == "step,signed_length,energy,delta_energy,phase,file"
    with pytest.raises(ValueError, match="time must be"):
        io.write_path(tmp_path / "bad", res, model, time="seconds")


def test_pvd_xml_is_a_collection(path_files):
    _, res, files = path_files
    root = ET.parse(files.pvd).getroot()
    assert root.get("type") == "Collection"
    ds = root.findall("./Collection/DataSet")
    assert len(ds) == len(res.states)
    assert all((Path(files.pvd).parent / d.get("file")).exists() for d in ds)


# ----------------------------------------------------------------------------- command line


# ----------------------------------------------------------------------------- layering
PHYSICS = [
    "tissue.py",
    "energy.py",
    "minimize.py",
    "transition.py",
    "generate.py",
    "topology.py",
    "geometry.py",
]


def _imports(path: Path) -> set:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            out.add("." * node.level + mod)
            for a in node.names:
                out.add("." * node.level + (mod + "." if mod else "") + a.name)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_layering():
    for name in PHYSICS:
        imps = _imports(SRC / name)
        assert not any(
            re.search(r"(^|\.)(io|render)(\.|$)", i)
            for i in imps
            if i.startswith(".") or i.startswith("intercalate")
        ), (name, imps)
    for f in (SRC / "io").glob("*.py"):
        assert not any("render" in i for i in _imports(f)), f


def test_path_is_exported_centred_on_the_t1_edge(tmp_path):
    """Edge 0 of seed 1 crosses the periodic box: re-centred, its four cells are together."""
    model = VertexModel(kappa=1.0, p0=3.722)
    t = Minimizer(model).relax(voronoi_tissue(64, seed=1)).tissue
    res = T1Path(model, K=4).run(t, 0)
    box = t.box
    diameter = 2 * np.sqrt(1.0 / np.pi) * 1.5  # a generous cell diameter at area 1
    for frame in ("centred", "tiled"):
        files = io.write_path(tmp_path / frame / "t1.pvd", res, model, frame=frame)
        reader = pv.get_reader(files.pvd)
        for i in (0, res.flip_index, len(res.states) - 1):
            reader.set_active_time_value(reader.time_values[i])
            mesh = reader.read()[0]
            image = mesh.cell_data["image"] if frame == "tiled" else np.zeros(mesh.n_cells)
            cid = mesh.cell_data["cell_id"]
            names = mesh.cell_data["role_name"]
            cents = []
            for role in ("E1", "E2", "S1", "S2"):
                sel = np.flatnonzero((cid == res.roles[role]) & (image == 0))
                assert len(sel) == 1 and names[sel[0]] == role
                cell = mesh.extract_cells(sel)
                cents.append(np.asarray(cell.points)[:, :2].mean(axis=0))
            cents = np.array(cents)
            assert np.all(np.linalg.norm(cents - box / 2, axis=1) < diameter)  # all at the centre
            assert "signed length" in str(mesh.field_data["time_meaning"][0])
            assert mesh.field_data["box"].shape == (1, 2)
        series = io.read_path(files.pvd)  # the periodic tissue reads back bit for bit
        same_tissue(res.tissue(res.flip_index), series.tissue(res.flip_index))
    if frame == "tiled":
        assert mesh.n_cells == 9 * 64
    # the old placement draws this path in pieces: its cells are not all near one point
    files = io.write_path(tmp_path / "box" / "t1.pvd", res, model, frame="box")
    mesh = pv.read(files.snapshots[0])
    cid = mesh.cell_data["cell_id"]
    cents = np.array(
        [
            np.asarray(mesh.extract_cells(np.flatnonzero(cid == res.roles[r])).points)[:, :2].mean(
                0
            )
            for r in ("E1", "E2", "S1", "S2")
        ]
    )
    assert np.ptp(cents, axis=0).max() > box.max() / 2

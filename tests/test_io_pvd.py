"""intercalate.io.pvd: a T1 path -> .pvd collection (+ .vtu steps, CSV) -> series."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import pyvista as pv
from render_conftest_helpers import same_tissue, t1_path

from intercalate import io
from intercalate.energy import VertexModel
from intercalate.generate import voronoi_tissue
from intercalate.minimize import Minimizer
from intercalate.transition import T1Path


@pytest.fixture(scope="module")
def path_files(tmp_path_factory):
    model, _, res = t1_path()
    out = tmp_path_factory.mktemp("path")
    files = io.write_path(out / "t1.pvd", res, model)
    return model, res, files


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


def test_pvd_xml_is_a_collection(path_files):
    _, res, files = path_files
    root = ET.parse(files.pvd).getroot()
    assert root.get("type") == "Collection"
    ds = root.findall("./Collection/DataSet")
    assert len(ds) == len(res.states)
    assert all((Path(files.pvd).parent / d.get("file")).exists() for d in ds)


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

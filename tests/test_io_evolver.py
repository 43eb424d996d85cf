"""Surface Evolver datafiles (intercalate.io.evolver), checked without the Evolver binary.

The datafile must say what we mean (string model on the torus, the box as periods, every
vertex, edge with its wraps and cell attachments, facet), and the quantities it declares,
evaluated in Python with Evolver's formulas from the parsed file, must reproduce
``VertexModel.energy``. A dump written by Surface Evolver 2.70 itself is parsed too.
Checks that need the binary live in ``benchmarks/bench_evolver.py`` only.
"""

import re

import numpy as np
import pytest

from intercalate.energy import AreaElasticity, LineTension, PerimeterElasticity, VertexModel
from intercalate.generate import honeycomb, voronoi_tissue
from intercalate.geometry import HEXAGON_SHAPE_INDEX
from intercalate.io.evolver import (
    FIXED_EDGE,
    edge_torus_area,
    evolver_datafile,
    parse_datafile,
    read_evolver,
    write_evolver,
)
from intercalate.tissue import Tissue


def section(text, name):
    """The non-empty lines of a datafile section (up to the next blank line)."""
    lines = text.splitlines()
    i = lines.index(name)
    out = []
    for ln in lines[i + 1 :]:
        if not ln.strip():
            break
        out.append(ln)
    return out


@pytest.fixture(scope="module")
def random64():
    return voronoi_tissue(64, seed=3)


# ----------------------------------------------------------------------------- syntax
def test_datafile_layout_honeycomb():
    t = honeycomb(4, 4)
    text, lay = evolver_datafile(t, VertexModel(p0=3.6))
    head = text.splitlines()
    for kw in (
        "STRING",
        "SPACE_DIMENSION 2",
        "TORUS",
        "PERIODS",
        "VERTICES",
        "EDGES",
        "FACES",
        "READ",
    ):
        assert kw in head, kw
    i = head.index("PERIODS")
    assert head[i + 1] == f"{float(t.box[0])!r} 0" and head[i + 2] == f"0 {float(t.box[1])!r}"
    assert "PARAMETER kappa = 1.0" in head and "PARAMETER shape_p0 = 3.6" in head
    assert "PARAMETER pref_area = 1.0" in head
    # one area and one perimeter instance and one energy function per cell
    assert sum(ln.startswith("METHOD_INSTANCE cell_") for ln in head) == 2 * t.n_cells
    q = [ln for ln in head if ln.startswith("QUANTITY cell_")]
    assert len(q) == t.n_cells
    i = int(np.flatnonzero(lay.area_offset == 0)[0]) + 1
    assert q[i - 1] == (
        f"QUANTITY cell_{i}_energy ENERGY FUNCTION (cell_{i}_area.value - "
        f"pref_area)^2 + kappa*(cell_{i}_peri.value - shape_p0)^2"
    )
    assert "METHOD_INSTANCE cell_1_area METHOD edge_torus_area" in head
    assert "METHOD_INSTANCE cell_1_peri METHOD edge_length" in head
    verts = section(text, "VERTICES")
    edges = section(text, "EDGES")
    faces = section(text, "FACES")
    assert len(verts) == t.n_vertices and len(edges) == t.n_edges and len(faces) == t.n_cells
    pat = re.compile(
        r"^(\d+) (\d+) (\d+) ([*+-]) ([*+-]) tension 0 cell_(\d+)_area "
        r"cell_(\d+)_peri cell_(\d+)_area- cell_(\d+)_peri$"
    )
    for k, ln in enumerate(edges):
        m = pat.match(ln)
        assert m, ln
        g = [m.group(j) for j in range(1, 10)]
        assert int(g[0]) == k + 1
        assert (int(g[1]) - 1, int(g[2]) - 1) == tuple(t.edges[k])
        c0, c1 = t.edge_cells[k]
        assert (int(g[5]), int(g[6]), int(g[7]), int(g[8])) == (c0 + 1, c0 + 1, c1 + 1, c1 + 1)
    assert np.array_equal(lay.edge_id, np.arange(1, t.n_edges + 1))
    # every facet is a closed loop of signed edges, counter-clockwise like the cell
    d = parse_datafile(text)
    for f, c in zip(d.cells(), t.cells, strict=True):
        assert [v - 1 for v in f] == list(c)
    assert text.rstrip().endswith("READ")


def test_wrap_signs_give_the_tissue_edge_vectors(random64):
    text, lay = evolver_datafile(random64)
    d = parse_datafile(text)
    assert d.string and d.torus and d.space_dimension == 2
    np.testing.assert_allclose(d.box, random64.box, rtol=0, atol=0)
    ids, tail, head, w, vec = d.edge_geometry()
    assert ids == list(range(1, random64.n_edges + 1))
    np.testing.assert_allclose(vec, random64.edge_vectors(), atol=1e-12)
    assert np.any(w != 0), "a random tissue has edges across the box"
    assert np.array_equal(w, lay.wraps)
    # Evolver's convention: the head is x[v] + w * period
    np.testing.assert_allclose(
        head, random64.vertices[random64.edges[:, 1]] + lay.wraps * random64.box, atol=0
    )


def test_numbers_round_trip_exactly(random64):
    text, _ = evolver_datafile(random64)
    d = parse_datafile(text)
    x = np.array([d.vertices[k] for k in sorted(d.vertices)])
    assert np.array_equal(x, random64.vertices)


# ----------------------------------------------------------------------------- energy
@pytest.mark.parametrize("p0", [3.6, 3.722, HEXAGON_SHAPE_INDEX, 3.9])
def test_energy_honeycomb(p0):
    t = honeycomb(4, 4)
    m = VertexModel(kappa=1.0, p0=p0)
    d = parse_datafile(evolver_datafile(t, m)[0])
    assert d.energy() == pytest.approx(m.energy(t), abs=1e-10, rel=0)


@pytest.mark.parametrize("seed", [1, 3, 7])
def test_energy_random_tissue(seed):
    t = voronoi_tissue(64, seed=seed)
    m = VertexModel(kappa=0.7, p0=3.8)
    text, lay = evolver_datafile(t, m)
    d = parse_datafile(text)
    assert abs(d.energy() - m.energy(t)) < 1e-10
    vals = d.method_values()
    np.testing.assert_allclose(
        [vals[f"cell_{i + 1}_area"] for i in range(t.n_cells)] + lay.area_offset,
        t.areas(),
        atol=1e-10,
    )
    np.testing.assert_allclose(
        [vals[f"cell_{i + 1}_peri"] for i in range(t.n_cells)], t.perimeters(), atol=1e-10
    )
    q = d.quantity_values()
    np.testing.assert_allclose(
        [q[f"cell_{i + 1}_energy"] for i in range(t.n_cells)], m.cell_energies(t), atol=1e-10
    )


def test_area_offsets_are_whole_torus_areas_and_written(random64):
    text, lay = evolver_datafile(random64)
    torus = float(random64.box.prod())
    k = lay.area_offset / torus
    np.testing.assert_allclose(k, np.rint(k), atol=0)
    assert np.any(k != 0), "some cell's edge_torus_area sum is off by a torus area"
    i = int(np.flatnonzero(k)[0])
    line = next(ln for ln in text.splitlines() if ln.startswith(f"QUANTITY cell_{i + 1}_"))
    assert f"cell_{i + 1}_area.value + {float(lay.area_offset[i])!r} - pref_area" in line


def test_energy_stays_right_when_vertices_move_without_rewrapping(random64):
    """Evolver moves vertices continuously (they may leave the box); the offsets written
    once must stay valid."""
    m = VertexModel()
    text, _ = evolver_datafile(random64, m)
    d = parse_datafile(text)
    rng = np.random.default_rng(0)
    x = random64.vertices + rng.normal(scale=0.02, size=random64.vertices.shape)
    # push the vertices near the box edge out of it (no rewrap), as Evolver can
    near = random64.vertices[:, 0] < 0.05
    x[near, 0] -= 0.06
    for k in d.vertices:
        d.vertices[k] = x[k - 1]
    moved = Tissue(x, random64.cells, random64.box)
    assert abs(d.energy() - m.energy(moved)) < 1e-10


def test_general_model_per_cell_terms():
    t = voronoi_tissue(16, seed=2)
    a0 = np.linspace(0.8, 1.2, t.n_cells)
    m = VertexModel(
        terms=(
            AreaElasticity(2.0, a0),
            PerimeterElasticity(0.5, 3.5),
            LineTension(0.3),
            AreaElasticity(0.5, 1.1),
        )
    )
    text, _ = evolver_datafile(t, m)
    assert "PARAMETER kappa" not in text
    assert abs(parse_datafile(text).energy() - m.energy(t)) < 1e-10
    per_cell = VertexModel(kappa=np.linspace(0.5, 1.5, t.n_cells), p0=3.7)
    assert (
        abs(parse_datafile(evolver_datafile(t, per_cell)[0]).energy() - per_cell.energy(t)) < 1e-10
    )


def test_edge_torus_area_closed_loop_is_area_mod_torus():
    t = voronoi_tissue(36, seed=5)
    x, box, e = t.vertices, t.box, t.edges
    d = t.edge_vectors()
    w = np.rint((x[e[:, 0]] + d - x[e[:, 1]]) / box).astype(int)
    a = edge_torus_area(x[e[:, 0]], x[e[:, 0]] + d, w[:, 1], box)
    ec = t.edge_cells
    s = np.bincount(ec[:, 0], a, minlength=t.n_cells) - np.bincount(
        ec[:, 1], a, minlength=t.n_cells
    )
    k = (t.areas() - s) / box.prod()
    np.testing.assert_allclose(k, np.rint(k), atol=1e-9)


# ----------------------------------------------------------------------------- fixed edge
def test_fixed_edge_quantity(random64):
    e = 17
    text, lay = evolver_datafile(random64, fixed_edge=e)
    L = float(random64.edge_lengths()[e])
    assert f"QUANTITY {FIXED_EDGE} FIXED = {L!r} METHOD edge_length" in text.splitlines()
    carrying = [ln for ln in section(text, "EDGES") if ln.endswith(f" {FIXED_EDGE}")]
    assert len(carrying) == 1 and carrying[0].startswith(f"{e + 1} ")
    assert lay.fixed_edge == e + 1 and lay.fixed_length == L
    d = parse_datafile(text)
    assert d.quantities[FIXED_EDGE]["type"] == "fixed"
    assert d.quantities[FIXED_EDGE]["target"] == L
    assert d.quantity_values()[FIXED_EDGE] == pytest.approx(L, rel=1e-14)
    # the constraint is not an energy
    assert d.energy() == pytest.approx(VertexModel().energy(random64), abs=1e-10)
    # by a pair of cells, with a target
    c = tuple(int(q) for q in random64.edge_cells[e])
    _, lay2 = evolver_datafile(random64, fixed_edge=c, fixed_length=0.1)
    assert lay2.fixed_edge == e + 1 and lay2.fixed_length == 0.1


def test_refusals(random64, tmp_path):
    with pytest.raises(ValueError, match="fixed_edge"):
        evolver_datafile(random64, fixed_length=0.2)
    with pytest.raises(ValueError, match="fixed_length"):
        evolver_datafile(random64, fixed_edge=0, fixed_length=-1.0)
    with pytest.raises(ValueError, match="VertexModel"):
        evolver_datafile(random64, "not a model")
    with pytest.raises(ValueError, match="not in the tissue"):
        evolver_datafile(random64, fixed_edge=10**6)
    with pytest.raises(ValueError, match="shape"):
        evolver_datafile(random64, VertexModel(p0=np.ones(3)))


# ----------------------------------------------------------------------------- files
def test_write_and_read_back(random64, tmp_path):
    p = tmp_path / "tissue.fe"
    m = VertexModel(p0=3.65)
    lay = write_evolver(p, random64, m, title="a test")
    assert lay.energy == m.energy(random64)
    text = p.read_text()
    assert text.startswith("// a test\n")
    back = read_evolver(p)
    assert np.array_equal(back.vertices, random64.vertices)
    assert all(np.array_equal(a, b) for a, b in zip(back.cells, random64.cells, strict=True))
    assert parse_datafile(str(p)).energy() == pytest.approx(m.energy(random64), abs=1e-10)


def test_read_section_is_written_after_read():
    text, _ = evolver_datafile(honeycomb(2, 2), read_section="g 10")
    assert text.rstrip().endswith("READ\ng 10")
    assert parse_datafile(text).energy() == pytest.approx(
        VertexModel().energy(honeycomb(2, 2)), abs=1e-10
    )


# A dump written by Surface Evolver 2.70a: voronoi_tissue(5, seed=3), VertexModel(p0=3.6),
# fixed_edge on edge 1 with target 0.3, after `g 5` (verbatim, up to the VIEW_MATRIX rows).
EVOLVER_DUMP = """\
// small.dmp: Dump of structure.

// datafilename: small.fe
vertices_predicted        11
edges_predicted           16
facets_predicted           6
facetedges_predicted      31
bodies_predicted           1
quantities_predicted            6
method_instances_predicted     12
// Total energy: 0.337193466939061
SPACE_DIMENSION 2
STRING

LINEAR

SCALE: 0.0817985777886836

PARAMETER kappa =  1
PARAMETER shape_p0 = 3.6
PARAMETER pref_area =  1

// Forward declarations
quantity fixed_edge;
quantity cell_1_energy;
quantity cell_2_energy;
quantity cell_3_energy;
quantity cell_4_energy;
quantity cell_5_energy;
method_instance cell_1_area;
method_instance cell_1_peri;
method_instance cell_2_area;
method_instance cell_2_peri;
method_instance cell_3_area;
method_instance cell_3_peri;
method_instance cell_4_area;
method_instance cell_4_peri;
method_instance cell_5_area;
method_instance cell_5_peri;
// End forward declarations

TORUS
PERIODS
 2.23606797749979 0
 0 2.23606797749979
//Numerical values of periods:
//   2.236067977499790   0.000000000000000
//   0.000000000000000   2.236067977499790


TOTAL_TIME 0.337225

VIEW_MATRIX
 0.894427190999916   0.000000000000000  -1.000000000000000
 0.000000000000000   0.894427190999916  -1.000000000000000
 0.000000000000000   0.000000000000000   1.000000000000000
slice_coeff = { 1.00000, 0.00000, 0.00000}


QUANTITY fixed_edge FIXED = 0.3  lagrange_multiplier 0.0197880853546578 method edge_length


METHOD_INSTANCE cell_1_area METHOD edge_torus_area
METHOD_INSTANCE cell_1_peri METHOD edge_length
QUANTITY cell_1_energy ENERGY  function (cell_1_area.value + 5 - pref_area)^2 + \
kappa*(cell_1_peri.value - shape_p0)^2

METHOD_INSTANCE cell_2_area METHOD edge_torus_area
METHOD_INSTANCE cell_2_peri METHOD edge_length
QUANTITY cell_2_energy ENERGY  function (cell_2_area.value - pref_area)^2 + \
kappa*(cell_2_peri.value - shape_p0)^2

METHOD_INSTANCE cell_3_area METHOD edge_torus_area
METHOD_INSTANCE cell_3_peri METHOD edge_length
QUANTITY cell_3_energy ENERGY  function (cell_3_area.value - pref_area)^2 + \
kappa*(cell_3_peri.value - shape_p0)^2

METHOD_INSTANCE cell_4_area METHOD edge_torus_area
METHOD_INSTANCE cell_4_peri METHOD edge_length
QUANTITY cell_4_energy ENERGY  function (cell_4_area.value - pref_area)^2 + \
kappa*(cell_4_peri.value - shape_p0)^2

METHOD_INSTANCE cell_5_area METHOD edge_torus_area
METHOD_INSTANCE cell_5_peri METHOD edge_length
QUANTITY cell_5_energy ENERGY  function (cell_5_area.value - pref_area)^2 + \
kappa*(cell_5_peri.value - shape_p0)^2

vertices        /*  coordinates  */
  1  0.608988215291374 0.252018955009135
  2   0.65720872570528 0.548118249381489
  3  0.0869006165505737  1.11609257268341
  4   1.74100671827858 0.783403345216373
  5   1.80615029818788  2.13115507602175
  6   2.05444626206084  2.02951392997307
  7   1.44833624607553 0.923939174124713
  8  0.161512030524799  1.41517363023516
  9   1.26819022404575  1.90211269361956
 10   1.19283516295339  1.68389667251653

edges
  1       1    2     * *  density 0 cell_1_area  cell_1_peri  cell_3_area- cell_3_peri  fixed_edge
  2       2    3     * *  density 0 cell_1_area  cell_1_peri  cell_4_area- cell_4_peri
  3       3    4     - *  density 0 cell_1_area  cell_1_peri  cell_2_area- cell_2_peri
  4       4    5     * -  density 0 cell_1_area  cell_1_peri  cell_3_area- cell_3_peri
  5       5    6     * *  density 0 cell_1_area  cell_1_peri  cell_2_area- cell_2_peri
  6       3    8     * *  density 0 cell_2_area  cell_2_peri  cell_4_area- cell_4_peri
  7       5    9     * *  density 0 cell_2_area  cell_2_peri  cell_3_area- cell_3_peri
  8       9   10     * *  density 0 cell_2_area  cell_2_peri  cell_5_area- cell_5_peri
  9       4    7     * *  density 0 cell_3_area  cell_3_peri  cell_2_area- cell_2_peri
 10       1    9     * -  density 0 cell_3_area  cell_3_peri  cell_5_area- cell_5_peri
 11       2    7     * *  density 0 cell_4_area  cell_4_peri  cell_3_area- cell_3_peri
 12       7   10     * *  density 0 cell_4_area  cell_4_peri  cell_2_area- cell_2_peri
 13       6    8     + *  density 0 cell_5_area  cell_5_peri  cell_2_area- cell_2_peri
 14       8   10     * *  density 0 cell_5_area  cell_5_peri  cell_4_area- cell_4_peri
 15       1    6     - -  density 0 cell_5_area  cell_5_peri  cell_1_area- cell_1_peri

faces    /* edge loop */
  1   1 2 3 4 5 -15 /*area 0*/
  2   -9 -3 6 -13 -5 7 8 -12 /*area 0*/
  3   -7 -4 9 -11 -1 10 /*area 0*/
  4   -2 11 12 -14 -6 /*area 0*/
  5   13 14 -8 -10 15 /*area 0*/

bodies  /* facets */

read

show_all_edges off
metric_conversion off
autorecalc on
gv_binary off
"""


def test_parse_an_evolver_dump():
    d = parse_datafile(EVOLVER_DUMP)
    assert d.parameters == {"kappa": 1.0, "shape_p0": 3.6, "pref_area": 1.0}
    assert len(d.vertices) == 10 and len(d.edges) == 15 and len(d.faces) == 5
    assert all(e["tension"] == 0.0 for e in d.edges.values())
    # Evolver's own total energy, printed in the dump's header (15 digits)
    assert d.energy() == pytest.approx(0.337193466939061, abs=1e-13)
    assert d.quantities[FIXED_EDGE]["target"] == 0.3
    assert d.quantity_values()[FIXED_EDGE] == pytest.approx(0.3, abs=1e-6)
    t = d.to_tissue()[0]
    assert t.n_cells == 5 and t.n_vertices == 10
    assert VertexModel(p0=3.6).energy(t) == pytest.approx(0.337193466939061, abs=1e-13)
    assert float(t.edge_lengths()[0]) == pytest.approx(0.3, abs=1e-6)


def test_dump_of_our_file_format_round_trips(tmp_path):
    """Our own file read as a dump would be (the same parser for both)."""
    t = voronoi_tissue(5, seed=3)
    p = tmp_path / "small.fe"
    write_evolver(p, t, VertexModel(p0=3.6), fixed_edge=0, fixed_length=0.3)
    d = parse_datafile(p)
    ref = parse_datafile(EVOLVER_DUMP)
    assert set(d.quantities) == set(ref.quantities)
    assert set(d.instances) == set(ref.instances)
    for k in d.edges:
        assert d.edges[k]["v"] == ref.edges[k]["v"]
        assert d.edges[k]["names"] == ref.edges[k]["names"]
    assert d.faces == ref.faces

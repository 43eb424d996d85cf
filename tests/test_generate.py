import numpy as np
import pytest

from intercalate import generate as gen
from intercalate.geometry import minimum_image


def test_rsa_points_respect_the_hard_core_and_are_seeded():
    box = gen.square_box(100)
    p = gen.rsa_points(100, box, packing_fraction=0.45, seed=7)
    r = np.sqrt(0.45 * box.prod() / (100 * np.pi))
    d = minimum_image(p[:, None, :] - p[None, :, :], box)
    dist = np.linalg.norm(d, axis=-1) + np.eye(100) * 10
    assert dist.min() >= 2 * r
    assert np.array_equal(p, gen.rsa_points(100, box, packing_fraction=0.45, seed=7))
    assert not np.array_equal(p, gen.rsa_points(100, box, packing_fraction=0.45, seed=8))


def brute_force_rsa(n, box, packing_fraction, seed):
    """RSA by a scan of every placed disk for each candidate (the definition)."""
    box = np.asarray(box, dtype=float)
    rng = np.random.default_rng(seed)
    d2 = (2 * np.sqrt(packing_fraction * box.prod() / (n * np.pi))) ** 2
    pts, k = np.empty((n, 2)), 0
    while k < n:
        for c in rng.random((64, 2)) * box:
            if k == 0 or np.min(np.sum(minimum_image(pts[:k] - c, box) ** 2, axis=1)) >= d2:
                pts[k] = c
                k += 1
                if k == n:
                    break
    return pts


@pytest.mark.parametrize(
    "n, box, pf",
    [
        (64, (8.0, 8.0), 0.5),  # the paper's tissues: 10 bins a side
        (300, (30.0, 10.0), 0.52),  # a long box, near jamming
        (5, (np.sqrt(5), np.sqrt(5)), 0.5),  # fewer than 3 bins a side: the plain scan
        (200, (20.0, 10.0), 0.0),  # points without a hard core
    ],
)
def test_rsa_cell_list_gives_the_points_of_the_scan_of_every_disk(n, box, pf):
    for seed in (1, 2, 3):
        assert np.array_equal(gen.rsa_points(n, box, pf, seed), brute_force_rsa(n, box, pf, seed))


def test_rsa_refuses_impossible_packing():
    with pytest.raises(ValueError, match="jams"):
        gen.rsa_points(10, (3, 3), packing_fraction=0.6)


@pytest.mark.parametrize("method", ["rsa", "poisson"])
def test_voronoi_tissue_is_a_valid_torus_tiling(method):
    t = gen.voronoi_tissue(64, seed=2, method=method)
    t.check(allow_multifold=False)
    assert t.n_cells == 64
    assert t.areas().sum() == pytest.approx(64.0, rel=1e-12)
    assert t.areas().mean() == pytest.approx(1.0)
    assert t.neighbour_counts().mean() == pytest.approx(6.0)  # Euler on the torus
    t2 = gen.voronoi_tissue(64, seed=2, method=method)
    assert np.array_equal(t.vertices, t2.vertices)


def test_voronoi_cells_contain_their_points():
    box = gen.square_box(25)
    p = gen.poisson_points(25, box, seed=4)
    t = gen.periodic_voronoi(p, box)
    c = t.centroids()
    # each point's nearest centroid (periodic) is its own cell's, for most cells
    d = np.linalg.norm(minimum_image(p[:, None] - c[None], box), axis=-1)
    assert np.mean(np.argmin(d, axis=1) == np.arange(25)) > 0.8


def test_co_circular_points_give_four_fold_vertices_not_a_crash():
    pts = np.array([(i + 0.5, j + 0.5) for i in range(4) for j in range(4)], float)
    t = gen.periodic_voronoi(pts, (4, 4))
    assert np.all(t.vertex_degrees() == 4)
    assert np.allclose(t.areas(), 1.0)


def test_coincident_points_are_refused():
    pts = gen.poisson_points(10, (3, 3), seed=1)
    pts[3] = pts[7]
    with pytest.raises(ValueError, match="coincide"):
        gen.periodic_voronoi(pts, (3, 3))


@pytest.mark.parametrize("bad", [dict(n_cells=0), dict(n_cells=10, method="lattice")])
def test_bad_generator_arguments(bad):
    with pytest.raises(ValueError):
        gen.voronoi_tissue(**bad)


def test_tiny_boxes():
    for seed in range(5):
        t = gen.voronoi_tissue(4, seed=seed)
        t.check()
        assert t.areas().sum() == pytest.approx(4)
    for n in (2, 3):
        with pytest.raises(ValueError, match="too small"):
            gen.voronoi_tissue(n, seed=0)
    t = gen.honeycomb(2, 2)
    assert t.n_cells == 4 and np.allclose(t.areas(), 1.0)


def test_honeycomb_box_and_refusals():
    t = gen.honeycomb(8, 8)
    assert t.box.prod() == pytest.approx(64.0)
    with pytest.raises(ValueError, match="even"):
        gen.honeycomb(3, 3)


def test_cell_counts_are_checked_clearly():
    from intercalate.generate import MAX_CELLS, check_cell_count

    with pytest.raises(ValueError, match="whole number, got 2.5"):
        gen.voronoi_tissue(2.5)
    with pytest.raises(ValueError, match="at least 2"):
        gen.voronoi_tissue(1)
    with pytest.raises(ValueError, match="more than the"):
        gen.voronoi_tissue(MAX_CELLS + 1)
    assert check_cell_count(64.0) == 64
    with pytest.raises(ValueError, match="whole number"):
        check_cell_count(True)


@pytest.mark.parametrize("n", [4, 12, 16, 24, 30, 36, 64, 100])
def test_honeycomb_shape_has_exactly_the_cells(n):
    from intercalate.generate import honeycomb_shape

    nx, ny = honeycomb_shape(n)
    assert nx * ny == n and ny % 2 == 0
    assert gen.honeycomb(nx, ny).n_cells == n


@pytest.mark.parametrize(("n", "near"), [(15, "14 or 16"), (63, "62 or 64"), (3, "2 or 4")])
def test_honeycomb_shape_refuses_impossible_counts(n, near):
    from intercalate.generate import honeycomb_shape

    with pytest.raises(ValueError, match=f"no periodic honeycomb has {n} cells.*{near}"):
        honeycomb_shape(n)

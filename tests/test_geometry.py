import numpy as np
import pytest

from intercalate import geometry as geo


def test_regular_polygon_area_and_perimeter_closed_forms():
    for n in range(3, 10):
        xy = geo.regular_polygon(n, area=2.5, phase=0.3)
        assert geo.polygon_area(xy) == pytest.approx(2.5, rel=1e-13)
        assert geo.polygon_perimeter(xy) == pytest.approx(
            geo.regular_polygon_perimeter(n, 2.5), rel=1e-13
        )


def test_hexagon_constants():
    hexagon = geo.regular_polygon(6, 1.0)
    assert geo.polygon_perimeter(hexagon) == pytest.approx(geo.HEXAGON_SHAPE_INDEX, rel=1e-14)
    edge = np.linalg.norm(hexagon[1] - hexagon[0])
    assert edge == pytest.approx(geo.HEXAGON_UNIT_EDGE, rel=1e-14)
    assert geo.HEXAGON_SHAPE_INDEX == pytest.approx(3.72242, abs=1e-5)


def test_minimum_image_and_wrap():
    box = np.array([3.0, 2.0])
    d = np.array([[2.9, -1.9], [-1.6, 0.4]])
    out = geo.minimum_image(d, box)
    assert np.allclose(out, [[-0.1, 0.1], [1.4, 0.4]])
    w = geo.wrap(np.array([[-1e-18, 2.0], [3.0, -0.5]]), box)
    assert np.all(w >= 0) and np.all(w < box)


def test_regular_polygon_refuses_bad_input():
    with pytest.raises(ValueError, match="at least 3"):
        geo.regular_polygon(2)
    with pytest.raises(ValueError, match="positive"):
        geo.regular_polygon(5, area=-1)

"""Small pure functions of plane geometry, shared by every layer.

All lengths are in units of the mean cell's ``sqrt(area)`` unless a caller says otherwise.
Arrays of points have shape ``(n, 2)``; a periodic box is a length-2 array ``(Lx, Ly)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from numpy.typing import ArrayLike

#: Shape index ``P / sqrt(A)`` of the regular hexagon, ``sqrt(8 * sqrt(3))`` = 3.72242...
HEXAGON_SHAPE_INDEX = float(np.sqrt(8.0 * np.sqrt(3.0)))

#: Edge length of the regular hexagon of unit area, ``sqrt(2) / 3**(3/4)`` = 0.6204...
HEXAGON_UNIT_EDGE = float(np.sqrt(2.0) / 3.0**0.75)


def minimum_image(d: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Wrap displacement vectors to their shortest periodic image.

    Parameters
    ----------
    d : ndarray, shape (..., 2)
        Displacements.
    box : ndarray, shape (2,)
        Box side lengths ``(Lx, Ly)``.

    Returns
    -------
    ndarray, shape (..., 2)
        ``d - box * round(d / box)``, each component in ``[-L/2, L/2]``.
    """
    box = np.asarray(box, dtype=float)
    return d - box * np.round(d / box)


def wrap(points: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Map points into the primary box ``[0, Lx) x [0, Ly)``."""
    box = np.asarray(box, dtype=float)
    out = np.mod(points, box)
    # np.mod can return exactly L for tiny negative inputs; fold those to 0.
    out[out >= box] -= np.broadcast_to(box, out.shape)[out >= box]
    return out


def polygon_area(xy: np.ndarray) -> float:
    """Signed area of a simple polygon (shoelace formula), positive if counter-clockwise.

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Vertices in order, not repeated at the end, already unwrapped.
    """
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_perimeter(xy: np.ndarray) -> float:
    """Perimeter of a closed polygon with vertices ``xy`` (shape (n, 2))."""
    return float(np.linalg.norm(np.roll(xy, -1, axis=0) - xy, axis=1).sum())


def regular_polygon(
    n: int, area: float = 1.0, center: ArrayLike = (0.0, 0.0), phase: float = 0.0
) -> np.ndarray:
    """Vertices of a regular ``n``-gon of given area, counter-clockwise.

    Parameters
    ----------
    n : int
        Number of sides (at least 3).
    area : float
        Area of the polygon (length units squared), positive.
    center : array_like, shape (2,)
        Centre of the polygon.
    phase : float
        Angle of the first vertex from the x axis (radians).

    Returns
    -------
    ndarray, shape (n, 2)
    """
    if n < 3:
        raise ValueError(f"a polygon needs at least 3 sides, got n={n}")
    if not area > 0:
        raise ValueError(f"area must be positive, got {area}")
    # area = n/2 R^2 sin(2 pi / n)
    r = np.sqrt(2.0 * area / (n * np.sin(2.0 * np.pi / n)))
    t = phase + 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([center[0] + r * np.cos(t), center[1] + r * np.sin(t)])


def regular_polygon_perimeter(n: int, area: float = 1.0) -> float:
    """Perimeter of the regular ``n``-gon of given area: ``2 sqrt(n tan(pi/n) A)``."""
    return float(2.0 * np.sqrt(n * np.tan(np.pi / n) * area))


def segments_intersect(p1: ArrayLike, p2: ArrayLike, q1: ArrayLike, q2: ArrayLike) -> bool:
    """Whether the closed segments p1-p2 and q1-q2 properly cross (shared ends excluded)."""

    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1 = orient(q1, q2, p1)
    d2 = orient(q1, q2, p2)
    d3 = orient(p1, p2, q1)
    d4 = orient(p1, p2, q2)
    return bool((d1 * d2 < 0) and (d3 * d4 < 0))

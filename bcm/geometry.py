"""Rigid convex polygons: mass properties, convexity, rotation.

Polygons are (k, 2) float64 arrays of vertices in counter-clockwise (CCW)
order, in metres. Masses are per unit thickness (kg/m) since the model is 2D;
polar inertia is about the centroid, per unit thickness (kg·m).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def polygon_area_centroid(v):
    """Signed area (m², > 0 for CCW) and centroid of polygon ``v`` (k, 2).

    Computed relative to the first vertex so that small cells far from the
    origin keep full precision.
    """
    k = v.shape[0]
    x0 = v[0, 0]
    y0 = v[0, 1]
    a2 = 0.0
    cx = 0.0
    cy = 0.0
    for i in range(1, k - 1):
        ax = v[i, 0] - x0
        ay = v[i, 1] - y0
        bx = v[i + 1, 0] - x0
        by = v[i + 1, 1] - y0
        cr = ax * by - ay * bx
        a2 += cr
        cx += cr * (ax + bx)
        cy += cr * (ay + by)
    area = 0.5 * a2
    if a2 == 0.0:
        return 0.0, x0, y0
    return area, x0 + cx / (3.0 * a2), y0 + cy / (3.0 * a2)


@njit(cache=True)
def polygon_polar_moment(v, cx, cy):
    """Second polar moment of area about (cx, cy), m⁴ (multiply by density for inertia)."""
    k = v.shape[0]
    j = 0.0
    for i in range(k):
        ax = v[i, 0] - cx
        ay = v[i, 1] - cy
        bx = v[(i + 1) % k, 0] - cx
        by = v[(i + 1) % k, 1] - cy
        cr = ax * by - ay * bx
        j += cr * (ax * ax + ax * bx + bx * bx + ay * ay + ay * by + by * by)
    return j / 12.0


def mass_properties(vertices: np.ndarray, density: float):
    """Return (mass, centroid (2,), polar inertia about the centroid) of a polygon.

    ``density`` is in kg/m³ and the polygon is taken as a prism of unit
    thickness, so mass is in kg/m and inertia in kg·m.
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    area, cx, cy = polygon_area_centroid(v)
    return density * area, np.array([cx, cy]), density * polygon_polar_moment(v, cx, cy)


def convexity_defect(vertices: np.ndarray) -> float:
    """Most negative normalised turn (cross product / (|e1||e2|)) along a CCW polygon.

    0 or positive means convex and CCW. Collinear vertices give 0.
    """
    v = np.asarray(vertices, dtype=np.float64)
    e = np.roll(v, -1, axis=0) - v
    e2 = np.roll(e, -1, axis=0)
    cross = e[:, 0] * e2[:, 1] - e[:, 1] * e2[:, 0]
    norm = np.linalg.norm(e, axis=1) * np.linalg.norm(e2, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        turn = np.where(norm > 0, cross / norm, -1.0)
    return float(turn.min())


def is_convex_ccw(vertices: np.ndarray, tol: float = 1e-9) -> bool:
    """True when the polygon is convex, CCW and non-degenerate (up to ``tol`` in turn)."""
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
        return False
    area, _, _ = polygon_area_centroid(np.ascontiguousarray(v))
    return area > 0 and convexity_defect(v) >= -tol

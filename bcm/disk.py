"""The disk polygon a tessellation fills, and its size: plain NumPy, no kernels (the workflow
plans its disks with these when it parses, before any engine module is imported)."""

from __future__ import annotations

import math

import numpy as np


def polygon_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def is_int(x) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def check_positive(name: str, x) -> float:
    if not (isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)
            and math.isfinite(x) and x > 0):
        raise ValueError(f"{name} must be a positive finite number (m), got {x!r}")
    return float(x)


def disk_polygon(d: float, boundary_sides: int, pole: str = "flat") -> np.ndarray:
    """Regular polygon standing for a disk of diameter ``d`` (m), CCW, centred at the origin.

    ``pole="flat"``: a horizontal side at the top and at the bottom, apothem
    ``d/2``, so two horizontal platens touching it are exactly ``d`` apart
    (the pole sides are snapped to ``y = +-d/2``).  ``pole="vertex"``: a vertex
    at the top and at the bottom, circumradius ``d/2``.  ``boundary_sides``
    must be an even integer >= 8.  Returns (boundary_sides, 2) float64 in m;
    vertex 0 is the right end of the bottom side (flat) or the bottom vertex.
    """
    d = check_positive("d", d)
    if not (is_int(boundary_sides) and boundary_sides >= 8 and boundary_sides % 2 == 0):
        raise ValueError(f"boundary_sides must be an even integer >= 8, got {boundary_sides!r}")
    if pole not in ("flat", "vertex"):
        raise ValueError(f"pole must be 'flat' or 'vertex', got {pole!r}")
    n = int(boundary_sides)
    k = np.arange(n)
    if pole == "flat":
        radius, theta0 = 0.5 * d / math.cos(math.pi / n), -0.5 * math.pi + math.pi / n
    else:
        radius, theta0 = 0.5 * d, -0.5 * math.pi
    theta = theta0 + 2.0 * math.pi * k / n
    poly = radius * np.column_stack([np.cos(theta), np.sin(theta)])
    if pole == "flat":
        poly[[0, n - 1], 1] = -0.5 * d
        poly[[n // 2 - 1, n // 2], 1] = 0.5 * d
    else:
        poly[[0, n // 2]] = [[0.0, -0.5 * d], [0.0, 0.5 * d]]
    return poly



def disk_size(d: float, *, n_v: int | None = None, d0: float | None = None, boundary_sides: int | None = None,
              pole: str = "flat"):
    """The disk polygon and cell count of a tessellation, without generating it.

    Exactly one of ``n_v`` and ``d0`` (m) is used (``generate`` checks that): ``n_v = round(S / d0**2)``
    or ``d0 = sqrt(S / n_v)``, S the polygon's area. Returns (boundary, boundary_sides, n_v, d0).
    Raises ValueError if ``d0`` gives fewer than 2 cells, naming the largest valid ``d0``; the
    workflow calls this at plan time so such a config fails before any job."""
    if boundary_sides is None:
        d0_est = d0 if d0 is not None else math.sqrt(0.25 * math.pi * d * d / n_v)
        boundary_sides = max(32, 4 * math.ceil(math.pi * d / (2.0 * d0_est) / 4.0))
    boundary = disk_polygon(d, boundary_sides, pole)
    S = polygon_area(boundary)
    if d0 is None:
        n_v = int(n_v)
        d0 = math.sqrt(S / n_v)
    else:
        n_v = round(S / d0 ** 2)
        if n_v < 2:
            raise ValueError(f"d0={d0!r} m gives n_v = round(S/d0**2) = {n_v} for d={d!r} m; "
                             f"n_v must be >= 2 (d0 <= {math.sqrt(S / 2):.6g} m)")
    return boundary, boundary_sides, n_v, d0

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from bcm.tessellation import Tessellation, disk_polygon, generate

D = 0.01  # particle diameter, m
REPO = Path(__file__).resolve().parents[1]


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def check_invariants(t: Tessellation, n_v: int, lam: float) -> None:
    """Independent check of every documented invariant of a generated tessellation."""
    d, d0 = t.params["d"], t.params["d0"]
    B = t.boundary
    S = 0.5 * np.sum(_cross(B, np.roll(B, -1, axis=0)))
    assert t.n_cells == n_v == len(t.seeds) == len(t.cell_start) - 1
    assert t.vertices.dtype == np.float64 and t.cell_start.dtype == np.int64
    # Seeds strictly inside the polygon, spaced by at least lam * d0.
    assert np.all(_cross(np.roll(B, -1, axis=0) - B, t.seeds[:, None, :] - B) > 0)
    dist = cKDTree(t.seeds).query(t.seeds, k=2)[0][:, 1]
    assert dist.min() >= lam * d0 * (1 - 1e-12)

    edges = {}
    for c in range(t.n_cells):
        v = t.cell_vertices(c)
        e = np.roll(v, -1, axis=0) - v
        assert len(v) >= 3
        assert np.all(np.any(e != 0, axis=1)), "consecutive vertices coincide"
        assert np.all(_cross(e, np.roll(e, -1, axis=0)) >= -1e-12 * d * d), "not convex/CCW"
        assert np.all(_cross(e, t.seeds[c] - v) > 0), "cell does not contain its seed"
        for k in range(len(v)):
            key = (v[k].tobytes(), v[(k + 1) % len(v)].tobytes())
            assert key not in edges
            edges[key] = (c, k)
    areas = t.areas()
    assert np.all(areas > 0)
    assert abs(areas.sum() - S) <= 1e-12 * S

    # Interior sides: each reversed in exactly one other cell, bit-identical endpoints.
    s = t.sides
    pairs = set()
    for (a, b), (c, k) in edges.items():
        other = edges.get((b, a))
        if other is None:
            continue
        assert other[0] != c
        pairs.add((min(c, other[0]), max(c, other[0])))
    assert len(s) == len(pairs) == len(set(zip(s.cell_i.tolist(), s.cell_j.tolist())))
    assert np.all(s.cell_i < s.cell_j)
    order = np.lexsort((s.cell_j, s.cell_i))
    assert np.array_equal(order, np.arange(len(s)))
    n_i = np.diff(t.cell_start)[s.cell_i]
    n_j = np.diff(t.cell_start)[s.cell_j]
    v = t.vertices
    assert np.array_equal(v[t.cell_start[s.cell_i] + s.k_i], s.p0)
    assert np.array_equal(v[t.cell_start[s.cell_i] + (s.k_i + 1) % n_i], s.p1)
    assert np.array_equal(v[t.cell_start[s.cell_j] + s.k_j], s.p1)
    assert np.array_equal(v[t.cell_start[s.cell_j] + (s.k_j + 1) % n_j], s.p0)
    assert np.array_equal(s.length, np.hypot(*(s.p1 - s.p0).T))

    # Boundary edges lie on the polygon and cover its perimeter exactly once.
    onb = t.on_boundary
    assert onb.shape == (len(v),) and np.count_nonzero(~onb) == 2 * len(s)
    cell = np.repeat(np.arange(t.n_cells), np.diff(t.cell_start))
    nxt = np.where(np.arange(len(v)) + 1 == t.cell_start[cell + 1], t.cell_start[cell],
                   np.arange(len(v)) + 1)
    edge_dir = np.roll(B, -1, axis=0) - B
    for p in (v[onb], v[nxt][onb]):
        off = _cross(edge_dir, p[:, None, :] - B) / np.hypot(*edge_dir.T)
        assert np.all(off >= -1e-12 * d) and np.all(np.min(np.abs(off), axis=1) <= 1e-12 * d)
    perimeter = np.sum(np.hypot(*edge_dir.T))
    assert abs(np.sum(np.hypot(*(v[nxt] - v)[onb].T)) - perimeter) <= 1e-12 * perimeter
    assert np.array_equal(t.is_rim, np.bincount(cell[onb], minlength=t.n_cells) > 0)

    if "n_short_sides" in t.params:  # reported by generate(): must agree with the sides themselves
        assert t.params["n_short_sides"] == np.count_nonzero(s.length < 0.05 * d0)
        assert t.params["min_side_over_d0"] == s.length.min() / d0
    centroid = (areas[:, None] * t.centroids()).sum(axis=0) / S
    assert np.all(np.abs(centroid) < 1e-12 * d)


@pytest.mark.parametrize("pole", ["flat", "vertex"])
@pytest.mark.parametrize("n_v", [10, 50, 500])
@pytest.mark.parametrize("lam", [0.0, 0.8])
def test_invariants(lam, n_v, pole):
    t = generate(D, n_v=n_v, lam=lam, seed=1, pole=pole)
    check_invariants(t, n_v, lam)
    assert t.params["pole"] == pole and t.params["lam"] == lam


def test_two_cells_and_many_boundary_sides():
    check_invariants(generate(D, n_v=2, lam=0.5, seed=3, boundary_sides=64), 2, 0.5)


def test_large_n_v():
    # the generator's speed is benchmarks' business; here, its invariants at the largest size used
    check_invariants(generate(D, n_v=4000, lam=0.8, seed=2), 4000, 0.8)


@pytest.mark.parametrize("pole", ["flat", "vertex"])
@pytest.mark.parametrize("n", [8, 10, 32, 116])
def test_disk_polygon(n, pole):
    P = disk_polygon(D, n, pole)
    assert P.shape == (n, 2)
    area = 0.5 * np.sum(_cross(P, np.roll(P, -1, axis=0)))
    mid_r = np.hypot(*(0.5 * (P + np.roll(P, -1, axis=0))).T)
    if pole == "flat":
        assert P[:, 1].max() - P[:, 1].min() == D
        assert np.sum(P[:, 1] == D / 2) == 2 and np.sum(P[:, 1] == -D / 2) == 2
        np.testing.assert_allclose(mid_r, D / 2, rtol=1e-14)
        np.testing.assert_allclose(area, n * (D / 2) ** 2 * math.tan(math.pi / n), rtol=1e-13)
    else:
        assert [0.0, D / 2] in P.tolist() and [0.0, -D / 2] in P.tolist()
        np.testing.assert_allclose(np.hypot(*P.T), D / 2, rtol=1e-14)
        np.testing.assert_allclose(area, 0.5 * n * (D / 2) ** 2 * math.sin(2 * math.pi / n),
                                   rtol=1e-13)
    assert area > 0  # CCW


def test_determinism_and_seed_dependence():
    a = generate(D, n_v=300, lam=0.8, seed=7)
    b = generate(D, n_v=300, lam=0.8, seed=7)
    for name in ("vertices", "cell_start", "seeds", "boundary"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    for name in ("cell_i", "cell_j", "k_i", "k_j", "p0", "p1", "length", "on_boundary"):
        assert np.array_equal(getattr(a.sides, name), getattr(b.sides, name))
    assert a.params == b.params
    c = generate(D, n_v=300, lam=0.8, seed=8)
    assert not np.array_equal(a.seeds, c.seeds)


def test_d0_and_n_v_agree():
    a = generate(D, n_v=200, lam=0.7, seed=4, boundary_sides=48)
    S = a.params["S"]
    assert a.params["d0"] == math.sqrt(S / 200)
    b = generate(D, d0=a.params["d0"], lam=0.7, seed=4, boundary_sides=48)
    assert b.params["n_v"] == 200
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.seeds, b.seeds)
    d0 = D / 15
    c = generate(D, d0=d0, lam=0.5)
    assert c.params["boundary_sides"] == max(32, 4 * math.ceil(math.pi * D / (2 * d0) / 4))
    assert c.params["n_v"] == round(c.params["S"] / d0 ** 2) == c.n_cells


@pytest.mark.parametrize("kwargs, field", [
    (dict(d=-1.0, n_v=10), "d must"),
    (dict(d=0.0, n_v=10), "d must"),
    (dict(d=D, n_v=1), "n_v"),
    (dict(d=D, n_v=10.5), "n_v"),
    (dict(d=D), "n_v"),
    (dict(d=D, n_v=10, d0=D / 3), "d0"),
    (dict(d=D, d0=D), "n_v must be >= 2"),
    (dict(d=D, d0=-D), "d0"),
    (dict(d=D, n_v=10, lam=-0.1), "lam"),
    (dict(d=D, n_v=10, lam=1.2), "lam"),
    (dict(d=D, n_v=10, lam=1.0), "lam"),
    (dict(d=D, n_v=10, boundary_sides=33), "boundary_sides"),
    (dict(d=D, n_v=10, boundary_sides=6), "boundary_sides"),
    (dict(d=D, n_v=10, pole="round"), "pole"),
    (dict(d=D, n_v=10, seed=-1), "seed"),
    (dict(d=D, n_v=10, max_attempts=0), "max_attempts"),
])
def test_bad_inputs(kwargs, field):
    d = kwargs.pop("d")
    with pytest.raises(ValueError, match=field):
        generate(d, **kwargs)


def test_disk_polygon_bad_inputs():
    with pytest.raises(ValueError, match=r"boundary_sides must be an even integer >= 8, got 7"):
        disk_polygon(D, 7)
    with pytest.raises(ValueError, match="d must"):
        disk_polygon(-D, 8)
    with pytest.raises(ValueError, match="pole"):
        disk_polygon(D, 8, "edge")


def test_jamming_fails_without_hanging():
    # a hang guard, not a timing: past jamming the generator must give up by itself, so a
    # subprocess that has not returned after 120 s (~0.1 s is typical) is a hang
    code = f"from bcm.tessellation import generate\ngenerate({D!r}, n_v=300, lam=0.95, seed=0)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=REPO)
    msg = proc.stderr.strip().splitlines()[-1]  # the traceback's last line: the error itself
    assert proc.returncode != 0 and msg.startswith("ValueError: ") and "largest" in msg
    assert "lam=0.95" in msg and "n_v=300" in msg
    best = float(msg.rsplit("about", 1)[1])
    assert 0.75 < best < 0.95
    generate(D, n_v=300, lam=best - 0.01, seed=0)  # the reported lam is indeed reachable


def test_tampered_cells_are_rejected():
    t = generate(D, n_v=50, lam=0.8)
    v = t.vertices.copy()
    q = np.flatnonzero(~t.on_boundary)[0]
    v[q] += 1e-4 * D  # move one copy of a shared vertex: the cells no longer tile the disk
    with pytest.raises(ValueError, match="tile"):
        Tessellation(vertices=v, cell_start=t.cell_start, seeds=t.seeds,
                     boundary=t.boundary, params=t.params)


def test_short_sides_are_kept_and_reported():
    t = generate(D, n_v=500, lam=0.0, seed=1)
    assert t.params["n_short_sides"] > 0
    assert t.params["min_side_over_d0"] < 0.05


def test_cocircular_lattice_seeds_merge_consistently():
    # A square lattice makes every Delaunay quad cocircular: the two circumcentres of
    # each quad differ by rounding only and must be merged identically in all four cells.
    from bcm.tessellation import _voronoi_cells

    h = 0.1 * D
    B = disk_polygon(D, 32)
    g = np.arange(-0.5 * D, 0.5 * D + 1e-9 * D, h)
    P = np.column_stack([a.ravel() for a in np.meshgrid(g, g)])
    P = P[np.all(_cross(np.roll(B, -1, axis=0) - B, P[:, None, :] - B) > 0, axis=1)]
    vertices, cell_start, n_merged = _voronoi_cells(P, B, D)
    assert n_merged > 0
    t = Tessellation(vertices=vertices, cell_start=cell_start, seeds=P, boundary=B,
                     params=dict(d=D, d0=h))
    check_invariants(t, len(P), 0.99)

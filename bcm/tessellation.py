"""Voronoi tessellation of a polygonal disk into the cells of the bonded-cell model.

A particle of diameter ``d`` is a regular polygon (:func:`disk_polygon`) cut
into ``n_v`` convex Voronoi cells whose seeds are placed by random sequential
addition (RSA) with a minimum spacing ``lam * d0``, ``d0 = sqrt(S / n_v)``
being the mean cell size and ``S`` the polygon area (Nguyen et al., PRE 91,
022203, 2015).

Conventions: SI units (lengths in m), the polygon is centred at the origin,
every polygon (disk and cells) is counter-clockwise (CCW), and the edge ``k``
of a polygon with ``n`` vertices runs from vertex ``k`` to vertex
``(k + 1) % n``.

Topology is made exact by construction: every Voronoi vertex is computed once
(one circumcentre per Delaunay triangle) and every point where a Voronoi edge
meets the disk boundary is computed from the labels of the two lines (the
Delaunay edge and the boundary side), so two cells sharing a side hold
bit-identical endpoints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay

from .disk import check_positive as _check_positive
from .disk import disk_polygon, disk_size  # noqa: F401 (bcm.tessellation.disk_polygon, disk_size)
from .disk import is_int as _is_int
from .disk import polygon_area as _polygon_area

_N_DUMMY = 32            # far dummy seeds that make every real Voronoi cell bounded
_DUMMY_RADIUS = 10.0     # radius of the dummy ring, in units of d
_MERGE_TOL = 1e-12       # Voronoi vertices closer than this (units of d) are merged
_SHORT_SIDE = 0.05       # a side is "short" below this length, in units of d0
_AREA_RTOL = 1e-12       # cell areas must sum to the polygon area to this relative tolerance
_RSA_BATCH = 8192        # RSA candidates drawn per call into the compiled scan
_MAX_ATTEMPTS = 200_000  # consecutive RSA rejections; lam=0.8 at n_v=5000 needs < 10_000
_BISECTION_STEPS = 7     # RSA trials used to estimate the largest reachable lam


@dataclass(frozen=True, eq=False, repr=False)
class Sides:
    """Interior sides (the bonds), one row per side shared by two cells.

    Rows are sorted by ``(cell_i, cell_j)``.  The side is edge ``k_i`` of cell
    ``cell_i`` (from vertex ``k_i`` to ``k_i + 1``) and edge ``k_j`` of cell
    ``cell_j``; ``p0 -> p1`` follows cell ``i``'s CCW order, so cell ``j``
    traverses it as ``p1 -> p0``.  Lengths in m.

    ``on_boundary`` (one entry per cell vertex, aligned with
    ``Tessellation.vertices``) tells whether the cell edge starting at that
    vertex lies on the disk boundary; ``is_rim`` (one entry per cell) tells
    whether the cell has at least one boundary edge.
    """

    cell_i: np.ndarray       # int64 (n,)
    cell_j: np.ndarray       # int64 (n,), cell_i < cell_j
    k_i: np.ndarray          # int64 (n,)
    k_j: np.ndarray          # int64 (n,)
    p0: np.ndarray           # float64 (n, 2), m
    p1: np.ndarray           # float64 (n, 2), m
    length: np.ndarray       # float64 (n,), m
    on_boundary: np.ndarray  # bool (n_vertex_total,)
    is_rim: np.ndarray       # bool (n_cells,)

    def __len__(self) -> int:
        return len(self.cell_i)

    def __repr__(self) -> str:
        return f"Sides(n={len(self)}, n_rim_cells={int(self.is_rim.sum())})"


@dataclass(frozen=True, eq=False, repr=False)
class Tessellation:
    """A disk polygon cut into convex CCW cells (all coordinates in m).

    ``vertices`` holds all cells' vertices concatenated; cell ``c`` owns
    ``vertices[cell_start[c]:cell_start[c + 1]]`` and contains ``seeds[c]``.
    ``boundary`` is the CCW disk polygon.  ``params`` is a JSON-serialisable
    record of the generation parameters and diagnostics.  ``sides`` is derived
    from the vertices alone (edges matched by their bit-exact endpoints), and
    construction fails with ``ValueError`` unless the cells tile the polygon
    (areas sum to its area within 1e-12 relative).
    """

    vertices: np.ndarray    # float64 (n_vertex_total, 2)
    cell_start: np.ndarray  # int64 (n_cells + 1,)
    seeds: np.ndarray       # float64 (n_cells, 2)
    boundary: np.ndarray    # float64 (n_boundary_vertices, 2)
    params: dict
    sides: Sides = field(init=False)
    _next: np.ndarray = field(init=False)  # index of the vertex following each vertex in its cell

    def __post_init__(self):
        vertices = np.ascontiguousarray(self.vertices, dtype=np.float64)
        cell_start = np.ascontiguousarray(self.cell_start, dtype=np.int64)
        seeds = np.ascontiguousarray(self.seeds, dtype=np.float64)
        boundary = np.ascontiguousarray(self.boundary, dtype=np.float64)
        counts = np.diff(cell_start)
        if (vertices.ndim != 2 or vertices.shape[1] != 2 or cell_start[0] != 0
                or cell_start[-1] != len(vertices) or np.any(counts < 3)
                or seeds.shape != (len(counts), 2)):
            raise ValueError("inconsistent tessellation arrays: vertices must be (n, 2), "
                             "cell_start must run from 0 to n with >= 3 vertices per cell, "
                             "seeds must be (n_cells, 2)")
        for name, value in (("vertices", vertices), ("cell_start", cell_start),
                            ("seeds", seeds), ("boundary", boundary)):
            object.__setattr__(self, name, value)
        cell = np.repeat(np.arange(len(counts)), counts)
        idx = np.arange(len(vertices))
        nxt = np.where(idx + 1 == cell_start[cell + 1], cell_start[cell], idx + 1)
        object.__setattr__(self, "_next", nxt)
        object.__setattr__(self, "sides", _find_sides(vertices, nxt, cell, cell_start))
        area, total = self.areas(), _polygon_area(boundary)
        if np.any(area <= 0) or abs(area.sum() - total) > _AREA_RTOL * total:
            raise ValueError(f"cells do not tile the disk polygon: sum of cell areas "
                             f"{area.sum()!r} m^2 vs polygon area {total!r} m^2 "
                             f"(min cell area {area.min()!r} m^2)")

    def __repr__(self) -> str:
        return (f"Tessellation(n_cells={self.n_cells}, n_sides={len(self.sides)}, "
                f"d={self.params.get('d')}, lam={self.params.get('lam')})")

    @property
    def n_cells(self) -> int:
        return len(self.cell_start) - 1

    @property
    def on_boundary(self) -> np.ndarray:
        """Bool per cell vertex: the cell edge starting there lies on the disk boundary."""
        return self.sides.on_boundary

    @property
    def is_rim(self) -> np.ndarray:
        """Bool per cell: the cell has at least one edge on the disk boundary."""
        return self.sides.is_rim

    def cell_vertices(self, c: int) -> np.ndarray:
        """Vertices of cell ``c``, (k, 2) in m, CCW."""
        return self.vertices[self.cell_start[c]:self.cell_start[c + 1]]

    def _fan(self):
        # Coordinates relative to each cell's first vertex keep the shoelace sums accurate.
        first = np.repeat(self.vertices[self.cell_start[:-1]], np.diff(self.cell_start), axis=0)
        a, b = self.vertices - first, self.vertices[self._next] - first
        return first, a, b, a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]

    def areas(self) -> np.ndarray:
        """Cell areas, (n_cells,) in m^2 (positive for CCW cells)."""
        return 0.5 * np.add.reduceat(self._fan()[3], self.cell_start[:-1])

    def centroids(self) -> np.ndarray:
        """Cell centroids (centres of area), (n_cells, 2) in m."""
        first, a, b, cross = self._fan()
        start = self.cell_start[:-1]
        moment = np.add.reduceat((a + b) * cross[:, None], start, axis=0)
        area2 = np.add.reduceat(cross, start)
        return first[start] + moment / (3.0 * area2[:, None])


def _find_sides(vertices, nxt, cell, cell_start) -> Sides:
    """Pair every cell edge with the reversed edge of a neighbour (bit-exact endpoints)."""
    n = len(vertices)
    void = np.dtype((np.void, 32))
    fwd = np.hstack([vertices, vertices[nxt]])
    rev = np.hstack([vertices[nxt], vertices])
    index = dict(zip(fwd.view(void).ravel().tolist(), range(n)))
    if len(index) != n:
        raise ValueError("two cell edges are identical: cells overlap")
    partner = np.array([index.get(key, -1) for key in rev.view(void).ravel().tolist()],
                       dtype=np.int64)
    on_boundary = partner < 0
    q = np.flatnonzero(~on_boundary)
    if np.any(cell[q] == cell[partner[q]]):
        raise ValueError("a cell edge is matched within its own cell: degenerate cell")
    q = q[cell[q] < cell[partner[q]]]
    r = partner[q]
    order = np.lexsort((q, cell[r], cell[q]))
    q, r = q[order], r[order]
    p0, p1 = vertices[q], vertices[nxt[q]]
    is_rim = np.zeros(len(cell_start) - 1, dtype=bool)
    is_rim[cell[on_boundary]] = True
    return Sides(cell_i=cell[q], cell_j=cell[r], k_i=q - cell_start[cell[q]],
                 k_j=r - cell_start[cell[r]], p0=p0, p1=p1,
                 length=np.hypot(*(p1 - p0).T), on_boundary=on_boundary, is_rim=is_rim)


# ---------------------------------------------------------------- seeds (RSA)

@njit(cache=True)
def _rsa_scan(cand, boundary, r_in2, r, lo, h, head, link, pts, n_placed, run, max_attempts):
    """Offer candidates in order; return (n_placed, consecutive rejections, candidates tested).

    A candidate counts as an attempt only if it is strictly inside the polygon;
    it is rejected if closer than ``r`` to a placed seed.  ``head``/``link``
    is a linked-list grid of cell size ``h >= r``, so a 3x3 block of grid
    cells holds every possible conflict.
    """
    nb = boundary.shape[0]
    nx, ny = head.shape
    n_target = pts.shape[0]
    tested = 0
    for q in range(cand.shape[0]):
        if n_placed == n_target or run >= max_attempts:
            break
        x, y = cand[q, 0], cand[q, 1]
        if x * x + y * y >= r_in2:  # the inscribed-circle shortcut skips the full test
            inside = True
            for m in range(nb):
                ax, ay = boundary[m, 0], boundary[m, 1]
                bx, by = boundary[(m + 1) % nb, 0], boundary[(m + 1) % nb, 1]
                if (bx - ax) * (y - ay) - (by - ay) * (x - ax) <= 0.0:
                    inside = False
                    break
            if not inside:
                continue
        tested += 1
        ix = min(max(int((x - lo[0]) / h), 0), nx - 1)
        iy = min(max(int((y - lo[1]) / h), 0), ny - 1)
        ok = True
        if r > 0.0:
            for gx in range(max(ix - 1, 0), min(ix + 2, nx)):
                for gy in range(max(iy - 1, 0), min(iy + 2, ny)):
                    p = head[gx, gy]
                    while p >= 0:
                        dx, dy = pts[p, 0] - x, pts[p, 1] - y
                        if dx * dx + dy * dy < r * r:
                            ok = False
                            break
                        p = link[p]
                    if not ok:
                        break
                if not ok:
                    break
        if ok:
            pts[n_placed, 0], pts[n_placed, 1] = x, y
            link[n_placed] = head[ix, iy]
            head[ix, iy] = n_placed
            n_placed += 1
            run = 0
        else:
            run += 1
    return n_placed, run, tested


def _rsa(boundary, n_v, r, seed, max_attempts):
    """RSA of up to ``n_v`` seeds at spacing ``r`` (m); returns (seeds, attempts)."""
    rng = np.random.default_rng(seed)
    lo, hi = boundary.min(axis=0), boundary.max(axis=0)
    # Grid cell size r (coarser when r is tiny, to bound the grid to ~4 n_v cells).
    h = max(r, float(np.max(hi - lo)) / (2.0 * math.sqrt(n_v)))
    nx, ny = (int(math.ceil(float(e) / h)) + 1 for e in hi - lo)
    head = np.full((nx, ny), -1, dtype=np.int64)
    link = np.full(n_v, -1, dtype=np.int64)
    pts = np.empty((n_v, 2))
    apothem = float(np.min(np.hypot(*(0.5 * (boundary + np.roll(boundary, -1, axis=0))).T)))
    r_in2 = (0.999 * apothem) ** 2
    placed, run, attempts = 0, 0, 0
    while placed < n_v and run < max_attempts:
        cand = lo + (hi - lo) * rng.random((_RSA_BATCH, 2))
        placed, run, tested = _rsa_scan(cand, boundary, r_in2, r, lo, h, head, link, pts,
                                        placed, run, max_attempts)
        attempts += tested
    return pts[:placed], attempts


def _largest_reachable_lam(boundary, n_v, d0, lam, seed, max_attempts):
    """Bisect lam in [lam/2, lam) with RSA trials of the same seed and attempt budget.

    ``lam/2`` (coverage < 0.2, far below jamming) always succeeds; the returned
    value is the largest lam that succeeded, within ``lam / 2**(steps+1)``.
    """
    lo, hi = 0.5 * lam, lam
    for _ in range(_BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        if len(_rsa(boundary, n_v, mid * d0, seed, max_attempts)[0]) == n_v:
            lo = mid
        else:
            hi = mid
    return lo


# ---------------------------------------------------------------- Voronoi cells

@njit(cache=True)
def _cut_point(c, lab, m, boundary, pts):
    """Point where the edge labelled ``lab`` of cell ``c`` crosses boundary line ``m``.

    Computed only from the labels, so every cell gets bit-identical points:
    a Voronoi edge (``lab >= 0``, the neighbour seed) is the bisector of seeds
    ``min(c, lab)`` and ``max(c, lab)``; a boundary edge (``lab = -1 - mm``)
    meets an adjacent line at a polygon corner, taken verbatim.
    """
    nb = boundary.shape[0]
    bx, by = boundary[m, 0], boundary[m, 1]
    m1 = (m + 1) % nb
    ex, ey = boundary[m1, 0] - bx, boundary[m1, 1] - by
    if lab >= 0:
        a, b = min(c, lab), max(c, lab)
        nx, ny = pts[b, 0] - pts[a, 0], pts[b, 1] - pts[a, 1]
        ox, oy = 0.5 * (pts[a, 0] + pts[b, 0]), 0.5 * (pts[a, 1] + pts[b, 1])
    else:
        mm = -1 - lab
        if mm == (m + nb - 1) % nb:
            return bx, by
        if mm == m1:
            return boundary[m1, 0], boundary[m1, 1]
        mm1 = (mm + 1) % nb
        ox, oy = boundary[mm, 0], boundary[mm, 1]
        nx, ny = -(boundary[mm1, 1] - oy), boundary[mm1, 0] - ox
    t = ((ox - bx) * nx + (oy - by) * ny) / (ex * nx + ey * ny)
    return bx + t * ex, by + t * ey


@njit(cache=True)
def _clip_cells(verts, labels, start, boundary, pts):
    """Sutherland-Hodgman clip of every cell against every boundary line, in index order.

    Each edge carries a label (neighbour seed, or ``-1 - m`` for boundary side
    ``m``); a vertex is emitted with the label of the edge leaving it.  Every
    cell applies the same lines in the same order and every new point comes
    from :func:`_cut_point`, so shared edges are clipped identically.  Exact
    consecutive duplicates (zero-length edges) are dropped at the end.
    """
    nb = boundary.shape[0]
    n_cells = start.shape[0] - 1
    cap = np.max(start[1:] - start[:-1]) + nb + 1
    bx = np.empty((2, cap))
    by = np.empty((2, cap))
    bl = np.empty((2, cap), dtype=np.int64)
    side = np.empty(cap)
    out_v = np.empty((verts.shape[0] + 4 * nb, 2))
    out_l = np.empty(verts.shape[0] + 4 * nb, dtype=np.int64)
    out_start = np.zeros(n_cells + 1, dtype=np.int64)
    n_out = 0
    for c in range(n_cells):
        cnt = start[c + 1] - start[c]
        for q in range(cnt):
            bx[0, q], by[0, q] = verts[start[c] + q, 0], verts[start[c] + q, 1]
            bl[0, q] = labels[start[c] + q]
        cur = 0
        for m in range(nb):
            ax, ay = boundary[m, 0], boundary[m, 1]
            ex, ey = boundary[(m + 1) % nb, 0] - ax, boundary[(m + 1) % nb, 1] - ay
            all_in = True
            for q in range(cnt):
                side[q] = ex * (by[cur, q] - ay) - ey * (bx[cur, q] - ax)
                if side[q] < 0.0:
                    all_in = False
            if all_in:
                continue
            new, k = 1 - cur, 0
            for q in range(cnt):
                q2 = (q + 1) % cnt
                s_in, e_in = side[q] >= 0.0, side[q2] >= 0.0
                if s_in:
                    bx[new, k], by[new, k], bl[new, k] = bx[cur, q], by[cur, q], bl[cur, q]
                    k += 1
                if s_in != e_in:
                    bx[new, k], by[new, k] = _cut_point(c, bl[cur, q], m, boundary, pts)
                    bl[new, k] = -1 - m if s_in else bl[cur, q]
                    k += 1
            cnt, cur = k, new
            if cnt < 3:
                raise ValueError("a Voronoi cell vanished when clipped to the disk")
        if n_out + cnt > out_v.shape[0]:
            grow = max(out_v.shape[0], cnt)
            out_v = np.concatenate((out_v, np.empty((grow, 2))))
            out_l = np.concatenate((out_l, np.empty(grow, dtype=np.int64)))
        for q in range(cnt):
            q2 = (q + 1) % cnt
            if bx[cur, q] == bx[cur, q2] and by[cur, q] == by[cur, q2]:
                continue
            out_v[n_out, 0], out_v[n_out, 1], out_l[n_out] = bx[cur, q], by[cur, q], bl[cur, q]
            n_out += 1
        out_start[c + 1] = n_out
    return out_v[:n_out], out_l[:n_out], out_start


def _voronoi_cells(seeds, boundary, d):
    """Voronoi cells of ``seeds`` clipped to ``boundary``: (vertices, cell_start, n_merged)."""
    n = len(seeds)
    phi = 2.0 * math.pi * np.arange(_N_DUMMY) / _N_DUMMY
    ring = _DUMMY_RADIUS * d * np.column_stack([np.cos(phi), np.sin(phi)])
    pts = np.vstack([seeds, ring])
    tri = Delaunay(pts)
    if len(tri.coplanar):
        raise ValueError("duplicate seeds: Delaunay triangulation dropped points")
    s = tri.simplices.astype(np.int64)
    a, b, c = pts[s[:, 0]], pts[s[:, 1]], pts[s[:, 2]]
    u, v = b - a, c - a
    cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    s[cross < 0] = s[cross < 0][:, [0, 2, 1]]  # orient every triangle CCW
    # One circumcentre per triangle: the Voronoi vertices, shared bit-exactly by all cells.
    uu, vv = np.sum(u * u, axis=1), np.sum(v * v, axis=1)
    cc = a + np.column_stack([v[:, 1] * uu - u[:, 1] * vv, u[:, 0] * vv - v[:, 0] * uu]) / (2.0 * cross[:, None])
    centroid = (a + b + c) / 3.0
    # Near-cocircular seeds give circumcentres closer than _MERGE_TOL*d: merge each
    # cluster of adjacent triangles onto its lowest index, so all cells agree.
    nt = len(s)
    t0 = np.repeat(np.arange(nt), 3)
    t1 = tri.neighbors.ravel()
    close = (t1 > t0)
    close[close] = np.hypot(*(cc[t0[close]] - cc[t1[close]]).T) < _MERGE_TOL * d
    n_comp, comp = connected_components(coo_matrix((np.ones(close.sum()), (t0[close], t1[close])),
                                                   shape=(nt, nt)), directed=False)
    rep = np.full(n_comp, nt, dtype=np.int64)
    np.minimum.at(rep, comp, np.arange(nt))
    vid = rep[comp]
    # Fan of triangles around each real seed p, CCW by the angle of their centroids;
    # the Voronoi edge from triangle (p, j, k) to the next one is dual to Delaunay edge (p, k).
    P = s.T.ravel()
    J = s[:, [1, 2, 0]].T.ravel()
    K = s[:, [2, 0, 1]].T.ravel()
    T = np.tile(np.arange(nt), 3)
    real = P < n
    P, J, K, T = P[real], J[real], K[real], T[real]
    ang = np.arctan2(centroid[T, 1] - pts[P, 1], centroid[T, 0] - pts[P, 0])
    order = np.lexsort((ang, P))
    P, J, K, T = P[order], J[order], K[order], T[order]
    start = np.concatenate([[0], np.cumsum(np.bincount(P, minlength=n))])
    idx = np.arange(len(P))
    nxt = np.where(idx + 1 == start[P + 1], start[P], idx + 1)
    if not np.array_equal(K, J[nxt]):
        raise ValueError("Delaunay fan around a seed is not closed")
    keep = vid[T] != vid[T[nxt]]
    start = np.concatenate([[0], np.cumsum(np.bincount(P[keep], minlength=n))])
    verts, labels, cell_start = _clip_cells(np.ascontiguousarray(cc[vid[T[keep]]]), K[keep],
                                            start, boundary, pts)
    if np.any(labels >= n):
        raise ValueError("a cell edge facing a dummy seed survived the clipping")
    return verts, cell_start, int(nt - n_comp)


# ---------------------------------------------------------------- public generator


def generate(d: float, *, n_v: int | None = None, d0: float | None = None, lam: float = 0.8,
             seed: int = 0, boundary_sides: int | None = None, pole: str = "flat",
             max_attempts: int = _MAX_ATTEMPTS) -> Tessellation:
    """Cut a disk of diameter ``d`` (m) into Voronoi cells (bonded-cell model).

    Give exactly one of ``n_v`` (number of cells, >= 2) and ``d0`` (mean cell
    size, m): ``n_v = round(S / d0**2)`` or ``d0 = sqrt(S / n_v)`` with ``S``
    the area of the disk polygon (m^2).  Seeds are placed by random sequential
    addition, uniform in the polygon, with minimum spacing ``lam * d0``,
    ``0 <= lam < 1``, drawn from ``np.random.default_rng(seed)``; the result
    is bit-for-bit deterministic.  ``boundary_sides`` defaults to
    ``max(32, 4 * ceil(pi * d / (2 * d0) / 4))`` (polygon side ~ d0/2), where
    for ``n_v`` given ``d0`` is first estimated from the circle area
    ``pi d^2 / 4``.  ``pole`` is passed to :func:`disk_polygon`.

    RSA jams (coverage ~0.547 in bulk, i.e. lam ~0.83, lower near the wall).
    After ``max_attempts`` consecutive rejected candidates a ``ValueError``
    reports how many seeds were placed and the largest lam that reached
    ``n_v``, estimated by a bisection of 7 RSA trials (same seed and budget)
between ``lam/2`` and ``lam``.

    ``params`` records the inputs plus ``S`` (m^2), ``rsa_attempts``,
    ``n_merged_vertices`` (Voronoi vertices merged because closer than
    1e-12 d), ``n_short_sides`` (interior sides shorter than 0.05 d0; they are
    kept) and ``min_side_over_d0``.
    """
    d = _check_positive("d", d)
    if (n_v is None) == (d0 is None):
        raise ValueError(f"give exactly one of n_v and d0, got n_v={n_v!r}, d0={d0!r}")
    if n_v is not None and not (_is_int(n_v) and n_v >= 2):
        raise ValueError(f"n_v must be an integer >= 2, got {n_v!r}")
    if d0 is not None:
        d0 = _check_positive("d0", d0)
    if not (isinstance(lam, (int, float, np.integer, np.floating)) and not isinstance(lam, bool)
            and 0.0 <= lam < 1.0):
        raise ValueError(f"lam must be a number in [0, 1), got {lam!r}")
    if not (_is_int(seed) and seed >= 0):
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if not (_is_int(max_attempts) and max_attempts >= 1):
        raise ValueError(f"max_attempts must be a positive integer, got {max_attempts!r}")
    boundary, boundary_sides, n_v, d0 = disk_size(d, n_v=n_v, d0=d0, boundary_sides=boundary_sides, pole=pole)
    S = _polygon_area(boundary)
    lam = float(lam)
    seeds, attempts = _rsa(boundary, n_v, lam * d0, int(seed), int(max_attempts))
    if len(seeds) < n_v:
        best = _largest_reachable_lam(boundary, n_v, d0, lam, int(seed), int(max_attempts))
        raise ValueError(
            f"lam={lam!r} is past jamming for n_v={n_v}: random sequential addition placed "
            f"{len(seeds)} of {n_v} seeds before {max_attempts} consecutive rejections; "
            f"the largest lam that reached n_v (bisection, {_BISECTION_STEPS} RSA trials, "
            f"same seed and budget) is about {best:.2f}")
    vertices, cell_start, n_merged = _voronoi_cells(seeds, boundary, d)
    params = dict(d=d, n_v=n_v, d0=d0, lam=lam, seed=int(seed), boundary_sides=int(boundary_sides),
                  pole=pole, max_attempts=int(max_attempts), S=S, rsa_attempts=int(attempts),
                  n_merged_vertices=n_merged)
    tess = Tessellation(vertices=vertices, cell_start=cell_start, seeds=seeds,
                        boundary=boundary, params=params)
    length = tess.sides.length
    params["n_short_sides"] = int(np.count_nonzero(length < _SHORT_SIDE * d0))
    params["min_side_over_d0"] = float(length.min() / d0)
    return tess

"""Contact elements: bonded sides, polygon–wall and polygon–polygon contacts.

Every contact *element* couples two bodies ``a`` and ``b``. Its impulse acts
on ``b`` and its opposite on ``a``; the unit normal ``n`` points from ``a``
to ``b`` and the tangent is ``t = (-n_y, n_x)``. An element has three rows of
unknowns (impulses, N·s/m):

* row 0 — normal impulse at point 1 (>= 0 is compressive);
* row 1 — normal impulse at point 2 (only when ``npts == 2``);
* row 2 — tangential impulse.

A bonded side has two points (its two end points) and ONE tangential unknown:
tangential forces applied anywhere on the side's line have the same line of
action, so only their sum is mechanically meaningful — which is exactly the
quantity the paper's shear criterion bounds. Detected contacts have one point
each. Each row stores its Jacobian as (dx, dy, wa, wb): the relative velocity
is ``u = dx (v_bx - v_ax) + dy (v_by - v_ay) + wb ω_b - wa ω_a``.

Gaps ``g`` (m) are positive when the surfaces are apart; a contact whose gap
is below the alert distance enters the solve with the Signorini condition on
``u_n + max(g - g_tol, 0)/(θ h)`` (it may close the gap within the step but
not overshoot it; g_tol = 1e-3 × alert). Bonded sides are glued: their
condition is on ``u_n`` alone.
"""

from __future__ import annotations

import numpy as np
from numba import njit

EDGE_IDS = 64  # edges told apart per polygon in a polygon-polygon key (Voronoi cells have far fewer)
KEY_FEATURES = 2 * EDGE_IDS * EDGE_IDS  # room for features (vertex/edge ids) inside one warm-start key


@njit(cache=True)
def world_vertices(pos, ang, vstart, lverts, out):
    """World coordinates of every polygon vertex (body frame rotated by ``ang``)."""
    nb = pos.shape[0]
    for b in range(nb):
        c = np.cos(ang[b])
        s = np.sin(ang[b])
        for k in range(vstart[b], vstart[b + 1]):
            x = lverts[k, 0]
            y = lverts[k, 1]
            out[k, 0] = pos[b, 0] + c * x - s * y
            out[k, 1] = pos[b, 1] + s * x + c * y


@njit(cache=True)
def _fill_row(J, e, row, dx, dy, ax, ay, bx, by):
    """Jacobian row for direction (dx, dy) at arms a=(ax, ay), b=(bx, by)."""
    J[e, row, 0] = dx
    J[e, row, 1] = dy
    J[e, row, 2] = ax * dy - ay * dx
    J[e, row, 3] = bx * dy - by * dx


@njit(cache=True)
def delassus(ne, ea, eb, npts, J, inv_m, W):
    """Local Delassus matrices W_e = J_e M⁻¹ J_eᵀ (3×3 per element, unused rows zero)."""
    for e in range(ne):
        a = ea[e]
        b = eb[e]
        for k in range(3):
            for m in range(3):
                W[e, k, m] = 0.0
        for k in range(3):
            if k == 1 and npts[e] == 1:
                continue
            for m in range(k, 3):
                if m == 1 and npts[e] == 1:
                    continue
                w = (
                    (inv_m[a, 0] + inv_m[b, 0]) * J[e, k, 0] * J[e, m, 0]
                    + (inv_m[a, 1] + inv_m[b, 1]) * J[e, k, 1] * J[e, m, 1]
                    + inv_m[a, 2] * J[e, k, 2] * J[e, m, 2]
                    + inv_m[b, 2] * J[e, k, 3] * J[e, m, 3]
                )
                W[e, k, m] = w
                W[e, m, k] = w


@njit(cache=True)
def bond_elements(
    nbond, bond_a, bond_b, bond_la, bond_lb, bond_ln, bond_npts, bond_side, side_intact, pos, ang, e0, ea, eb, npts, J,
    gap, pts, key, bond_of
):
    """Append one element per bond unit whose side still holds cohesion, at the given configuration.

    A unit with ``bond_npts`` 2 is a whole side: a two-point element with one shared
    tangential row at the side's midpoint. A unit with ``bond_npts`` 1 is one end point
    of a side (the ``point`` law): a one-point element with its own tangential row at
    that point; it stays in the solve while its side has cohesion at either point.
    ``bond_la/lb`` (nbond, 2, 2): the unit's point(s) in the frames of a and b;
    ``bond_ln`` (nbond, 2): a's outward side normal in a's frame; ``bond_side`` maps a
    unit to its side and ``side_intact`` says which sides hold cohesion. The gap at a
    point is the separation of a's and b's copies of it along the normal. Returns the
    new element count.
    """
    e = e0
    for i in range(nbond):
        if not side_intact[bond_side[i]]:
            continue
        a = bond_a[i]
        b = bond_b[i]
        ca = np.cos(ang[a])
        sa = np.sin(ang[a])
        cb = np.cos(ang[b])
        sb = np.sin(ang[b])
        nx = ca * bond_ln[i, 0] - sa * bond_ln[i, 1]
        ny = sa * bond_ln[i, 0] + ca * bond_ln[i, 1]
        mx = 0.0
        my = 0.0
        np_i = bond_npts[i]
        for p in range(np_i):
            pax = pos[a, 0] + ca * bond_la[i, p, 0] - sa * bond_la[i, p, 1]
            pay = pos[a, 1] + sa * bond_la[i, p, 0] + ca * bond_la[i, p, 1]
            pbx = pos[b, 0] + cb * bond_lb[i, p, 0] - sb * bond_lb[i, p, 1]
            pby = pos[b, 1] + sb * bond_lb[i, p, 0] + cb * bond_lb[i, p, 1]
            px = 0.5 * (pax + pbx)
            py = 0.5 * (pay + pby)
            pts[e, p, 0] = px
            pts[e, p, 1] = py
            gap[e, p] = (pbx - pax) * nx + (pby - pay) * ny
            _fill_row(J, e, p, nx, ny, px - pos[a, 0], py - pos[a, 1], px - pos[b, 0], py - pos[b, 1])
            mx += 0.5 * px
            my += 0.5 * py
        if np_i == 1:
            mx = pts[e, 0, 0]
            my = pts[e, 0, 1]
            pts[e, 1, 0] = mx
            pts[e, 1, 1] = my
            gap[e, 1] = 0.0
            for m in range(4):
                J[e, 1, m] = 0.0
        _fill_row(J, e, 2, -ny, nx, mx - pos[a, 0], my - pos[a, 1], mx - pos[b, 0], my - pos[b, 1])
        ea[e] = a
        eb[e] = b
        npts[e] = np_i
        key[e] = -1 - i
        bond_of[e] = i
        e += 1
    return e


@njit(cache=True)
def _point_element(e, a, b, nx, ny, px, py, g, pos, ea, eb, npts, J, gap, pts, key, bond_of, k):
    ea[e] = a
    eb[e] = b
    npts[e] = 1
    pts[e, 0, 0] = px
    pts[e, 0, 1] = py
    pts[e, 1, 0] = px
    pts[e, 1, 1] = py
    gap[e, 0] = g
    gap[e, 1] = 0.0
    _fill_row(J, e, 0, nx, ny, px - pos[a, 0], py - pos[a, 1], px - pos[b, 0], py - pos[b, 1])
    for m in range(4):
        J[e, 1, m] = 0.0
    _fill_row(J, e, 2, -ny, nx, px - pos[a, 0], py - pos[a, 1], px - pos[b, 0], py - pos[b, 1])
    key[e] = k
    bond_of[e] = -1


@njit(cache=True)
def wall_elements(
    walls, wall_normal, polys, radius, vstart, wv, pos, alert, e0, cap, ea, eb, npts, J, gap, pts, key, bond_of
):
    """Append polygon-vertex vs wall contacts with gap < ``alert``.

    A wall is the half-plane behind the line through its body position with
    outward unit normal ``wall_normal`` (walls translate, never rotate). The
    bounding-circle test makes this one dot product per polygon and wall, so
    only polygons at the wall (rim cells of a disk) are examined vertex by
    vertex. Returns the element count, or -1 if ``cap`` would be exceeded.
    """
    nb = pos.shape[0]
    e = e0
    for w in walls:
        nx = wall_normal[w, 0]
        ny = wall_normal[w, 1]
        for b in polys:
            dc = (pos[b, 0] - pos[w, 0]) * nx + (pos[b, 1] - pos[w, 1]) * ny
            if dc - radius[b] > alert:
                continue
            for k in range(vstart[b], vstart[b + 1]):
                g = (wv[k, 0] - pos[w, 0]) * nx + (wv[k, 1] - pos[w, 1]) * ny
                if g < alert:
                    if e >= cap:
                        return -1
                    px = wv[k, 0] - 0.5 * g * nx
                    py = wv[k, 1] - 0.5 * g * ny
                    kk = (w * nb + b) * KEY_FEATURES + (k - vstart[b])
                    _point_element(e, w, b, nx, ny, px, py, g, pos, ea, eb, npts, J, gap, pts, key, bond_of, kk)
                    e += 1
    return e


@njit(cache=True)
def _edge(wv, start, n, i):
    """Edge i of the polygon whose n vertices start at ``start``: origin, direction, length."""
    x1 = wv[start + i, 0]
    y1 = wv[start + i, 1]
    ex = wv[start + (i + 1) % n, 0] - x1
    ey = wv[start + (i + 1) % n, 1] - y1
    return x1, y1, ex, ey, np.sqrt(ex * ex + ey * ey)


@njit(cache=True)
def _max_separation(wv, s1, e1, s2, e2):
    """Largest separation of polygon 2 from an edge of polygon 1 (SAT), and that edge."""
    n1 = e1 - s1
    best = -1e300
    best_edge = 0
    for i in range(n1):
        x1, y1, ex, ey, ln = _edge(wv, s1, n1, i)
        if ln == 0.0:
            continue
        nx = ey / ln
        ny = -ex / ln
        smin = 1e300
        for k in range(s2, e2):
            s = (wv[k, 0] - x1) * nx + (wv[k, 1] - y1) * ny
            if s < smin:
                smin = s
        if smin > best:
            best = smin
            best_edge = i
    return best, best_edge


@njit(cache=True)
def _bonded(a, b, adj_start, adj_body, adj_bond, side_intact):
    for k in range(adj_start[a], adj_start[a + 1]):
        if adj_body[k] == b:
            return side_intact[adj_bond[k]]
    return False


@njit(cache=True)
def polygon_elements(
    polys,
    radius,
    vstart,
    wv,
    pos,
    alert,
    adj_start,
    adj_body,
    adj_bond,
    side_intact,
    e0,
    cap,
    ea,
    eb,
    npts,
    J,
    gap,
    pts,
    key,
    bond_of,
):
    """Append polygon–polygon contacts (pairs not joined by an intact bond).

    Broad phase: a uniform grid of pitch 2·max radius + alert on the polygon
    centres, so each polygon is tested against its 3×3 grid neighbourhood
    (O(n)). Narrow phase: separating axes; the edge of largest separation is
    the reference face, the most anti-parallel edge of the other polygon is
    clipped to the reference face's side lines, giving up to two points —
    two for face-to-face contact, as the shadow-overlap method does.
    Returns the element count, or -1 if ``cap`` would be exceeded.
    """
    nb = pos.shape[0]
    npoly = polys.shape[0]
    if npoly < 2:
        return e0
    rmax = 0.0
    xmin = 1e300
    ymin = 1e300
    xmax = -1e300
    ymax = -1e300
    for b in polys:
        rmax = max(rmax, radius[b])
        xmin = min(xmin, pos[b, 0])
        ymin = min(ymin, pos[b, 1])
        xmax = max(xmax, pos[b, 0])
        ymax = max(ymax, pos[b, 1])
    pitch = 2.0 * rmax + alert
    gx = int((xmax - xmin) / pitch) + 1
    gy = int((ymax - ymin) / pitch) + 1
    # Counting sort of polygons into grid cells (deterministic order).
    cell_of = np.empty(npoly, dtype=np.int64)
    count = np.zeros(gx * gy + 1, dtype=np.int64)
    for q in range(npoly):
        b = polys[q]
        ix = int((pos[b, 0] - xmin) / pitch)
        iy = int((pos[b, 1] - ymin) / pitch)
        cell_of[q] = ix * gy + iy
        count[cell_of[q] + 1] += 1
    for c in range(gx * gy):
        count[c + 1] += count[c]
    order = np.empty(npoly, dtype=np.int64)
    fill = count[:-1].copy()
    for q in range(npoly):
        order[fill[cell_of[q]]] = q
        fill[cell_of[q]] += 1
    e = e0
    for q in range(npoly):
        a = polys[q]
        ix = cell_of[q] // gy
        iy = cell_of[q] % gy
        for jx in range(max(ix - 1, 0), min(ix + 2, gx)):
            for jy in range(max(iy - 1, 0), min(iy + 2, gy)):
                c = jx * gy + jy
                for m in range(count[c], count[c + 1]):
                    b = polys[order[m]]
                    if b <= a:
                        continue
                    dx = pos[b, 0] - pos[a, 0]
                    dy = pos[b, 1] - pos[a, 1]
                    rr = radius[a] + radius[b] + alert
                    if dx * dx + dy * dy > rr * rr:
                        continue
                    if _bonded(a, b, adj_start, adj_body, adj_bond, side_intact):
                        continue
                    e = _collide(a, b, vstart, wv, pos, alert, nb, e, cap, ea, eb, npts, J, gap, pts, key, bond_of)
                    if e < 0:
                        return -1
    return e


@njit(cache=True)
def _collide(a, b, vstart, wv, pos, alert, nb, e, cap, ea, eb, npts, J, gap, pts, key, bond_of):
    sa, fa = vstart[a], vstart[a + 1]
    sb, fb = vstart[b], vstart[b + 1]
    sepa, edga = _max_separation(wv, sa, fa, sb, fb)
    if sepa > alert:
        return e
    sepb, edgb = _max_separation(wv, sb, fb, sa, fa)
    if sepb > alert:
        return e
    # Prefer a as reference unless b is clearly better: avoids flip-flopping.
    if sepb > sepa + 1e-9 * (abs(sepa) + alert):
        ref, inc, rs, rf, is_, if_, edge = b, a, sb, fb, sa, fa, edgb
    else:
        ref, inc, rs, rf, is_, if_, edge = a, b, sa, fa, sb, fb, edga
    x1, y1, tx, ty, ln = _edge(wv, rs, rf - rs, edge)
    tx /= ln
    ty /= ln
    nx = ty
    ny = -tx
    # Incident edge: most anti-parallel to the reference normal.
    ni = if_ - is_
    best = 1e300
    ie = 0
    for i in range(ni):
        _, _, ex, ey, le = _edge(wv, is_, ni, i)
        if le == 0.0:
            continue
        d = (ey * nx - ex * ny) / le
        if d < best:
            best = d
            ie = i
    px = np.empty(2)
    py = np.empty(2)
    px[0] = wv[is_ + ie, 0]
    py[0] = wv[is_ + ie, 1]
    px[1] = wv[is_ + (ie + 1) % ni, 0]
    py[1] = wv[is_ + (ie + 1) % ni, 1]
    # Clip the incident segment to the slab of the reference edge.
    lo = 0.0
    hi = ln
    s0 = (px[0] - x1) * tx + (py[0] - y1) * ty
    s1 = (px[1] - x1) * tx + (py[1] - y1) * ty
    if s0 == s1:
        return e
    for p in range(2):
        s = s0 if p == 0 else s1
        if s < lo or s > hi:
            target = lo if s < lo else hi
            f = (target - s0) / (s1 - s0)
            if f < 0.0 or f > 1.0:
                continue
        else:
            f = 0.0 if p == 0 else 1.0
        qx = px[0] + f * (px[1] - px[0])
        qy = py[0] + f * (py[1] - py[0])
        g = (qx - x1) * nx + (qy - y1) * ny
        if g >= alert:
            continue
        if e >= cap:
            return -1
        cx = qx - 0.5 * g * nx
        cy = qy - 0.5 * g * ny
        lo_b = min(ref, inc)
        hi_b = max(ref, inc)
        # The key names the two faces by body (the lower-numbered body's edge, then the other's)
        # and the point by its place along the lower body's edge, not by which face is the
        # reference: two near-parallel faces swap as reference with the sign of their tilt,
        # and the warm start must still find the same point's impulse. The incident edge runs
        # against the reference edge, so along the lower body's edge the order of the incident
        # edge's ends is p when the incident body is the lower one, reversed otherwise.
        lo_edge, hi_edge = (ie, edge) if inc == lo_b else (edge, ie)
        along = p if inc == lo_b else 1 - p
        feature = ((lo_edge % EDGE_IDS) * EDGE_IDS + hi_edge % EDGE_IDS) * 2 + along
        kk = (lo_b * nb + hi_b) * KEY_FEATURES + feature
        _point_element(e, ref, inc, nx, ny, cx, cy, g, pos, ea, eb, npts, J, gap, pts, key, bond_of, kk)
        e += 1
    return e


@njit(cache=True)
def warm_start(ne, key, r, r_base, prev_key_sorted, prev_r_sorted, prev_dr_sorted, bond_of, bond_r, bond_dr, extrap):
    """Initial impulses: bonds from their own history, detected contacts by key lookup.

    The previous step's impulse is extrapolated by ``extrap`` times its last
    increment: under steady loading of a rigid, sub-critical network the
    impulses grow linearly with the load, so ``extrap = 1`` starts NLGS at the
    exact answer. ``r_base`` receives the un-extrapolated previous impulse
    (to form the next increment).
    """
    nprev = prev_key_sorted.shape[0]
    for e in range(ne):
        i = bond_of[e]
        if i >= 0:
            for k in range(3):
                r_base[e, k] = bond_r[i, k]
                r[e, k] = bond_r[i, k] + extrap * bond_dr[i, k]
            continue
        lo = 0
        hi = nprev
        while lo < hi:
            mid = (lo + hi) // 2
            if prev_key_sorted[mid] < key[e]:
                lo = mid + 1
            else:
                hi = mid
        if lo < nprev and prev_key_sorted[lo] == key[e]:
            for k in range(3):
                r_base[e, k] = prev_r_sorted[lo, k]
                r[e, k] = prev_r_sorted[lo, k] + extrap * prev_dr_sorted[lo, k]
        else:
            for k in range(3):
                r_base[e, k] = 0.0
                r[e, k] = 0.0

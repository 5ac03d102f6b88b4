"""Direct tests of the polygon–polygon narrow phase, of warm-start keys and of the contact order.

The narrow phase (``bcm.contacts._collide``, reached through
``Simulation.contact_elements``) is checked on configurations with exact answers:
unit squares (L = 1 m) face to face and vertex on face, rigidly rotated about an
arbitrary point. Conventions of the engine (bcm/contacts.py):

* every detected contact point is its own element, ``npts == 1``, ``bond_of == -1``;
* ``ea`` owns the reference face, ``eb`` the incident edge; the normal
  ``n = J[e, 0, :2]`` is the reference face's outward normal (from ``ea`` to ``eb``),
  the tangent ``J[e, 2, :2] = (-n_y, n_x)``, and the angular entries are the arms'
  cross products ``J[e, k, 2] = (p - x_a) × d``, ``J[e, k, 3] = (p - x_b) × d``;
* the incident edge is clipped to the reference face's slab; the gap is the clipped
  incident point's distance to the reference face along ``n``; the contact point is the
  midpoint between the incident point and its projection, ``q - g n / 2``.

Geometric tolerance: 1e-12 m absolute (bodies of size 1 m, i.e. 1e-12 relative to the
body size; the round-off of the rotated vertex transforms is ~1e-15 m).

Then: warm-start keys across steps (``warm_start``: ``r = r_prev + extrapolate · (r_prev -
r_base_prev)`` for a contact whose key is found), and the invariant of
``interleaved_order`` (greedy colouring, visited colour by colour, stable within a
colour, so consecutive updates within a colour share no body).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bcm.brazilian import CrushParams, build
from bcm.contacts import EDGE_IDS, KEY_FEATURES
from bcm.scenes import Control, Material, Scene, SolverSettings
from bcm.solver import interleaved_order
from bcm.tessellation import generate

SQ = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
H = math.sqrt(0.5)
ALERT = 1e-2  # m
TOL = 1e-12  # m (and dimensionless for unit vectors): geometric tolerance
CENTRE = np.array([0.37, -1.23])  # arbitrary centre of the rigid rotations
ANGLES = (0.0, 0.3, 1.1, 2.5)
GAPS = (1e-4, -1e-5)  # a separation and a small overlap


def rot(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def diamond(u, g=0.0):
    """A unit square rotated 45°, CCW, its bottom vertex at (u, 1 + g)."""
    return np.array([[u, 1 + g], [u + H, 1 + g + H], [u, 1 + g + 2 * H], [u - H, 1 + g + H]])


def pair(polys, dt=1e-3, **kw):
    """Unbonded polygons compiled with alert ALERT (their start configuration must not overlap)."""
    kw.setdefault("solver", SolverSettings(dt=dt, alert=ALERT))
    return Scene(polygons=polys, bonds="none", **kw).compile()


def place(sim, shift, theta):
    """(pos, ang): the compiled configuration, body ``shift[0]`` translated by ``shift[1]``,
    then every body rotated rigidly by ``theta`` about CENTRE."""
    pos = sim.pos.copy()
    ang = sim.ang.copy()
    if shift is not None:
        pos[shift[0]] += shift[1]
    R = rot(theta)
    pos = CENTRE + (pos - CENTRE) @ R.T
    return pos, ang + theta


def detect(sim, pos, ang):
    """Polygon contacts at (pos, ang): a dict of the element arrays' first ne rows (copies)."""
    ne, nbe = sim.contact_elements(pos, ang, ALERT, bonds=False)
    assert nbe == 0
    out = {k: getattr(sim, k)[:ne].copy() for k in ("ea", "eb", "npts", "J", "gap", "pts", "key", "bond_of")}
    out["ne"] = ne
    out["pos"] = pos
    return out


def check_point_elements(c):
    """Structure every detected element must have (module docstring), to 1e-12."""
    for e in range(c["ne"]):
        assert c["npts"][e] == 1 and c["bond_of"][e] == -1
        assert c["gap"][e, 1] == 0.0 and np.all(c["J"][e, 1] == 0.0)
        assert np.all(c["pts"][e, 1] == c["pts"][e, 0])
        n = c["J"][e, 0, :2]
        t = c["J"][e, 2, :2]
        assert abs(np.hypot(*n) - 1.0) < TOL
        np.testing.assert_allclose(t, [-n[1], n[0]], rtol=0, atol=TOL)
        p = c["pts"][e, 0]
        arm_a = p - c["pos"][c["ea"][e]]
        arm_b = p - c["pos"][c["eb"][e]]
        for row, d in ((0, n), (2, t)):
            assert abs(c["J"][e, row, 2] - (arm_a[0] * d[1] - arm_a[1] * d[0])) < TOL
            assert abs(c["J"][e, row, 3] - (arm_b[0] * d[1] - arm_b[1] * d[0])) < TOL


def by_tangent(c, t):
    """Element indices sorted by their point's coordinate along ``t``."""
    return np.argsort(c["pts"][:, 0] @ t)


# ---------------------------------------------------------------------------
# 1. face to face
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("theta", ANGLES)
@pytest.mark.parametrize("g", GAPS)
@pytest.mark.parametrize("off", (0.0, 0.3))
def test_face_to_face_two_points_at_the_overlap_ends(theta, g, off):
    """B = unit square on top of A, shifted by ``off`` along the face, at separation g; the pair
    rotated rigidly by θ about CENTRE. Exactly two elements (A, B), at the ends of the faces'
    overlap [off, 1], each at the midpoint q - g n/2 of the gap, normal R (0, 1), gaps g."""
    sim = pair([SQ, SQ + [off, 1.0]])
    c = detect(sim, *place(sim, (1, [0.0, g]), theta))
    R = rot(theta)
    n = R @ [0.0, 1.0]
    assert c["ne"] == 2
    check_point_elements(c)
    assert list(c["ea"]) == [0, 0] and list(c["eb"]) == [1, 1]  # tie: A (body 0) is the reference
    want = CENTRE + (np.array([[off, 1 + g / 2], [1.0, 1 + g / 2]]) - CENTRE) @ R.T
    o = by_tangent(c, R @ [1.0, 0.0])
    np.testing.assert_allclose(c["pts"][o, 0], want, rtol=0, atol=TOL)
    np.testing.assert_allclose(c["J"][:, 0, :2], [n, n], rtol=0, atol=TOL)
    np.testing.assert_allclose(c["gap"][:, 0], [g, g], rtol=0, atol=TOL)
    assert abs(c["gap"][0, 0] - g) < 1e-9 * abs(g)  # gaps to 1e-9 relative even at 1e-5
    assert len(set(c["key"])) == 2


def test_face_to_face_beyond_alert_gives_no_contact():
    """Separation 1.5 alert: no element; 0.5 alert: the two."""
    sim = pair([SQ, SQ + [0.0, 1.0]])
    assert detect(sim, *place(sim, (1, [0.0, 1.5 * ALERT]), 1.1))["ne"] == 0
    assert detect(sim, *place(sim, (1, [0.0, 0.5 * ALERT]), 1.1))["ne"] == 2


# ---------------------------------------------------------------------------
# 2. vertex on face
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("theta", ANGLES)
@pytest.mark.parametrize("g", GAPS)
@pytest.mark.parametrize("u", (0.5, 0.2))
def test_vertex_on_face_one_point(theta, g, u):
    """A square rotated 45° with its bottom vertex at (u, 1 + g) above A's top face, the pair
    rotated by θ: exactly one element (A, B) at q - g n/2 = R (u, 1 + g/2), normal R (0, 1),
    gap g (the diamond's other clipped point is ~0.2–0.5 m away, beyond the alert)."""
    sim = pair([SQ, diamond(u)])
    c = detect(sim, *place(sim, (1, [0.0, g]), theta))
    R = rot(theta)
    assert c["ne"] == 1
    check_point_elements(c)
    assert (c["ea"][0], c["eb"][0]) == (0, 1)
    np.testing.assert_allclose(c["pts"][0, 0], CENTRE + R @ (np.array([u, 1 + g / 2]) - CENTRE), rtol=0, atol=TOL)
    np.testing.assert_allclose(c["J"][0, 0, :2], R @ [0.0, 1.0], rtol=0, atol=TOL)
    assert abs(c["gap"][0, 0] - g) < TOL and abs(c["gap"][0, 0] - g) < 1e-9 * abs(g)


# ---------------------------------------------------------------------------
# 3. the reference face does not change the contact
# ---------------------------------------------------------------------------
LOWER_UPPER = {
    "squares": (SQ, SQ + [0.0, 1.0]),
    "squares-offset": (SQ, SQ + [0.3, 1.0]),
    "small-under-bar": (0.4 * SQ, np.array([[-0.5, 0.4], [1.5, 0.4], [1.5, 0.8], [-0.5, 0.8]])),
}


@pytest.mark.parametrize("theta", (0.0, 1.1, 2.5))
@pytest.mark.parametrize("g", GAPS)
@pytest.mark.parametrize("case", sorted(LOWER_UPPER))
def test_swapping_bodies_swaps_the_reference_face_not_the_contact(case, g, theta):
    """Parallel faces tie in SAT and body 0 is then the reference: listing (lower, upper) makes the
    lower body's face the reference, (upper, lower) the upper's. Both give the same two points
    and gaps; the normal into the upper body is the same; and each element's Jacobian is the
    same physical one, J' = -J with the a/b angular columns exchanged (1e-12)."""
    lo, up = LOWER_UPPER[case]
    s1 = pair([lo, up])
    s2 = pair([up, lo])
    c1 = detect(s1, *place(s1, (1, [0.0, g]), theta))
    c2 = detect(s2, *place(s2, (0, [0.0, g]), theta))
    assert c1["ne"] == c2["ne"] == 2
    check_point_elements(c1)
    check_point_elements(c2)
    # the reference really changes: the lower body's face first, the upper body's second
    assert list(c1["ea"]) == [0, 0] and list(c2["ea"]) == [0, 0]  # body 0 is `lo` in s1, `up` in s2
    R = rot(theta)
    t = R @ [1.0, 0.0]
    n_up = R @ [0.0, 1.0]
    o1, o2 = by_tangent(c1, t), by_tangent(c2, t)
    np.testing.assert_allclose(c1["pts"][o1], c2["pts"][o2], rtol=0, atol=TOL)
    np.testing.assert_allclose(c1["gap"][o1, 0], c2["gap"][o2, 0], rtol=0, atol=TOL)
    np.testing.assert_allclose(c1["gap"][:, 0], g, rtol=0, atol=TOL)
    # normal into the upper body: +n where the upper body is eb (s1), -n where it is ea (s2)
    np.testing.assert_allclose(c1["J"][:, 0, :2], [n_up, n_up], rtol=0, atol=TOL)
    np.testing.assert_allclose(-c2["J"][:, 0, :2], [n_up, n_up], rtol=0, atol=TOL)
    J1, J2 = c1["J"][o1], c2["J"][o2]
    np.testing.assert_allclose(J2[:, :, :2], -J1[:, :, :2], rtol=0, atol=TOL)
    np.testing.assert_allclose(J2[:, :, 2], -J1[:, :, 3], rtol=0, atol=TOL)
    np.testing.assert_allclose(J2[:, :, 3], -J1[:, :, 2], rtol=0, atol=TOL)


@pytest.mark.parametrize("theta", (0.0, 0.3, 2.5))
def test_better_axis_of_body_b_makes_it_the_reference(theta):
    """Vertex on face with the diamond listed first: its own faces separate worse (SAT -0.35 m)
    than A's top face (g), so A (now body 1) is taken as the reference. The element is the
    same as with A listed first: ea = A, eb = diamond, same point, normal, gap and Jacobian
    (1e-12), and its key names the same two edges, the lower-numbered body's first."""
    g = 1e-4
    s1 = pair([SQ, diamond(0.2)])
    s2 = pair([diamond(0.2), SQ])
    c1 = detect(s1, *place(s1, (1, [0.0, g]), theta))
    c2 = detect(s2, *place(s2, (0, [0.0, g]), theta))
    assert c1["ne"] == c2["ne"] == 1
    check_point_elements(c2)
    assert (c1["ea"][0], c1["eb"][0]) == (0, 1) and (c2["ea"][0], c2["eb"][0]) == (1, 0)
    e1, e2 = ((c["key"][0] % KEY_FEATURES) // 2 for c in (c1, c2))
    assert (e1 // EDGE_IDS, e1 % EDGE_IDS) == (e2 % EDGE_IDS, e2 // EDGE_IDS)  # (A's, diamond's) = swapped
    np.testing.assert_allclose(c2["pts"], c1["pts"], rtol=0, atol=TOL)
    np.testing.assert_allclose(c2["gap"], c1["gap"], rtol=0, atol=TOL)
    np.testing.assert_allclose(c2["J"], c1["J"], rtol=0, atol=TOL)


@pytest.mark.parametrize("theta", (0.0, 1.1))
@pytest.mark.parametrize("swap", (False, True))
def test_overhanging_block_statics_do_not_depend_on_the_reference(swap, theta):
    """B (unit square, 2500 kg/m) rests on fixed A overhanging by 0.3 under gravity (both rotated by
    θ with gravity): the two normal impulses follow the lever rule about B's centroid,
    r(x=0.3) = W 0.2/0.7 and r(x=1) = W 0.5/0.7 with W = m g dt, whichever face is the
    reference (B listed second or first); the tangential impulses cancel and B stays at rest."""
    R = rot(theta)
    lo, up = SQ @ R.T, (SQ + [0.3, 1.0]) @ R.T
    polys = [up, lo] if swap else [lo, up]
    ib, ia = (0, 1) if swap else (1, 0)
    dt, grav, mu = 1e-3, 9.81, 0.5
    sim = pair(polys, solver=SolverSettings(dt=dt, alert=ALERT, tol=1e-12, max_sweeps=100000),
               material=Material(mu_s=mu), controls={ia: Control("fixed")}, gravity=tuple(R @ [0.0, -grav]))
    info = sim.step()
    assert info.converged and sim.ne == 2
    W = 2500.0 * grav * dt
    n_up = R @ [0.0, 1.0]
    sgn = np.where(sim.eb[:2] == ib, 1.0, -1.0)  # impulse on eb along +J; on B along sgn·J
    np.testing.assert_allclose(sim.J[:2, 0, :2] * sgn[:, None], [n_up, n_up], rtol=0, atol=TOL)
    x = sim.pts[:2, 0] @ (R @ [1.0, 0.0])  # along A's bottom face, from A's corner at the origin
    o = np.argsort(x)
    np.testing.assert_allclose(x[o], [0.3, 1.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim.r[o, 0], [W * 0.2 / 0.7, W * 0.5 / 0.7], rtol=1e-8)
    assert abs(sim.r[0, 2] + sim.r[1, 2]) < 1e-8 * W
    assert np.max(np.abs(sim.vel[ib])) < 1e-8 * grav * dt


# ---------------------------------------------------------------------------
# 4. warm-start keys across steps
# ---------------------------------------------------------------------------
def record(sim):
    """key -> (r, r_base) of the detected (unbonded) elements of the last step."""
    ne = sim.ne
    return {int(k): (sim.r[e].copy(), sim.r_base[e].copy()) for e, k in enumerate(sim.key[:ne]) if sim.bond_of[e] < 0}


def test_resting_block_keys_persist_and_warm_start_extrapolates():
    """B resting centred on fixed A under gravity (μ 0.5, extrapolate 1): the two keys are the
    same on every step; step 1 converges to r_n = W/2 per point (W = m g dt); step 2's warm start
    is r_base = r1 and r = r1 + 1·(r1 - 0) = 2 r1 (no previous impulse before step 1); step 3's is
    r = r2 + (r2 - r1) = r1 (the impulse is steady). Relative 1e-9."""
    dt, grav = 1e-3, 9.81
    sim = pair([SQ, SQ + [0.0, 1.0]], solver=SolverSettings(dt=dt, alert=ALERT, tol=1e-12, max_sweeps=100000),
               material=Material(mu_s=0.5), controls={0: Control("fixed")}, gravity=(0.0, -grav))
    W = 2500.0 * grav * dt
    assert sim.step().converged
    keys1 = sorted(sim.key[: sim.ne])
    assert len(keys1) == 2
    np.testing.assert_allclose(sim.r[:2, 0], [W / 2, W / 2], rtol=1e-9)
    r1 = record(sim)
    sim.prepare_step()
    assert sorted(sim.key[: sim.ne]) == keys1
    for e in range(2):
        k = int(sim.key[e])
        np.testing.assert_allclose(sim.r_base[e], r1[k][0], rtol=0, atol=0)
        np.testing.assert_allclose(sim.r[e], 2 * r1[k][0], rtol=1e-15, atol=1e-300)
        assert sim.r[e, 0] == pytest.approx(W, rel=1e-9)
    assert sim.step().converged
    r2 = record(sim)
    sim.prepare_step()
    assert sorted(sim.key[: sim.ne]) == keys1
    for e in range(2):
        k = int(sim.key[e])
        np.testing.assert_allclose(sim.r[e], 2 * r2[k][0] - r1[k][0], rtol=1e-15, atol=1e-300)
        assert sim.r[e, 0] == pytest.approx(W / 2, rel=1e-9)


def test_sliding_block_keys_persist_while_the_points_move():
    """B pushed along fixed A (F = m g/2 > μ m g, μ 0.3, extrapolate 0.5) slides: over 8 steps
    the point at B's trailing corner moves, yet the two keys never change and every step's
    warm start is exactly r = r_prev + 0.5 (r_prev - r_base_prev) of the same key's previous
    step; B slides, so the friction impulses sum to μ times the normal ones (1e-8)."""
    dt, grav, mu = 1e-3, 9.81, 0.3
    m = 2500.0
    sim = pair([SQ, SQ + [0.0, 1.0]],
               solver=SolverSettings(dt=dt, alert=ALERT, tol=1e-12, max_sweeps=100000, extrapolate=0.5),
               material=Material(mu_s=mu), gravity=(0.0, -grav),
               controls={0: Control("fixed"), 1: Control("force", force=(0.5 * m * grav, 0.0, 0.0))})
    keys = None
    prev = None
    x_trail = []
    for n in range(8):
        sim.prepare_step()
        assert sim.ne == 2
        if keys is None:
            keys = sorted(sim.key[:2])
        assert sorted(sim.key[:2]) == keys
        for e in range(2):
            if prev is None:
                assert np.all(sim.r[e] == 0.0)
            else:
                rp, rb = prev[int(sim.key[e])]
                np.testing.assert_array_equal(sim.r_base[e], rp)
                np.testing.assert_allclose(sim.r[e], rp + 0.5 * (rp - rb), rtol=1e-15, atol=1e-300)
        assert sim.step().converged
        assert sim.vel[1, 0] > 0.0
        assert np.sum(sim.r[:2, 2]) == pytest.approx(mu * np.sum(sim.r[:2, 0]), rel=1e-8)
        x_trail.append(np.min(sim.pts[:2, 0, 0]))
        prev = record(sim)
    assert x_trail[-1] - x_trail[0] > 1e-6  # the trailing contact point moved


@pytest.mark.xfail(strict=True, reason="engine limitation: a polygon-polygon key names the reference and "
                   "incident edges; when a vertex's two edges swap as the incident one (the vertex bisector "
                   "crossing the face normal) the same vertex contact gets a new key and warm_start loses its "
                   "impulse for that step")
def test_vertex_contact_key_does_not_depend_on_the_incident_edge():
    """The diamond's bottom vertex on A's top face, the diamond turned by -1e-9 and +1e-9 rad about
    that vertex: the same contact (same point and gap, to 1e-12), so the same key."""
    g = 1e-4
    sim = pair([SQ, diamond(0.5, g)])
    v = np.array([0.5, 1 + g])
    cs = []
    for d in (-1e-9, 1e-9):
        pos, ang = sim.pos.copy(), sim.ang.copy()
        pos[1] = v + rot(d) @ (pos[1] - v)
        ang[1] += d
        cs.append(detect(sim, pos, ang))
    assert cs[0]["ne"] == cs[1]["ne"] == 1
    np.testing.assert_allclose(cs[0]["pts"], cs[1]["pts"], rtol=0, atol=TOL)
    np.testing.assert_allclose(cs[0]["gap"], cs[1]["gap"], rtol=0, atol=TOL)
    assert cs[0]["key"][0] == cs[1]["key"][0]


def test_reference_hysteresis_keeps_keys_under_round_off_tilt():
    """B overhanging A by 0.3 at gap 1e-4, B tilted by ±1e-13 rad: the SATs differ by ~1e-14 m,
    inside the 1e-9 (|sep| + alert) preference for body 0, so A stays the reference and the
    keys are those of the untilted pair."""
    sim = pair([SQ, SQ + [0.3, 1.0 + 1e-4]])
    base = detect(sim, sim.pos, sim.ang)
    for d in (-1e-13, 1e-13):
        ang = sim.ang.copy()
        ang[1] += d
        c = detect(sim, sim.pos, ang)
        assert list(c["ea"]) == [0, 0]
        assert list(c["key"]) == list(base["key"])


def test_face_contact_keys_survive_a_change_of_reference_face():
    """B overhanging A by 0.3 at gap 1e-4, tilted by -1e-7 and +1e-7 rad about its centroid: the
    two contacts are at the same places (x = 0.3 and x = 1 to 1e-7 m, gaps 1e-4 to 1e-7 m), but
    for -1e-7 B's face separates better and becomes the reference. The keys should not change."""
    sim = pair([SQ, SQ + [0.3, 1.0 + 1e-4]])
    cs = []
    for d in (-1e-7, 1e-7):
        ang = sim.ang.copy()
        ang[1] += d
        cs.append(detect(sim, sim.pos, ang))
    assert cs[0]["ne"] == cs[1]["ne"] == 2
    o0, o1 = by_tangent(cs[0], [1.0, 0.0]), by_tangent(cs[1], [1.0, 0.0])
    np.testing.assert_allclose(cs[0]["pts"][o0, 0], cs[1]["pts"][o1, 0], rtol=0, atol=2e-7)
    np.testing.assert_allclose(cs[0]["gap"][o0, 0], cs[1]["gap"][o1, 0], rtol=0, atol=2e-7)
    assert sorted(cs[0]["key"]) == sorted(cs[1]["key"])


# ---------------------------------------------------------------------------
# 5. interleaved order
# ---------------------------------------------------------------------------
MAXC = 64  # interleaved_order's colour cap (the last colour collects the overflow)


def greedy_colours(ea, eb, nb):
    """Reference of interleaved_order's docstring: each element, in storage order, takes the
    smallest colour not yet used at either of its bodies (capped at MAXC - 1)."""
    used = [set() for _ in range(nb)]
    col = []
    for a, b in zip(ea, eb):
        c = 0
        while c < MAXC - 1 and (c in used[a] or c in used[b]):
            c += 1
        used[a].add(c)
        used[b].add(c)
        col.append(c)
    return np.array(col, dtype=np.int64)


def check_interleaved(order, ea, eb, nb, ncol=None):
    """The invariants of interleaved_order on order (ne,). Returns the number of colours."""
    ne = len(ea)
    assert sorted(order.tolist()) == list(range(ne)), "not a permutation of range(ne)"
    col = greedy_colours(ea, eb, nb)
    # visited colour by colour, stable (storage order) within a colour
    np.testing.assert_array_equal(order, np.lexsort((np.arange(ne), col)))
    nc = int(col.max()) + 1 if ne else 0
    if ncol is not None:
        assert ncol == nc
    # within a colour below the overflow colour no two elements share a body ...
    for c in range(min(nc, MAXC - 1)):
        bodies = np.concatenate([ea[col == c], eb[col == c]])
        assert len(np.unique(bodies)) == len(bodies), f"colour {c} has two elements on one body"
    # ... so consecutive updates share a body only across a colour boundary
    oc = col[order]
    for i in range(ne - 1):
        e, f = order[i], order[i + 1]
        if {ea[e], eb[e]} & {ea[f], eb[f]}:
            assert oc[i] != oc[i + 1] or oc[i] == MAXC - 1, f"updates {i}, {i + 1} share a body"
    # greedy minimality: an element of colour c meets every colour c' < c at an earlier element
    for e in range(ne):
        for c in range(col[e]):
            earlier = np.arange(e)[col[:e] == c]
            meets = np.isin(ea[earlier], (ea[e], eb[e])) | np.isin(eb[earlier], (ea[e], eb[e]))
            assert np.any(meets), f"element {e} (colour {col[e]}) could have taken colour {c}"
    return nc


def test_interleaved_order_on_random_and_overflowing_graphs():
    """Direct calls: 300 random elements on 40 bodies (colours counted by the reference), and a star
    of 70 elements on one body: 64 colours, the 7 overflow elements all in the last colour."""
    rng = np.random.default_rng(7)
    nb = 40
    ea = rng.integers(0, nb, 300)
    eb = (ea + rng.integers(1, nb, 300)) % nb
    order = np.full(320, -1, dtype=np.int64)
    ncol = interleaved_order(300, ea, eb, nb, order)
    assert check_interleaved(order[:300], ea, eb, nb, ncol) == ncol and ncol > 5
    assert np.all(order[300:] == -1)
    ea = np.zeros(70, dtype=np.int64)
    eb = np.arange(1, 71, dtype=np.int64)
    order = np.empty(70, dtype=np.int64)
    assert interleaved_order(70, ea, eb, 71, order) == MAXC
    np.testing.assert_array_equal(order, np.arange(70))  # colours 0..62, then 63..69 in colour 63
    check_interleaved(order, ea, eb, 71, MAXC)


@pytest.fixture(scope="module")
def disk_scene():
    return build(generate(0.01, n_v=40, lam=0.8, seed=1), CrushParams())[0]


@pytest.mark.parametrize("bonded", (True, False))
def test_interleaved_order_invariant_on_a_crushed_voronoi_disk(disk_scene, bonded):
    """A Brazilian crush of an n_v = 40 Voronoi disk: bonded (3 crush steps; elements = bonded
    sides + platen contacts) and unbonded (the cells meet through ~200 detected contacts, 2 per
    shared side, plus the platen contacts). After prepare_step with order="interleaved",
    order[:ne] is a permutation of range(ne) and exactly the greedy colour-by-colour order of
    the docstring, without overflow (< 64 colours), so no colour holds two elements on one body."""
    scene = disk_scene
    if not bonded:
        scene = Scene(**{**scene.__dict__, "bond_sides": None, "bonds": "none"})
    sim = scene.compile()
    assert sim.s.order == "interleaved"
    if bonded:
        for _ in range(3):
            sim.step()
    sim.prepare_step()
    ne = sim.ne
    ea, eb = sim.ea[:ne].copy(), sim.eb[:ne].copy()
    nwall = int(np.sum(sim.is_wall[ea]))
    ndet = int(np.sum(sim.bond_of[:ne] < 0)) - nwall
    assert nwall >= 2
    if bonded:
        assert sim.n_bond_elements > 80 and ndet == 0
    else:
        assert sim.n_bond_elements == 0 and ndet > 150
    order = sim.order[:ne].copy()
    ncol = check_interleaved(order, ea, eb, sim.nb)
    assert 3 <= ncol < MAXC
    again = np.empty(ne, dtype=np.int64)
    assert interleaved_order(ne, ea, eb, sim.nb, again) == ncol
    np.testing.assert_array_equal(again, order)

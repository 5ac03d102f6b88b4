"""Analytic checks of the contact-dynamics engine on scenes small enough to solve by hand.

Every test builds a scene of one to four unit squares (L = 1 m), runs a few
steps and compares forces / velocities / break loads with closed-form answers.
Forces are impulses over one step divided by dt. Conventions used below:

* a bonded side is one element (ea, eb) with npts == 2: rows 0 and 1 are the
  normal impulses at the side's two end points (>= 0 compressive, the
  cohesive limit is -f_c·dt with f_c = σc·L/2), row 2 the shared tangential
  impulse;
* loads given "at a point" are applied at the centroid as a force plus the
  torque of that force about the centroid (bcm applies forces at centroids).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bcm.scenes import Control, InputError, Material, Scene, SolverSettings, Wall

SQ = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
L = 1.0
SIGMA_C = 100.0  # Pa -> a bonded unit side breaks in pure tension at σc·L = 100 N/m
G = 9.81
DT = 1e-3
VBREAK = 1e-6


def settings(dt=DT, **kw):
    kw.setdefault("tol", 1e-10)
    kw.setdefault("break_velocity", VBREAK)
    kw.setdefault("max_sweeps", 20000)
    return SolverSettings(dt=dt, **kw)


def step(sim):
    info = sim.step()
    assert info.converged, f"step {info.step} did not converge: {info}"
    return info


def bond_forces(sim, bond=0):
    """(f1n, f2n, ft) in N/m of the element carrying ``bond``."""
    (e,) = np.nonzero(sim.bond_of[: sim.ne] == bond)[0]
    assert sim.npts[e] == 2
    return sim.r[e] / sim.s.dt


def point_velocity(sim, b, p):
    """Velocity (2,) of body b's material point at world position p."""
    vx, vy, om = sim.vel[b]
    dx, dy = np.asarray(p, float) - sim.pos[b]
    return np.array([vx - om * dy, vy + om * dx])


def pair_scene(force, mu=0.5, density=2500.0, dy=False, **kw):
    """A fixed (body 0), B (body 1) right of it (or on top if ``dy``), B under a constant load."""
    b = SQ + ([0.0, 1.0] if dy else [1.0, 0.0])
    return Scene(
        polygons=[SQ, b],
        material=Material(sigma_c=SIGMA_C, mu_s=mu),
        solver=settings(**kw),
        density=density,
        bonds="shared",
        controls={0: Control("fixed"), 1: Control("force", force=tuple(float(x) for x in force))},
    ).compile()


# ---------------------------------------------------------------------------
# 1. pure tension
# ---------------------------------------------------------------------------
def test_tension_holds_below_and_breaks_above_sigma_c_L():
    """Pure tension of a bonded side: holds for F < σc·L with f_n = -F/2 per point,
    breaks (tension mode) within a few steps for F > σc·L."""
    F = 0.99 * SIGMA_C * L
    sim = pair_scene((F, 0.0, 0.0))
    for _ in range(20):
        step(sim)
    assert sim.bond_intact[0], "bond broke at 0.99 σc L"
    assert np.max(np.abs(sim.vel[1])) < 1e-12, f"B moves under a sub-critical load: v = {sim.vel[1]}"
    f1, f2, ft = bond_forces(sim)
    # normal forces -F/2 per point, 1e-6 relative
    assert f1 == pytest.approx(-F / 2, rel=1e-6) and f2 == pytest.approx(-F / 2, rel=1e-6), (f1, f2)
    assert abs(ft) < 1e-6 * F, ft

    F = 1.01 * SIGMA_C * L
    sim = pair_scene((F, 0.0, 0.0))
    for n in range(10):
        step(sim)
        if not sim.bond_intact[0]:
            break
    assert not sim.bond_intact[0], "bond still intact after 10 steps at 1.01 σc L"
    assert sim.bond_break_step[0] <= 5, f"break took {sim.bond_break_step[0] + 1} steps"
    assert sim.bond_break_mode[0] == 1, "expected a tension break"


def test_tension_ramp_break_load_is_sigma_c_L():
    """Spring-driven ramp in tension (driver at v, stiffness k; the spring control clamps
    B's y and θ): while the bond holds, B stays at rest and the side's total normal force
    equals minus the spring load; it breaks (tension) when the load reaches σc·L.
    Load increment per step k·v·dt = 0.1 N/m = 0.1 % of σc·L (the resolution);
    break load = σc·L asserted within 1 %.
    (With y and θ of B clamped the split between the two points is statically
    indeterminate, so only the total is checked here; the split is checked with free B above.)"""
    k, v = 1e4, 0.01  # N/m², m/s -> load rate 100 N/m/s, 0.1 N/m per step
    sim = Scene(
        polygons=[SQ, SQ + [1.0, 0.0]],
        material=Material(sigma_c=SIGMA_C, mu_s=0.5),
        solver=settings(),
        density=100.0,  # light block: once critical it opens past break_velocity within ~1 step
        controls={0: Control("fixed"), 1: Control("spring", dof="x", stiffness=k, driver_velocity=v)},
    ).compile()
    x0 = sim.pos[1, 0]
    fc = SIGMA_C * L / 2
    brk = None
    for n in range(1200):
        t, x = sim.t, sim.pos[1, 0]
        step(sim)
        load = k * (x0 + v * (t + sim.s.theta * sim.s.dt) - x)  # spring force on B during this step
        f1, f2, _ = bond_forces(sim) if sim.bond_intact[0] or sim.bond_break_step[0] == n else (0.0, 0.0, 0.0)
        assert min(f1, f2) >= -fc * (1 + 1e-9), f"tension above the cohesive limit: {f1}, {f2}"
        if not sim.bond_intact[0]:
            brk = load
            break
        if load < SIGMA_C * L:
            assert abs(sim.vel[1, 0]) < 1e-12, f"B moves at load {load} < σc L"
            assert f1 + f2 == pytest.approx(-load, rel=1e-9, abs=1e-9), (f1 + f2, -load)
        else:  # critical but not yet opening faster than break_velocity: both points at -f_c
            assert f1 == pytest.approx(-fc, rel=1e-9) and f2 == pytest.approx(-fc, rel=1e-9), (f1, f2)
    assert brk is not None, "bond never broke under the ramp"
    assert brk >= SIGMA_C * L, f"broke at {brk} N/m below σc L"
    assert brk == pytest.approx(SIGMA_C * L, rel=0.01), f"break load {brk} N/m, expected σc L = {SIGMA_C * L} N/m (1 %)"
    assert sim.bond_break_mode[0] == 1


# ---------------------------------------------------------------------------
# 2. off-centre tension
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("e", [0.25, -0.25, 0.4, -0.4])
def test_off_centre_tension(e):
    """Force F along +x applied at height y_c + e on B (torque -F·e about its centroid):
    statics gives f(lower) = -F/2 (1 - 2e/L), f(upper) = -F/2 (1 + 2e/L), so the bond
    breaks at F* = σc L / (1 + 2|e|/L). Holds at 0.99 F*, breaks at 1.01 F*; at the break
    B pivots on the less-loaded point (ω·e < 0, that point's normal velocity is 0 while
    the other opens). For |e| > L/3 the freed block keeps pivoting on that corner, which
    then carries compression against A."""
    Fs = SIGMA_C * L / (1 + 2 * abs(e) / L)
    # bond side oriented along A's CCW edge: point 1 = (1, 0) (lower), point 2 = (1, 1) (upper)
    lower, upper = np.array([1.0, 0.0]), np.array([1.0, 1.0])

    F = 0.99 * Fs
    sim = pair_scene((F, 0.0, -F * e))
    for _ in range(20):
        step(sim)
    assert sim.bond_intact[0], f"bond broke at 0.99 F* (e = {e})"
    assert np.max(np.abs(sim.vel[1])) < 1e-12, sim.vel[1]
    f1, f2, ft = bond_forces(sim)
    assert f1 == pytest.approx(-F / 2 * (1 - 2 * e / L), rel=1e-6), (f1, -F / 2 * (1 - 2 * e / L))
    assert f2 == pytest.approx(-F / 2 * (1 + 2 * e / L), rel=1e-6), (f2, -F / 2 * (1 + 2 * e / L))

    F = 1.01 * Fs
    sim = pair_scene((F, 0.0, -F * e))
    for n in range(10):
        step(sim)
        if not sim.bond_intact[0]:
            break
    assert not sim.bond_intact[0], f"bond intact after 10 steps at 1.01 F* (e = {e})"
    assert sim.bond_break_mode[0] == 1
    # state of the breaking step: loaded point at the limit, other point closed
    f1, f2, _ = bond_forces(sim)
    fc = SIGMA_C * L / 2
    hot, cold = (upper, lower) if e > 0 else (lower, upper)
    f_hot, f_cold = (f2, f1) if e > 0 else (f1, f2)
    assert f_hot == pytest.approx(-fc, rel=1e-9), f"more-loaded point at {f_hot}, expected -f_c = {-fc}"
    assert f_cold > -fc * (1 - 1e-6), f"less-loaded point at the limit too: {f_cold}"
    om = sim.vel[1, 2]
    assert om * e < 0, f"ω = {om} has the wrong sign for e = {e}"
    assert abs(point_velocity(sim, 1, cold)[0]) < 1e-9 * abs(om), f"pivot point moves along the normal: {point_velocity(sim, 1, cold)}"
    assert point_velocity(sim, 1, hot)[0] > VBREAK, "the broken point does not open"

    if abs(e) > L / 3:
        # freed block: corner `cold` is pushed into A; it must be held by a compressive contact
        for _ in range(10):
            step(sim)
            sel = np.nonzero((sim.ea[: sim.ne] + sim.eb[: sim.ne] == 1) & (sim.npts[: sim.ne] == 1))[0]
            d = np.linalg.norm(sim.pts[sel, 0] - cold, axis=1)
            near = sel[d < 0.1]
            far = sel[d >= 0.1]
            assert len(near) >= 1, "no contact at the pivot corner after the break"
            assert np.all(sim.r[near, 0] > 0), f"pivot contact not compressive: {sim.r[near, 0] / sim.s.dt}"
            assert np.all(sim.r[far, 0] == 0), f"far contact loaded: {sim.r[far, 0] / sim.s.dt}"
            assert sim.vel[1, 2] * e < 0
            assert abs(point_velocity(sim, 1, cold)[0]) < 1e-6, "pivot corner separates from A / penetrates"


# ---------------------------------------------------------------------------
# 3. shear under a normal preload
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "mu, h, regime",
    [(0.5, 0.5, "sliding"), (0.3, 0.25, "sliding"), (0.5, 2.0, "tipping"), (2.0, 0.5, "tipping")],
)
def test_shear_with_preload(mu, h, regime):
    """B on top of fixed A (shared side y = 1, L = 1), preload N0 pressing B down,
    tangential force T in +x at height h above the interface. Statics:
    f1 + f2 = N0, f(x=1) - f(x=0) = 2Th/L, shear = T. Break at
    T* = min(μ, L/(2h)) (N0 + σc L): sliding (shear limit μ(f1+f2+2f_c)) if μ < L/(2h),
    tipping (tension at the trailing point) otherwise. Bracketed within 1 %."""
    N0 = 50.0
    Ts = min(mu, L / (2 * h)) * (N0 + SIGMA_C * L)
    assert (mu < L / (2 * h)) == (regime == "sliding")
    arm = h - 0.5  # height of the load above B's centroid

    T = 0.99 * Ts
    sim = pair_scene((T, -N0, -T * arm), mu=mu, dy=True)
    for _ in range(20):
        step(sim)
    assert sim.bond_intact[0], f"bond broke at 0.99 T* ({regime})"
    assert np.max(np.abs(sim.vel[1])) < 1e-12, sim.vel[1]
    f1, f2, ft = bond_forces(sim)  # point 1 = (1, 1), point 2 = (0, 1); tangent (-1, 0)
    assert f1 == pytest.approx(N0 / 2 + T * h / L, rel=1e-6), (f1, N0 / 2 + T * h / L)
    assert f2 == pytest.approx(N0 / 2 - T * h / L, rel=1e-6), (f2, N0 / 2 - T * h / L)
    assert ft == pytest.approx(T, rel=1e-6), (ft, T)

    T = 1.01 * Ts
    sim = pair_scene((T, -N0, -T * arm), mu=mu, dy=True)
    for _ in range(10):
        step(sim)
        if not sim.bond_intact[0]:
            break
    assert not sim.bond_intact[0], f"bond intact after 10 steps at 1.01 T* ({regime})"
    assert sim.bond_break_mode[0] == (2 if regime == "sliding" else 1), sim.bond_break_mode[0]


# ---------------------------------------------------------------------------
# 4. block on a slope
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("alpha_deg", [20.0, 35.0])
def test_block_on_slope(alpha_deg):
    """Unit block on a fixed plane inclined at α, friction μ = 0.5, gravity g:
    sticks if tan α < μ (v = 0, the plane carries the weight), else slides down
    the slope with acceleration g (sin α - μ cos α), measured from velocities (1e-6 relative)."""
    mu = 0.5
    a = math.radians(alpha_deg)
    t = np.array([math.cos(a), math.sin(a)])
    n = np.array([-math.sin(a), math.cos(a)])
    block = np.array([0 * t, t, t + n, n]) + 2.0 * t
    sim = Scene(
        polygons=[block], material=Material(sigma_c=SIGMA_C, mu_s=mu), solver=settings(), bonds="none",
        walls=[Wall(point=(0.0, 0.0), normal=tuple(n), friction=mu)], gravity=(0.0, -G),
    ).compile()
    W = sim.mass[0] * G
    vt = []
    for _ in range(20):
        step(sim)
        vt.append(float(sim.vel[0, :2] @ t))
        assert abs(sim.vel[0, :2] @ n) < 1e-12 and abs(sim.vel[0, 2]) < 1e-12, sim.vel[0]
    vt = np.array(vt)
    if math.tan(a) < mu:
        assert np.max(np.abs(vt)) < 1e-12, f"block creeps on a sticking slope: v_t = {vt[-1]}"
        fw = sim.wall_force(1)
        assert fw == pytest.approx([0.0, W], rel=1e-6, abs=1e-6 * W), fw
    else:
        acc = (vt[-1] - vt[4]) / (15 * sim.s.dt)
        expect = -G * (math.sin(a) - mu * math.cos(a))  # down the slope = -t
        assert acc == pytest.approx(expect, rel=1e-6), f"acceleration {acc}, expected {expect}"


# ---------------------------------------------------------------------------
# 5. stack
# ---------------------------------------------------------------------------
def test_bonded_stack_on_floor():
    """Four centred unit blocks bonded into a column on a floor, gravity: interface k
    (counted from the top) carries k·W, W/2·k per point; the floor carries 4W (1e-6 relative)."""
    n = 4
    sim = Scene(
        polygons=[SQ + [0.0, k] for k in range(n)], material=Material(sigma_c=1e12, mu_s=0.5), solver=settings(),
        walls=[Wall(point=(0.0, 0.0), normal=(0.0, 1.0), friction=0.5)], gravity=(0.0, -G),
    ).compile()
    assert sim.n_bonds == n - 1
    W = sim.mass[0] * G
    for _ in range(5):
        step(sim)
    for i in range(sim.n_bonds):
        lo, hi = sorted((sim.bond_a[i], sim.bond_b[i]))
        assert hi == lo + 1
        k = n - hi  # interface below block `hi`, counted from the top
        f1, f2, ft = bond_forces(sim, i)
        assert f1 == pytest.approx(k * W / 2, rel=1e-6) and f2 == pytest.approx(k * W / 2, rel=1e-6), (k, f1, f2, k * W / 2)
        assert abs(ft) < 1e-6 * W, ft
    fw = sim.wall_force(n)
    assert fw[1] == pytest.approx(n * W, rel=1e-6), (fw, n * W)
    assert abs(fw[0]) < 1e-6 * W, fw
    assert np.max(np.abs(sim.vel[:n])) < 1e-9, sim.vel[:n]
    assert not np.any(~sim.bond_intact)


# ---------------------------------------------------------------------------
# 6. sliding to rest
# ---------------------------------------------------------------------------
def test_block_slides_to_rest():
    """Unit block launched at v0 = 1 m/s on a floor with μ = 0.5: decelerates at μg and stops
    after d = v0²/(2μg) = 0.10194 m (t = v0/(μg) = 0.204 s), 1 % tolerance with dt = 1e-3 s
    (~204 steps); then stays exactly at rest (no drift over 100 more steps)."""
    mu, v0 = 0.5, 1.0
    sim = Scene(
        polygons=[SQ], material=Material(sigma_c=SIGMA_C, mu_s=mu), solver=settings(dt=1e-3), bonds="none",
        walls=[Wall(point=(0.0, 0.0), normal=(0.0, 1.0), friction=mu)], gravity=(0.0, -G),
        velocities={0: (v0, 0.0, 0.0)},
    ).compile()
    x0 = sim.pos[0].copy()
    stop = None
    for i in range(300):
        v_prev = sim.vel[0, 0]
        step(sim)
        if stop is None:
            if abs(sim.vel[0, 0]) < 1e-9:
                stop, x_stop = i, sim.pos[0].copy()
            else:
                # constant deceleration μg while sliding
                assert (v_prev - sim.vel[0, 0]) / sim.s.dt == pytest.approx(mu * G, rel=1e-6)
        else:
            assert np.max(np.abs(sim.vel[0])) < 1e-12, f"block moves again after stopping: {sim.vel[0]}"
    assert stop is not None, "block never stopped"
    d = x_stop[0] - x0[0]
    assert d == pytest.approx(v0**2 / (2 * mu * G), rel=0.01), f"stopping distance {d}, expected {v0**2 / (2 * mu * G)}"
    assert (stop + 1) * sim.s.dt == pytest.approx(v0 / (mu * G), abs=2 * sim.s.dt)
    assert np.max(np.abs(sim.pos[0] - x_stop)) < 1e-12, "drift after stopping"
    assert abs(sim.ang[0]) < 1e-12


# ---------------------------------------------------------------------------
# 7. free flight and a perfectly inelastic collision
# ---------------------------------------------------------------------------
def test_free_flight_and_inelastic_collision():
    """Zero gravity. A (2500 kg/m) flies at 1 m/s toward B (5000 kg/m) at rest, 0.5 m apart.
    Before contact: velocity exactly constant, x = x0 + v t. The head-on impact conserves
    momentum (1e-12 relative) and is perfectly inelastic: both end at v0·mA/(mA+mB) = 1/3 m/s,
    no relative normal velocity, no spin, kinetic energy mA/(mA+mB) of the initial one.
    Interpenetration at most the θ-scheme's (1-θ)·dt·v0 (gap evaluated at mid-step)."""
    dt = 1e-2
    sim = Scene(
        polygons=[SQ, SQ + [1.5, 0.0]], solver=settings(dt=dt), bonds="none", density=[2500.0, 5000.0],
        velocities={0: (1.0, 0.0, 0.0)},
    ).compile()
    m = sim.mass[:2]
    P0 = m @ sim.vel[:2, :2]
    E0 = sim.kinetic_energy()
    x0 = sim.pos[0, 0]
    for i in range(80):
        step(sim)
        P = m @ sim.vel[:2, :2]
        assert np.all(np.abs(P - P0) <= 1e-12 * np.abs(P0[0])), f"momentum drift {P - P0} at step {i}"
        if sim.t < 0.5 - 1e-9:  # before contact
            assert np.array_equal(sim.vel[0], [1.0, 0.0, 0.0]) and np.array_equal(sim.vel[1], [0.0, 0.0, 0.0])
            assert sim.pos[0, 0] == pytest.approx(x0 + sim.t, abs=1e-12)
        overlap = (sim.pos[0, 0] + 0.5) - (sim.pos[1, 0] - 0.5)
        assert overlap <= (1 - sim.s.theta) * dt * 1.0 * (1 + 1e-9), f"penetration {overlap} m"
    vc = m[0] / m.sum()
    assert sim.vel[0, 0] == pytest.approx(vc, rel=1e-9) and sim.vel[1, 0] == pytest.approx(vc, rel=1e-9), sim.vel[:2]
    assert abs(sim.vel[1, 0] - sim.vel[0, 0]) < 1e-12
    assert np.max(np.abs(sim.vel[:2, 1:])) < 1e-12, sim.vel[:2]
    assert sim.kinetic_energy() == pytest.approx(E0 * m[0] / m.sum(), rel=1e-9)


# ---------------------------------------------------------------------------
# 8. input validation
# ---------------------------------------------------------------------------
def _scene(**kw):
    base = dict(polygons=[SQ, SQ + [1.0, 0.0]])
    base.update(kw)
    return Scene(**base)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: _scene(density=-1.0), "density"),
        (lambda: _scene(material=Material(sigma_c=0.0)), "sigma_c"),
        (lambda: _scene(material=Material(sigma_c=-5.0)), "sigma_c"),
        (lambda: _scene(material=Material(mu_s=-0.1)), "mu_s"),
        (lambda: _scene(polygons=[np.array([[0, 0], [2, 0], [1, 0.2], [1, 1], [0, 1]], float)]), r"polygons\[0\]"),
        (lambda: _scene(polygons=[SQ, (SQ + [1.0, 0.0])[::-1]]), r"polygons\[1\]"),
        (lambda: _scene(polygons=[SQ, SQ + [0.5, 0.0]]), "overlap"),
        (lambda: _scene(bonds=[[0, 5]]), r"bonds\[0\]"),
        (lambda: _scene(solver=SolverSettings(theta=0.0)), "theta"),
    ],
    ids=["density<0", "sigma_c=0", "sigma_c<0", "mu_s<0", "non-convex", "clockwise", "overlap", "bond-index", "theta=0"],
)
def test_bad_input_raises_input_error(make, field):
    """Invalid scenes raise InputError (a ValueError) whose message names the bad field."""
    with pytest.raises(InputError, match=field):
        make().compile()


def test_unknown_key_in_scene_dict():
    """Scene.from_dict rejects unknown keys, naming them (top level and nested)."""
    with pytest.raises(InputError, match="gravty"):
        Scene.from_dict({"polygons": [SQ.tolist()], "gravty": [0, -9.81]})
    with pytest.raises(InputError, match="sigma"):
        Scene.from_dict({"polygons": [SQ.tolist()], "material": {"sigma": 1.0}})
    assert issubclass(InputError, ValueError)

"""The three bond laws on scenes with closed-form break loads (bcm.simulation, "Bond laws").

Scenes as in test_analytic: unit squares (L = 1 m), σc = 100 Pa, so a side breaks in pure
tension at σc·L = 100 N/m and f_c = σc·L/2 = 50 N/m per point. A single side between a fixed
and a free block is statically determinate in its normal forces, so every law has the same
break load there; the laws differ in *when* a side at a threshold breaks (plastic: once it
moves faster than break_velocity; brittle and point: in the step it reaches the threshold) and
in *what* breaks (the point law: one end point, the other keeps its cohesion).
"""

from __future__ import annotations

import numpy as np
import pytest

from bcm.brazilian import CrushParams, crush
from bcm.limit import limit_load
from bcm.scenes import BOND_LAWS, POINT_LAWS, Control, InputError, Material, Scene
from bcm.tessellation import generate

from test_analytic import DT, L, SIGMA_C, SQ, VBREAK, settings, step

FC = SIGMA_C * L / 2
# The laws that hold every side to its analytic break load. ``lmgc90`` takes a point's cohesion
# on a slide status with nothing moving, below these loads, as LMGC90 does: its rungs are pinned
# to LMGC90's in tests/test_lmgc90_law.py.
ANALYTIC_LAWS = tuple(law for law in BOND_LAWS if law != "lmgc90")


def pair(force, law, mu=0.5, density=2500.0, dy=False):
    """Fixed A (body 0) and B (body 1) right of it (on top if ``dy``) under a constant load."""
    b = SQ + ([0.0, 1.0] if dy else [1.0, 0.0])
    return Scene(
        polygons=[SQ, b], material=Material(sigma_c=SIGMA_C, mu_s=mu, bond_law=law), solver=settings(),
        density=density, bonds="shared",
        controls={0: Control("fixed"), 1: Control("force", force=tuple(float(x) for x in force))},
    ).compile()


def normal_forces(sim):
    """Normal force (N/m) at the side's points 0 and 1, whatever the law's element layout."""
    ne = sim.ne
    bo = sim.bond_of[:ne]
    if sim.bond_law in POINT_LAWS:
        out = np.full(2, np.nan)
        for e in np.nonzero(bo >= 0)[0]:
            out[bo[e] % 2] = sim.r[e, 0] / sim.s.dt
        return out
    (e,) = np.nonzero(bo == 0)[0]
    return sim.r[e, :2] / sim.s.dt


def run_until_break(sim, steps):
    for n in range(steps):
        step(sim)
        if not sim.bond_intact.all():
            return n
    return None


def test_bond_law_is_validated():
    with pytest.raises(InputError, match="material.bond_law must be one of 'side-plastic', 'side-brittle', 'point'"):
        pair((1.0, 0.0, 0.0), "brittle")
    with pytest.raises(InputError, match="bond_law must be one of"):
        CrushParams(bond_law="plastic").validate()


def test_point_law_has_one_unit_per_end_point():
    sim = pair((0.0, 0.0, 0.0), "point")
    assert sim.n_sides == 1 and sim.n_bonds == 2
    assert list(sim.bond_table().point) == [0, 1] and list(sim.bond_table().side) == [0, 0]
    step(sim)
    assert sim.ne == 2 and list(sim.npts[:2]) == [1, 1]


@pytest.mark.parametrize("law", ANALYTIC_LAWS)
def test_pure_tension_breaks_at_sigma_c_L(law):
    """Pure tension F along the normal: f_n = -F/2 at each point; holds at 0.99 σc L with
    the block at rest, breaks at 1.01 σc L (tension mode; under the point law both points)."""
    F = 0.99 * SIGMA_C * L
    sim = pair((F, 0.0, 0.0), law)
    assert run_until_break(sim, 20) is None, f"{law}: broke at 0.99 σc L"
    assert np.max(np.abs(sim.vel[1])) < 1e-12
    np.testing.assert_allclose(normal_forces(sim), [-F / 2, -F / 2], rtol=1e-6)

    sim = pair((1.01 * SIGMA_C * L, 0.0, 0.0), law)
    n = run_until_break(sim, 10)
    assert n is not None and n <= 5, f"{law}: no break within 10 steps at 1.01 σc L"
    assert np.all(sim.bond_break_mode[~sim.bond_intact] == 1)
    if law in POINT_LAWS:
        assert not sim.bond_intact.any(), "one point of a symmetric side survived its twin"


@pytest.mark.parametrize("law", BOND_LAWS)
def test_plastic_side_holds_until_it_moves_brittle_laws_break_at_once(law):
    """A heavy block (m = 2.05e4 kg/m) pulled at F = σc L + 1 N/m. Every law puts both points
    at -f_c in the first step. Brittle, point and lmgc90 (its points open: noctc) break there
    (step 0). The plastic laws hold the threshold force while B accelerates at a = (F - σc L)/m
    and break in the first step whose end velocity exceeds break_velocity: v after step n is
    a (n + 1) dt, so at n* = floor(vbreak m / ((F - σc L) dt)) = floor(20.5) = 20."""
    m = 2.05e4
    sim = pair((SIGMA_C * L + 1.0, 0.0, 0.0), law, density=m)
    n = run_until_break(sim, 40)
    if law in ("side-plastic", "point-plastic"):
        expect = int(np.floor(VBREAK * m / (1.0 * DT)))
        assert n == expect == 20, (n, expect)
    else:
        assert n == 0, n
    assert np.all(sim.bond_break_mode[~sim.bond_intact] == 1)


@pytest.mark.parametrize("law", ANALYTIC_LAWS)
@pytest.mark.parametrize("e", [0.25, -0.4])
def test_off_centre_tension(law, e):
    """Force F along the normal at eccentricity e: f(lower) = -F/2 (1 - 2e/L), f(upper) =
    -F/2 (1 + 2e/L), so the side breaks at F* = σc L / (1 + 2|e|/L) under every law (the
    normal forces are determinate). Holds at 0.99 F*; at 1.01 F* the side laws lose the whole
    side, the point law only the more-loaded point, the other keeps its cohesion."""
    Fs = SIGMA_C * L / (1 + 2 * abs(e) / L)
    F = 0.99 * Fs
    sim = pair((F, 0.0, -F * e), law)
    assert run_until_break(sim, 20) is None, f"{law}: broke at 0.99 F*"
    np.testing.assert_allclose(normal_forces(sim), [-F / 2 * (1 - 2 * e / L), -F / 2 * (1 + 2 * e / L)], rtol=1e-6)

    sim = pair((1.01 * Fs, 0.0, -1.01 * Fs * e), law)
    n = run_until_break(sim, 10)
    assert n is not None, f"{law}: intact after 10 steps at 1.01 F*"
    hot = 1 if e > 0 else 0  # the upper point (1, 1) is point 1
    if law in POINT_LAWS:
        assert list(sim.bond_intact) == [hot == 1, hot == 0], sim.bond_intact
        assert sim.bond_break_mode[hot] == 1
        assert sim.side_intact[0], "the side lost its cohesion with one point still bonded"
    else:
        assert not sim.bond_intact[0] and sim.bond_break_mode[0] == 1


@pytest.mark.parametrize("law", ANALYTIC_LAWS)
@pytest.mark.parametrize("mu, h, regime", [(0.5, 0.5, "sliding"), (0.5, 2.0, "tipping")])
def test_shear_under_preload(law, mu, h, regime):
    """B on fixed A, preload N0 = 50 N/m, tangential force T at height h above the side:
    T* = min(μ, L/(2h)) (N0 + σc L) under every law (the point law's per-point cones add up
    to the side's, μ Σ (f_n,p + f_c)). Sliding breaks on shear; tipping breaks the trailing
    point in tension, and under the point law only that point."""
    N0 = 50.0
    Ts = min(mu, L / (2 * h)) * (N0 + SIGMA_C * L)
    arm = h - 0.5
    sim = pair((0.99 * Ts, -N0, -0.99 * Ts * arm), law, mu=mu, dy=True)
    assert run_until_break(sim, 20) is None, f"{law} {regime}: broke at 0.99 T*"
    assert np.max(np.abs(sim.vel[1])) < 1e-12

    sim = pair((1.01 * Ts, -N0, -1.01 * Ts * arm), law, mu=mu, dy=True)
    n = run_until_break(sim, 10)
    assert n is not None, f"{law} {regime}: intact after 10 steps at 1.01 T*"
    broken = ~sim.bond_intact
    if regime == "sliding":
        assert np.all(sim.bond_break_mode[broken] == 2)
        if law in POINT_LAWS:
            assert broken.all(), "a sliding side broke at one point only"
    else:
        assert np.all(sim.bond_break_mode[broken] == 1)
        if law in POINT_LAWS:
            # B tips about x = 1 (point 0 of the side, at (1, 1)); the trailing point (0, 1) breaks
            assert list(broken) == [False, True], broken


@pytest.mark.parametrize("law", ANALYTIC_LAWS)
def test_brittle_laws_at_zero_friction_break_on_shear_only_when_sliding(law):
    """μs = 0: a bonded side has no shear strength, its shear bound (zero) holds at every step.
    A pure preload (no tangential load) must not break it under any law; a tangential load
    makes it slide and break on shear."""
    sim = pair((0.0, -50.0, 0.0), law, mu=0.0, dy=True)
    assert run_until_break(sim, 10) is None
    sim = pair((1.0, -50.0, 0.0), law, mu=0.0, dy=True)
    n = run_until_break(sim, 10)
    assert n is not None and np.all(sim.bond_break_mode[~sim.bond_intact] == 2)


@pytest.mark.parametrize("law", BOND_LAWS)
def test_crush_peak_is_below_the_limit_analysis_bound(law):
    """On a real disk (n_v = 40, λ = 0.8, μs = 0.3) every law's converged peak is statically
    admissible for the side's Mohr-Coulomb set, whose limit load (the LP) bounds it from above;
    the point law's per-point cones are a subset of that set (they add up to it)."""
    tess = generate(0.01, n_v=40, lam=0.8, seed=3)
    res = crush(tess, CrushParams(mu_s=0.3, bond_law=law, max_sweeps=100000, max_stress_ratio=10.0))
    lim = limit_load(tess, 1e7, 0.3, 0.3)
    assert lim.status == "bounded"
    s = res.summary
    assert s["status"] == "failed" and s["fractured"], s["status"]
    assert 0.0 < s["sigma_p_over_sigma_c"] <= lim.sigma_over_sigma_c * (1 + 1e-3), (s["sigma_p_over_sigma_c"], lim.sigma_over_sigma_c)


# ---------------------------------------------------------------------------
# failure as the paper defines it (bcm.brazilian, "Failure")
# ---------------------------------------------------------------------------
FAST = dict(load_step=0.01, tol=1e-6, max_stress_ratio=6.0)


def test_sigma_p_is_the_peak_at_fracture_when_the_rubble_jams():
    """Brittle sides at μs = 1 (n_v = 30, seed 2): the bond graph splits into two large
    fragments, and the jammed fragments then carry more than the load at the split. σp is the
    largest σ_F up to the fracture step, not the running maximum of the run, and the run stops
    once the fragments carry σp again instead of loading the rubble to the censoring load."""
    res = crush(generate(0.01, n_v=30, lam=0.8, seed=2), CrushParams(mu_s=1.0, bond_law="side-brittle", **FAST))
    s, se = res.summary, res.series
    k = s["fracture_step"]
    assert s["fractured"] and s["status"] == "failed" and s["rubble_carried_peak"]
    assert k >= s["peak_step"] >= 0
    sp = s["sigma_p"]
    assert sp == se.sigma_F[se.step <= k].max()
    after = se.sigma_F[se.step > k]
    assert after.max() >= sp and se.sigma_F.max() > sp, "this run must be one where the definition matters"
    assert s["sigma_after_fracture_max_over_sigma_c"] == pytest.approx(after.max() / 1e7, rel=1e-12)
    assert se.sigma_spring.iloc[-1] < 6.0 * 1e7, "the rubble was loaded to the censoring stress"
    # the two other stress measures' strengths come from the same steps as sigma_p
    upto = se[se.step <= k]
    assert s["sigma_p_contacts"] == upto.sigma_contacts.max() and s["sigma_p_cells"] == upto.sigma_cells.max()
    assert se.sigma_contacts.max() > s["sigma_p_contacts"], "the rubble's load must be left out"


def test_fracture_definition_changes_nothing_where_the_stress_falls():
    """Today's plastic law (n_v = 30, seed 2, μs = 0.3): the stress falls after the split, so σp
    is the running maximum of the whole run, as it was before fracture was defined."""
    res = crush(generate(0.01, n_v=30, lam=0.8, seed=2), CrushParams(mu_s=0.3, **FAST))
    s, se = res.summary, res.series
    assert s["fractured"] and not s["rubble_carried_peak"] and s["status"] == "failed"
    assert s["sigma_p"] == se.sigma_F.max()
    assert se.sigma_F.iloc[-1] < 0.5 * s["sigma_p"]


def test_fracture_fraction_is_validated():
    with pytest.raises(InputError, match="fracture_fraction"):
        CrushParams(fracture_fraction=0.7).validate()


@pytest.mark.parametrize("law, n_v", [("side-brittle", 50), ("point", 50), ("side-plastic", 20), ("point-plastic", 20)])
def test_sigma_p_under_load_step_refinement(law, n_v):
    """Halving the load step (2e-3 -> 1e-3 σc per step, μs = 0, the config's solver otherwise):
    the plastic laws' σp moves by < 0.5 %; the laws that break a point the step it reaches -f_c
    lose a third of it (benchmarks/bench_load_step.py measures the same on an n_v = 200 disk over
    four halvings: it keeps falling). Under rigid cells each step breaks every point that the
    step's converged solution puts at the threshold, so the damage per unit load grows as the
    step shrinks."""
    tess = generate(0.01, n_v=n_v, lam=0.8, seed=1)
    sp = [crush(tess, CrushParams(bond_law=law, mu_s=0.0, load_step=h, accel="nncg", tol=1e-7,
                                  max_stress_ratio=30.0)).summary["sigma_p_over_sigma_c"] for h in (2e-3, 1e-3)]
    change = sp[1] / sp[0] - 1.0
    if law.endswith("plastic"):
        assert abs(change) < 0.005, (law, sp)
    else:
        assert change < -0.2, (law, sp)

"""bcm's ``lmgc90`` bond law: LMGC90's status rule for IQS_MOHR_DS_CLB (bcm.simulation, "Bond laws").

The rule itself is pinned on exact numbers (:func:`bcm.simulation.lmgc90_status`, as
mu_SC_std_solver_ in LMGC90's mod_nlgs.f90 reads), and the law on the two-cell rungs of the
LMGC90 ladder (benchmarks/peers/lmgc90/rungs.py) against LMGC90's own break loads, measured by
bisection to 5e-4 of the analytic load (results/tables/peer_lmgc90_rungs.csv, written by
bisect_rungs.py; tests/test_peer_lmgc90.py runs LMGC90 itself at the same loads). These tests
need no LMGC90 build.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bcm.simulation import STATUS_NOCTC, STATUS_SLIDE, STATUS_STICK, lmgc90_status

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks" / "peers" / "lmgc90"))
import rungs  # noqa: E402

RUNGS_TABLE = ROOT / "results" / "tables" / "peer_lmgc90_rungs.csv"

# A Delassus block with normal-tangential coupling, and a cohesive impulse c
WNN, WNT, WTT, C = 2.0, 0.5, 1.0, 0.25


def status(fn, ft, mu):
    """The status from the shifted free velocities f = q - c W e_n, as LMGC90 is given them."""
    return lmgc90_status(fn + WNN * C, ft + WNT * C, WNN, WNT, WTT, C, mu)


def test_no_contact_when_the_shifted_normal_free_velocity_is_not_negative():
    """``if (vvlocfreen .ge. 0.D0)``: noctc, whatever the tangential velocity; an exact zero (a
    point at the tensile threshold with no opening velocity, the tie at -f_c) is noctc too."""
    assert lmgc90_status(WNN * C, WNT * C, WNN, WNT, WTT, C, 0.5) == STATUS_NOCTC  # f = 0 exactly
    assert status(1e-3, 5.0, 0.5) == STATUS_NOCTC
    assert lmgc90_status(-1e-300, 0.0, WNN, 0.0, WTT, 0.0, 0.5) == STATUS_STICK  # the least contact, r_t = 0


def stick_prediction(fn, ft):
    """The stick impulse (r_n + c, r_t) = -W⁻¹ f of LMGC90's local problem."""
    w = np.array([[WNN, WNT], [WNT, WTT]])
    return -np.linalg.solve(w, [fn, ft])


@pytest.mark.parametrize("mu", [0.0, 0.3, 1.0])
def test_slides_exactly_when_the_stick_prediction_leaves_the_cone(mu):
    """Otherwise the stick prediction decides, with no slip needed: stick while |r_t| <= mu (r_n + c),
    its edge included (``Cforward .ge. 0 .and. Cbackward .le. 0``), slide on either side
    beyond it. Free velocities chosen so that the prediction's r_t runs across the cone."""
    seen = {STATUS_STICK: 0, STATUS_SLIDE: 0}
    for rt in np.linspace(-1.2, 1.2, 49):
        # f = -W (r_n + c, r_t) with r_n + c = 0.5: the stick prediction is (0.5, rt)
        f = -np.array([[WNN, WNT], [WNT, WTT]]) @ np.array([0.5, rt])
        pred = stick_prediction(f[0], f[1])
        np.testing.assert_allclose(pred, [0.5, rt], atol=1e-14)
        lim = mu * pred[0]
        if abs(abs(pred[1]) - lim) < 1e-9:
            continue  # on the edge within round-off: the next test poses the tie exactly
        want = STATUS_STICK if abs(pred[1]) < lim else STATUS_SLIDE
        assert status(f[0], f[1], mu) == want, (rt, pred)
        seen[want] += 1
    assert seen[STATUS_SLIDE] >= 10 and (mu == 0.0 or seen[STATUS_STICK] >= 5), seen


def test_the_cone_edge_itself_sticks_and_one_step_beyond_it_slides():
    """The tie on the cone's edge, in exactly representable numbers: W diagonal, f = (-1, ∓0.25),
    mu = 0.5, so the prediction is (1/2, ±1/4), on the edge: stick. The next float beyond slides."""
    w = (2.0, 0.0, 1.0)
    for sgn in (1.0, -1.0):
        ft = -sgn * 0.25
        assert lmgc90_status(-1.0, ft, *w, 0.0, 0.5) == STATUS_STICK
        beyond = np.nextafter(ft, -sgn * np.inf)
        assert lmgc90_status(-1.0, beyond, *w, 0.0, 0.5) == STATUS_SLIDE
    # mu = 0: only an exact zero tangential prediction sticks
    assert lmgc90_status(-1.0, 0.0, *w, 0.0, 0.0) == STATUS_STICK
    assert lmgc90_status(-1.0, 1e-300, *w, 0.0, 0.0) == STATUS_SLIDE


def lmgc90_brackets():
    t = pd.read_csv(RUNGS_TABLE)
    t = t[t.code == "lmgc90"].set_index("rung")
    return {name: (float(t.loc[name, "holds"]), float(t.loc[name, "breaks"])) for name in rungs.RUNGS}


# The rungs where LMGC90 breaks below the analytic load, with nothing moving, on a slide status
SLIDE_RUNGS = ("off_centre", "shear", "shear_flat", "tipping")


@pytest.mark.parametrize("name", SLIDE_RUNGS)
def test_lmgc90_law_breaks_at_lmgc90s_load_on_each_rung(name):
    """At the last load factor at which LMGC90 held (10 steps, every point cohesive) bcm's lmgc90 law
    holds too, and at LMGC90's first breaking factor, 4.9e-4 of the analytic load above it, it
    loses a point in step 1 on a slide status, B at rest when it does: the same bracket as
    LMGC90's, to the last halving. Well below the analytic load, where the `point` law holds
    (off-centre 0.45, shear 0.67, shear at the interface 0.39, tipping 0.64 of it)."""
    holds, breaks = lmgc90_brackets()[name]
    assert breaks < 0.7 and breaks - holds < 5e-4
    held = rungs.run_bcm_lmgc90(name, holds)
    assert held["broke_at"] == -1 and held["intact"] == held["points"] and held["moved"] == 0.0, held
    assert all(held["converged"])
    broke = rungs.run_bcm_lmgc90(name, breaks)
    assert broke["broke_at"] == 0 and broke["modes"] == ["shear"] and broke["moved_at_break"] == 0.0, broke
    point = rungs.run_bcm(name, breaks)
    assert point["broke_at"] == -1, "the point law must hold here: the rungs would not tell the laws apart"


def test_tension_rung_is_a_tie_on_the_cone_edge():
    """Pure tension puts a tangential self-stress on the side (r_t,0 = -r_t,1, in equilibrium for any
    value), the same in both codes (±10.385 N/m at 0.5 σc L, the LMGC90 rows of
    docs/peers.md). From 0.6 σc L the cones μ (f_n + f_c) are narrower than it and both codes hold
    the points on the cone's edge with nothing moving: a tie that LMGC90's iterate decides as stick
    (it breaks at σc L) and bcm's iterate, just beyond the edge (8e-11 relative at 0.99 σc L), as slide
    (at 0.6 σc L)."""
    r = rungs.run_bcm_lmgc90("tension", 0.5)
    assert r["broke_at"] == -1
    (fn0, _, ft0), (fn1, _, ft1) = r["bond_forces"]
    assert fn0 == pytest.approx(-25.0, rel=1e-9) and fn1 == pytest.approx(-25.0, rel=1e-9)
    assert abs(ft0 + ft1) < 1e-9 and abs(ft0) == pytest.approx(10.3846, abs=1e-4)  # a self-stress
    assert abs(ft0) < 0.5 * (fn0 + rungs.SIGMA_C * rungs.L / 2)  # inside the cone: 12.5 N/m
    broke = rungs.run_bcm_lmgc90("tension", 0.6003)
    assert broke["broke_at"] == 0 and broke["modes"] == ["shear"] and broke["moved_at_break"] == 0.0, broke
    held_l, broke_l = lmgc90_brackets()["tension"]
    assert held_l > 0.999 and broke_l > 1.0  # LMGC90: the analytic load


def test_lmgc90_law_breaks_in_tension_past_sigma_c_L():
    """Past the analytic load the points open (noctc): tension mode, both points, step 1."""
    r = rungs.run_bcm_lmgc90("tension", 1.001)
    assert r["broke_at"] == 0 and r["intact"] == 0 and r["modes"] == ["tension"], r

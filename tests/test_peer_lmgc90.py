"""The LMGC90 ladder's two-cell rungs: LMGC90, bcm and the analytic break load to 1e-3.

Each rung (benchmarks/peers/lmgc90/rungs.py) poses one scene alike in both codes: two bonded
unit squares, A fixed, B under a constant load, in LMGC90 with IQS_MOHR_DS_CLB (cohn = σc,
coht = μ σc) on its PLPLx points and in bcm with the ``point`` law. bcm holds at 0.999 × the
analytic break load of every rung and breaks at 1.001 × in the first step. LMGC90 does so in
pure tension; in shear it breaks at the load at which the first point of the side carries the
side's whole tangential force on its own cone, and in off-centre tension, shear and tipping it
loses a point's cohesion below the analytic load with nothing moving, on the slide status of
its end-of-step local solve (docs/peers.md, "The two-cell rungs"). The tests that run LMGC90 need its build (ensure_lmgc90.sh, or
LMGC90_PREFIX): without it they skip, and fail when CI=true.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

PEER = Path(__file__).resolve().parents[1] / "benchmarks" / "peers" / "lmgc90"
sys.path.insert(0, str(PEER))

import driver  # noqa: E402
import rungs  # noqa: E402

from bcm.params import InputError  # noqa: E402

HOLD, BREAK = 0.999, 1.001  # the bracket: the break load to 1e-3


@pytest.fixture(scope="module")
def lmgc90():
    prefix = driver.lmgc90_prefix(build_if_missing=False)
    if prefix is None or not (prefix / "venv/bin/python").exists():
        msg = "no LMGC90 build (run benchmarks/peers/lmgc90/ensure_lmgc90.sh or set LMGC90_PREFIX)"
        if os.environ.get("CI") == "true":
            pytest.fail(msg)
        pytest.skip(msg)
    return prefix


@pytest.mark.parametrize("name", rungs.RUNGS)
def test_bcm_point_law_breaks_at_the_analytic_load(name):
    held = rungs.run_bcm(name, HOLD)
    assert held["broke_at"] == -1 and held["intact"] == held["points"], held
    assert held["moved"] < 1e-12, held
    broke = rungs.run_bcm(name, BREAK)
    assert broke["broke_at"] == 0, broke


def bracket_lmgc90(prefix, name, load_factor):
    """LMGC90 holds at 0.999 x and breaks in the first 10 steps at 1.001 x ``load_factor`` x the analytic load."""
    held = rungs.run_lmgc90(name, HOLD * load_factor, prefix=prefix)
    assert held["cohesive_after_step1"] == 2, f"expected both PLPLx points of the side cohesive after step 1: {held}"
    assert held["broke_at"] == -1 and held["intact"] == 2, held
    assert held["moved"] < 1e-12, held
    assert all(held["converged"]), held["sweeps"]
    broke = rungs.run_lmgc90(name, BREAK * load_factor, prefix=prefix)
    assert broke["broke_at"] >= 0, broke


def test_lmgc90_tension_breaks_at_sigma_c_L(lmgc90):
    bracket_lmgc90(lmgc90, "tension", 1.0)


def test_lmgc90_shear_breaks_when_the_first_point_reaches_its_cone(lmgc90):
    """LMGC90's shear break load is not the side's mu (N0 + sigma_c L): NLGS puts the side's whole
    tangential force on its first (leading) point, which loses its cohesion on its own cone:
    T = mu (N0/2 + sigma_c L/2) / (1 - mu h/L), 2/3 of the side's at h = 0.5."""
    t_l = rungs.lmgc90_shear_load("shear")
    ts = rungs.rung("shear")[2]
    assert t_l / ts == pytest.approx(2 / 3, rel=1e-12)
    bracket_lmgc90(lmgc90, "shear", t_l / ts)


@pytest.mark.parametrize("name", ["off_centre", "tipping", "shear"])
def test_lmgc90_loses_cohesion_on_a_slide_status_without_slip(lmgc90, name):
    """Below the analytic break load (0.999 x, where bcm's point law holds: above), LMGC90 loses a
    point's cohesion: at the end of the step the point is on its cone, |f_t| = mu (f_n + sigma_c L/2),
    its status slifw or slibw, and nothing moves: the status of the end-of-step local solve alone
    decides (mod_nlgs.f90, solve_nlgs: Mstck is kept only on a stick status)."""
    r = rungs.run_lmgc90(name, HOLD, prefix=lmgc90)
    assert r["broke_at"] >= 0, r
    dump = r["dumps"][r["broke_at"] + 1]
    mu, fc = 0.5, rungs.SIGMA_C * rungs.L / 2
    lost = [i for i, st in enumerate(dump["status"]) if st in ("slifw", "slibw")]
    assert lost, dump["status"]
    for i in lost:
        row = np.asarray(dump["rows"][i])
        ft, fn, vt, vn = row[6], row[7], row[8], row[9]
        assert abs(ft) == pytest.approx(mu * (fn + fc), rel=1e-6, abs=1e-9 * fc), (ft, fn)
        assert abs(vt) < 1e-9 and abs(vn) < 1e-9, (vt, vn)


def test_lmgc90_bond_points_are_the_side_ends(lmgc90):
    """Each bonded side is two PLPLx points at its ends (shrink 0), each carrying cohn·L/2:
    under 0.999 σc L of pure tension each point carries -F/2."""
    held = rungs.run_lmgc90("tension", HOLD, prefix=lmgc90)
    rows = np.asarray(held["contacts"]["rows"])
    assert len(rows) == 2
    ys = sorted(rows[:, 1])
    np.testing.assert_allclose(ys, [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(rows[:, 0], 1.0, atol=1e-12)
    F = HOLD * rungs.SIGMA_C * rungs.L
    np.testing.assert_allclose(rows[:, 7], -F / 2, rtol=1e-6)  # get_all gives forces (impulse / h)


def test_crush_spec_maps_the_laws():
    from bcm.brazilian import CrushParams
    from bcm.tessellation import generate

    tess = generate(0.01, n_v=12, lam=0.5, seed=1)
    p = CrushParams(sigma_c=1e7, mu_s=0.3, platen_friction=0.4, loading="velocity", strain_step=2e-7,
                    bond_law="point", accel="none")
    spec, k = driver.crush_spec(tess, p)
    coh = spec["laws"]["cohes"]
    assert coh == dict(law="IQS_MOHR_DS_CLB", cohn=1e7, coht=0.3 * 1e7, stfr=0.3, dyfr=0.3)
    assert spec["laws"]["plate"] == dict(law="IQS_CLB", fric=0.4)
    assert len(spec["bodies"]) == tess.n_cells + 2
    top = spec["bodies"][-1]
    assert top["drive"]["velocity"][1] == pytest.approx(-2e-7 * 0.01 / k["dt"], rel=1e-15)
    # the platens' faces on bcm's platen lines
    assert min(v[1] for v in top["vertices"]) == tess.boundary[:, 1].max()
    assert max(v[1] for v in spec["bodies"][-2]["vertices"]) == tess.boundary[:, 1].min()
    assert spec["scale"] == 1.0 + 1e-6


def test_crush_spec_rejects_spring_loading_and_bad_specs():
    from bcm.brazilian import CrushParams
    from bcm.tessellation import generate

    tess = generate(0.01, n_v=12, lam=0.5, seed=1)
    with pytest.raises(InputError, match="loading"):
        driver.crush_spec(tess, CrushParams(loading="spring"))
    spec, _ = driver.crush_spec(tess, CrushParams(loading="velocity", strain_step=2e-7))
    with pytest.raises(InputError, match="spec.scale"):
        driver.check_spec({**spec, "scale": 1.1})
    with pytest.raises(InputError, match="spec.dt"):
        driver.check_spec({**spec, "dt": -1.0})
    bad = {**spec, "bodies": [{**spec["bodies"][0], "vertices": [[0, 0], [1, 0]]}]}
    with pytest.raises(InputError, match=r"spec.bodies\[0\].vertices"):
        driver.check_spec(bad)


def test_twelve_cell_disk_first_step_agrees(lmgc90):
    """The 12-cell rung: a disk of 12 cells (λ 0.5, seed 1, μs = 0), its first platen step
    (2e-7 d) solved to convergence (Quad 1e-10, plain NLGS) in both codes, with the same cells
    (LMGC90's scaled by 1 + 1e-6 about their centroids, the input-precision fix), points, masses
    and platen speed: σ_F agrees to 1e-5."""
    from bcm.brazilian import CrushParams, crush
    from bcm.tessellation import generate

    tess = generate(0.01, n_v=12, lam=0.5, seed=1)
    p = CrushParams(sigma_c=1e7, mu_s=0.0, bond_law="point", loading="velocity", strain_step=2e-7, tol=1e-10,
                    max_sweeps=100_000, accel="none", max_steps=1, break_velocity_factor=1e-6)
    s_l, _ = driver.crush_lmgc90(tess, p, steps=1, prefix=lmgc90)
    s_b = crush(tess, p).series
    assert bool(s_l.converged.iloc[0]) and bool(s_b.converged.iloc[0])
    assert s_l.sigma_F.iloc[0] == pytest.approx(s_b.sigma_F.iloc[0], rel=1e-5)
    assert 0.1 < s_b.sigma_F.iloc[0] / 1e7 < 1.0  # the step carries load: not a trivial agreement

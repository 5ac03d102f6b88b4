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


def assert_lmgc90_holds_then_breaks(prefix, name, load_factor):
    """LMGC90 holds at 0.999 x and breaks in the first 10 steps at 1.001 x ``load_factor`` x the analytic load."""
    held = rungs.run_lmgc90(name, HOLD * load_factor, prefix=prefix)
    assert held["cohesive_after_step1"] == 2, f"expected both PLPLx points of the side cohesive after step 1: {held}"
    assert held["broke_at"] == -1 and held["intact"] == 2, held
    assert held["moved"] < 1e-12, held
    assert all(held["converged"]), held["sweeps"]
    broke = rungs.run_lmgc90(name, BREAK * load_factor, prefix=prefix)
    assert broke["broke_at"] >= 0, broke


def test_lmgc90_tension_breaks_at_sigma_c_L(lmgc90):
    """Pure tension: LMGC90 holds at 0.999 σc L and breaks at 1.001 σc L, the analytic load."""
    assert_lmgc90_holds_then_breaks(lmgc90, "tension", 1.0)


def test_lmgc90_shear_breaks_when_the_first_point_reaches_its_cone(lmgc90):
    """LMGC90's shear break load is not the side's mu (N0 + sigma_c L): NLGS puts the side's whole
    tangential force on its first (leading) point, which loses its cohesion on its own cone:
    T = mu (N0/2 + sigma_c L/2) / (1 - mu h/L), 2/3 of the side's at h = 0.5."""
    t_l = rungs.lmgc90_shear_load("shear")
    ts = rungs.rung("shear")[2]
    assert t_l / ts == pytest.approx(2 / 3, rel=1e-12)
    assert_lmgc90_holds_then_breaks(lmgc90, "shear", t_l / ts)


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


def test_crush_spec_maps_spring_loading():
    """Spring loading: the top platen's x and rotation held, y on bcm's spring (its stiffness,
    driver speed and platen mass from bcm.brazilian.build)."""
    from bcm.brazilian import CrushParams
    from bcm.tessellation import generate

    tess = generate(0.01, n_v=12, lam=0.5, seed=1)
    p = CrushParams(loading="spring", load_step=2e-3, mu_s=0.3)
    spec, k = driver.crush_spec(tess, p)
    top = spec["bodies"][-1]
    assert top["drive"] == {"velocity": [0.0, None, 0.0]}
    assert top["spring"] == dict(dof=2, stiffness=k["stiffness"], driver_velocity=-k["driver_velocity"],
                                 mass=k["platen_mass"])
    assert k["stiffness"] * k["driver_velocity"] * k["dt"] == pytest.approx(2e-3 * p.sigma_c * k["d"], rel=1e-12)
    assert spec["stop"]["max_spring_force"] == pytest.approx(p.max_stress_ratio * p.sigma_c * k["d"], rel=1e-15)
    assert "spring" not in spec["bodies"][-2]


def test_crush_spec_rejects_bad_specs():
    from bcm.brazilian import CrushParams
    from bcm.tessellation import generate

    tess = generate(0.01, n_v=12, lam=0.5, seed=1)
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


def test_lmgc90_spring_is_bcms_implicit_spring(lmgc90):
    """A free body on bcm's spring (nothing in contact): LMGC90's trajectory, with the dof's inverse
    mass 1/(m + kθ²h²) and the step's force k (x_d(t + θh) - x - θhv) added to Fext
    (lmgc_side.spring_force), is bcm's implicit θ-method spring step for step, to 1e-10 of the
    amplitude (measured 9e-13): period 20 steps, 60 steps."""
    import math

    from bcm.scenes import Control, Material, Scene, SolverSettings

    h, m, n, v = 1e-3, 1.0, 60, -0.1
    k = m * (2 * math.pi / (20 * h)) ** 2
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    far = sq + [0.0, 10.0]
    sim = Scene(polygons=[far], material=Material(sigma_c=100.0, mu_s=0.5), solver=SolverSettings(dt=h), density=m,
                bonds="none", controls={0: Control("spring", dof="y", stiffness=k, driver_velocity=v)}).compile()
    y_b = []
    for _ in range(n):
        sim.step()
        y_b.append(float(sim.pos[0, 1]))
    spec = dict(bodies=[dict(vertices=sq.tolist(), color="FIXED", density=m, drive={"velocity": [0.0, 0.0, 0.0]}),
                        dict(vertices=far.tolist(), color="SPRNG", density=m, drive={"velocity": [0.0, None, 0.0]},
                             spring=dict(dof=2, stiffness=k, driver_velocity=v, mass=m))],
                laws={"plate": dict(law="IQS_CLB", fric=0.5)}, see=[dict(cd="SPRNG", an="FIXED", law="plate", alert=1e-3)],
                dt=h, theta=0.5, steps=n, solver=dict(type="Stored_Delassus_Loops", norm="Quad ", tol=1e-10, relax=1.0,
                                                      check_every=10, max_sweeps=100))
    res = driver.run_spec(spec, prefix=lmgc90)
    y_l = np.array([c[1][1] for c in res["series"]["coor"]])
    y_b = np.array(y_b)
    amp = np.max(np.abs(y_b - 10.5))
    assert amp > 1e-3  # the body travels: not a trivial agreement
    np.testing.assert_allclose(y_l, y_b, rtol=0, atol=1e-10 * amp)


def test_spring_ramp_breaks_in_the_same_step_in_both_codes(lmgc90):
    """Two bonded cells, B pulled in tension by a spring from a driver (rungs.RAMP_K, RAMP_V): while
    the bond holds B is at rest in both codes and the side carries the step's spring force
    k v (t + θh) (to 1e-12 N/m in LMGC90); with B's rotation held both codes' NLGS leave the load on
    the side's first point, which loses its cohesion in step 168 (load 50.25 N/m, the first above
    σc L/2 = 50 N/m: rungs.py), in both."""
    b = rungs.run_bcm_spring_ramp(200)
    lm = rungs.run_lmgc90_spring_ramp(200, prefix=lmgc90)
    n = lm["broke_at"]
    assert n == b["broke_at"] == 167
    assert rungs.ramp_load(n + 1) > rungs.SIGMA_C * rungs.L / 2 > rungs.ramp_load(n)  # ramp_load: 1-based
    assert max(abs(x) for x in b["x"][:n]) < 1e-12 and max(abs(x) for x in lm["x"][:n]) < 1e-12
    loads = np.array([rungs.ramp_load(i + 1) for i in range(n + 1)])
    np.testing.assert_allclose(lm["spring_force"][: n + 1], loads, rtol=1e-12)
    np.testing.assert_allclose(-np.asarray(lm["reac"])[: n + 1, 0], loads, rtol=0, atol=1e-12)
    assert all(lm["converged"][: n + 1])


def test_twelve_cell_disk_under_spring_loading(lmgc90):
    """The 12-cell disk (λ 0.5, seed 1, μs = 0.3) under spring loading, load step 2e-2, Quad 1e-10,
    plain NLGS. While the disk is rigid, σ_F of step n is the spring force of the step,
    load_step σc (n - 1/2), in both codes to 1e-7 (measured: 4e-9 in LMGC90, 1e-8 in bcm; the
    platen and the cells keep velocities of the order of the solvers' tolerance). LMGC90's first
    points lose their cohesion in step 5 (σ_F 0.09 σc) on a slide status with nothing moving (its
    shear rule: docs/peers.md), and bcm's point law breaks its first point in step 18 (0.35 σc),
    in tension."""
    from bcm.brazilian import CrushParams, crush
    from bcm.tessellation import generate

    tess = generate(0.01, n_v=12, lam=0.5, seed=1)
    ls = 2e-2
    p = CrushParams(sigma_c=1e7, mu_s=0.3, bond_law="point", loading="spring", load_step=ls, tol=1e-10,
                    max_sweeps=100_000, accel="none", max_steps=20, break_velocity_factor=1e-6)
    s_l, _ = driver.crush_lmgc90(tess, p, steps=20, prefix=lmgc90)
    res = crush(tess, p)
    s_b = res.series
    first_l = int(np.nonzero(s_l.lost_points.to_numpy() > 0)[0][0])
    b = res.bonds[res.bonds.break_step >= 0].sort_values("break_step")
    first_b = int(b.break_step.iloc[0])
    assert (first_l, first_b) == (4, 17)
    assert s_l.lost_slide.iloc[first_l] == s_l.lost_points.iloc[first_l] == s_l.lost_at_rest.iloc[first_l]
    assert b.break_mode.iloc[0] == "tension"
    n = np.arange(first_l)
    want = ls * (n + 0.5)
    np.testing.assert_allclose(s_l.sigma_F.to_numpy()[n] / p.sigma_c, want, rtol=1e-7)
    np.testing.assert_allclose(s_b.sigma_F.to_numpy()[: first_b] / p.sigma_c, ls * (np.arange(first_b) + 0.5), rtol=1e-7)
    assert bool(s_l.converged.iloc[: first_l].all()) and bool(s_b.converged.iloc[: first_b].all())


def test_lmgc90_holds_and_breaks_at_its_tabled_rung_loads(lmgc90):
    """The LMGC90 brackets that tests/test_lmgc90_law.py pins bcm's ``lmgc90`` law to
    (results/tables/peer_lmgc90_rungs.csv, by bisect_rungs.py) are LMGC90's: it holds for 10
    steps at the tabled ``holds`` factor and loses a point in step 1 at ``breaks``."""
    import pandas as pd

    t = pd.read_csv(Path(__file__).resolve().parents[1] / "results" / "tables" / "peer_lmgc90_rungs.csv")
    t = t[t.code == "lmgc90"].set_index("rung")
    for name in ("off_centre", "shear", "shear_flat", "tipping"):
        held = rungs.run_lmgc90(name, float(t.loc[name, "holds"]), prefix=lmgc90)
        assert held["broke_at"] == -1 and held["intact"] == 2 and held["moved"] < 1e-12, (name, held)
        broke = rungs.run_lmgc90(name, float(t.loc[name, "breaks"]), prefix=lmgc90)
        assert broke["broke_at"] == 0, (name, broke)


def test_twelve_cell_disk_under_spring_loading_lmgc90_law(lmgc90):
    """The 12-cell disk of test_twelve_cell_disk_under_spring_loading under bcm's ``lmgc90`` law, with
    LMGC90's warm start: its first point loses its cohesion on a slide status in step 6, one step
    after LMGC90's first (step 5) and twelve before the ``point`` law's (step 18, in tension); every
    point it loses by step 14 it loses on a slide, as LMGC90 loses 24 of its 27 by then."""
    import compare

    from bcm.brazilian import CrushParams
    from bcm.tessellation import generate

    tess = generate(0.01, n_v=12, lam=0.5, seed=1)
    p = CrushParams(sigma_c=1e7, mu_s=0.3, bond_law="lmgc90", loading="spring", load_step=2e-2, tol=1e-10,
                    max_sweeps=100_000, accel="none", max_steps=20, break_velocity_factor=1e-6)
    s_l, _ = driver.crush_lmgc90(tess, p, steps=20, prefix=lmgc90)
    res = compare.bcm_crush(tess, p, 0.0)
    lost_l = s_l.lost_points.to_numpy()
    b = res.bonds[res.bonds.break_step >= 0]
    first_l = int(np.nonzero(lost_l > 0)[0][0])
    assert (first_l, int(b.break_step.min())) == (4, 5)
    assert s_l.lost_slide.iloc[first_l] == lost_l[first_l]
    upto = b[b.break_step <= 13]
    assert len(upto) > 0 and (upto.break_mode == "shear").all()
    assert int(s_l.lost_slide.iloc[:14].sum()) == 24 and int(lost_l[:14].sum()) == 27


def test_tension_rung_self_stress_is_the_same_in_both_codes(lmgc90):
    """Pure tension at 0.5 σc L: each point carries -F/2 and a tangential force of the same size and
    opposite sign (a self-stress: any value is in equilibrium), and both codes' NLGS land on the
    same value, 10.385 N/m, to 1e-6 (tests/test_lmgc90_law.py: from 0.6 σc L it reaches the cones'
    edge, where the two codes' ties part)."""
    lm = rungs.run_lmgc90("tension", 0.5, prefix=lmgc90)
    rows = np.asarray(lm["contacts"]["rows"])
    b = rungs.run_bcm_lmgc90("tension", 0.5)
    ft_l = sorted(abs(rows[:, 6]))
    ft_b = sorted(abs(f[2]) for f in b["bond_forces"])
    assert rows[0, 6] == pytest.approx(-rows[1, 6], rel=1e-9)
    np.testing.assert_allclose(ft_l, ft_b, rtol=1e-6)
    assert ft_b[0] > 10.0

"""Brazilian test: stress identity, determinism, limit-analysis bound, refinement, bad input.

Small disks (n_v = 40–50) so that each crush takes about a second once Numba
has compiled. Reference numbers (this machine, measured when the tests were
written) are in the README's Accuracy section.
"""

import math

import numpy as np
import pytest

from bcm.brazilian import CrushParams, crush
from bcm.limit import limit_load
from bcm.scenes import InputError
from bcm.simulation import SimulationError
from bcm.tessellation import generate

SC = 1e7


@pytest.fixture(scope="module")
def disk50():
    return generate(0.01, n_v=50, lam=0.8, seed=1)


@pytest.fixture(scope="module")
def disk40():
    return generate(0.01, n_v=40, lam=0.8, seed=2)


@pytest.fixture(scope="module")
def crush50(disk50):
    return crush(disk50, CrushParams(mu_s=0.0, sigma_c=SC))


def test_contact_stress_equals_platen_force_times_d2_over_S(disk50):
    """Quasi-static: (1/S) Σ f_y ℓ_y over cells and platen contacts = F d / S = σ_F d²/S."""
    res = crush(disk50, CrushParams(mu_s=0.3, max_steps=60))
    s = res.series
    S = float(np.sum(disk50.areas()))
    d = disk50.params["d"]
    pre = s[s.converged & (s.sigma_F > 0.01 * SC)]
    assert len(pre) > 40
    ratio = pre.sigma_contacts / pre.sigma_F
    assert np.allclose(ratio, d * d / S, rtol=1e-4), (ratio.min(), ratio.max(), d * d / S)
    # the two platens carry the same force (quasi-static), to the solver tolerance
    assert np.allclose(pre.sigma_top, pre.sigma_bottom, rtol=1e-4)
    # the paper's inter-cell-only sum differs by a rim term of relative order d0/d
    d0 = disk50.params["d0"]
    rim = np.abs(pre.sigma_cells / pre.sigma_contacts - 1.0)
    assert rim.max() < 3 * d0 / d and rim.min() > 0.0


def test_peak_matches_limit_analysis_at_mu0(crush50, disk50):
    """μs = 0: the converged peak is the rigid-plastic collapse load (within 2 %), never above it by more than the load-step lag (1 %)."""
    lp = limit_load(disk50, SC, 0.0, 0.3)
    assert lp.status == "bounded"
    ratio = crush50.summary["sigma_p_over_sigma_c"] / lp.sigma_over_sigma_c
    assert 0.98 <= ratio <= 1.01, ratio
    assert crush50.summary["status"] == "failed"
    assert crush50.summary["broken_bonds"] > 0 and crush50.summary["fragments"] >= 2


@pytest.mark.parametrize("mu,seed", [(0.1, 3), (0.3, 4)])
def test_peak_below_limit_analysis_bound(mu, seed):
    """Any quasi-static CD state is statically admissible: σp <= σ_LP (1 + 1 %)."""
    tess = generate(0.01, n_v=40, lam=0.8, seed=seed)
    lp = limit_load(tess, SC, mu, 0.3)
    res = crush(tess, CrushParams(mu_s=mu, max_stress_ratio=8.0))
    sp = res.summary["sigma_p_over_sigma_c"]
    assert math.isfinite(sp)
    if lp.status == "bounded":
        assert sp <= lp.sigma_over_sigma_c * 1.01, (sp, lp.sigma_over_sigma_c)
    else:
        assert lp.status == "unbounded"


def test_peak_converges_under_refinement(disk40):
    """Tolerance 1e-6 → 1e-7 (at load step 1e-3) moves σp by less than 1 %, and load step
    2e-3 → 1e-3 (at tol 1e-7, the default) by less than 0.5 %."""
    fine = crush(disk40, CrushParams(mu_s=0.0, tol=1e-7, load_step=1e-3)).summary["sigma_p"]
    loose = crush(disk40, CrushParams(mu_s=0.0, tol=1e-6, load_step=1e-3)).summary["sigma_p"]
    coarse = crush(disk40, CrushParams(mu_s=0.0, tol=1e-7, load_step=2e-3)).summary["sigma_p"]
    assert len({fine, loose, coarse}) == 3  # three different runs, not one setting compared with itself
    assert abs(loose / fine - 1) < 0.01, (loose, fine)
    assert abs(coarse / fine - 1) < 0.005, (coarse, fine)


def test_peak_insensitive_to_spring_stiffness_and_break_velocity(disk40):
    """The loading spring (×10 in stiffness) and the break velocity (×10) are not knobs on σp (< 1 %)."""
    ref = crush(disk40, CrushParams(mu_s=0.0)).summary["sigma_p"]
    for kw in (dict(spring_period=20.0), dict(spring_period=63.25), dict(break_velocity_factor=0.1), dict(break_velocity_factor=1.0)):
        sp = crush(disk40, CrushParams(mu_s=0.0, **kw)).summary["sigma_p"]
        assert abs(sp / ref - 1) < 0.01, (kw, sp, ref)


def test_plain_and_accelerated_nlgs_reach_the_same_peak(crush50, disk50):
    """NNCG (the default) and plain NLGS converge to the same μs = 0 peak (the collapse load, unique) within 1 %;
    NNCG needs fewer sweeps to get there."""
    plain = crush(disk50, CrushParams(mu_s=0.0, sigma_c=SC, accel="none")).summary
    acc = crush50.summary
    assert acc["params"]["accel"] == "nncg"
    assert abs(acc["sigma_p"] / plain["sigma_p"] - 1) < 0.01, (acc["sigma_p"], plain["sigma_p"])
    pre = lambda s: s["total_sweeps"]  # noqa: E731
    assert pre(acc) < pre(plain), (pre(acc), pre(plain))


def test_post_peak_cap_leaves_the_peak_and_the_failure_unchanged(disk40):
    """Capping the sweeps once σ_F is past the peak changes nothing up to the peak (bit-identical rows) and the run still ends failed."""
    full = crush(disk40, CrushParams(mu_s=0.3))
    cap = crush(disk40, CrushParams(mu_s=0.3, post_peak_sweeps=50))
    assert cap.summary["status"] == full.summary["status"] == "failed"
    assert cap.summary["sigma_p"] == full.summary["sigma_p"]
    pk = full.summary["peak_step"]
    cols = ["sigma_F", "sweeps", "broken"]
    assert cap.series[cap.series.step <= pk][cols].equals(full.series[full.series.step <= pk][cols])
    assert cap.summary["post_peak_capped_steps"] >= 1
    capped = cap.series[cap.series.capped]
    assert (capped.sweeps <= 50).all() and (capped.step > pk).all()
    # defaults (post_peak_start "break"): the cap starts right after the first step that broke a bond
    # and stays on to the end (no capped step comes within post_peak_drop of the peak here)
    se = cap.series
    assert cap.summary["post_peak_rewinds"] == 0
    trigger = se[se.broken_now > 0].step.min()
    assert capped.step.tolist() == list(range(trigger + 1, int(se.step.max()) + 1))
    # "below_peak" waits until sigma_F is post_peak_drop below the running peak after a break
    late = crush(disk40, CrushParams(mu_s=0.3, post_peak_sweeps=50, post_peak_start="below_peak", post_peak_drop=0.0))
    sl = late.series
    trigger = sl[(sl.broken > 0) & (sl.sigma_F < sl.sigma_F.cummax())].step.min()
    assert sl[sl.capped].step.tolist() == list(range(trigger + 1, int(sl.step.max()) + 1))
    assert late.summary["sigma_p"] == full.summary["sigma_p"]
    assert full.summary["post_peak_capped_steps"] == 0


def test_post_peak_cap_rewinds_when_the_stress_recovers():
    """A light platen makes σ_F dip and recover after a break: the capped steps are discarded and redone
    uncapped, so σp is exactly the uncapped run's and the series has each step once. (Which disks dip
    and recover depends on the load path: of n_v = 40, λ = 0.8 seeds 1–12, seeds 2, 4 and 7 do.)"""
    disk = generate(0.01, n_v=40, lam=0.8, seed=4)
    kw = dict(mu_s=0.3, tol=1e-6, platen_mass_ratio=0.01)
    full = crush(disk, CrushParams(**kw))
    cap = crush(disk, CrushParams(post_peak_sweeps=5, post_peak_drop=1e-3, post_peak_start="below_peak", **kw))
    assert cap.summary["post_peak_rewinds"] >= 1
    assert cap.summary["sigma_p"] == full.summary["sigma_p"]
    assert cap.series.step.tolist() == list(range(len(cap.series)))
    # no new peak after the rewind, yet the later drop caps the run again
    assert cap.summary["peak_step"] == full.summary["peak_step"]
    assert cap.summary["post_peak_capped_steps"] >= 1


def test_post_peak_cap_after_a_break_rewinds_when_the_peak_comes_later():
    """This disk's first bond breaks one step before its peak. The default cap starts right after the
    break; the capped step comes within post_peak_drop of the peak, so the run rewinds, recomputes that
    step uncapped and finds the same peak as the uncapped run."""
    tess = generate(0.01, n_v=40, lam=0.0, seed=6)
    kw = dict(mu_s=0.0, tol=1e-6)
    full = crush(tess, CrushParams(**kw))
    cap = crush(tess, CrushParams(post_peak_sweeps=200, **kw))
    fs = full.series
    assert fs[fs.broken_now > 0].step.min() < full.summary["peak_step"]  # the premise: a break before the peak
    assert cap.summary["post_peak_rewinds"] >= 1
    assert cap.summary["sigma_p"] == full.summary["sigma_p"]
    assert cap.series.step.tolist() == list(range(len(cap.series)))


def test_determinism(disk40):
    """Same inputs ⇒ bit-identical series (all columns but wall time) and summary."""
    p = CrushParams(mu_s=0.2, max_steps=150)
    a = crush(disk40, p)
    b = crush(disk40, p)
    cols = [c for c in a.series.columns if c != "wall_time"]
    assert a.series[cols].equals(b.series[cols])
    for k in ("sigma_p", "strain_at_peak", "total_sweeps", "broken_bonds"):
        assert a.summary[k] == b.summary[k]


def test_packed_solve_is_bit_identical_to_the_unpacked_sweep(disk50):
    """Simulation.step gathers the element arrays into the sweep order before NLGS (cache
    locality): the same updates in the same order, so impulses, velocities and solver
    record equal those of sweeping the unpacked arrays through the order. Checked on
    states with sides at a tensile or friction limit (near the peak) and after breaks."""
    from bcm.brazilian import build
    from bcm.simulation import apply_all
    from bcm.solver import nlgs

    sim = build(disk50, CrushParams(mu_s=0.1))[0].compile()
    checked = 0
    broke = False
    for step in range(1, 3000):
        if step % 200 == 0 or (broke and checked < 6):
            sim.prepare_step()
            ne = sim.ne
            o = sim.order[:ne]
            assert not np.array_equal(o, np.arange(ne))  # the gather is not the identity
            s = sim.s
            vel0 = sim.vfree.copy()
            apply_all(ne, sim.ea, sim.eb, sim.J, sim.r, vel0, sim.inv_m)
            r_u, vel_u = sim.r.copy(), vel0.copy()
            out_u = nlgs(ne, sim.order, sim.ea, sim.eb, sim.npts, sim.J, sim.W, sim.Wi, sim.gv, sim.coh_impulse, sim.mu, r_u,
                         vel_u, sim.inv_m, s.tol, s.max_sweeps, s.check_every, False, s.vscale, 1.0, 1)
            vel_p = vel0.copy()
            out_p = sim._solve(ne, vel_p)
            assert tuple(out_p) == tuple(out_u)
            assert np.array_equal(sim.r[:ne], r_u[:ne]) and np.array_equal(vel_p, vel_u)
            checked += 1
        info = sim.step()
        broke = broke or info.n_broken_now > 0
        if sim.n_components > 1 and checked >= 6:
            break
    assert broke and checked >= 6


def test_starved_solver_is_flagged_not_accepted(disk40):
    """A tiny sweep cap is reported as non-converged steps; strict mode raises."""
    res = crush(disk40, CrushParams(mu_s=0.3, max_sweeps=5, max_steps=30))
    assert res.summary["nonconverged_steps"] > 0
    assert res.summary["nonconverged_steps"] == int((~res.series.converged).sum())
    with pytest.raises(SimulationError, match="did not converge"):
        crush(disk40, CrushParams(mu_s=0.3, max_sweeps=5, max_steps=30, strict=True))


def test_summary_and_snapshots(disk40):
    res = crush(disk40, CrushParams(mu_s=0.0, snapshots=True))
    s = res.summary
    for k in ("sigma_p", "strain_at_peak", "sigma_p_contacts", "strain_at_peak_contacts", "bonds", "broken_bonds",
              "fragments", "nonconverged_steps", "total_sweeps", "wall_time", "params", "version", "error_estimate_at_peak"):
        assert k in s
    assert set(s["params"]) == set(CrushParams.names())
    assert s["bonds"] == len(disk40.sides.cell_i)
    # the crush loop's own CPU time (single-threaded): positive and within its wall time
    assert 0.0 < s["cpu_time"] <= s["wall_time"] * 1.01 + 1e-3
    net = res.network
    assert set(net.snapshot) == {"peak", "pre_rupture"}
    peak = net[net.snapshot == "peak"]
    # the platen rows of the peak snapshot carry the peak force
    top = peak[peak.platen == "top"]
    assert np.isclose((top.fn1.sum()) / disk40.params["d"], s["sigma_p"], rtol=0.02)
    # critical flags only on bonds, and some bonds are critical at the peak
    assert not peak.critical_tension[peak.kind != "bond"].any()
    assert peak.critical_tension.any()
    assert set(res.bonds.break_mode[~res.bonds.intact]) <= {"tension", "shear"}


def test_velocity_mode_runs(disk40):
    """The paper's imposed-velocity mode: finite peak (its value is solver-dependent)."""
    res = crush(disk40, CrushParams(mu_s=0.0, loading="velocity", strain_step=2e-5, max_steps=400))
    assert math.isfinite(res.summary["sigma_p"]) and res.summary["sigma_p"] > 0


@pytest.mark.parametrize(
    "kw,field",
    [
        (dict(mu_s=-0.1), "mu_s"),
        (dict(sigma_c=0.0), "sigma_c"),
        (dict(sigma_c=float("nan")), "sigma_c"),
        (dict(platen_friction=-1.0), "platen_friction"),
        (dict(loading="force"), "loading"),
        (dict(load_step=0.0), "load_step"),
        (dict(density=-5.0), "density"),
        (dict(tol=0.0), "tol"),
        (dict(tol=5.0), "tol"),  # a relative change of 5 would end every step at its first check
        (dict(max_sweeps=0), "max_sweeps"),
        (dict(norm="l2"), "norm"),
        (dict(accel="cg"), "accel"),
        (dict(post_peak_sweeps=0), "post_peak_sweeps"),
        (dict(post_peak_drop=1.5), "post_peak_drop"),
        (dict(post_peak_drop=-0.01), "post_peak_drop"),
        (dict(post_peak_start="peak"), "post_peak_start"),
        (dict(break_velocity_factor=10.0), "break_velocity_factor"),  # +70 % at 10, no break at 100
    ],
)
def test_bad_crush_parameters(disk40, kw, field):
    with pytest.raises(InputError, match=field):
        crush(disk40, CrushParams(**kw))


def test_summary_reports_the_largest_overlap(crush50):
    """Every run records the largest interpenetration of its unbonded contacts (a time-step check):
    the summary's value is the series' maximum, and at the default step it is round-off sized."""
    s = crush50.summary
    assert s["broken_bonds"] > 0  # the run had unbonded contacts to measure
    assert s["max_overlap_over_d0"] == crush50.series.overlap.max() / s["derived"]["d0"]
    assert 0.0 <= s["max_overlap_over_d0"] < 1e-4

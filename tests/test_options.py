"""Solver options no other test runs: θ ≠ 1/2, norm="bound", relax ≠ 1, order="storage" and
extrapolate < 1 (bcm.scenes.SolverSettings), their validation, and how the CLI exposes them.

1. Exact scenes (the unit squares of test_analytic: L = 1 m, σc = 100 Pa, dt = 1e-3 s, tol 1e-10)
   under every option: a bonded block below its break load stays at rest with the statics'
   contact forces; above it, it breaks at the step the closed form gives; a stack carries its
   weight; a block sliding on a floor and a block in free flight follow the θ-method's discrete
   trajectory for a constant acceleration a (below).
2. The n_v = 30 disk: a crush (μs = 0, load step 0.02 σc) reaches the default's peak under
   norm="bound", relax and order="storage"; extrapolate and θ, which CrushParams does not carry,
   are run for 15 loading steps of the same disk, where the platen force is known exactly.
3. Validation (InputError naming the field) and the CLI: ``bcm crush`` flags, ``bcm run`` scene files.

θ-method for a constant acceleration a: the free velocity is explicit in the force, so
v_n = v0 + a t_n, and q_{n+1} = q_n + h ((1-θ) v_n + θ v_{n+1}) = q_n + h v_n + θ a h², whence

    q_n = q0 + v0 t_n + a t_n²/2 + (θ - 1/2) a h t_n,        t_n = n h;

exact for θ = 1/2, shifted by (θ - 1/2) a h t otherwise (1.2e-4 m for the slide below at θ = 0.25).

Found (see the xfail): relax is validated in (0, 1.99], but projected over-relaxation does not
converge on frictional sliding contacts beyond ω ≈ 1.62 at μ = 0.5 (ω ≈ 1.34 at μ = 0.8).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

import bcm.brazilian
import bcm.tessellation
from bcm.brazilian import CrushParams, build, crush
from bcm.cli import main
from bcm.scenes import Control, InputError, Material, Scene, SolverSettings, Wall
from bcm.simulation import SimulationError
from bcm.tessellation import generate

from test_analytic import DT, G, L, SIGMA_C, SQ, VBREAK, bond_forces, pair_scene, settings, step

FC = SIGMA_C * L / 2  # cohesive limit per point of a unit side, N/m

# Every non-default value exercised on the exact scenes (the defaults: θ 0.5, quad, ω 1,
# interleaved, extrapolate 1 are what test_analytic runs).
OPTIONS = {
    "theta=0.25": dict(theta=0.25),
    "theta=0.75": dict(theta=0.75),
    "theta=1": dict(theta=1.0),
    "norm=bound": dict(norm="bound"),
    "relax=0.5": dict(relax=0.5),
    "relax=1.5": dict(relax=1.5),
    "relax=1.9": dict(relax=1.9),
    "order=storage": dict(order="storage"),
    "extrapolate=0": dict(extrapolate=0.0),
    "extrapolate=0.5": dict(extrapolate=0.5),
}

RELAX_SLIDING = (
    "projected over-relaxation does not converge on a block sliding on two frictional floor points "
    "(μ = 0.5) at ω = 1.9, inside the validated range (0, 1.99]: from the first step the sweeps "
    "alternate exactly between r_n = (0.58, 1.88) m g dt at the two points (exact: 0.25, 0.75) and 0, "
    "residual 2.7e7 after 20000 sweeps, and the non-converged step ends with zero contact impulses "
    "(v_y = -g dt: the block falls into the floor). Converges within 20000 sweeps for ω <= 1.619 at "
    "μ = 0.5 (1.6: 760 sweeps), ω <= 1.335 at μ = 0.8, up to 1.99 at μ = 0.3; a resting block converges at 1.99"
)


def options(xfail=None):
    """OPTIONS as pytest params; ``xfail``: {id: reason} for the ones known to fail here."""
    xfail = xfail or {}
    return [
        pytest.param(kw, id=name, marks=[pytest.mark.xfail(strict=True, reason=xfail[name])] if name in xfail else [])
        for name, kw in OPTIONS.items()
    ]


# ---------------------------------------------------------------------------
# 1. exact scenes
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("opt", options())
def test_bonded_pair_below_break_load_holds_with_the_statics_forces(opt):
    """Two loads at 0.99 of their break load on B bonded to fixed A (test_analytic's scenes):
    off-centre tension F at e = L/4 (f = -F/2 (1 ∓ 2e/L), f_t = 0; F* = σc L / (1 + 2e/L)) and
    shear T at height h = L/2 under a preload N0 = 50 N/m, μ = 0.5 (f = N0/2 ± T h/L, f_t = T;
    T* = μ (N0 + σc L)). After 20 steps: bond intact, B at rest (|v| < 1e-12), forces within 1e-6
    of the load (measured <= 7e-12 of it, at relax 1.9; <= 2e-16 otherwise)."""
    e = 0.25
    F = 0.99 * SIGMA_C * L / (1 + 2 * e / L)
    N0, mu, h = 50.0, 0.5, 0.5
    T = 0.99 * mu * (N0 + SIGMA_C * L)
    cases = [
        (pair_scene((F, 0.0, -F * e), **opt), (-F / 2 * (1 - 2 * e / L), -F / 2 * (1 + 2 * e / L), 0.0), F),
        (pair_scene((T, -N0, -T * (h - 0.5)), mu=mu, dy=True, **opt), (N0 / 2 + T * h / L, N0 / 2 - T * h / L, T), T),
    ]
    for sim, expect, scale in cases:
        for _ in range(20):
            step(sim)
        assert sim.bond_intact[0]
        assert np.max(np.abs(sim.vel[1])) < 1e-12, sim.vel[1]
        np.testing.assert_allclose(bond_forces(sim), expect, rtol=1e-6, atol=1e-6 * scale)


@pytest.mark.parametrize("opt", options())
def test_bonded_pair_above_break_load_breaks_at_the_analytic_step(opt):
    """Pure tension F = 1.01 σc L on B (m = 2500 kg/m): both points hold at -f_c while B
    accelerates at a = (F - σc L)/m, so after step n (1-based) B opens at v = n dt a (1e-9
    relative); the side-plastic side breaks, in tension, in the first step whose v exceeds the
    break velocity: n* = floor(v_break / (dt a)) + 1 = 3 (v_break / (dt a) = 2.5)."""
    F = 1.01 * SIGMA_C * L
    sim = pair_scene((F, 0.0, 0.0), **opt)
    a = (F - SIGMA_C * L) / sim.mass[1]
    ratio = VBREAK / (DT * a)
    assert abs(ratio - round(ratio)) > 0.1  # not at a step boundary
    n_break = math.floor(ratio) + 1
    for n in range(1, n_break + 1):
        step(sim)
        f1, f2, ft = bond_forces(sim)  # this step's element, also in the step that breaks it
        assert f1 == pytest.approx(-FC, rel=1e-9) and f2 == pytest.approx(-FC, rel=1e-9), (n, f1, f2)
        assert abs(ft) < 1e-9 * FC
        assert sim.vel[1, 0] == pytest.approx(n * DT * a, rel=1e-9), (n, sim.vel[1, 0], n * DT * a)
        assert abs(sim.vel[1, 1]) < 1e-15 and abs(sim.vel[1, 2]) < 1e-15
        assert sim.bond_intact[0] == (n < n_break), f"intact = {sim.bond_intact[0]} after step {n}"
    assert sim.bond_break_step[0] == n_break - 1 and sim.bond_break_mode[0] == 1


@pytest.mark.parametrize("opt", options())
def test_bonded_stack_carries_its_weight(opt):
    """Four unit blocks bonded into a column on a floor under gravity (five elements, so the
    order, relaxation and norm of Gauss-Seidel matter): interface k from the top carries k W,
    k W/2 per point, no shear; the floor carries 4 W; all at rest (1e-6 relative; measured
    <= 2.1e-8 W, at extrapolate 0.5; 1e-12 W under the bound norm)."""
    n = 4
    sim = Scene(
        polygons=[SQ + [0.0, k] for k in range(n)], material=Material(sigma_c=1e12, mu_s=0.5), solver=settings(**opt),
        walls=[Wall(point=(0.0, 0.0), normal=(0.0, 1.0), friction=0.5)], gravity=(0.0, -G),
    ).compile()
    W = sim.mass[0] * G
    for _ in range(5):
        step(sim)
    for i in range(sim.n_bonds):
        k = n - max(sim.bond_a[i], sim.bond_b[i])  # blocks above the interface
        np.testing.assert_allclose(bond_forces(sim, i), [k * W / 2, k * W / 2, 0.0], rtol=1e-6, atol=1e-6 * W)
    np.testing.assert_allclose(sim.wall_force(n), [0.0, n * W], rtol=1e-6, atol=1e-6 * W)
    assert np.max(np.abs(sim.vel[:n])) < 1e-9, sim.vel[:n]
    assert sim.bond_intact.all()


@pytest.mark.parametrize("opt", options(xfail={"relax=1.9": RELAX_SLIDING}))
def test_sliding_block_follows_the_theta_method_trajectory(opt):
    """Unit block launched at v0 = 1 m/s on a floor, μ = 0.5, gravity: while it slides (100 steps,
    t = 0.1 s < v0/(μ g)) a = -μ g, so v_n = v0 - μ g t_n (1e-10 m/s) and
    x_n = x0 + v0 t - μ g t²/2 - (θ - 1/2) μ g dt t (1e-12 m; the θ term is 1.2e-4 m at θ = 0.25);
    the block neither rises, sinks nor turns (1e-12)."""
    mu, v0 = 0.5, 1.0
    sim = Scene(
        polygons=[SQ], material=Material(sigma_c=SIGMA_C, mu_s=mu), solver=settings(**opt), bonds="none",
        walls=[Wall(point=(0.0, 0.0), normal=(0.0, 1.0), friction=mu)], gravity=(0.0, -G),
        velocities={0: (v0, 0.0, 0.0)},
    ).compile()
    th, h, a = sim.s.theta, sim.s.dt, -mu * G
    x0 = sim.pos[0].copy()
    for n in range(1, 101):
        step(sim)
        t = n * h
        assert sim.vel[0, 0] == pytest.approx(v0 + a * t, abs=1e-10), (n, sim.vel[0])
        assert sim.pos[0, 0] == pytest.approx(x0[0] + v0 * t + 0.5 * a * t * t + (th - 0.5) * a * h * t, abs=1e-12), n
        assert abs(sim.vel[0, 1]) < 1e-10 and abs(sim.vel[0, 2]) < 1e-10, sim.vel[0]
        assert abs(sim.pos[0, 1] - x0[1]) < 1e-12 and abs(sim.ang[0]) < 1e-12
    if th != 0.5:  # the θ = 1/2 trajectory is excluded by far more than the tolerance
        assert abs(sim.pos[0, 0] - (x0[0] + v0 * t + 0.5 * a * t * t)) > 1e-5


@pytest.mark.parametrize("theta", [0.25, 0.5, 0.75, 1.0])
def test_free_flight_follows_the_theta_method_trajectory(theta):
    """No contacts (ne = 0): a block thrown at (0.3, 2) m/s spinning at 0.5 rad/s under gravity for
    50 steps: q = q0 + v0 t + g t²/2 + (θ - 1/2) g dt t, angle ω t (1e-12)."""
    v0 = np.array([0.3, 2.0])
    sim = Scene(polygons=[SQ], solver=settings(theta=theta), bonds="none", gravity=(0.0, -G),
                velocities={0: (*v0, 0.5)}).compile()
    g = np.array([0.0, -G])
    q0 = sim.pos[0].copy()
    for _ in range(50):
        step(sim)
        assert sim.ne == 0
    t, h = sim.t, sim.s.dt
    expect = q0 + v0 * t + 0.5 * g * t * t + (theta - 0.5) * g * h * t
    np.testing.assert_allclose(sim.pos[0], expect, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.vel[0], [v0[0], v0[1] - G * t, 0.5], rtol=0, atol=1e-12)
    assert sim.ang[0] == pytest.approx(0.5 * t, abs=1e-12)


def ramp(extrapolate):
    """test_analytic's tension ramp (B's x on a spring whose driver moves at v, k = 1e4 N/m²), one
    element, checked after every sweep: returns (sweeps per step, total normal force + load per step)."""
    k, v = 1e4, 0.01
    sim = Scene(
        polygons=[SQ, SQ + [1.0, 0.0]], material=Material(sigma_c=SIGMA_C, mu_s=0.5),
        solver=settings(extrapolate=extrapolate, check_every=1), density=100.0,
        controls={0: Control("fixed"), 1: Control("spring", dof="x", stiffness=k, driver_velocity=v)},
    ).compile()
    x0 = sim.pos[1, 0]
    sweeps, resid = [], []
    for _ in range(20):
        t, x = sim.t, sim.pos[1, 0]
        sweeps.append(step(sim).sweeps)
        load = k * (x0 + v * (t + sim.s.theta * sim.s.dt) - x)
        f1, f2, _ = bond_forces(sim)
        resid.append((f1 + f2 + load) / load)
        assert sim.bond_intact[0] and abs(sim.vel[1, 0]) < 1e-12
    return sweeps, resid


def test_extrapolation_on_a_linear_ramp_is_exact_only_at_one():
    """Linear loading (the load grows by k v dt per step) of one bonded side, whose local solve is
    exact: from step 3 on the warm start r_{n-1} + (r_{n-1} - r_{n-2}) is the answer, so
    extrapolate = 1 converges in one sweep; extrapolate = 0 and 0.5 start one (half an) increment
    short and need the second sweep. Steps 1-2 (no full history) take two sweeps for all three.
    The total normal force equals the spring load (1e-9 relative) for every factor."""
    runs = {ex: ramp(ex) for ex in (0.0, 0.5, 1.0)}
    for ex, (sweeps, resid) in runs.items():
        assert max(abs(r) for r in resid) < 1e-9, (ex, resid)
        assert sweeps[:2] == [2, 2], (ex, sweeps)
        assert sweeps[2:] == [1 if ex == 1.0 else 2] * 18, (ex, sweeps)


# ---------------------------------------------------------------------------
# 2. the n_v = 30 disk
# ---------------------------------------------------------------------------
SC = 1e7
CRUSH = dict(mu_s=0.0, load_step=0.02)  # μs = 0: the peak is the collapse load of the cells


@pytest.fixture(scope="module")
def disk():
    return generate(0.01, n_v=30, lam=0.8, seed=1)


@pytest.fixture(scope="module")
def default_crush(disk):
    return crush(disk, CrushParams(**CRUSH))


@pytest.mark.parametrize("opt", [dict(norm="bound"), dict(relax=0.7), dict(relax=1.3), dict(order="storage")],
                         ids=["norm=bound", "relax=0.7", "relax=1.3", "order=storage"])
def test_crush_reaches_the_default_peak(disk, default_crush, opt):
    """A full crush (default NNCG-accelerated solver, tol 1e-7) with the option: same peak step and
    σp within 1e-3 of the default's (measured <= 1.0e-5; σp/σc = 1.020 at step 54), failed, no
    non-converged step; while the disk is rigid (first 40 steps, load <= 0.81 σc) both platens
    carry the spring load: σ_F = load_step σc (n + 1/2) within 1e-4 (measured <= 3.5e-5, at
    relax 0.7; 1.8e-5 for the default). A
    different total sweep count shows the option reached the solver."""
    res = crush(disk, CrushParams(**CRUSH, **opt))
    s, ref = res.summary, default_crush.summary
    assert s["status"] == ref["status"] == "failed"
    assert s["nonconverged_steps"] == 0 == ref["nonconverged_steps"]
    assert s["peak_step"] == ref["peak_step"]
    assert s["sigma_p"] == pytest.approx(ref["sigma_p"], rel=1e-3), (s["sigma_p"], ref["sigma_p"])
    assert s["total_sweeps"] != ref["total_sweeps"]
    rigid = res.series[res.series.step < 40]
    load = CRUSH["load_step"] * SC * (rigid.step + 0.5)
    np.testing.assert_allclose(rigid.sigma_top, load, rtol=1e-4)
    np.testing.assert_allclose(rigid.sigma_bottom, load, rtol=1e-4)


def disk_steps(tess, steps=15, **solver):
    """``steps`` loading steps of the disk (μs = 0, load step 0.04 σc, plain NLGS) with SolverSettings
    fields CrushParams does not carry set on the built scene. Returns (rows, sim, derived constants)."""
    scene, k = build(tess, CrushParams(mu_s=0.0, load_step=0.04, accel="none"))
    for name, value in solver.items():
        setattr(scene.solver, name, value)
    sim = scene.compile()
    top, bot = sim.walls[1], sim.walls[0]
    rows = []
    for _ in range(steps):
        info = sim.step()
        rows.append(dict(sweeps=info.sweeps, converged=info.converged, top=-sim.wall_force(top)[1] / k["d"],
                         bottom=sim.wall_force(bot)[1] / k["d"], speed=float(np.abs(sim.vel[sim.polys, :2]).max())))
    return pd.DataFrame(rows), sim, k


@pytest.fixture(scope="module")
def disk_runs(disk):
    cache = {}

    def run(**solver):
        key = tuple(sorted(solver.items()))
        if key not in cache:
            cache[key] = disk_steps(disk, **solver)
        return cache[key]

    return run


@pytest.mark.parametrize("solver", [dict(extrapolate=0.0), dict(extrapolate=0.5), dict(extrapolate=1.0),
                                    dict(theta=0.75), dict(theta=1.0)],
                         ids=["extrapolate=0", "extrapolate=0.5", "extrapolate=1", "theta=0.75", "theta=1"])
def test_disk_loading_steps_carry_the_spring_load(disk_runs, solver):
    """15 steps of the rigid disk (load up to 0.6 σc): the platen stays at rest, so the force on it
    is the spring's at t + θ dt: F/d = load_step σc (n + θ) at both platens within 1e-4 (measured
    <= 1.3e-5), every step converged, no bond broken, cells at rest to the solver's tolerance
    (speed < 1e-3 of the break velocity; measured <= 1.2e-5 of it)."""
    rows, sim, k = disk_runs(**solver)
    assert sim.s.theta == solver.get("theta", 0.5) and sim.s.extrapolate == solver.get("extrapolate", 1.0)
    assert rows.converged.all() and sim.bond_intact.all()
    load = 0.04 * SC * (np.arange(len(rows)) + sim.s.theta)
    np.testing.assert_allclose(rows.top, load, rtol=1e-4)
    np.testing.assert_allclose(rows.bottom, load, rtol=1e-4)
    assert rows.speed.max() < 1e-3 * k["break_velocity"], (rows.speed.max(), k["break_velocity"])


def test_disk_extrapolation_saves_sweeps_under_linear_loading(disk_runs):
    """Same 15 steps: from step 3 on (full history) the exact-for-linear-loading warm start
    (extrapolate = 1) needs no more sweeps than 0 or 0.5 at any step, and less than 0.6 times
    their total (measured 0.36x and 0.39x; per step at least 1.17x fewer). Step 1 is the same for all."""
    sw = {ex: disk_runs(extrapolate=ex)[0].sweeps.to_numpy() for ex in (0.0, 0.5, 1.0)}
    assert sw[0.0][0] == sw[0.5][0] == sw[1.0][0]
    for ex in (0.0, 0.5):
        assert np.all(sw[1.0][2:] <= sw[ex][2:]), (ex, sw[1.0], sw[ex])
        assert sw[1.0][2:].sum() < 0.6 * sw[ex][2:].sum(), (ex, sw[1.0][2:].sum(), sw[ex][2:].sum())


# ---------------------------------------------------------------------------
# 3. validation and the command line
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("field, value, message", [
    ("relax", 0.0, r"solver\.relax must be > 0 and <= 1\.99, got 0\.0"),
    ("relax", -0.5, r"solver\.relax must be > 0 and <= 1\.99"),
    ("relax", 2.0, r"solver\.relax must be > 0 and <= 1\.99, got 2\.0"),
    ("relax", 1.995, r"solver\.relax must be > 0 and <= 1\.99"),
    ("relax", math.nan, r"solver\.relax must be a finite number"),
    ("relax", math.inf, r"solver\.relax must be a finite number"),
    ("theta", -0.1, r"solver\.theta must be > 0 and <= 1"),
    ("theta", 1.01, r"solver\.theta must be > 0 and <= 1"),
    ("extrapolate", -0.1, r"solver\.extrapolate must be >= 0 and <= 1"),
    ("extrapolate", 1.5, r"solver\.extrapolate must be >= 0 and <= 1"),
    ("norm", "max", r"solver\.norm must be 'bound' or 'quad', got 'max'"),
    ("order", "random", r"solver\.order must be 'interleaved' or 'storage', got 'random'"),
])
def test_out_of_range_option_is_rejected_naming_the_field(field, value, message):
    with pytest.raises(InputError, match=message):
        SolverSettings(**{field: value}).validate()
    with pytest.raises(InputError, match=message):  # before any computation, at compile
        Scene(polygons=[SQ], solver=SolverSettings(**{field: value})).compile()


@pytest.mark.parametrize("kw", [dict(relax=1.99), dict(relax=1e-3), dict(theta=1.0), dict(theta=1e-3),
                                dict(extrapolate=0.0), dict(extrapolate=1.0)])
def test_range_ends_are_accepted(kw):
    sim = Scene(polygons=[SQ], solver=SolverSettings(**kw)).compile()  # validates, then builds
    (field, value), = kw.items()
    assert getattr(sim.s, field) == value


def test_crush_params_reject_relax_and_order_naming_them():
    with pytest.raises(InputError, match=r"solver\.relax must be > 0 and <= 1\.99"):
        CrushParams(relax=2.5).validate()
    with pytest.raises(InputError, match=r"solver\.order must be"):
        CrushParams(order="random").validate()
    with pytest.raises(InputError, match=r"solver\.norm must be"):
        CrushParams(norm="max").validate()


TESS = ["--nv", "12", "--lam", "0.5", "--seed", "3"]


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_crush_help_lists_the_solver_flags(capsys):
    code, out, _ = _run(capsys, "crush", "--help")
    assert code == 0
    for flag in ("--norm {bound,quad}", "--relax X", "--order {interleaved,storage}"):
        assert flag in out, flag


@pytest.mark.parametrize("argv, field, value", [
    (["--norm", "bound"], "norm", "bound"),
    (["--relax", "0.5"], "relax", 0.5),
    (["--relax", "1.99"], "relax", 1.99),
    (["--order", "storage"], "order", "storage"),
])
def test_crush_flag_reaches_the_params(tmp_path, capsys, monkeypatch, argv, field, value):
    seen = {}

    def fake_crush(tess, params, progress=False):
        seen["params"] = params
        raise SimulationError("stop here")

    monkeypatch.setattr(bcm.brazilian, "crush", fake_crush)
    code, _, err = _run(capsys, "crush", *TESS, *argv, "--quiet", "--out", tmp_path / "o")
    assert code == 1 and "stop here" in err  # parsed and validated, then handed to crush
    assert getattr(seen["params"], field) == value


def test_crush_runs_with_the_solver_flags(tmp_path, capsys):
    code, _, err = _run(capsys, "crush", *TESS, "--load-step", "0.02", "--tol", "1e-4", "--norm", "bound",
                        "--relax", "1.3", "--order", "storage", "--quiet", "--out", tmp_path / "c")
    assert code == 0, err
    s = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert (s["params"]["norm"], s["params"]["relax"], s["params"]["order"]) == ("bound", 1.3, "storage")
    assert s["status"] == "failed" and math.isfinite(s["sigma_p"]) and s["sigma_p"] > 0


@pytest.mark.parametrize("argv, needle", [
    (["--norm", "max"], "--norm"),
    (["--relax", "2"], "(--relax)"),
    (["--relax", "0"], "(--relax)"),
    (["--relax", "-1"], "(--relax)"),
    (["--relax", "nan"], "(--relax)"),
    (["--relax", "fast"], "--relax"),
    (["--order", "random"], "--order"),
])
def test_crush_bad_solver_flag_exits_2_naming_it(tmp_path, capsys, monkeypatch, argv, needle):
    def forbidden(*args, **kwargs):
        raise AssertionError("computation started despite bad input")

    monkeypatch.setattr(bcm.brazilian, "crush", forbidden)
    monkeypatch.setattr(bcm.tessellation, "generate", forbidden)
    code, out, err = _run(capsys, "crush", *TESS, *argv, "--out", tmp_path / "o")
    assert code == 2
    assert needle in err and "Traceback" not in err and out == ""
    assert not (tmp_path / "o").exists()


# `bcm crush` has no --theta / --extrapolate (CrushParams carries neither): a scene file does.
SLIDE = dict(
    polygons=[SQ.tolist()],
    material=dict(sigma_c=SIGMA_C, mu_s=0.5),
    solver=dict(dt=DT, tol=1e-10, max_sweeps=20000, break_velocity=VBREAK, theta=0.75, extrapolate=0.5,
                norm="bound", relax=1.3, order="storage"),
    walls=[dict(point=[0.0, 0.0], normal=[0.0, 1.0], friction=0.5)],
    bonds="none", gravity=[0.0, -G], velocities={"0": [1.0, 0.0, 0.0]}, steps=50,
)


def test_run_scene_with_every_option_follows_the_theta_trajectory(tmp_path, capsys):
    """``bcm run`` of the sliding block with θ 0.75, extrapolate 0.5, bound norm, ω 1.3, storage
    order: the settings reach the engine (summary) and the block ends on the θ-trajectory
    x = x0 + v0 t - μ g t²/2 - (θ - 1/2) μ g dt t, v = v0 - μ g t (1e-12 m, 1e-10 m/s)."""
    path = tmp_path / "slide.json"
    path.write_text(json.dumps(SLIDE))
    code, _, err = _run(capsys, "run", path, "--quiet", "--out", tmp_path / "r")
    assert code == 0, err
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    for name in ("theta", "extrapolate", "norm", "relax", "order"):
        assert s["settings"][name] == SLIDE["solver"][name], name
    assert s["nonconverged_steps"] == 0
    body = pd.read_parquet(tmp_path / "r" / "bodies.parquet").iloc[0]
    t, th, a = 50 * DT, 0.75, -0.5 * G
    assert body.x == pytest.approx(0.5 + t + 0.5 * a * t * t + (th - 0.5) * a * DT * t, abs=1e-12)
    assert body.vx == pytest.approx(1.0 + a * t, abs=1e-10)
    assert body.y == pytest.approx(0.5, abs=1e-12) and abs(body.angle) < 1e-12


@pytest.mark.parametrize("field, value", [("theta", 1.5), ("theta", 0.0), ("extrapolate", -0.5), ("extrapolate", 1.5),
                                          ("relax", 2.0), ("norm", "max"), ("order", "random")])
def test_run_scene_bad_option_exits_2_naming_it(tmp_path, capsys, field, value):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({**SLIDE, "solver": {**SLIDE["solver"], field: value}}))
    code, out, err = _run(capsys, "run", path, "--out", tmp_path / "r")
    assert code == 2
    assert err.startswith("bcm: error: ") and f"solver.{field}" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()

"""A figure's speed lever: its plan (bcm.plan) and its validation (workflow/scripts/lever_check.py),
on synthetic run tables with known answers."""
import copy
import runpy
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from bcm.plan import Plan, load_config

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = REPO / "workflow" / "scripts"
CONTRACT = {"max_shift_in_half": 0.2, "max_mean_shift": 0.01}
STATS = {"ci": 0.95, "n_boot": 200, "seed": 7}


@pytest.fixture(scope="module")
def config():
    return load_config(REPO / "config" / "config.yaml")


def with_lever(config, fig, **lever):
    cfg = copy.deepcopy(config)
    cfg[fig]["lever"].update(lever)
    return cfg


# ---------------------------------------------------------------- the plan
def test_lever_sets_pair_the_figures_reference_crushes_with_the_lever(config):
    plan = Plan(with_lever(config, "fig7", adopted=False))
    sets = plan.lever_sets["fig7"]
    # by default the contract's least: 20 disks per lambda of Fig 7's 30, all 11 of each Fig 9 point
    assert len(sets["reference"]) == len(sets["lever"]) == 20 * len(config["fig7"]["lam"])
    assert len(plan.lever_sets["fig9"]["reference"]) == len(plan.fig_runs["fig9"])
    for ref, lev in zip(sets["reference"], sets["lever"]):
        assert {k: v for k, v in ref.items() if k != "run"} == {k: v for k, v in lev.items() if k != "run"}
        a, b = plan.runs[ref["run"]], plan.runs[lev["run"]]
        assert a["tess"] == b["tess"]
        diff = {k for k in a["crush"] if a["crush"][k] != b["crush"][k]}
        assert diff == set(config["fig7"]["lever"]["crush"])
        assert b["crush"]["tol"] == config["fig7"]["lever"]["crush"]["tol"]
    # not adopted: the figure crushes with its own settings, which are the references
    fig_runs = {r["run"] for r in plan.fig_runs["fig7"]}
    assert {r["run"] for r in sets["reference"]} <= fig_runs
    assert not {r["run"] for r in sets["lever"]} & fig_runs


def test_an_adopted_lever_is_what_the_figure_crushes_with(config):
    plan = Plan(with_lever(config, "fig7", adopted=True))
    lever = config["fig7"]["lever"]["crush"]
    assert len(plan.fig_runs["fig7"]) == 150
    for r in plan.fig_runs["fig7"]:
        crush = plan.runs[r["run"]]["crush"]
        assert all(crush[k] == v for k, v in lever.items())
    # the validation's lever crushes are the figure's own (one crush each, shared)
    assert {r["run"] for r in plan.lever_sets["fig7"]["lever"]} <= {r["run"] for r in plan.fig_runs["fig7"]}


def test_fig6_lever_applies_only_at_its_mu_s(config):
    plan = Plan(with_lever(config, "fig6", adopted=True, mu_s=[0.0, 0.3]))
    tol = config["fig6"]["lever"]["crush"]["tol"]
    for r in plan.fig_runs["fig6"]:
        crush = plan.runs[r["run"]]["crush"]
        assert (crush["tol"] == tol) == (r["mu_s_set"] in (0.0, 0.3))
    assert {r["mu_s_set"] for r in plan.lever_sets["fig6"]["reference"]} == {0.0, 0.3}


@pytest.mark.parametrize(
    "fig, lever, message",
    [
        ("fig7", {"crush": {"mu_s": 0.5}}, r"fig7.lever.crush.mu_s: a lever sets the numerics only"),
        ("fig7", {"validate_samples": 19}, r"fig7.lever.validate_samples: 19; must be >= min\(20, fig7.samples\) = 20"),
        ("fig9", {"validate_samples": 10}, r"fig9.lever.validate_samples: 10; must be >= min\(20, fig9.samples\) = 11"),
        ("fig7", {"validate_samples": 31}, r"<= fig7.samples = 30"),
        ("fig6", {"mu_s": [0.35]}, r"fig6.lever.mu_s: 0.35 is not one of fig6.mu_s"),
    ],
)
def test_a_bad_lever_is_refused_naming_its_key(config, fig, lever, message):
    with pytest.raises(ValueError, match=message):
        Plan(with_lever(config, fig, **lever))


# ---------------------------------------------------------------- the check
def runs(fig, scale=1.0, n=20, seed=3):
    """A synthetic aggregate of one figure's validation disks: Weibull strengths (m = 8) per set,
    every run failed, sigma_c = 1e7; ``scale`` multiplies every sigma_p (the lever's answer)."""
    rng = np.random.default_rng(seed)
    if fig == "fig7":
        keys = [{"lam": lam} for lam in (0.0, 0.8)]
    else:  # fig9: a power law sigma_p/sigma_c = 3 n_v^-0.25 over three sizes
        keys = [{"series": "const_d", "lam": 0.8, "d": 0.01, "d0": d0, "n_cells": nv}
                for d0, nv in ((1e-3, 80), (5e-4, 320), (2.5e-4, 1280))]
    rows = []
    for key in keys:
        base = 2.0 if fig == "fig7" else 3.0 * key["n_cells"] ** -0.25
        for k, s in enumerate(base * rng.weibull(8.0, n) * scale):
            rows.append(dict(key, sample=k, status="failed", sigma_p=s * 1e7, sigma_p_over_sigma_c=s,
                             p_sigma_c=1e7, cpu_time=10.0 * scale, total_sweeps=1000))
    return pd.DataFrame(rows)


def check(tmp_path, fig, ref, lev, adopted=False):
    paths = {}
    for name, df in (("reference", ref), ("lever", lev)):
        paths[name] = str(tmp_path / f"{name}.parquet")
        df.to_parquet(paths[name])
    fake = SimpleNamespace(
        input=SimpleNamespace(lib=str(SCRIPTS / "figlib.py"), **paths),
        output=SimpleNamespace(table=str(tmp_path / "lever.csv"), report=str(tmp_path / "lever.md")),
        params=SimpleNamespace(fig=fig, stats=STATS, contract=CONTRACT,
                               lever={"crush": {"tol": 3e-7}, "adopted": adopted}),
    )
    sys.path.insert(0, str(SCRIPTS))
    try:
        runpy.run_path(str(SCRIPTS / "lever_check.py"), init_globals={"snakemake": fake})
    finally:
        sys.path.remove(str(SCRIPTS))
    return pd.read_csv(fake.output.table), Path(fake.output.report).read_text()


def row(T, set_, stat):
    r = T[(T.set == set_) & (T.statistic == stat)]
    assert len(r) == 1
    return r.iloc[0]


def test_a_lever_that_scales_sigma_p_moves_the_means_and_not_m(tmp_path):
    """sigma_p x 1.005 on every disk: the means and sigma_w move by exactly +0.5 %, the Weibull
    modulus (scale-free) not at all; the per-disk error is 0.5 % on every disk."""
    ref = runs("fig7")
    T, md = check(tmp_path, "fig7", ref, runs("fig7", scale=1.005))
    for lam in ("lam=0", "lam=0.8"):
        mean = row(T, lam, "mean sigma_p/sigma_c")
        assert mean.mean_shift == pytest.approx(0.005, rel=1e-9)
        assert mean.shift_in_half == pytest.approx(mean["shift"] / (mean.reference_hi - mean.reference), rel=1e-12)
        m = row(T, lam, "Weibull m")
        assert abs(m["shift"]) < 1e-8 * m.reference
        sw = row(T, lam, "sigma_w/sigma_c")
        assert sw.lever / sw.reference == pytest.approx(1.005, rel=1e-8)
        assert mean.disk_median_abs == pytest.approx(0.005, rel=1e-9)
        assert mean.disk_worst_abs == pytest.approx(0.005, rel=1e-9)
        assert mean.cpu_ratio == pytest.approx(1.005)
    # a 0.5 % shift of a mean whose 20-disk interval is ~ +-6 % is far inside 0.2 half-intervals
    assert T.passes.all() and T.lever_passes.all()
    assert "fig7: tol=3e-07 — passes" in md


def test_a_mean_shift_above_one_percent_fails_the_contract(tmp_path):
    """x 1.02: 2 % on every mean is more than the contract's 1 %, whatever the interval; m (scale-
    free) still passes, and the figure's verdict is a fail that counts the failing rows."""
    T, md = check(tmp_path, "fig7", runs("fig7"), runs("fig7", scale=1.02))
    means = T[T.statistic == "mean sigma_p/sigma_c"]
    assert (means.mean_shift > 0.01).all() and not means.passes.any()
    assert T[T.statistic == "Weibull m"].passes.all()
    assert not T.lever_passes.any()
    assert f"FAILS on {int((~T.passes).sum())} of 6 statistics" in md


def test_a_shift_of_a_quarter_half_interval_fails_even_below_one_percent(tmp_path):
    """One disk of a large set (200 disks, a narrow interval) moved so that the mean shifts by 0.25
    of its half-interval but by less than 1 %: the interval part of the contract fails it."""
    from scipy import stats

    ref = runs("fig7", n=200)
    lev = ref.copy()
    at = ref.lam == 0.0
    x = ref[at].sigma_p_over_sigma_c.to_numpy()
    half = stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x))
    i = ref[at].index[0]
    lev.loc[i, ["sigma_p_over_sigma_c", "sigma_p"]] += np.array([1.0, 1e7]) * 0.25 * half * len(x)
    T, _ = check(tmp_path, "fig7", ref, lev)
    mean = row(T, "lam=0", "mean sigma_p/sigma_c")
    assert mean.shift_in_half == pytest.approx(0.25, rel=1e-9)
    assert abs(mean.mean_shift) < 0.01
    assert not mean.passes
    assert row(T, "lam=0.8", "mean sigma_p/sigma_c").passes


def test_fig9_a_uniform_scale_moves_every_point_and_no_exponent(tmp_path):
    """Every disk x 0.995: each point's mean moves by -0.5 %, the power-law exponents b not at all
    (a uniform scale changes A only), and the point sets are named by series, lambda, d and d0."""
    T, _ = check(tmp_path, "fig9", runs("fig9", n=11), runs("fig9", scale=0.995, n=11))
    points = T[T.statistic == "mean sigma_p/sigma_c"]
    assert len(points) == 3
    assert set(points.set) == {f"series=const_d lam=0.8 d=0.01 d0={d0:g}" for d0 in (1e-3, 5e-4, 2.5e-4)}
    assert np.allclose(points.mean_shift, -0.005, rtol=1e-9)
    fits = T[T.statistic == "power-law b"]
    assert set(fits.set) >= {"fit lam0.8_all", "fit lam0.8_const_d"}
    assert np.allclose(fits["shift"], 0.0, atol=1e-12)
    assert T.passes.all()


def test_the_check_refuses_runs_that_are_not_the_same_disks(tmp_path):
    ref = runs("fig7")
    lev = ref.iloc[::-1].reset_index(drop=True)
    with pytest.raises(ValueError, match="not the same disks in the same order"):
        check(tmp_path, "fig7", ref, lev)

"""Accuracy instruments: cheap stability cases, the limit-load bound, refinement, starved solver, `bcm limit`.

Tiny disks (n_v = 20–40): each crush takes well under a few seconds once Numba
has compiled. The full matrices are the workflow targets `workprecision` and
`stability` (workflow/rules/accuracy.smk).
"""

import argparse
import json
import math
import os
import sys

import numpy as np
import pytest

# the study code lives on the workflow side, next to the scripts that run it
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "workflow", "scripts"))
from accuracy_lib import (Probe, central_side, make_disk, measure_crush, run_stability_case,  # noqa: E402
                          stability_checks)
from accuracy_plan import cfg_for_disk, stability_cases, workprecision_settings  # noqa: E402
from bcm.brazilian import CrushParams, crush  # noqa: E402
from bcm.limit import limit_load  # noqa: E402

SC = 1e7
BASE = dict(sigma_c=SC, mu_s=0.3, platen_friction=0.3)


def _case(name, disk, params=None, pre_broken=0):
    cfg = dict(base=BASE, cases=[dict(name=name, disk=disk, params=params or {}, pre_broken=pre_broken)])
    (case,) = stability_cases(cfg)
    return case


CHEAP = [
    ("mu0", dict(n_v=30, lam=0.8, seed=1), dict(mu_s=0.0), 0),
    ("mu1", dict(n_v=20, lam=0.8, seed=2), dict(mu_s=1.0, max_stress_ratio=8.0), 0),
    ("lam0_short_sides", dict(n_v=30, lam=0.0, seed=10), {}, 0),
    ("pre_broken_bond", dict(n_v=30, lam=0.8, seed=1), {}, 1),
    ("zero_platen_friction", dict(n_v=30, lam=0.8, seed=2), dict(platen_friction=0.0), 0),
    ("load_step_x10", dict(n_v=30, lam=0.8, seed=2), dict(load_step=2e-2), 0),
    ("heavy_platen_light_cells", dict(n_v=20, lam=0.8, seed=2), dict(platen_mass_ratio=100.0, density=25.0), 0),
    ("zero_capacity_mu0", dict(n_v=20, lam=0.8, seed=3), dict(mu_s=0.0), 0),
]


@pytest.mark.parametrize("name,disk,params,pre", CHEAP, ids=[c[0] for c in CHEAP])
def test_cheap_stability_case(name, disk, params, pre):
    """Finite outputs, no NaN; KE of the cells never above the work input (+1 %); overlap < 1e-3 d0; σp ≤ σ_LP."""
    row = run_stability_case(_case(name, disk, params, pre))
    assert row["status"] in ("failed", "no_failure", "max_strain"), row.get("error")
    assert row["finite_state"] and row["finite_series"]
    assert math.isfinite(row["sigma_p_over_sigma_c"]) and row["sigma_p_over_sigma_c"] >= 0
    assert row["energy_excess_cells_rel"] <= 1e-2, row["energy_excess_cells_rel"]
    assert row["max_overlap_over_d0"] < 1e-3, row["max_overlap_over_d0"]
    assert row["ok"], {k: row[k] for k in row if k.startswith("ok")}
    if name == "lam0_short_sides":
        assert row["min_side_over_d0"] < 0.01  # seed 10: shortest side 6e-3 d0
    if name == "pre_broken_bond":
        assert row["broken_bonds_at_peak"] >= 1
    if name == "zero_capacity_mu0":  # the LP says the disk has (almost) no strength: so does the crush
        assert row["lp_status"] == "bounded" and row["sigma_lp_over_sigma_c"] < 0.02
        assert row["sigma_p_over_sigma_c"] < 0.02


def test_zero_capacity_mechanism_fails_at_once():
    """μs = 0 and frictionless platens: the LP capacity is 0 (a mechanism); the crush fails within the
    break-detection lag (a few tens of load steps), it does not build up strength."""
    row = run_stability_case(_case("zpf_mu0", dict(n_v=30, lam=0.8, seed=2), dict(platen_friction=0.0, mu_s=0.0)))
    assert row["lp_status"] == "bounded" and abs(row["sigma_lp_over_sigma_c"]) < 1e-9
    assert row["status"] == "failed" and row["sigma_p_over_sigma_c"] < 0.1 and row["peak_step"] < 50
    assert row["ok_finite"] and row["ok_energy"] and row["ok_overlap"]


def test_a_clear_error_is_a_row_not_a_crash():
    row = run_stability_case(_case("past_jamming", dict(n_v=60, lam=0.95, seed=1)))
    assert row["status"] == "error" and "jamming" in row["error"]
    assert row["clear_error"] and row["ok_finite"]


def test_pre_broken_bond_is_broken_from_the_first_step():
    tess = make_disk(dict(n_v=30, lam=0.8, seed=1))
    b = central_side(tess)
    res = crush(tess, CrushParams(mu_s=0.3, max_steps=5), observer=Probe(pre_broken=[b]))
    assert not res.bonds.intact[b] and res.bonds.break_mode[b] == "imposed" and res.bonds.break_step[b] == 0
    assert res.series.broken.iloc[0] >= 1


@pytest.mark.parametrize("mu", [0.1, 0.3])
def test_peak_below_limit_load_on_several_disks(mu):
    """σp ≤ σ_LP (1 + 1 %) on three disks; an unbounded LP only skips the comparison."""
    n_bounded = 0
    for seed in (1, 2, 3):
        tess = make_disk(dict(n_v=30, lam=0.8, seed=seed))
        lp = limit_load(tess, SC, mu, 0.3)
        row, _ = measure_crush(tess, CrushParams(mu_s=mu, max_stress_ratio=8.0), lp=lp)
        assert math.isfinite(row["sigma_p_over_sigma_c"])
        if lp.status == "bounded":
            n_bounded += 1
            assert row["sigma_p_over_sigma_c"] <= lp.sigma_over_sigma_c * 1.01, (seed, row["sigma_p_over_lp"])
        else:
            assert lp.status == "unbounded"
    assert n_bounded >= 2


def test_limit_load_unbounded_at_mu1():
    assert limit_load(make_disk(dict(n_v=20, lam=0.8, seed=1)), SC, 1.0, 0.3).status == "unbounded"


@pytest.mark.parametrize("mu", [0.0, 0.3, 1.0])
def test_limit_load_interior_point_matches_dual_simplex(mu):
    """The default LP method (interior point + crossover) reaches the dual simplex's optimum and status; repeatable bit for bit."""
    for seed in (1, 2):
        tess = make_disk(dict(n_v=60, lam=0.8, seed=seed))
        ipm = limit_load(tess, SC, mu, 0.3)
        ds = limit_load(tess, SC, mu, 0.3, method="highs-ds")
        assert ipm.status == ds.status, (seed, ipm.message, ds.message)
        if mu == 1.0:
            assert ipm.status == "unbounded"
        else:
            assert ipm.status == "bounded"
            assert ipm.sigma_over_sigma_c == pytest.approx(ds.sigma_over_sigma_c, rel=1e-9, abs=0.0)
            assert limit_load(tess, SC, mu, 0.3).force == ipm.force


def test_limit_load_rejects_unknown_method():
    with pytest.raises(ValueError, match="method: 'simplex' is not one of highs-ipm, highs-ds, highs"):
        limit_load(make_disk(dict(n_v=20, lam=0.8, seed=1)), SC, 0.3, 0.3, method="simplex")


def test_peak_converges_under_refinement():
    """Finest two settings differ by < 0.2 %; the defaults carry < 1 % (the error the README states)."""
    tess = make_disk(dict(n_v=30, lam=0.8, seed=2))
    sp = {}
    for name, kw in (("loose", dict(tol=1e-3)), ("default", {}), ("fine", dict(tol=1e-7, load_step=1e-3)),
                     ("finest", dict(tol=1e-8, load_step=5e-4))):
        sp[name] = crush(tess, CrushParams(mu_s=0.3, **kw)).summary["sigma_p"]
    d_fine = abs(sp["fine"] / sp["finest"] - 1)
    d_default = abs(sp["default"] / sp["finest"] - 1)
    d_loose = abs(sp["loose"] / sp["finest"] - 1)
    assert d_fine < 2e-3, sp
    assert d_default < 1e-2, sp
    assert d_fine < d_default < d_loose, sp  # errors shrink under refinement
    assert d_loose > 0.1  # a loose tolerance is visibly wrong (the knob matters)


def test_starved_solver_is_flagged():
    tess = make_disk(dict(n_v=30, lam=0.8, seed=2))
    row, ser = measure_crush(tess, CrushParams(mu_s=0.3, max_sweeps=5, max_steps=40))
    assert row["nonconverged_steps"] > 0 and row["nonconverged_steps"] == int((~ser.converged).sum())
    assert row["nonconverged_steps_to_peak"] > 0
    assert math.isfinite(row["error_estimate_at_peak"]) and row["error_estimate_at_peak"] > 1e-6


def test_workprecision_settings_from_config():
    import yaml
    from pathlib import Path

    cfg = yaml.safe_load((Path(__file__).parents[1] / "config/config.yaml").read_text())["accuracy"]
    wp = cfg["workprecision"]
    st = workprecision_settings(wp)
    knobs = {s.knob for s in st}
    assert {"reference", "refinement", "default", "paper", "tol", "load_step", "max_sweeps", "joint"} <= knobs
    for s in st:  # every setting is a valid CrushParams
        CrushParams(**{**wp["base"], **s.overrides}).validate()
    cases = stability_cases(cfg["stability"])
    assert len({c["name"] for c in cases}) == len(cases)
    assert any(c["group"] == "sigma_c" for c in cases)
    # the full set's n_v = 4000 case carries its own timeout; the others use the global one
    full = stability_cases({**cfg["stability"], "case_set": "full"})
    huge = [c for c in full if c["group"] == "n_v_huge"]
    assert huge and all(c["timeout"] > cfg["stability"]["timeout"] for c in huge)
    assert all(c["timeout"] == cfg["stability"]["timeout"] for c in cases)
    # every large disk of the full work-precision set gets the lean set, every setting valid
    large = [d for d in wp["disk_sets"]["full"] if d["n_v"] >= wp["large"]["min_n_v"]]
    assert large  # the full set has a large disk
    lean = workprecision_settings(cfg_for_disk(wp, large[0]))
    assert len(lean) < len(st) and lean[0].overrides == wp["large"]["reference"]
    for s in lean:
        CrushParams(**{**wp["base"], **s.overrides}).validate()


def test_stability_checks_flag_a_bad_row():
    good = dict(status="failed", finite_state=True, finite_series=True, sigma_p=1.0, energy_excess_cells_rel=0.0,
                max_overlap_over_d0=1e-8, sigma_p_over_lp=0.99, p_loading="spring", p_load_step=2e-3,
                sigma_lp_over_sigma_c=1.0)
    assert stability_checks(good)["ok"]
    assert not stability_checks({**good, "sigma_p": float("nan")})["ok_finite"]
    assert not stability_checks({**good, "energy_excess_cells_rel": 0.1})["ok_energy"]
    assert not stability_checks({**good, "max_overlap_over_d0": 0.2})["ok_overlap"]
    assert not stability_checks({**good, "sigma_p_over_lp": 1.05})["ok_lp"]


# ---------------------------------------------------------------- bcm limit

def _limit(argv):
    from bcm.cli_limit import add_limit_parser

    parser = argparse.ArgumentParser(prog="bcm")
    sub = parser.add_subparsers(dest="command")
    add_limit_parser(sub)
    args = parser.parse_args(["limit", *argv])
    args.argv = ["bcm", "limit", *argv]
    return args.func(args)


def test_bcm_limit_bounded_and_unbounded(tmp_path, capsys):
    out = tmp_path / "lim"
    assert _limit(["--nv", "20", "--seed", "1", "--mu-s", "0", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "sigma_LP" in text
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "bounded" and math.isfinite(s["sigma_lp_over_sigma_c"]) and s["sigma_lp_over_sigma_c"] > 0
    lp = limit_load(make_disk(dict(n_v=20, lam=0.8, seed=1)), SC, 0.0, 0.3)
    assert s["sigma_lp_over_sigma_c"] == pytest.approx(lp.sigma_over_sigma_c, rel=1e-9)

    assert _limit(["--nv", "20", "--seed", "1", "--mu-s", "1", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith("unbounded")
    assert json.loads((out / "summary.json").read_text())["status"] == "unbounded"


def test_bcm_limit_from_tessellation_file(tmp_path, capsys):
    from bcm.io import save_tessellation

    tess = make_disk(dict(n_v=20, lam=0.8, seed=2))
    f = tmp_path / "t.parquet"
    save_tessellation(tess, f)
    assert _limit(["--tessellation", str(f), "--sigma-c", "2e7", "--mu-s", "0.3", "--platen-friction", "0.3"]) == 0
    assert "sigma_LP/sigma_c" in capsys.readouterr().out
    from bcm.cli import CLIError

    with pytest.raises(CLIError):
        _limit(["--tessellation", str(f), "--nv", "20"])


def test_limit_command_through_main(capsys):
    """`bcm limit` is wired into the main CLI: a finite bound at μs = 0."""
    from bcm.cli import main

    assert main(["limit", "--nv", "50", "--lam", "0.8", "--seed", "1", "--mu", "0"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("sigma_LP = ") and "sigma_LP/sigma_c = 1.567" in out


def test_large_disks_get_the_lean_workprecision_set_and_small_ones_do_not_see_it():
    cfg = dict(base={"mu_s": 0.3}, reference={"tol": 1e-8, "accel": "none"}, refinement={"tol": 1e-7},
               default={}, paper={"p": {"loading": "velocity"}}, knobs={"tol": [1e-3, 1e-5], "max_sweeps": [10]},
               joint=[{"tol": 1e-3}],
               large={"min_n_v": 1000, "reference": {"tol": 1e-8}, "paper": {}, "knobs": {"tol": [1e-5]}, "joint": []})
    small = cfg_for_disk(cfg, {"n_v": 200})
    assert "large" not in small and small == {k: v for k, v in cfg.items() if k != "large"}
    big = cfg_for_disk(cfg, {"n_v": 1000})
    assert big["reference"] == {"tol": 1e-8} and big["refinement"] == {"tol": 1e-7} and big["base"] == {"mu_s": 0.3}
    labels = [s.label for s in workprecision_settings(big)]
    assert labels == ["reference=ref", "refinement=ref/2", "default=default", "tol=1e-05"]
    assert len(workprecision_settings(small)) == 3 + 1 + 3 + 1

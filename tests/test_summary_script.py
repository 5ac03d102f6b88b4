"""workflow/scripts/summary.py on hand-made tables: what results/summary.md says for known inputs."""
import runpy
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from conftest import md_table_rows

REPO = Path(__file__).resolve().parents[1]
NAN = np.nan
CAVEATS = {"bond_law=point": "POINT-REASON", "pole=vertex": "VERTEX-REASON", "platen_friction=0.0": "PF0-REASON",
           "regime=lmgc90_v2e-8": "LMGC-REASON"}


def _reading(name, law, pole, pf, regime, q, value, lo, hi, paper, stage="headline"):
    return dict(reading=name, stage=stage, bond_law=law, pole=pole, platen_friction=pf, regime=regime,
                quantity=q, value=value, lo=lo, hi=hi, paper=paper)


def _inputs(tmp_path, levers):
    t6 = pd.DataFrame([dict(mu_s=0.0, n=9, n_failed=9, mean=0.75, ci_lo=0.70, ci_hi=0.80, censored_at_min=NAN,
                            limit_mean_bounded=NAN, limit_n_unbounded=0),
                       dict(mu_s=1.0, n=9, n_failed=7, mean=14.0, ci_lo=12.0, ci_hi=16.0, censored_at_min=24.0,
                            limit_mean_bounded=NAN, limit_n_unbounded=0)])
    sc = 1e7
    t7 = pd.DataFrame([dict(lam=lam, n=30, n_failed=30, sigma_c=sc, m_mle=m * 1.1, m=m, m_lo=m - 1, m_hi=m + 2,
                            sigma_w=w * sc, sigma_w_lo=(w - 0.1) * sc, sigma_w_hi=(w + 0.1) * sc,
                            sigma_p_mean=w * sc * 0.95, sigma_p_std=0.1 * sc, sigma_p_pred=w * sc * 0.94, ci=0.95)
                       for lam, m, w in ((0.0, 3.25, 2.5), (0.4, 4.5, 2.9), (0.8, 5.75, 3.3))])
    t9 = pd.DataFrame([dict(kind="point", fit=NAN, b=NAN, b_lo=NAN, b_hi=NAN, points=NAN),
                       dict(kind="fit", fit="lam0.8_all", b=0.125, b_lo=0.0625, b_hi=0.1875, points=6),
                       dict(kind="fit", fit="lam0_const_d_b", b=0.375, b_lo=0.25, b_hi=0.5, points=3),
                       dict(kind="fit", fit="lam0.8_const_d", b=0.15, b_lo=0.1, b_hi=0.2, points=3)])
    # Fig 6's disks: samples 1-3 at mu_s 0 and 1; sample 3 held at mu_s = 1 (censored), so the
    # paired ratio is over samples 1 and 2: (12 + 18) / (0.5 + 1.0) = 20 exactly
    run = dict(p_load_step=2e-3, p_tol=1e-7, p_max_stress_ratio=24.0, p_loading="spring",
               p_platen_friction=0.3, p_norm="quad", p_bond_law="side-plastic", tess_pole="flat")
    agg6 = pd.DataFrame([dict(run, mu_s_set=mu, sample=k, sigma_p_over_sigma_c=sp, status=st)
                         for mu, k, sp, st in ((0.0, 1, 0.5, "failed"), (0.0, 2, 1.0, "failed"), (0.0, 3, 0.75, "failed"),
                                               (1.0, 1, 12.0, "failed"), (1.0, 2, 18.0, "failed"),
                                               (1.0, 3, 24.0, "no_failure"))])
    rd = pd.DataFrame([
        _reading("side-plastic|flat|pf0.3|spring", "side-plastic", "flat", 0.3, "spring", "sp_mu0", 0.7, 0.6, 0.8, 0.4),
        _reading("point|vertex|pf0|lmgc90_v2e-8", "point", "vertex", 0.0, "lmgc90_v2e-8", "sp_mu0", 0.41, 0.3, 0.5, 0.4),
        _reading("side-plastic|flat|pf0.3|spring", "side-plastic", "flat", 0.3, "spring", "m_lam0", 6.1, 4.0, 8.0, 6.0),
        _reading("side-brittle|flat|pf0.3|spring", "side-brittle", "flat", 0.3, "spring", "m_lam0", 9.0, 6.0, 13.0, 6.0),
    ])
    paths = {}
    for name, df in (("fig6", t6), ("fig7", t7), ("fig9", t9), ("readings", rd)):
        paths[name] = tmp_path / f"{name}.csv"
        df.to_csv(paths[name], index=False)
    agg6.to_parquet(tmp_path / "agg6.parquet")
    out = tmp_path / "summary.md"
    snakemake = SimpleNamespace(
        input=SimpleNamespace(tables=[str(paths[f]) for f in ("fig6", "fig7", "fig9")],
                              fig6=str(tmp_path / "agg6.parquet"), lib=str(REPO / "workflow/scripts/figlib.py"),
                              work_precision=[]),
        params=SimpleNamespace(stats={"ci": 0.95, "n_boot": 500, "seed": 1}, readings=str(paths["readings"]),
                               caveats=CAVEATS, levers=levers, fig7_nv=1000),
        output=[str(out)],
    )
    return snakemake, out


@pytest.fixture
def summary(tmp_path):
    levers = {"fig6": {"crush": {"tol": 3e-7}, "mu_s": [0.0, 0.3], "adopted": True},
              "fig7": {"crush": {"tol": 3e-7}, "adopted": False}, "fig9": None}
    snakemake, out = _inputs(tmp_path, levers)
    runpy.run_path(str(REPO / "workflow/scripts/summary.py"), init_globals={"snakemake": snakemake})
    return out.read_text()


HEAD = "| quantity | paper | ours |"


def test_headline_rows_and_verdicts(summary):
    rows = {r[0]: r for r in md_table_rows(summary, HEAD)}
    r = rows["⟨σp⟩/σc at μs = 0 (Fig 6)"]
    assert r[1:5] == ["0.4", "0.75 [0.7, 0.8]", "no: paper below", "0.7 [0.6, 0.8]"]
    r = rows["Weibull m at λ = 0 (Fig 7)"]
    assert r[1:4] == ["6", "3.25 [2.25, 5.25]", "no: paper above"]
    r = rows["b at λ = 0, constant d (Fig 9b)"]
    assert r[1:4] == ["0.3", "0.375 [0.25, 0.5]", "yes"]
    assert r[4:] == ["–", "–", "–", "the readings study does not measure it"]
    assert "- ⟨σp⟩/σc at μs = 1 (Fig 6): 7/9 failed; the others held >= 24.00 (censored, not in the mean)." in summary


def test_the_mu_ratio_is_paired_by_disk_over_the_disks_that_failed_at_both(summary):
    r = {r[0]: r for r in md_table_rows(summary, HEAD)}["⟨σp⟩(μs = 1)/⟨σp⟩(μs = 0) (Fig 6)"]
    assert r[1] == "3" and r[2].startswith("20 [")  # (12 + 18) / (0.5 + 1.0); sample 3 left out
    lo, hi = (float(v) for v in r[2][4:-1].split(", "))
    assert 18.0 <= lo <= 20.0 <= hi <= 24.0  # a resample of the two pairs gives 18/1, 30/1.5 or 12/0.5
    assert "the 2 of 3 disks that failed at both" in summary


def test_closest_reading_and_why_it_is_not_the_configs(summary):
    rows = {r[0]: r for r in md_table_rows(summary, HEAD)}
    sp0 = rows["⟨σp⟩/σc at μs = 0 (Fig 6)"]
    # named by the factors in which it differs from the config's reading, with its stage
    assert sp0[5] == "point, pole vertex, platen_friction 0, regime lmgc90_v2e-8 (headline)" and sp0[6] == "0.41 [0.3, 0.5]"
    # every factor in which the closest reading differs, in order, with its caveat
    assert sp0[7] == ("bond_law point: POINT-REASON; pole vertex: VERTEX-REASON; platen_friction 0: PF0-REASON; "
                      "regime lmgc90_v2e-8: LMGC-REASON")
    m0 = rows["Weibull m at λ = 0 (Fig 7)"]  # ours is the closest: no reason needed
    assert m0[4] == "6.1 [4, 8]" and m0[5] == "the config’s reading (headline)" and m0[7] == "the config's reading"
    assert rows["⟨σp⟩(μs = 1)/⟨σp⟩(μs = 0) (Fig 6)"][5] == "–"  # no such rows in the readings table


def test_a_level_without_a_caveat_is_named(tmp_path):
    snakemake, out = _inputs(tmp_path, {"fig6": None, "fig7": None, "fig9": None})
    snakemake.params.caveats = {}
    runpy.run_path(str(REPO / "workflow/scripts/summary.py"), init_globals={"snakemake": snakemake})
    rows = {r[0]: r for r in md_table_rows(out.read_text(), HEAD)}
    assert rows["⟨σp⟩/σc at μs = 0 (Fig 6)"][7].startswith("bond_law point: no reason recorded (config readings.caveats)")


def test_eq4_ratio_per_lambda(summary):
    """<sigma_p> / (sigma_w Gamma(1 + 1/m)) per lambda, from the Fig 7 table's columns."""
    import math
    rows = {r[0]: r for r in md_table_rows(summary, "| λ | ⟨σp⟩ / (σ_w Γ(1+1/m)) |")}
    assert list(rows) == ["0", "0.4", "0.8"]
    assert rows["0"][1] == f"{0.95 / 0.94:.3g}"
    lo = (2.5 * 0.95 - 1.959963984540054 * 0.1 / math.sqrt(30)) / (2.6 * math.gamma(1 + 1 / 3.25))
    assert rows["0"][2].startswith(f"[{lo:.3g}, ")


def test_m_of_lambda_and_the_exponents_with_their_intervals(summary):
    m = md_table_rows(summary, "| λ | N (failed) | m |")
    assert [r[0] for r in m] == ["0", "0.4", "0.8"]
    assert m[1] == ["0.4", "30 (30)", "4.5", "[3.5, 6.5]", "2.9", "[2.8, 3]"]
    b = {r[0]: r for r in md_table_rows(summary, "| fit | points | b |")}
    assert b["lam0.8_all"] == ["lam0.8_all", "6", "0.125", "[0.0625, 0.188]", "0.24"]
    assert b["lam0.8_const_d"][4] == "–"  # the paper gives no b for this fit


def test_settings_per_figure(summary):
    assert "- fig6: lever {'tol': 3e-07} at μs [0.0, 0.3], adopted after its validation" in summary
    assert ("- fig7: the config's crush settings; its lever {'tol': 3e-07} is not adopted (its validation: "
            "results/levers.md, results/tables/lever_fig7.csv).") in summary
    assert "- fig9: the config's crush settings (no lever)." in summary
    assert "- fig7: n_v = 1000, as the paper's text describes the series" in summary

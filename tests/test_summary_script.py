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
    agg6 = pd.DataFrame([dict(p_load_step=2e-3, p_tol=1e-7, p_max_stress_ratio=24.0, p_loading="spring",
                              p_platen_friction=0.3, p_norm="quad", p_bond_law="side-plastic", tess_pole="flat")])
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


def test_headline_rows_and_verdicts(summary):
    rows = {r[0]: r for r in md_table_rows(summary, "| quantity | ours | interval | paper |")}
    r = rows["<sigma_p>/sigma_c at mu_s = 0 (Fig 6)"]
    assert r[1:6] == ["0.75", "[0.7, 0.8]", "0.4", "no: paper below", "9/9 failed"]
    r = rows["Weibull m at lambda = 0 (Fig 7)"]
    assert r[1:5] == ["3.25", "[2.25, 5.25]", "6", "no: paper above"]
    r = rows["b at lambda = 0, constant d (Fig 9b)"]
    assert r[1:5] == ["0.375", "[0.25, 0.5]", "0.3", "yes"]


def test_closest_reading_and_why_it_is_not_the_configs(summary):
    rows = {r[0]: r for r in md_table_rows(summary, "| quantity | paper | this reading")}
    sp0 = rows["sp_mu0"]
    assert sp0[2] == "0.7 [0.6, 0.8]"
    assert sp0[3] == "point|vertex|pf0|lmgc90_v2e-8 (headline)" and sp0[4] == "0.41 [0.3, 0.5]"
    # every factor in which the closest reading differs, in order, with its caveat
    assert sp0[5] == ("bond_law point: POINT-REASON; pole vertex: VERTEX-REASON; platen_friction 0: PF0-REASON; "
                      "regime lmgc90_v2e-8: LMGC-REASON")
    m0 = rows["m_lam0"]  # ours is the closest: no reason needed
    assert m0[3].startswith("side-plastic|flat|pf0.3|spring") and m0[5] == "the config's reading"
    assert "mu_ratio" not in rows  # no such rows in the readings table


def test_a_level_without_a_caveat_is_named(tmp_path):
    snakemake, out = _inputs(tmp_path, {"fig6": None, "fig7": None, "fig9": None})
    snakemake.params.caveats = {}
    runpy.run_path(str(REPO / "workflow/scripts/summary.py"), init_globals={"snakemake": snakemake})
    rows = {r[0]: r for r in md_table_rows(out.read_text(), "| quantity | paper | this reading")}
    assert rows["sp_mu0"][5].startswith("bond_law point: no reason recorded (config readings.caveats)")


def test_m_of_lambda_and_the_exponents_with_their_intervals(summary):
    m = md_table_rows(summary, "| λ | N (failed) | m |")
    assert [r[0] for r in m] == ["0", "0.4", "0.8"]
    assert m[1] == ["0.4", "30 (30)", "4.5", "[3.5, 6.5]", "2.9", "[2.8, 3]"]
    b = {r[0]: r for r in md_table_rows(summary, "| fit | points | b |")}
    assert b["lam0.8_all"] == ["lam0.8_all", "6", "0.125", "[0.0625, 0.188]", "0.24"]
    assert b["lam0.8_const_d"][4] == "–"  # the paper gives no b for this fit


def test_settings_per_figure(summary):
    assert "- fig6: lever {'tol': 3e-07} at μs [0.0, 0.3], adopted after its validation" in summary
    assert "- fig7: the config's crush settings; its lever {'tol': 3e-07} is not adopted." in summary
    assert "- fig9: the config's crush settings (no lever)." in summary
    assert "- fig7: n_v = 1000, as the paper's text describes the series" in summary

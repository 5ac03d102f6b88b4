"""The statistics bench's arithmetic, on synthetic per-run tables with known answers (no crushes)."""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))
import bench_lever_stats  # noqa: E402


def _table(scale=1.0, sweeps=0.5, n=20, seed=3):
    """Two settings on n disks per lambda: the second's sigma_p is the first's times ``scale``."""
    rng = np.random.default_rng(seed)
    rows = []
    for lam, (m, sw) in {0.0: (6.0, 1.4), 0.8: (10.0, 2.3)}.items():
        sp = sw * rng.weibull(m, n)
        for k in range(n):
            for label, f, cost in (("production", 1.0, 1.0), ("lever", scale, sweeps)):
                rows.append(dict(n_v=500, lam=lam, seed=k + 1, mu_s=0.3, setting=label, bond_law="side-plastic",
                                 status="failed", sigma_p_over_sigma_c=sp[k] * f, wall_time=10.0 * cost,
                                 total_sweeps=int(1000 * cost), n_steps=100))
    return pd.DataFrame(rows)


def test_a_lever_that_scales_every_peak_moves_the_mean_and_not_m():
    # Weibull m is scale-free: sigma_p x 1.01 on every disk leaves m exactly, moves the mean by +1 %
    st = bench_lever_stats.report(_table(scale=1.01), n_boot=200, log=lambda s: None)
    lever = st[st.setting == "lever"]
    base = st[st.setting == "production"].set_index("lam")
    assert np.allclose(lever.rel, 0.01, atol=1e-12) and np.allclose(lever.rel_lo, 0.01, atol=1e-12)
    assert np.allclose(lever.dm, 0.0, atol=1e-6) and np.allclose(lever.max_abs_rel, 0.01, atol=1e-12)
    for _, row in lever.iterrows():
        b = base.loc[row.lam]
        assert row.m == pytest.approx(b.m, rel=1e-6) and row.sigma_w == pytest.approx(1.01 * b.sigma_w, rel=1e-6)
        assert row.rel_in_half == pytest.approx(0.01 * b["mean"] / b.mean_half, rel=1e-9)
    assert np.allclose(lever.sweeps_ratio, 0.5) and np.allclose(lever.wall_ratio, 0.5)


def test_an_identical_setting_has_no_difference_and_the_intervals_cover_the_known_m():
    st = bench_lever_stats.report(_table(scale=1.0, sweeps=1.0), n_boot=400, log=lambda s: None)
    lever = st[st.setting == "lever"]
    assert np.allclose(lever[["rel", "rel_lo", "rel_hi", "dm", "dm_lo", "dm_hi"]].to_numpy(), 0.0, atol=1e-12)
    prod = st[st.setting == "production"].set_index("lam")
    # the drawn populations' m (6 and 10) inside the 95 % intervals of these 20-disk samples
    assert prod.loc[0.0].m_lo < 6.0 < prod.loc[0.0].m_hi and prod.loc[0.8].m_lo < 10.0 < prod.loc[0.8].m_hi


def test_bad_arguments_fail_early_naming_the_flag(capsys):
    for argv, flag in ((["--samples", "2"], "--samples"), (["--jobs", "0"], "--jobs"), (["--n-v", "1"], "--n-v"),
                       (["--settings", "x:nope=1"], "nope")):
        with pytest.raises(SystemExit) as exc:
            bench_lever_stats.main(["--config", str(REPO / "config/config.yaml")] + argv)
        assert exc.value.code == 2
        assert flag in capsys.readouterr().err

"""The benchmark report's arithmetic: which crushes the paper config plans, and how they are priced.

No timing here (that is the benchmarks' job): a synthetic cost table with known power laws."""

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import re

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))
import bench_crush  # noqa: E402


@pytest.fixture(scope="module")
def paper():
    return yaml.safe_load((REPO / "config/config.yaml").read_text())


def test_planned_crushes_are_the_papers(paper):
    plan = bench_crush.planned_crushes(paper)
    n = plan.groupby("figure").size()
    # Fig 6: 11 mu_s x 9 disks; Fig 7: 5 lambda x 30; Fig 9: (8 + 8) combinations x 11 at 0.8, 8 x 11 at 0
    assert (n["fig6"], n["fig7"], n["fig9"], n["fig4"], n["fig8"]) == (99, 150, 264, 2, 1)
    f7 = plan[plan.figure == "fig7"]
    assert sorted(f7.lam.unique()) == [0.0, 0.2, 0.4, 0.6, 0.8] and (f7.groupby("lam").size() == 30).all()
    f9 = plan[plan.figure == "fig9"]
    assert (f9.lam == 0.0).sum() == 88 and (f9.lam == 0.8).sum() == 176
    assert f9.n_v.min() >= 40 and f9.n_v.max() <= 1100
    assert set(plan[plan.figure == "fig6"].mu_s) == {round(0.1 * k, 1) for k in range(11)}


def _table(curves, nvs=(100, 200, 400)):
    rows = [dict(n_v=nv, lam=lam, run="default", status="failed", wall_time=c * nv**a)
            for lam, (c, a) in curves.items() for nv in nvs]
    rows.append(dict(n_v=300, lam=0.8, run="default", status="no_failure", wall_time=1e9))  # not fitted
    rows.append(dict(n_v=300, lam=0.8, run="baseline", status="failed", wall_time=1e9))  # not the default
    return pd.DataFrame(rows)


def test_price_is_the_fitted_power_law_interpolated_in_lambda(paper):
    curves = {0.8: (1e-3, 2.0), 0.0: (4e-3, 2.0)}  # lambda = 0 costs 4x
    plan, model = bench_crush.price_plan(_table(curves), paper)
    for lam, (c, a) in curves.items():
        fitted = model.curves[lam]
        assert fitted[0] == pytest.approx(a, rel=1e-9) and math.exp(fitted[1]) == pytest.approx(c, rel=1e-9)
    # at a measured lambda: the power law itself; in between: log-linear (lambda = 0.4 -> 2x)
    want = {0.0: 4e-3, 0.2: 4e-3 * 2**-0.5, 0.4: 2e-3, 0.6: 2e-3 * 2**-0.5, 0.8: 1e-3}
    for lam, c in want.items():
        rows = plan[plan.lam == lam]
        assert np.allclose(rows.cpu_s, c * rows.n_v.astype(float) ** 2, rtol=1e-9), lam
    # one measured lambda: every crush on that curve (clamped)
    plan1, _ = bench_crush.price_plan(_table({0.8: (1e-3, 2.0)}), paper)
    assert np.allclose(plan1.cpu_s, 1e-3 * plan1.n_v.astype(float) ** 2, rtol=1e-9)
    text = bench_crush.full_run_estimate(_table(curves), paper)
    assert f"Total: {len(plan)} crushes, {plan.cpu_s.sum() / 3600:.1f} CPU hours" in text


def test_price_needs_two_failed_runs(paper):
    table = _table({0.8: (1e-3, 2.0)}, nvs=(100,))
    assert bench_crush.price_plan(table, paper)[0] is None
    assert "needs at least two" in bench_crush.full_run_estimate(table, paper)


def test_plan_tasks_baseline_and_reference_on_the_first_lambda_only():
    tasks = bench_crush.plan_tasks([50, 100, 2000], [0.8, 0.0], 100, {100}, {"tol": 1e-7}, other_lam_max_nv=100)
    got = {(nv, lam, label) for nv, lam, label, _ in tasks}
    assert got == {(50, 0.8, "default"), (100, 0.8, "default"), (2000, 0.8, "default"), (50, 0.8, "baseline"),
                   (100, 0.8, "baseline"), (100, 0.8, "reference"), (50, 0.0, "default"), (100, 0.0, "default")}
    kw = {(nv, label): k for nv, lam, label, k in tasks if lam == 0.8}
    assert kw[(100, "reference")]["tol"] == pytest.approx(1e-8)
    assert kw[(50, "baseline")]["accel"] == "none" and kw[(50, "baseline")]["post_peak_sweeps"] is None


def test_bad_arguments_fail_early_naming_the_flag(capsys):
    for argv, flag in ((["--lam", "0.9"], "--lam"), (["--jobs", "0"], "--jobs"), (["--nv", "1"], "--nv")):
        with pytest.raises(SystemExit) as err:
            bench_crush.main(argv)
        assert err.value.code == 2 and flag in capsys.readouterr().err


def test_post_peak_bench_with_a_config_reproduces_the_workflows_crush(paper, tmp_path, capsys):
    # --config: the config's crush settings and disk, so its uncapped and capped rows are the
    # crushes the workflow would run (bit for bit), and its own post-peak cap is the capped setting.
    # A config far from the CrushParams defaults (loose tolerance, coarse step, another cap), so
    # a bench that ignored it would give other numbers.
    import bench_post_peak

    from bcm.brazilian import CrushParams, crush
    from bcm.tessellation import generate

    cfg = {**paper, "crush": {**paper["crush"], "tol": 1e-5, "load_step": 0.01, "post_peak_sweeps": 50}}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(cfg))
    out = tmp_path / "pp.csv"
    bench_post_peak.main(["--config", str(tmp_path / "c.yaml"), "--nv", "30", "--lam", "0.8",
                          "--pairs", "1:0.3", "--csv", str(out)])
    rows = pd.read_csv(out).set_index("setting")
    label = f"{cfg['crush']['post_peak_start']}:0.02"  # the config's own cap
    assert list(rows.index) == ["uncapped", label]
    tess = generate(cfg["d"], n_v=30, lam=0.8, seed=1, pole=cfg["pole"], boundary_sides=cfg["boundary_sides"])
    for setting, cap in (("uncapped", None), (label, 50)):
        kw = {**bench_crush.production_settings(cfg), "mu_s": 0.3, "post_peak_sweeps": cap}
        s = crush(tess, CrushParams(**kw)).summary
        assert (s["sigma_p_over_sigma_c"], s["total_sweeps"]) == tuple(rows.loc[setting, ["sigma_p_over_sigma_c", "total_sweeps"]])
    default = crush(tess, CrushParams(mu_s=0.3, post_peak_sweeps=None)).summary
    assert default["total_sweeps"] != rows.loc["uncapped", "total_sweeps"]
    with pytest.raises(SystemExit) as err:
        bench_post_peak.main(["--pairs", "101-0.7"])
    assert err.value.code == 2 and "--pairs" in capsys.readouterr().err


KERNEL_BEFORE_ONE_POINT_FAST_PATH = "e4645c2"  # the last commit whose one-point units always ran local_point


def test_kernel_ab_bench_finds_the_one_point_fast_path_equal_to_round_off(capsys):
    # The kernel of this tree against the kernel before one-point units got the closed-sticking fast
    # path (r - W⁻¹ ũ with a packed 2×2 inverse): another evaluation of the same local solution, so
    # after 60 sweeps on a point-law disk (every bond element a one-point unit) the impulses differ
    # at round-off only; a wrong fast path (another case, another solution) would differ at O(1).
    import subprocess

    import bench_kernel_ab

    known = subprocess.run(["git", "-C", str(REPO), "cat-file", "-e", f"{KERNEL_BEFORE_ONE_POINT_FAST_PATH}^{{commit}}"])
    if known.returncode != 0:
        pytest.skip("a clone without that commit (shallow)")
    assert bench_kernel_ab.main(["--base", KERNEL_BEFORE_ONE_POINT_FAST_PATH, "--nv", "40", "--sweeps", "20",
                                 "--repeats", "1", "--bond-law", "point"]) == 1
    out = capsys.readouterr().out
    m = re.search(r"bit-identical impulses and velocities after 60 sweeps: False \(largest impulse difference ([0-9.e+-]+) ", out)
    assert m and float(m.group(1)) < 1e-9, out
    assert "(order None)" in out and "this tree (order None)" in out
    with pytest.raises(SystemExit) as err:
        bench_kernel_ab.main(["--base", "no-such-revision"])
    assert "--base" in str(err.value)
    with pytest.raises(SystemExit) as err:
        bench_kernel_ab.main(["--nv", "5"])
    assert err.value.code == 2 and "--nv" in capsys.readouterr().err


def _proc_children_listed():
    import os

    return Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children").exists()


@pytest.mark.skipif(not _proc_children_listed(), reason="reads a process's children from /proc/PID/task/PID/children (Linux)")
def test_killing_the_crush_bench_ends_its_worker_processes(tmp_path):
    # SIGTERM to the parent alone (what `kill PID` or a scheduler's cancel sends) must not leave
    # the --jobs workers crushing on, orphaned.
    import os
    import signal
    import subprocess
    import time

    proc = subprocess.Popen([sys.executable, str(REPO / "benchmarks/bench_crush.py"), "--nv", "2000", "4000",
                             "--jobs", "2", "--md", str(tmp_path / "b.md"), "--csv", str(tmp_path / "b.csv")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    children_file = Path(f"/proc/{proc.pid}/task/{proc.pid}/children")

    def workers():
        # the spawned pool workers (the resource tracker, also a child, is not one)
        pids = [int(p) for p in children_file.read_text().split()] if children_file.exists() else []
        return [p for p in pids if b"--multiprocessing-fork" in Path(f"/proc/{p}/cmdline").read_bytes()]

    deadline = time.time() + 120
    while len(workers()) < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    pids = workers()
    assert len(pids) == 2, "the bench did not start its two workers"
    os.kill(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=30) == 128 + signal.SIGTERM
    deadline = time.time() + 30
    alive = pids
    while alive and time.time() < deadline:
        alive = [p for p in alive if Path(f"/proc/{p}").exists()
                 and Path(f"/proc/{p}/stat").read_text().split(") ")[1][0] != "Z"]
        time.sleep(0.2)
    assert not alive, f"worker processes {alive} outlived the killed bench"
    assert not (tmp_path / "b.md").exists() and not (tmp_path / "b.csv").exists()


def test_limit_bench_finds_both_lp_methods_agree_and_rejects_bad_flags(capsys):
    import bench_limit

    assert bench_limit.main(["--nv", "40", "--mu", "0", "1"]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| 40 |")]
    assert len(rows) == 2 and "| bounded |" in rows[0] and "| unbounded |" in rows[1], out
    assert "agree on every disk" in out
    for argv, flag in ((["--nv", "5"], "--nv"), (["--mu", "-1"], "--mu"), (["--lam", "2"], "--lam")):
        with pytest.raises(SystemExit):
            bench_limit.main(argv)
        assert flag in capsys.readouterr().err


def test_load_step_bench_tells_a_converged_law_from_one_that_is_not(tmp_path, capsys):
    # two halvings of the load step on a small disk: the plastic law's sigma_p holds to 0.5 %, the
    # point law's falls (tests/test_bond_laws.py measures the same on the engine directly)
    import bench_load_step

    out = tmp_path / "ls.csv"
    bench_load_step.main(["--config", str(REPO / "config/config.yaml"), "--nv", "20", "--mu", "0", "--laws", "side-plastic", "point",
                          "--steps", "4e-3", "2e-3", "1e-3", "--csv", str(out)])
    rows = pd.read_csv(out)
    assert len(rows) == 6 and set(rows.law) == {"side-plastic", "point"}
    sp = rows.set_index(["law", "load_step"]).sigma_p_over_sigma_c
    assert abs(sp["side-plastic", 1e-3] / sp["side-plastic", 2e-3] - 1) < 0.005
    assert sp["point", 1e-3] < 0.9 * sp["point", 4e-3]
    text = capsys.readouterr().out
    assert "side-plastic converged" in text and "point NOT converged" in text
    with pytest.raises(SystemExit) as err:
        bench_load_step.main(["--steps", "1e-3"])
    assert err.value.code == 2 and "--steps" in capsys.readouterr().err


def test_levers_bench_compares_each_setting_with_the_reference(tmp_path, capsys):
    import bench_levers

    out = tmp_path / "lv.csv"
    bench_levers.main(["--config", str(REPO / "config/config.yaml"), "--disk-set", "smoke", "--mu", "0", "--settings", "production", "coarse:load_step=4e-3",
                       "--csv", str(out)])
    rows = pd.read_csv(out)
    assert list(rows.setting.unique()) == ["reference", "production", "coarse"] and len(rows) == 6
    assert (rows[rows.setting == "reference"].rel_diff == 0).all()
    # side-plastic (the config's law) converges: on these n_v = 30 disks the production settings are
    # within 1 % of the reference (tol 1e-8, half the load step), and twice their load step is
    # further from it on each disk
    prod = rows[rows.setting == "production"].rel_diff.abs().to_numpy()
    coarse = rows[rows.setting == "coarse"].rel_diff.abs().to_numpy()
    assert (prod < 0.01).all() and (coarse > prod).all(), (prod, coarse)
    assert "summary over 2 crushes of the smoke set" in capsys.readouterr().out
    for bad in (["--settings", "x:tol"], ["--settings", "x:no_such_field=1"], ["--disk-set", "huge"]):
        with pytest.raises(SystemExit) as err:
            bench_levers.main(bad)
        assert err.value.code == 2

"""The benchmark report's arithmetic: which crushes the paper config plans, and how they are priced.

No timing here (that is the benchmarks' job): a synthetic cost table with known power laws."""

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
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


def test_kernel_matches_the_stored_kernel_before_the_one_point_fast_path():
    # This tree's kernel against the kernel before one-point units got the closed-sticking fast
    # path (r - W⁻¹ ũ with a packed 2×2 inverse), stored with the state it ran on in
    # tests/data/kernel_reference.json (tests/data/make_kernel_reference.py says how): another
    # evaluation of the same local solution, so after 60 sweeps on a point-law disk (every bond
    # element a one-point unit) the impulses differ at round-off only; a wrong fast path (another
    # case, another solution) would differ at O(1).
    import json

    sys.path.insert(0, str(REPO / "tests/data"))
    import make_kernel_reference as ref

    from bcm.solver import nlgs

    doc = json.loads((REPO / "tests/data/kernel_reference.json").read_text())
    assert (doc["kernel_commit"], doc["bond_law"], doc["sweeps"]) == (ref.REV, "point", ref.SWEEPS)
    inputs = {k: np.array(v["values"], dtype=v["dtype"]).reshape(v["shape"]) for k, v in doc["inputs"].items()}
    assert (inputs["npts"] == 1).all()  # the point law: one-point units only
    r, _, out = ref.sweep(nlgs, inputs, doc["vscale"], None)
    assert out[0] == doc["sweeps_done"] == ref.SWEEPS
    want = np.array(doc["r"]).reshape(r.shape)
    rel = np.max(np.abs(r - want)) / np.max(np.abs(want))
    assert 0 < rel < 1e-9, rel  # not bit-identical (the fast path runs), equal to round-off


def test_kernel_ab_bench_rejects_bad_flags(capsys):
    import bench_kernel_ab

    with pytest.raises(SystemExit) as err:
        bench_kernel_ab.main(["--base", "no-such-revision"])
    assert "--base" in str(err.value)
    with pytest.raises(SystemExit) as err:
        bench_kernel_ab.main(["--nv", "5"])
    assert err.value.code == 2 and "--nv" in capsys.readouterr().err


BLOCKED_WORKER = """
import os
import sys
import time

sys.path.insert(0, {bench!r})
import bench_crush


def blocked(task):
    # a crush that announces itself and never ends: the kill lands while every worker is in it
    open(os.path.join({out!r}, f"worker-{{os.getpid()}}"), "w").close()
    time.sleep(600)


if __name__ == "__main__":
    bench_crush.one = blocked  # the spawned workers find it in this script (their __mp_main__)
    bench_crush.main(["--nv", "20", "30", "--jobs", "2", "--kernel-nv", "20", "--kernel-sweeps", "1",
                      "--reference-nv", "--md", os.path.join({out!r}, "b.md"),
                      "--csv", os.path.join({out!r}, "b.csv")])
"""


def _running(pid):
    """Whether process ``pid`` runs (a zombie, exited but not yet reaped, does not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(") ", 1)[1][0] != "Z"
    except (FileNotFoundError, ProcessLookupError):
        return False


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads a process's state from /proc/PID/stat (Linux)")
def test_killing_the_crush_bench_ends_its_worker_processes(tmp_path):
    # SIGTERM to the parent alone (what `kill PID` or a scheduler's cancel sends) must not leave
    # the --jobs workers crushing on, orphaned. The workers run a crush that never ends and write
    # a file when they start it, so the kill lands at a known point: both workers inside a crush.
    import contextlib
    import os
    import signal
    import subprocess
    import time

    script = tmp_path / "bench.py"
    script.write_text(BLOCKED_WORKER.format(bench=str(REPO / "benchmarks"), out=str(tmp_path)))
    err = tmp_path / "err.log"
    with open(err, "w") as fh:
        proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.DEVNULL, stderr=fh)
    workers = lambda: [int(p.name.split("-")[1]) for p in tmp_path.glob("worker-*")]  # noqa: E731
    try:
        deadline = time.monotonic() + 300  # two spawned interpreters importing the engine, on a busy machine
        while len(workers()) < 2:
            assert proc.poll() is None, err.read_text()[-3000:]
            assert time.monotonic() < deadline, "the bench did not start its two workers"
            time.sleep(0.1)
        os.kill(proc.pid, signal.SIGTERM)
        assert proc.wait(timeout=60) == 128 + signal.SIGTERM
        deadline = time.monotonic() + 60
        while any(_running(p) for p in workers()) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not [p for p in workers() if _running(p)], f"worker processes {workers()} outlived the killed bench"
        assert not (tmp_path / "b.md").exists() and not (tmp_path / "b.csv").exists()
    finally:  # whatever failed, leave no process of this test behind
        for pid in [proc.pid] + [p for p in workers() if _running(p)]:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        proc.wait()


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
    with pytest.raises(SystemExit) as err:  # a tolerance out of CrushParams's range, before any crush
        bench_load_step.main(["--config", str(REPO / "config/config.yaml"), "--tol", "0.9"])
    assert err.value.code == 2 and "solver.tol must be > 0 and <= 0.5, got 0.9" in capsys.readouterr().err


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

"""The Snakemake workflow on the smoke config, in a temporary copy of the project.

One real smoke run (module fixture, ~4 min on 2 cores) is shared by all tests; the rest are dry
runs (-n) that read the plan: which jobs would run, and which would come from the
between-workflow cache. The copy holds Snakefile, workflow/, config/, profiles/ and bcm/: the
crush and tessellate scripts import the bcm/ next to the Snakefile, i.e. exactly the sources
hashed into the cache keys, so editing the copy's engine is a real engine edit.
"""
import contextlib
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import snakemake  # noqa: F401  (a declared test dependency: without it, fail at collection, not skip)
from conftest import copy_project

REPO = Path(__file__).resolve().parents[1]
FIGS = ["fig1", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9"]
SMOKE = ["--configfile", "config/smoke.yaml"]
SMOKE_CRUSHES = 39  # the smoke config's figure crushes (the default target)
SMOKE_READING_CRUSHES = 56  # its tiny readings study (target `readings`)
FROM_CACHE = "will be obtained from global between-workflow cache"


def smk(wf, *args, check=True):
    env = dict(os.environ, SNAKEMAKE_OUTPUT_CACHE=str(wf / ".cache" / "snakemake"))
    p = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=wf, env=env, capture_output=True, text=True)
    out = p.stdout + p.stderr
    if check and p.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed ({p.returncode}):\n{out[-4000:]}")
    return p.returncode, out


def plan(wf, *args):
    """Dry run -> ({rule: count}, output text)."""
    _, out = smk(wf, "-n", "-c2", *SMOKE, *args)
    counts = {}
    if "Job stats" in out:
        for m in re.finditer(r"^([A-Za-z_][\w]*)\s+(\d+)$", out.split("Job stats", 1)[1], re.M):
            counts.setdefault(m.group(1), int(m.group(2)))
    return counts, out


@pytest.fixture(scope="module")
def wf(tmp_path_factory):
    wf = tmp_path_factory.mktemp("wf")
    copy_project(wf)
    t0 = time.perf_counter()
    smk(wf, "-c2", "all", "readings", *SMOKE)  # the default target and the readings study (targets first: --configfile takes several values)
    wf.joinpath("smoke_wall_time.txt").write_text(f"{time.perf_counter() - t0:.1f}\n")
    return wf


def test_chain_writes_every_figure_and_table(wf):
    for f in FIGS:
        for p in (f"results/figures/{f}.png", f"results/figures/{f}.pdf", f"results/tables/{f}.csv"):
            assert (wf / p).stat().st_size > 0, p
    text = (wf / "results/summary.md").read_text()
    assert "| quantity | paper | ours |" in text and "Weibull m" in text
    # the cost table counts every crush of the plan once (39 in the smoke config), under the figures
    cost = pd.read_csv(wf / "results/tables/run_cost.csv")
    assert cost.crushes.sum() == 39 and set(cost.figure) <= set(FIGS) and (cost.wall_hours > 0).all()
    # the crushes record their CPU time, which cannot exceed their wall time by more than round-off
    assert (cost.process_cpu_hours > 0).all() and (cost.process_cpu_hours <= cost.wall_hours * 1.01 + 1e-6).all()
    assert abs(cost.share.sum() - 1.0) < 1e-4  # written to 6 significant digits
    report = (wf / "results/run_cost.md").read_text()
    assert "crushes," in report and "## Where the time goes" in report and "## On more cores" in report
    # every crush's time is in exactly one phase or outside the steps: the shares add up to 1
    shares = cost[[f"share_{p}" for p in ("loading", "near_peak_intact", "damage_to_peak", "after_peak", "outside")]]
    assert ((shares.sum(axis=1) - 1.0).abs() < 1e-4).all()
    # ... and each load step of each run is counted in exactly one phase
    steps = cost[[f"steps_{p}" for p in ("loading", "near_peak_intact", "damage_to_peak", "after_peak")]]
    assert (steps.sum(axis=1) == cost.n_steps).all() and (cost.n_steps > 0).all()
    # and the steps at the sweep cap or within 1 % of the peak are a part of it
    assert ((cost.at_sweep_cap_share >= 0) & (cost.at_sweep_cap_share <= 1 + 1e-6)).all()
    assert ((cost.within_1pct_of_peak_share > 0) & (cost.within_1pct_of_peak_share <= 1 + 1e-6)).all()
    # the smoke wall time (goal: < 5 min on 2 cores) is reported, not asserted: a timing is a
    # benchmark's job, and a loaded CI machine is not this one
    print(f"smoke chain: {(wf / 'smoke_wall_time.txt').read_text().strip()} s")


def job_priorities(out):
    """(rule, wildcards text, priority) of every job in a dry run's output."""
    return [(e[1], e[3], e[4]) for e in scheduling_events(out) if e[0] == "start"]


def test_crushes_are_prioritised_by_their_estimated_cost(wf):
    # Snakemake starts the ready jobs of highest priority first; a crush's priority is its estimated
    # wall time, so longer crushes start earlier; tessellations (seconds) go before every crush
    _, out = smk(wf, "-n", "-c2", *SMOKE, "--forceall")
    jobs = job_priorities(out)
    tess = [p for r, _, p in jobs if r == "tessellate"]
    crush = [(re.search(r"tess=(\S+), cp=mu([\d.]+)_", w).groups(), p) for r, w, p in jobs if r == "crush"]
    assert len(crush) == SMOKE_CRUSHES and tess and min(tess) > max(p for _, p in crush)
    # the same disk: cost rises with mu_s above 0.4 (Fig 6, progressive damage), never falls
    by_tess = {}
    for (t, mu), p in crush:
        by_tess.setdefault(t, []).append((float(mu), p))
    fig6 = by_tess["d0.01_nv25_lam0.8_s101"]
    assert [m for m, _ in sorted(fig6)] == [0.0, 0.5, 1.0]
    assert [p for _, p in sorted(fig6)] == sorted(p for _, p in fig6) and sorted(fig6)[-1][1] > sorted(fig6)[0][1]
    # the same mu_s and lambda: more cells, more cost
    sized = sorted((int(m.group(2)), m.group(3), mu, p) for (t, mu), p in crush
                   if (m := re.match(r"d([\d.]+)_nv(\d+)_lam([\d.]+)_s\d+$", t)))
    groups = {}
    for n, lam, mu, p in sized:
        groups.setdefault((lam, mu), []).append((n, p))
    assert any(len({n for n, _ in g}) > 1 for g in groups.values())
    for g in groups.values():
        assert [p for _, p in g] == sorted(p for _, p in g)
    # and the chain's own run honoured them: no tessellation started after a crush, and no crush
    # started while a crush of higher priority was ready (its disk tessellated) and waiting
    check_started_by_priority(min((wf / ".snakemake" / "log").glob("*.snakemake.log")).read_text())


def scheduling_events(log):
    """A Snakemake log's job starts ("start", rule, jobid, wildcards, priority) and finishes
    ("finish", jobid), in the order logged."""
    events, cur = [], None
    for line in log.splitlines() + [""]:
        if cur is not None and not line.startswith(" "):
            events.append(("start", cur["rule"], cur.get("jobid"), cur.get("wildcards", ""), float(cur.get("priority", 0))))
            cur = None
        if m := re.match(r"(?:local)?rule (\w+):$", line):
            cur = {"rule": m.group(1)}
        elif cur is not None and (m := re.match(r"\s+(jobid|wildcards|priority): (.*)$", line)):
            cur[m.group(1)] = m.group(2)
        elif m := re.match(r"Finished jobid: (\d+) ", line):
            events.append(("finish", m.group(1)))
    return events


def check_started_by_priority(log):
    events = scheduling_events(log)
    crushes = {e[3]: e[4] for e in events if e[:2] == ("start", "crush")}
    tess_of_job = {e[2]: e[3] for e in events if e[:2] == ("start", "tessellate")}
    assert crushes and tess_of_job
    done, started = set(), set()
    for e in events:
        if e[0] == "finish" and e[1] in tess_of_job:
            done.add(tess_of_job[e[1]])
        elif e[:2] == ("start", "tessellate"):
            assert not started, f"tessellation {e[3]} started after a crush"
        elif e[:2] == ("start", "crush"):
            ready = {w: p for w, p in crushes.items()
                     if w not in started and w != e[3] and w.split(",")[0] in done}
            assert not ready or e[4] >= max(ready.values()), (e[3], e[4], max(ready.items(), key=lambda x: x[1]))
            started.add(e[3])
    assert started == set(crushes)


def test_second_run_does_nothing(wf):
    _, out = smk(wf, "-c2", *SMOKE)
    assert "Nothing to be done" in out


def test_cache_hits_for_all_simulations_after_deleting_results(wf):
    shutil.move(wf / "results", wf / "results.kept")
    try:
        counts, out = plan(wf)
        n_sim = counts["crush"] + counts["tessellate"] + counts["limit"]
        assert counts["crush"] == SMOKE_CRUSHES and n_sim > SMOKE_CRUSHES and counts["limit"] > 0
        assert out.count(FROM_CACHE) == n_sim
        assert "will be written to global between-workflow cache" not in out
    finally:
        shutil.rmtree(wf / "results", ignore_errors=True)
        shutil.move(wf / "results.kept", wf / "results")


def test_changing_one_mu_reruns_exactly_those_simulations(wf):
    (wf / "mu.yaml").write_text("fig6: {mu_s: [0.0, 0.4, 1.0]}\n")  # smoke: [0.0, 0.5, 1.0]
    counts, out = plan(wf, "--configfile", "config/smoke.yaml", "mu.yaml")
    samples = 3
    assert counts.get("crush") == samples and "tessellate" not in counts
    crushed = re.findall(r"output: (results/crush/\S+?)/run\.summary\.json", out)
    assert len(crushed) == samples and all("/mu0.4_" in c for c in crushed)
    # ... and the LP bounds of those three (Fig 6's table reports them), nothing else
    assert counts.get("limit") == samples
    assert out.count("will be written to global between-workflow cache") == 2 * samples


@contextlib.contextmanager
def edited(path):
    """Append a comment to ``path`` (a content change) for the duration of the block."""
    keep = path.read_text()
    try:
        path.write_text(keep + "\n# an edit\n")
        yield
    finally:
        path.write_text(keep)


def test_editing_a_figure_script_reruns_no_simulation(wf):
    with edited(wf / "workflow/scripts/fig6.py"):
        counts, _ = plan(wf)
        assert counts.get("figure") == 1 and "crush" not in counts and "tessellate" not in counts
    assert "Nothing to be done" in plan(wf)[1]  # content checksum: back to up to date


def test_editing_the_engine_reruns_the_simulations_and_reverting_reuses_them(wf):
    with edited(wf / "bcm/solver.py"):
        counts, out = plan(wf)
        assert counts.get("crush") == SMOKE_CRUSHES  # every simulation ...
        # ... but not the tessellations nor the LP bounds (solver.py is not theirs)
        assert "tessellate" not in counts and "limit" not in counts
        assert FROM_CACHE not in out  # new cache keys
    assert "Nothing to be done" in plan(wf)[1]
    # a module no simulation imports is not in the key
    with edited(wf / "bcm/cli.py"):
        assert "Nothing to be done" in plan(wf)[1]


def test_two_seeds_give_two_different_results(wf):
    runs = sorted((wf / "results/crush").glob("d0.01_nv30_lam0_s100[12]/*/run.summary.json"))
    assert len(runs) == 2
    s = [json.loads(p.read_text()) for p in runs]
    assert s[0]["tessellation"]["seed"] != s[1]["tessellation"]["seed"]
    assert s[0]["sigma_p"] != s[1]["sigma_p"]
    assert os.path.realpath(runs[0]) != os.path.realpath(runs[1])  # distinct cache entries
    t = [wf / f"results/tess/d0.01_nv30_lam0_s100{k}.parquet" for k in (1, 2)]
    assert os.path.realpath(t[0]) != os.path.realpath(t[1])
    assert t[0].read_bytes() != t[1].read_bytes()


@pytest.mark.parametrize("overlay, key", [("fig6: {mu_sx: [0.1]}\n", "mu_sx"),
                                          ("crush: {load_step: 5.0}\n", "load_step"),
                                          ("fig7: {lam: [0.0, 0.95]}\n", "0.95"),
                                          ("accuracy: {workprecision: {large: {min_n_vv: 1000}}}\n", "min_n_vv")])
def test_bad_config_fails_before_any_job_naming_the_key(wf, overlay, key):
    (wf / "bad.yaml").write_text(overlay)
    rc, out = smk(wf, "-n", "-c2", "--configfile", "config/smoke.yaml", "bad.yaml", check=False)
    assert rc != 0
    assert key in out and "validat" in out.lower()
    assert "rule crush" not in out and "Job stats" not in out


@pytest.mark.parametrize("overlay, key", [("crush: {max_sweeps: 1.0e+5}\n", "crush.max_sweeps"),
                                          ("fig6: {samples: 3.0}\n", "fig6.samples"),
                                          ("fig6: {crush: {mu_s: 0.5}}\n", "fig6.crush.mu_s"),
                                          ("accuracy: {workprecision: {knobs: {load_stepp: [1.0e-3]}}}\n",
                                           "accuracy.workprecision (load_stepp"),
                                          ("fig9: {const_d0: {d0: 0.05}}\n", "fig9.const_d0: d0=0.05 m gives n_v")])
def test_float_integer_or_shadowed_key_fails_before_any_job(wf, overlay, key):
    """JSON Schema accepts 1.0e+5 as an integer, a figure's crush block may set the value that
    figure sweeps, and the accuracy settings are free-form CrushParams fields: all are stopped at
    planning with the key named, not left to fail in (or be silently ignored by) the jobs."""
    (wf / "bad.yaml").write_text(overlay)
    rc, out = smk(wf, "-n", "-c2", "--configfile", "config/smoke.yaml", "bad.yaml", check=False)
    assert rc != 0
    assert f"config key {key}" in out
    assert "rule crush" not in out and "Job stats" not in out


def test_smoke_chain_runs_a_tiny_readings_study(wf):
    """The readings study (its own target): its report names every screened bond law and pole,
    its table has screen and headline rows with the paper's values, and the summary names the
    config's reading (the smoke config keeps config.yaml's bond law, side-plastic)."""
    text = (wf / "results/readings.md").read_text()
    for name in ("side-plastic|flat", "side-brittle|vertex", "point|flat|pf0.3|lmgc90_v2e-5"):
        assert "| " + name.replace("|", "\\|") in text, name  # pipes in a cell are escaped
    t = pd.read_csv(wf / "results/tables/readings.csv")
    assert set(t.stage) == {"screen", "headline"}
    assert {"sp_mu0", "sp_mu1", "mu_ratio", "m_lam0", "m_lam0.8", "b_lam0.8"} <= set(t.quantity)
    assert (t[t.quantity == "m_lam0.8"].paper == 10.0).all()
    # each row says where its peaks were: the median peak step (from 1) and the runs capped there
    assert (t.peak_step_median >= 1).all() and t.peak_at_cap.between(0, t.n).all()
    assert "## The peak step" in text and "| peak step at the sweep cap |" in text
    summary = (wf / "results/summary.md").read_text()
    assert "why it is not the config's reading |" in summary and "## Fig 7: the Weibull modulus m(λ)" in summary
    assert (wf / "results/figures/readings.png").stat().st_size > 0
    summary = (wf / "results/summary.md").read_text()
    assert "## Headline numbers" in summary and "bond law **side-plastic**" in summary
    # what the Fig 6 mean is over is said as computed (it leaves the censored disks out)
    assert "never dropped" not in summary and "Fig 6 means are over the disks that failed only" in summary


def test_work_precision_table_is_an_input_of_the_summary(wf):
    """The summary quotes results/tables/work_precision.csv when it exists: a declared input then,
    so a new or changed table reruns the summary (and nothing else: not the study itself)."""
    wp = wf / "results/tables/work_precision.csv"
    assert not wp.exists() and "Nothing to be done" in plan(wf)[1]
    wp.write_text("")
    try:
        counts, out = plan(wf)
    finally:
        wp.unlink()
    assert {r: n for r, n in counts.items() if r != "total"} == {"summary": 1, "all": 1}, out
    assert re.search(r"^\s+input: .*results/tables/work_precision\.csv", out, re.M), out
    assert "Nothing to be done" in plan(wf)[1]  # without the table: up to date again


def test_full_config_plans_every_figure(wf):
    rc, out = smk(wf, "-n", "-c2", "--cache", "--config", "unused=1", check=False)  # unknown key -> error
    assert rc != 0 and "unused" in out
    wp = wf / "results/tables/work_precision.csv"
    wp.write_text("")  # a work-precision table newer than the study's sources: an input, not rebuilt
    try:
        _, out = smk(wf, "-n", "-c2")
    finally:
        wp.unlink()
    for f in FIGS:
        assert f"results/figures/{f}.pdf" in out
    assert "results/summary.md" in out and "results/run_cost.md" in out
    assert not re.search(r"^workprecision\w*\s+\d+$", out, re.M)  # the study is not planned
    # 522 figure crushes; the LP bound only for the figures whose tables report it (Figs 5 and 6:
    # 6 + 99 disk and mu_s pairs); the readings study (602 crushes) is its own target
    assert re.search(r"^crush\s+522$", out, re.M) and re.search(r"^limit\s+105$", out, re.M)
    assert "results/tables/readings.csv" not in out
    _, out = smk(wf, "-n", "-c2", "readings")
    assert re.search(r"^crush\s+602$", out, re.M) and "limit" not in out.split("Job stats", 1)[1]


def test_lint_and_snakefmt():
    p = subprocess.run([sys.executable, "-m", "snakemake", "--lint"], cwd=REPO, capture_output=True, text=True)
    assert p.returncode == 0 and "Congratulations" in p.stdout + p.stderr, p.stdout + p.stderr
    fmt = shutil.which("snakefmt")
    if fmt is None:
        pytest.skip("snakefmt not installed")
    p = subprocess.run([fmt, "--check", "Snakefile", "workflow/"], cwd=REPO, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr


def test_slurm_profile_dry_runs(wf):
    pytest.importorskip("snakemake_executor_plugin_slurm",
                        reason="the SLURM executor plugin is optional (the workflow extra), not a test dependency")
    smk(wf, "-n", "--workflow-profile", "profiles/slurm", *SMOKE)  # raises unless the dry run succeeds
    _, out = smk(wf, "-n", "--workflow-profile", "profiles/slurm")
    assert re.search(r"^crush\s+522$", out, re.M)


def test_report_holds_every_figure_with_its_caption(wf):
    """`snakemake --report` after the run: one self-contained HTML page with every figure, table and
    report of the run embedded, each with its caption from workflow/report/ (the parameters read
    from the run's config, the paper's value it reproduces) and the workflow's description."""
    import yaml

    t0 = time.perf_counter()
    smk(wf, "-c2", *SMOKE, "--report", "results/report.html")
    html = (wf / "results/report.html").read_text()
    print(f"report: {len(html) / 1e6:.1f} MB in {time.perf_counter() - t0:.1f} s")
    assert len(html) > 1_000_000  # the figures are in the page (data URIs), not linked to
    # the report's data: {path: {"caption": html, "labels": ..., "data_uri": ...}} and the description
    results = json.loads(re.search(r"^\s*var results = (\{.*\});$", html, re.M).group(1))
    desc = json.loads(re.search(r"^\s*var workflow_desc = (.*);$", html, re.M).group(1))
    assert "Bonded-cell model: the Brazilian test" in desc and "σc = 10 MPa" in desc
    smoke = yaml.safe_load((wf / "config/smoke.yaml").read_text())
    title = {"fig1": "Voronoi meshes of the disk", "fig4": "incipient cracking",
             "fig5": "axial stress versus axial strain", "fig6": "compressive strength versus intercell friction",
             "fig7": "Weibull statistics of the strength", "fig8": "normal-force network just before rupture",
             "fig9": "size effect"}
    paper = {"fig6": "about 0.4 at μs = 0 to about 1.2 at μs = 1", "fig7": "from about 6 at λ = 0 to about 10 at λ = 0.8",
             "fig9": "b ≈ 0.24 at λ = 0.8"}
    for f in FIGS:
        for p in (f"results/figures/{f}.png", f"results/figures/{f}.pdf", f"results/tables/{f}.csv"):
            assert p in results, p
            r = results[p]
            assert r["data_uri"].startswith("data:") and r["labels"]["figure"] == f, p
            cap = " ".join(r["caption"].split())
            assert title[f] in cap and "Reproduces the paper's Fig." in cap, (p, cap)
            assert paper.get(f, "") in cap, (p, cap)
            # the parameters are the run's (smoke) config, not the paper's
            run = f"n_v = {smoke[f]['n_v']}," if "n_v" in smoke[f] else f"{smoke[f]['samples']} tessellations per point"
            assert run in cap, (p, cap)
    assert "the headline numbers, ours against the paper's" in results["results/summary.md"]["caption"]
    for p in ("results/run_cost.md", "results/tables/run_cost.csv"):
        assert "what the crushes cost" in results[p]["caption"], p

"""The smoke chain through the SLURM profile (profiles/slurm) on a real single-node Slurm cluster.

The cluster is started by tests/slurm/start-cluster.sh (slurmctld, slurmd, munged, slurmdbd on a
local MariaDB; .ci/run starts and stops it). Without a cluster these tests fail when CI=true and
skip otherwise. Each run works in a temporary copy of the project with its own between-workflow
cache, so every simulation really runs as a SLURM job; the copy holds the committed files of results/
as a fresh clone does, older than the scripts that make them:

- the smoke chain, `snakemake --workflow-profile profiles/slurm --configfile config/smoke.yaml`,
  with the account and partition of the local cluster given the profile's way (its
  default-resources block on the command line, plus slurm_account and slurm_partition): every
  tessellation, crush and limit bound is a SLURM job that `sacct` lists as COMPLETED, the local
  rules are not; the figure tables, run_cost.csv and results/summary.md equal a local
  `snakemake -c2` run's byte for byte, wall-time columns aside; a second run has nothing to do.
  The local run is $BCM_SLURM_REFERENCE (a project directory where `snakemake -c2 --configfile
  config/smoke.yaml` ran: .ci/run passes its own smoke chain's) or, if that is not set, one run here.
- faults (tests/slurm/faults.yaml): a crush cancelled with scancel while it runs and a crush
  killed at its SLURM time limit are each reported failed, by name and SLURM state; the rerun
  recomputes exactly those two, and the crush that completed beside them stays.
"""
import csv
import io
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import committed, copy_project

REPO = Path(__file__).resolve().parents[1]
SMOKE = ["--configfile", "config/smoke.yaml"]
FIGS = ["fig1", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9"]
# what the chain writes and the comparison covers
COMPARED = [*(f"tables/{f}.csv" for f in FIGS), "tables/run_cost.csv", "summary.md"]
ACCOUNT = os.environ.get("BCM_SLURM_ACCOUNT", "bcm")  # tests/slurm/start-cluster.sh's
PARTITION = os.environ.get("BCM_SLURM_PARTITION", "debug")
SLURM_RULES = ("tessellate", "crush", "limit")  # the rules that run as SLURM jobs (the others are localrules)
# The plugin's first status check comes 40 s after a submission, and 40 s after each check that saw
# a job finish: on a cluster whose jobs last seconds that is most of the wall time.
POLL = ["--slurm-init-seconds-before-status-checks", "5"]
# columns that hold a measured time or a share of one, not a result: left out of the comparison
# (fig5.csv: wall_time; run_cost.csv: wall_hours, process_cpu_hours, share*, median/longest_crush_s)
TIMING = re.compile(r"wall|cpu|time|share|_crush_s$", re.I)
IN_CI = os.environ.get("CI", "").lower() in ("true", "1", "yes")


def _cluster_state():
    """'' if a node of the cluster is up (idle, mixed or allocated), else why not."""
    if shutil.which("sinfo") is None:
        return "no Slurm commands (sinfo) on PATH"
    p = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True)
    if p.returncode != 0:
        return f"sinfo failed: {p.stderr.strip()[:300]}"
    states = set(p.stdout.split())
    if not states & {"idle", "mixed", "allocated"}:
        return f"no node up (sinfo: {sorted(states)})"
    p = subprocess.run(["sacct", "-n", "-X", "-S", "now"], capture_output=True, text=True)
    if p.returncode != 0:
        return f"no accounting (sacct failed: {p.stderr.strip()[:300]})"
    return ""


@pytest.fixture(scope="module")
def cluster():
    why = _cluster_state()
    if why:
        msg = f"no Slurm cluster ({why}): start one with tests/slurm/start-cluster.sh (as root)"
        if IN_CI:
            pytest.fail(msg + "; CI=true, so this is a failure")
        pytest.skip(msg)


def copy_clone(dest):
    """The project as a fresh clone holds it: the workflow and engine (conftest.copy_project) and the
    committed files of results/ (git's index, not the working copies, which a smoke run overwrites).
    The summary reads one of them when present (the readings study's table,
    results/tables/readings.csv), so a copy without them writes another summary.md. A checkout writes
    results/ before workflow/, so there the committed figures, tables and summary are older than the
    scripts that make them and the chain recomputes them; here they are given an mtime older than
    every file of the project to the same end (copied with their own, the chain's committed targets
    would look up to date and it would have nothing to do)."""
    copy_project(dest)
    oldest = min(f.stat().st_mtime for f in dest.rglob("*") if f.is_file())
    p = subprocess.run(["git", "-C", str(REPO), "ls-files", "results"], capture_output=True, text=True)
    if p.returncode == 0:
        tracked = {name: committed(name) for name in p.stdout.split()}
    else:
        tracked = {str(f.relative_to(REPO)): f.read_bytes() for f in (REPO / "results/tables").glob("readings.csv")}
    for name, data in tracked.items():
        (dest / name).parent.mkdir(parents=True, exist_ok=True)
        (dest / name).write_bytes(data)
        os.utime(dest / name, (oldest - 60, oldest - 60))


def profile_resources():
    """The profile's default-resources block plus the local cluster's account and partition: given on
    the command line, --default-resources replaces the profile's whole block (profiles/slurm)."""
    prof = yaml.safe_load((REPO / "profiles/slurm/config.yaml").read_text())
    res = dict(prof["default-resources"], slurm_account=ACCOUNT, slurm_partition=PARTITION)
    return ["--default-resources", *(f"{k}={v}" for k, v in res.items())]


def env_for(wf):
    return dict(os.environ, SNAKEMAKE_OUTPUT_CACHE=str(wf / ".cache" / "snakemake"))


def smk_slurm(wf, *args, log=None):
    """snakemake through the SLURM profile in wf -> (returncode, output). args first: they hold the targets,
    which must not follow an option that takes several values."""
    cmd = [sys.executable, "-m", "snakemake", *args, "--workflow-profile", "profiles/slurm", *profile_resources(), *POLL]
    out = open(log, "w+") if log else None
    p = subprocess.run(cmd, cwd=wf, env=env_for(wf), stdout=out or subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if out:
        out.seek(0)
        text = out.read()
        out.close()
    else:
        text = p.stdout
    return p.returncode, text


def job_stats(out):
    counts = {}
    if "Job stats" in out:
        for m in re.finditer(r"^([A-Za-z_]\w*)\s+(\d+)$", out.split("Job stats", 1)[1], re.M):
            counts.setdefault(m.group(1), int(m.group(2)))
    return counts


def run_id(out):
    m = re.search(r"SLURM run ID: (\S+)", out)
    assert m, "no SLURM run ID in the output:\n" + out[-3000:]
    return m.group(1)


def sacct_jobs(run):
    """[(jobid, state, rule, wildcards)] of the SLURM jobs of one Snakemake run (its run ID is the job
    name; the comment is rule_<rule>_wildcards_<wildcards>)."""
    p = subprocess.run(["sacct", "-X", "-n", "-P", "--name", run, "-S", "now-1days", "-E", "now",
                        "-o", "JobIDRaw,State,Comment"], capture_output=True, text=True, check=True)
    jobs = []
    for line in p.stdout.splitlines():
        jobid, state, comment = line.split("|", 2)
        m = re.match(r"rule_([A-Za-z_]\w*?)(?:_wildcards_(.*))?$", comment)
        assert m, f"job {jobid}: comment {comment!r} does not name its rule"
        jobs.append((jobid, state.split()[0], m.group(1), m.group(2) or ""))
    return jobs


def table_rows(path):
    """A CSV's rows as strings, without the timing columns; the bytes of any other file."""
    text = path.read_text()
    if path.suffix != ".csv":
        return text
    rows = list(csv.reader(io.StringIO(text)))
    keep = [i for i, name in enumerate(rows[0]) if not TIMING.search(name)] if rows else []
    return [[r[i] if i < len(r) else None for i in keep] for r in rows]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The results/ of a local `snakemake -c2` run of the smoke config."""
    given = os.environ.get("BCM_SLURM_REFERENCE")
    if given:
        res = Path(given) / "results"
        assert (res / "summary.md").is_file(), f"BCM_SLURM_REFERENCE={given}: no results/summary.md there"
        return res
    wf = tmp_path_factory.mktemp("local")
    copy_clone(wf)
    p = subprocess.run([sys.executable, "-m", "snakemake", "-c2", *SMOKE], cwd=wf, env=env_for(wf),
                       capture_output=True, text=True)
    assert p.returncode == 0, (p.stdout + p.stderr)[-4000:]
    return wf / "results"


@pytest.fixture(scope="module")
def slurm_chain(cluster, tmp_path_factory):
    # one project copy for the chain and the fault test: Numba's on-disk cache is keyed on the
    # sources' paths, so a second copy would compile the kernels again inside its first crush jobs
    wf = tmp_path_factory.mktemp("slurm")
    copy_clone(wf)
    t0 = time.perf_counter()
    rc, out = smk_slurm(wf, *SMOKE, log=wf / "slurm-run.log")
    wall = time.perf_counter() - t0
    assert rc == 0, f"the SLURM smoke chain failed ({rc}):\n{out[-6000:]}"
    jobs = sacct_jobs(run_id(out))
    states = {}
    for _, state, rule, _ in jobs:
        states.setdefault(rule, {}).setdefault(state, 0)
        states[rule][state] += 1
    print(f"\nSLURM smoke chain: {len(jobs)} SLURM jobs in {wall:.0f} s wall; states by rule: {states}")
    return wf, out, jobs, wall


def test_every_simulation_ran_as_a_completed_slurm_job(slurm_chain):
    wf, out, jobs, _ = slurm_chain
    stats = job_stats(out)
    assert stats.get("crush", 0) >= 39 and stats.get("tessellate", 0) > 0, stats
    by_rule = {}
    for jobid, state, rule, wildcards in jobs:
        assert state == "COMPLETED", f"SLURM job {jobid} ({rule} {wildcards}) ended {state}"
        by_rule.setdefault(rule, set()).add(wildcards)
    # exactly one SLURM job per tessellation, crush and limit bound of the plan, and nothing else
    assert set(by_rule) == {r for r in SLURM_RULES if stats.get(r)}, (by_rule.keys(), stats)
    for rule in by_rule:
        assert len(by_rule[rule]) == stats[rule] == sum(1 for j in jobs if j[2] == rule), rule
    # the resources of the profile and the rules reached sbatch: time limit (-t), memory, CPUs
    p = subprocess.run(["sacct", "-X", "-n", "-P", "--name", run_id(out), "-S", "now-1days", "-E", "now",
                        "-o", "JobIDRaw,Timelimit,ReqMem,ReqCPUS"], capture_output=True, text=True, check=True)
    asked = {line.split("|", 1)[0]: tuple(line.split("|")[1:]) for line in p.stdout.splitlines()}
    for jobid, _, rule, _ in jobs:
        assert asked[jobid] == ("04:00:00" if rule == "crush" else "01:00:00", "2000M", "1"), (jobid, rule, asked[jobid])
    # every crush output is there, through the between-workflow cache (a symlink into it)
    crushes = sorted((wf / "results/crush").glob("*/*/run.summary.json"))
    assert len(crushes) == stats["crush"] and all(p.is_symlink() and p.resolve().is_file() for p in crushes)


def test_tables_and_summary_equal_the_local_run(slurm_chain, reference):
    wf = slurm_chain[0]
    ours = wf / "results"
    for name in COMPARED:
        a, b = table_rows(ours / name), table_rows(reference / name)
        assert a == b, f"{name} differs between the SLURM run and the local run"
    # the tables without a timing column are equal as files
    same_bytes = [n for n in COMPARED if (ours / n).read_bytes() == (reference / n).read_bytes()]
    timed = [n for n in COMPARED if n.endswith(".csv") and any(TIMING.search(c) for c in (reference / n).read_text().split("\n", 1)[0].split(","))]
    assert set(same_bytes) | set(timed) == set(COMPARED), (same_bytes, timed)
    print(f"\nequal to the local run byte for byte: {', '.join(same_bytes)}; "
          f"and with their timing columns aside: {', '.join(timed)}")


def test_second_run_has_nothing_to_do(slurm_chain):
    wf = slurm_chain[0]
    rc, out = smk_slurm(wf, "-n", *SMOKE)
    assert rc == 0 and "Nothing to be done" in out, out[-3000:]


def _wait_for(what, secs, fn, proc, log, poll=0.5):
    t = time.time()
    while time.time() - t < secs:
        v = fn()
        if v:
            return v
        if proc.poll() is not None:
            raise AssertionError(f"snakemake ended ({proc.returncode}) before {what}:\n{log.read_text()[-4000:]}")
        time.sleep(poll)
    raise AssertionError(f"timed out after {secs} s waiting for {what}")


def _job_of(pid):
    try:
        env = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    except OSError:
        return None
    for v in env:
        if v.startswith(b"SLURM_JOB_ID="):
            return v.split(b"=", 1)[1].decode()
    return None


def _squeue(run):
    p = subprocess.run(["squeue", "-h", "--name", run, "-o", "%i|%T|%k"], capture_output=True, text=True)
    return [line.split("|", 2) for line in p.stdout.splitlines()]


def test_scancel_and_time_limit_are_reported_and_only_those_crushes_rerun(slurm_chain):
    """In the chain's project copy and cache, after the chain (its crushes are not in this plan)."""
    wf = slurm_chain[0]
    shutil.copy(REPO / "tests/slurm/faults.yaml", wf / "faults.yaml")
    faults = yaml.safe_load((wf / "faults.yaml").read_text())
    smoke = yaml.safe_load((wf / "config/smoke.yaml").read_text())
    # the crushes by their tessellation's n_v: fig4's is cancelled, fig8's times out, fig5's completes
    cancelled, timed_out = (f"nv{faults[f]['n_v']}_" for f in ("fig4", "fig8"))
    beside = f"nv{smoke['fig5']['n_v']}_"
    target = ["fig4", "fig5", "fig8", "--until", "crush", "--configfile", "config/smoke.yaml", "faults.yaml"]  # targets first
    # every crush of this run gets a 1-minute SLURM time limit (sbatch -t 1)
    t0 = time.perf_counter()
    log = wf / "faults-run.log"
    cmd = [sys.executable, "-m", "snakemake", *target, "--workflow-profile", "profiles/slurm", *profile_resources(),
           *POLL, "--set-resources", "crush:runtime=1", "crush:mem_mb=2000"]
    with open(log, "w") as fh:
        proc = subprocess.Popen(cmd, cwd=wf, env=env_for(wf), stdout=fh, stderr=subprocess.STDOUT, text=True)
    try:
        run = _wait_for("the SLURM run ID", 120,
                        lambda: (m := re.search(r"SLURM run ID: (\S+)", log.read_text())) and m.group(1), proc, log)

        def running_victim():
            for jobid, state, comment in _squeue(run):
                if comment.startswith("rule_crush_") and cancelled in comment and state == "RUNNING":
                    return jobid
        victim = _wait_for("the fig4 crush to run", 300, running_victim, proc, log)
        time.sleep(3)  # inside the job: Snakemake's start-up and the crush
        subprocess.run(["scancel", victim], check=True)
        t_cancel = time.perf_counter() - t0
        rc = proc.wait(timeout=600)
    finally:
        if proc.poll() is None:  # Ctrl-C: Snakemake cancels its SLURM jobs
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    out = log.read_text()
    wall1 = time.perf_counter() - t0
    assert rc != 0, out[-4000:]
    jobs = {j[0]: j for j in sacct_jobs(run)}
    # each fault reported: the rule, the job's wildcards and SLURM job id, the SLURM state
    errors = out.split("Error in rule ")[1:]
    failed = {}
    for e in errors:
        m = re.search(r"SLURM-job '(\d+)' failed, SLURM status is: '(\w+)'", e)
        if m and e.startswith("crush:"):
            failed[m.group(1)] = (m.group(2), re.search(r"output: (\S+)", e).group(1))  # the job, by its output
    assert victim in failed and failed[victim][0] == "CANCELLED" and cancelled in failed[victim][1], (failed, out[-4000:])
    timeouts = [j for j, (state, wc) in failed.items() if state == "TIMEOUT" and timed_out in wc]
    assert len(timeouts) == 1 and len(failed) == 2, (failed, out[-4000:])
    assert jobs[victim][1] == "CANCELLED" and jobs[timeouts[0]][1] == "TIMEOUT"
    # the crush beside them completed and is kept
    done = [j for j in jobs.values() if j[2] == "crush" and beside in j[3]]
    assert len(done) == 1 and done[0][1] == "COMPLETED", jobs
    sc = f"_sc{float(faults['fig5']['sigma_c'][0]):g}_"
    assert len(list((wf / "results/crush").glob(f"*{beside}*/*{sc}*/run.summary.json"))) == 1

    # the rerun: the plan holds exactly the two failed crushes, and it recomputes them on the cluster
    rc, plan = smk_slurm(wf, "-n", *target)
    assert rc == 0 and job_stats(plan) == {"crush": 2, "total": 2}, plan[-3000:]
    planned = set(re.findall(r"wildcards: tess=(\S+?),", plan))
    assert len(planned) == 2 and {any(k in t for t in planned) for k in (cancelled, timed_out)} == {True}, planned
    t1 = time.perf_counter()
    rc, out2 = smk_slurm(wf, *target, log=wf / "faults-rerun.log")
    wall2 = time.perf_counter() - t1
    assert rc == 0, out2[-4000:]
    assert job_stats(out2) == {"crush": 2, "total": 2}, out2[-3000:]
    rerun = sacct_jobs(run_id(out2))
    assert sorted(j[1] for j in rerun) == ["COMPLETED", "COMPLETED"] and all(j[2] == "crush" for j in rerun)
    assert {any(k in j[3] for j in rerun) for k in (cancelled, timed_out)} == {True}
    assert all((wf / "results/crush" / t).is_dir() for t in planned)
    # nothing of the killed jobs runs on: no process holds their SLURM job ids
    left = [pid for pid in os.listdir("/proc") if pid.isdigit() and _job_of(pid) in (victim, timeouts[0])]
    assert not left, f"processes of the killed jobs still run: {left}"
    print(f"\nfaults: scancel of SLURM job {victim} at {t_cancel:.0f} s -> CANCELLED, SLURM job {timeouts[0]} -> TIMEOUT "
          f"(1-min limit); run ended after {wall1:.0f} s; rerun of exactly those 2 crushes: "
          f"{', '.join(f'{j[0]} {j[1]}' for j in rerun)} in {wall2:.0f} s")

"""workflow/rules/scheduler.smk: Snakemake's scheduler keeps one re-evaluation timer, a daemon."""
import runpy
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

REPO = Path(__file__).resolve().parents[1]
SMK = REPO / "workflow" / "rules" / "scheduler.smk"


def test_the_patch_replaces_snakemakes_timer():
    ns = runpy.run_path(str(SMK))  # plain Python: no Snakemake directive in it
    from snakemake.scheduling.job_scheduler import JobScheduler

    assert JobScheduler._schedule_reevalutation is ns["_one_reevaluation_timer"]


def test_one_pending_timer_at_a_time():
    one_timer = runpy.run_path(str(SMK))["_one_reevaluation_timer"]
    sched = SimpleNamespace(_open_jobs=threading.Semaphore(0))
    for _ in range(5):  # five passes before the timespan ends: one wake-up, not five
        one_timer(sched, 0.2)
    first = sched._bcm_reevaluation_timer
    assert first.daemon
    first.join(2.0)
    assert sched._open_jobs.acquire(blocking=False)
    assert not sched._open_jobs.acquire(blocking=False)
    one_timer(sched, 0.05)  # after it fired, the next pass starts a new one
    assert sched._bcm_reevaluation_timer is not first
    sched._bcm_reevaluation_timer.join(2.0)
    assert sched._open_jobs.acquire(blocking=False)


def test_snakemake_exits_without_waiting_for_the_timespan(tmp_path):
    """30 jobs under a one-hour rate-limiter timespan: with Snakemake's own timers (not daemon
    threads) the process would wait an hour at exit; with the patch it ends with its jobs."""
    (tmp_path / "Snakefile").write_text(
        f'include: "{SMK}"\n\n'
        "rule all:\n    input: expand('out/{i}.txt', i=range(30))\n\n"
        "rule one:\n    output: 'out/{i}.txt'\n    shell: 'echo {wildcards.i} > {output}'\n"
    )
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "snakemake", "-c2", "--max-jobs-per-timespan", "1000/1h", "-q"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    elapsed = time.perf_counter() - t0
    assert p.returncode == 0, p.stderr
    assert len(list((tmp_path / "out").glob("*.txt"))) == 30
    assert elapsed < 90, elapsed  # the timespan is 3600 s

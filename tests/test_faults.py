"""A long run survives faults: kill -9 of a crush job or of Snakemake itself, and a damaged
between-workflow cache entry (workflow/rules/cache_check.smk).

One temporary copy of the project (like tests/test_workflow.py: Snakefile, workflow/, config/,
profiles/, bcm/) and a subset of the smoke config: the six crushes of a two-sample Fig 6 (two
disks x mu_s in {0, 0.5, 1}: target `fig6 --until crush`), with a finer load step so that a
crush computes for 0.3-2.5 s and a kill can land inside it. A clean run gives the reference; each
fault test then starts from empty results/ and .snakemake/ and its own cache directory (holding
the clean run's tessellations, so only crushes run) and must end with the reference's numbers.
"""
import base64
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import snakemake  # noqa: F401  (a declared test dependency: without it, fail at collection, not skip)
from conftest import copy_project

REPO = Path(__file__).resolve().parents[1]
OVERLAY = "fig6: {samples: 2, crush: {load_step: 0.002}}\n"
TARGET = ["fig6", "--until", "crush", "--configfile", "config/smoke.yaml", "faults.yaml"]
N_CRUSHES = 2 * 3
OUTPUTS = ("summary.json", "series.parquet", "network.parquet", "bonds.parquet")
TO_CACHE = "will be written to global between-workflow cache"
STORED = re.compile(r"Moving output file (results/crush/\S+?)/run\.summary\.json to cache\.")
ENTRY = re.compile(r"^[0-9a-f]{64}[._]")


def env(wf, cache):
    e = dict(os.environ, SNAKEMAKE_OUTPUT_CACHE=str(cache))
    if (wf / ".cache" / "numba").is_dir():
        e["NUMBA_CACHE_DIR"] = str(wf / ".cache" / "numba")
    return e


def smk(wf, cache, *args, check=True):
    p = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=wf, env=env(wf, cache),
                       capture_output=True, text=True)
    out = p.stdout + p.stderr
    if check and p.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed ({p.returncode}):\n{out[-4000:]}")
    return p.returncode, out


def run(wf, cache, check=True):
    """snakemake -c2 on the target -> (returncode, output, runs whose crush computed and stored)."""
    rc, out = smk(wf, cache, "-c2", *TARGET, check=check)
    return rc, out, set(STORED.findall(out))


def plan(wf, cache):
    """Dry run -> (runs whose crush job would run, those of them that would compute, output)."""
    _, out = smk(wf, cache, "-n", "-c2", *TARGET)
    jobs = set(re.findall(r"output: (results/crush/\S+?)/run\.summary\.json", out))
    compute = set(re.findall(rf"Output file (results/crush/\S+?)/run\.summary\.json {TO_CACHE}", out))
    return jobs, compute, out


def numbers(path):
    """A run summary without its timings (wall, CPU, solver time): the crush is deterministic."""
    s = json.loads(Path(path).read_text())
    return {k: v for k, v in s.items() if not k.endswith("_time")}


def sha1(path):
    return hashlib.sha1(str(path).encode()).hexdigest()


class Copy(type(Path())):
    """The project copy's directory; the fixture adds its runs, reference numbers, the clean
    run's cache and its entry (hash) of each run."""


@pytest.fixture(scope="module")
def wf(tmp_path_factory):
    wf = Copy(os.path.realpath(tmp_path_factory.mktemp("faults")))
    copy_project(wf)
    (wf / "faults.yaml").write_text(OVERLAY)
    # With NUMBA_CACHE_DIR set, Numba files its cache under a hash of the source directory's
    # path, so a copy of bcm/ would compile everything again (a minute on 2 cores). Give the
    # copy the project's compiled functions: Numba stamps them with the source's content hash,
    # so a stale one is simply recompiled.
    if os.environ.get("NUMBA_CACHE_DIR"):
        dst = wf / ".cache" / "numba"
        dst.mkdir(parents=True)
        src = Path(os.environ["NUMBA_CACHE_DIR"]) / f"bcm_{sha1(REPO / 'bcm')}"
        if src.is_dir():
            shutil.copytree(src, dst / f"bcm_{sha1(wf / 'bcm')}")
    wf.clean = wf / "caches" / "clean"
    wf.clean.mkdir(parents=True)
    t0 = time.perf_counter()
    _, _, stored = run(wf, wf.clean)
    print(f"clean run: {time.perf_counter() - t0:.1f} s")
    assert len(stored) == N_CRUSHES
    wf.runs = sorted(stored)
    wf.reference = {r: numbers(wf / f"{r}/run.summary.json") for r in wf.runs}
    wf.entry = {r: Path(os.path.realpath(wf / f"{r}/run.summary.json")).name.split(".")[0] for r in wf.runs}
    return wf


def fresh(wf, name, entries=lambda n: re.fullmatch(r"[0-9a-f]{64}\.parquet", n)):
    """Empty results/ and .snakemake/, and a new cache directory holding the clean run's
    entries that ``entries`` selects (by default its tessellations)."""
    for d in ("results", ".snakemake"):
        shutil.rmtree(wf / d, ignore_errors=True)
    cache = wf / "caches" / name
    cache.mkdir()
    for f in wf.clean.iterdir():
        if f.is_file() and entries(f.name):
            shutil.copy2(f, cache / f.name)
    return cache


def finished(wf):
    """Runs whose four outputs are all there."""
    return {r for r in wf.runs if all((wf / f"{r}/run.{o}").exists() for o in OUTPUTS)}


def marked_incomplete(wf):
    """Runs with an output Snakemake marked incomplete (.snakemake/incomplete/<base64 of path>)."""
    d = wf / ".snakemake" / "incomplete"
    names = {p.name for p in d.rglob("*")} if d.is_dir() else set()
    return {r for r in wf.runs
            if any(base64.urlsafe_b64encode(f"{r}/run.{o}".encode()).decode() in names for o in OUTPUTS)}


def crush_processes(wf):
    """{pid: run} of the running crush.py processes of this copy (cwd = wf; run None until the
    script has opened its log)."""
    procs = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().split(b"\0")
            if not (len(cmd) > 1 and os.path.basename(cmd[0]).startswith(b"python")
                    and cmd[1].endswith(b".crush.py") and os.readlink(d / "cwd") == str(wf)):
                continue
            run_ = None
            for fd in (d / "fd").iterdir():
                target = os.readlink(fd)
                if target.startswith(f"{wf}/results/logs/crush/") and target.endswith(".log"):
                    run_ = "results/crush/" + target[len(f"{wf}/results/logs/crush/"):-len(".log")]
            procs[int(d.name)] = run_
        except OSError:  # gone meanwhile
            continue
    return procs


def computing(wf, procs):
    """(pid, run) of a crush that is inside its load steps: its log has a step line, no status."""
    for pid, r in procs.items():
        if r is None:
            continue
        log = wf / f"results/logs/crush/{r.removeprefix('results/crush/')}.log"
        text = log.read_text() if log.exists() else ""
        if "step" in text and "status=" not in text:
            return pid, r
    return None


def start(wf, cache):
    """snakemake -c2 on the target in the background, in its own process group."""
    log = open(wf / f"run-{time.monotonic_ns()}.log", "w+")
    p = subprocess.Popen([sys.executable, "-m", "snakemake", "-c2", *TARGET], cwd=wf,
                         env=env(wf, cache), stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    p.log = log
    return p


def output_of(p):
    p.log.seek(0)
    return p.log.read()


def wait_for_a_computing_crush(wf, p, timeout=240):
    """Wait until at least one crush has finished (outputs stored, not marked incomplete) and
    another one is computing."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        assert p.poll() is None, f"snakemake ended before the kill:\n{output_of(p)[-3000:]}"
        if (finished(wf) - marked_incomplete(wf)) and (hit := computing(wf, crush_processes(wf))):
            return hit
        time.sleep(0.05)
    raise AssertionError(f"no crush computing within {timeout} s:\n{output_of(p)[-3000:]}")


@pytest.fixture
def background():
    """Started snakemake processes; any still running at the end is killed (its group, by id)."""
    procs = []
    yield procs
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
        p.log.close()


def assert_no_truncated_output(wf):
    """Every file under a final output name in results/crush is whole (the scripts write a
    temporary sibling and rename it)."""
    for f in (wf / "results" / "crush").rglob("run.*"):
        if f.name.endswith(".json"):
            json.loads(f.read_text())
        else:
            pq.read_metadata(f)


def assert_reference(wf):
    for r in wf.runs:
        assert numbers(wf / f"{r}/run.summary.json") == wf.reference[r], r


def test_kill_9_of_a_crush_job_recomputes_only_it_and_the_unstarted(wf, background):
    """kill -9 of one crush's Python process inside its load steps, after another finished."""
    t0 = time.perf_counter()
    cache = fresh(wf, "kill-job")
    p = start(wf, cache)
    background.append(p)
    while True:
        pid, killed = wait_for_a_computing_crush(wf, p)
        try:
            os.kill(pid, signal.SIGKILL)
            break
        except ProcessLookupError:  # it ended between the look and the kill: take the next one
            continue
    assert p.wait(timeout=240) != 0  # the failed job stops the run (keep-going: false) ...
    out = output_of(p)
    assert "died with <Signals.SIGKILL: 9>" in out and "Exiting because a job execution failed" in out
    # ... after the crush that was running beside it finished and was stored
    done = finished(wf)
    assert done and killed not in done and len(done) < N_CRUSHES
    assert done == set(STORED.findall(out))
    # Snakemake deleted the killed job's outputs and its incomplete marks; nothing under a final
    # name is left of it (at most a hidden temporary file of an interrupted write)
    assert not any(os.path.lexists(wf / f"{killed}/run.{o}") for o in OUTPUTS)
    assert all(f.name.startswith(".") for f in (wf / killed).glob("*"))
    assert not marked_incomplete(wf)
    assert_no_truncated_output(wf)
    # the next plain run resumes: exactly the killed crush and the ones not started
    _, out, recomputed = run(wf, cache)
    assert recomputed == set(wf.runs) - done and killed in recomputed
    assert_reference(wf)
    print(f"killed {killed}; {len(done)} finished kept, {len(recomputed)} run again; "
          f"{time.perf_counter() - t0:.1f} s")


def test_kill_9_of_snakemake_resumes_only_the_unfinished_crushes(wf, background):
    """kill -9 of Snakemake's process group while a crush computes, after another finished."""
    t0 = time.perf_counter()
    cache = fresh(wf, "kill-snakemake")
    p = start(wf, cache)
    background.append(p)
    wait_for_a_computing_crush(wf, p)
    os.killpg(p.pid, signal.SIGKILL)  # Snakemake and its jobs, as a kill of the whole session does
    assert p.wait(timeout=60) == -signal.SIGKILL
    t_end = time.monotonic() + 10
    while crush_processes(wf) and time.monotonic() < t_end:
        time.sleep(0.1)
    assert not crush_processes(wf)
    in_flight = marked_incomplete(wf)
    done = finished(wf) - in_flight
    assert done and in_flight
    # the finished crushes are in the cache (results/ links to it); what the killed jobs left
    # under final names is whole, and marked incomplete, so it is never taken as a result
    for r in done:
        assert os.path.realpath(wf / f"{r}/run.summary.json").startswith(f"{cache}/")
    assert_no_truncated_output(wf)
    todo, compute, _ = plan(wf, cache)
    assert todo == set(wf.runs) - done and in_flight <= todo
    # a job killed after its outputs went into the cache is taken from there, not recomputed
    assert 0 < len(compute) <= len(todo) < N_CRUSHES
    # The plain rerun: the incomplete files do not stop it (profiles/default: rerun-incomplete).
    # The lock the killed Snakemake left does (it holds no process id, so no run can tell it is
    # stale): `snakemake --unlock` first, as its message says.
    rc, out, recomputed = run(wf, cache, check=False)
    assert "IncompleteFilesException" not in out
    if rc != 0:
        assert "LockException" in out and not recomputed, out[-3000:]
        smk(wf, cache, "--unlock", *TARGET)
        _, out, recomputed = run(wf, cache)
    assert recomputed == compute
    assert not marked_incomplete(wf)
    assert_reference(wf)
    print(f"{len(done)} finished kept, {len(in_flight)} in flight, {len(todo)} run again; lock left: "
          f"{rc != 0}; {time.perf_counter() - t0:.1f} s")


def test_truncated_and_overwritten_cache_entries_are_recomputed(wf):
    """A workflow reading a shared cache (here with no results/ yet, so every crush would come
    from it) in which one entry was truncated and another overwritten with garbage."""
    t0 = time.perf_counter()
    cache = fresh(wf, "damaged", entries=lambda n: ENTRY.match(n))  # all of the clean run's cache
    truncated, overwritten = wf.runs[1], wf.runs[4]
    a = cache / f"{wf.entry[truncated]}.series.parquet"
    b = cache / f"{wf.entry[overwritten]}.summary.json"
    with open(a, "r+b") as f:
        f.truncate(a.stat().st_size // 2)
    b.write_bytes(os.urandom(b.stat().st_size))
    _, out, recomputed = run(wf, cache)
    for f in (a, b):
        assert re.search(rf"Cache check: {re.escape(str(f))} is damaged: .+; its entry \(4 file\(s\)\) is "
                         r"moved into quarantine/ and the job is recomputed\.", out), out[-3000:]
    assert out.count("Cache check:") == 2
    assert recomputed == {truncated, overwritten}  # exactly those two crushes ...
    # ... the other four crush jobs (no results/ yet) took their entries from the cache
    assert len(re.findall(r"^(?:local)?rule crush:$", out, re.M)) == N_CRUSHES
    assert_reference(wf)
    assert {f.name for f in (cache / "quarantine").iterdir()} == {
        f"{wf.entry[r]}.{o}" for r in (truncated, overwritten) for o in OUTPUTS}
    pq.read_metadata(a)  # the recomputed entries are whole
    json.loads(b.read_text())
    print(f"{time.perf_counter() - t0:.1f} s")


def load_cache_check():
    g = {"workflow": types.SimpleNamespace(is_main_process=False)}  # define, do not run
    exec(compile((REPO / "workflow/rules/cache_check.smk").read_text(), "cache_check.smk", "exec"), g)
    g["_cc_logger"] = types.SimpleNamespace(warnings=[], debug=lambda m: None)
    g["_cc_logger"].warning = g["_cc_logger"].warnings.append
    return g


def test_cache_check_opens_each_file_once_and_a_changed_one_again(tmp_path):
    g = load_cache_check()
    opened = []
    problem = g["cache_entry_problem"]
    g["cache_entry_problem"] = lambda p: opened.append(os.path.basename(p)) or problem(p)
    h = [hashlib.sha256(str(i).encode()).hexdigest() for i in range(4)]
    for x in h:
        pq.write_table(pa.table({"x": [1.0, 2.0]}), tmp_path / f"{x}.series.parquet")
        (tmp_path / f"{x}.summary.json").write_text('{"sigma_p": 1.0}\n')
    (tmp_path / f"{h[3]}.parquet").write_bytes(b"PAR1" + b"\0" * 40 + b"PAR1")  # magic, no footer
    (tmp_path / "unrelated.txt").write_text("not an entry")
    stale = tmp_path / "tmpabcd1234"
    stale.mkdir()
    os.utime(stale, (time.time() - 2 * 86400,) * 2)
    (tmp_path / "tmpfresh").mkdir()  # a store in progress: left alone
    assert g["check_output_cache"](str(tmp_path)) == [f"{h[3]}.parquet"]
    assert len(opened) == 9 and "unrelated.txt" not in opened
    assert not (tmp_path / f"{h[3]}.series.parquet").exists()  # the whole entry moved aside
    assert {p.name for p in (tmp_path / "quarantine").iterdir()} == {
        f"{h[3]}.series.parquet", f"{h[3]}.summary.json", f"{h[3]}.parquet", "tmpabcd1234"}
    assert (tmp_path / "tmpfresh").is_dir()
    assert len(g["_cc_logger"].warnings) == 2
    # the second pass opens nothing ...
    opened.clear()
    assert g["check_output_cache"](str(tmp_path)) == [] and opened == []
    # ... until a file changes, even with its size and mtime put back (its ctime moves)
    f = tmp_path / f"{h[0]}.summary.json"
    st = f.stat()
    f.write_text('{"sigma_p": 2.')
    f.write_text(f.read_text().ljust(st.st_size))
    os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert f.stat().st_size == st.st_size and f.stat().st_mtime_ns == st.st_mtime_ns
    assert g["check_output_cache"](str(tmp_path)) == [f.name] and opened == [f.name]
    # an unreadable index is ignored: everything is checked again
    (tmp_path / g["CACHE_CHECK_INDEX"]).write_text("{garbage")
    opened.clear()
    g["check_output_cache"](str(tmp_path))
    assert len(opened) == 4

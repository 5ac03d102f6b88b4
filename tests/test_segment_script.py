"""workflow/segment.sh: one logged segment of a long run, checked with a stand-in `snakemake`."""
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

FAKE_SNAKEMAKE = """#!/usr/bin/env bash
echo "args: $*"
echo "Finished jobid: 1 (Rule: tessellate)"
if [ -n "${FAKE_SLEEP:-}" ]; then
  # a long job: on SIGTERM finish the one in flight (unless told to ignore it) and exit 1
  [ -n "${FAKE_IGNORE_TERM:-}" ] && trap '' TERM || trap 'echo "Finished jobid: 3 (Rule: crush)"; exit 1' TERM
  # a running job that ignores SIGTERM too, as a crush in flight may
  bash -c "trap '' TERM; for _ in $(seq 600); do sleep 0.1; done" &
  echo $! > "$FAKE_SLEEP.job"
  touch "$FAKE_SLEEP"
  for _ in $(seq 600); do sleep 0.1; done
fi
echo "Finished jobid: 2 (Rule: crush)"
exit "${FAKE_RC:-0}"
"""


@pytest.fixture
def tree(tmp_path):
    """A git tree holding segment.sh, and a PATH whose `snakemake` only echoes."""
    work = tmp_path / "tree"
    (work / "workflow").mkdir(parents=True)
    shutil.copy(ROOT / "workflow" / "segment.sh", work / "workflow" / "segment.sh")
    env = dict(os.environ, GIT_AUTHOR_NAME="t", GIT_AUTHOR_EMAIL="t@t", GIT_COMMITTER_NAME="t",
               GIT_COMMITTER_EMAIL="t@t")
    for cmd in (["init", "-q"], ["add", "."], ["commit", "-qm", "tree"]):
        subprocess.run(["git", *cmd], cwd=work, check=True, env=env)
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "snakemake").write_text(FAKE_SNAKEMAKE)
    (bin_dir / "snakemake").chmod(0o755)
    env["PATH"] = f"{bin_dir}:{env['PATH']}"
    env["SNAKEMAKE_OUTPUT_CACHE"] = str(tmp_path / "cache" / "snakemake")
    env.pop("BCM_SEGMENTS", None)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=work, env=env,
                            capture_output=True, text=True, check=True).stdout.strip()
    return work, env, commit


def running(pid):
    """Whether process ``pid`` exists and is not a zombie (Linux /proc)."""
    try:
        return "State:\tZ" not in Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False


def _segment(work, env, *args, rc=0):
    env = dict(env, FAKE_RC=str(rc))
    return subprocess.run(["bash", str(work / "workflow" / "segment.sh"), *args], cwd=work,
                          env=env, capture_output=True, text=True, timeout=60)


def test_script_parses():
    subprocess.run(["bash", "-n", str(ROOT / "workflow" / "segment.sh")], check=True)


def test_each_segment_appends_one_line(tree):
    work, env, commit = tree
    segments = Path(env["SNAKEMAKE_OUTPUT_CACHE"]).parent / "segments.tsv"
    first = _segment(work, env, "levers", "fig4")
    assert first.returncode == 0, first.stderr
    second = _segment(work, env, "fig9", rc=3)
    assert second.returncode == 3, second.stderr
    lines = segments.read_text().splitlines()
    assert lines[0].split("\t") == ["commit", "start", "end", "wall_s", "rc", "jobs_finished",
                                    "args"]
    assert len(lines) == 3
    row1, row2 = (line.split("\t") for line in lines[1:])
    assert row1[0] == commit and row1[4:] == ["0", "2", "levers fig4"]
    assert row2[0] == commit and row2[4:] == ["3", "2", "fig9"]
    assert int(row1[3]) >= 0
    logs = sorted(segments.parent.glob("segment_*.log"))
    assert logs and "args: -c2 fig9" in logs[-1].read_text()


def test_a_dirty_tree_is_marked(tree):
    work, env, commit = tree
    (work / "workflow" / "segment.sh").write_text(
        (work / "workflow" / "segment.sh").read_text() + "\n# edited\n")
    assert _segment(work, env, "all").returncode == 0
    segments = Path(env["SNAKEMAKE_OUTPUT_CACHE"]).parent / "segments.tsv"
    assert segments.read_text().splitlines()[1].split("\t")[0] == f"{commit}+dirty"


def test_no_cache_named_is_an_early_error(tree):
    work, env, _ = tree
    env = {k: v for k, v in env.items() if k != "SNAKEMAKE_OUTPUT_CACHE"}
    out = _segment(work, env, "all")
    assert out.returncode != 0
    assert "SNAKEMAKE_OUTPUT_CACHE" in out.stderr
    assert "args:" not in out.stdout


@pytest.mark.parametrize("ignore_term, rc, jobs", [(False, "1", "2"), (True, "137", "1")])
def test_a_stopped_segment_still_writes_its_line(tree, tmp_path, ignore_term, rc, jobs):
    """SIGTERM to segment.sh: Snakemake gets it, finishes what it can and exits; the line is
    written with its exit code and the signal. A Snakemake that ignores SIGTERM is killed
    after the grace period (1 s here), and the line is still written."""
    import signal
    import time

    work, env, commit = tree
    started = tmp_path / "started"
    env = dict(env, FAKE_SLEEP=str(started), BCM_STOP_GRACE="1")
    if ignore_term:
        env["FAKE_IGNORE_TERM"] = "1"
    proc = subprocess.Popen(["bash", str(work / "workflow" / "segment.sh"), "fig9"], cwd=work, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while not started.exists():
        assert time.monotonic() < deadline and proc.poll() is None, "the stand-in never started"
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=30)
    assert str(proc.returncode) == rc
    segments = Path(env["SNAKEMAKE_OUTPUT_CACHE"]).parent / "segments.tsv"
    row = segments.read_text().splitlines()[1].split("\t")
    assert row[0] == commit and row[4:] == [rc, jobs, "fig9 (stopped by SIGTERM)"]
    if ignore_term:  # killed after the grace period: its running job went with it
        job = int(Path(f"{started}.job").read_text())
        deadline = time.monotonic() + 5
        while running(job):
            assert time.monotonic() < deadline, "the job of a killed Snakemake is still running"
            time.sleep(0.05)

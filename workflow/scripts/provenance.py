"""Snakemake script: results/run_provenance.md, where the committed figures come from.

The tree that built them (its commit, and whether it was clean), the machine, the versions that
enter every crush's cache key, each segment of the run as workflow/segment.sh logged it
(``snakemake.params.segments``: commit, start, end, wall_s, rc, jobs_finished, args; tab-separated)
with a check that the segment's commit holds the same engine files as this tree (``git diff``:
a segment on another engine would have computed other crushes), and the CPU hours per figure
(results/tables/run_cost.csv) plus the lever-validation crushes that no figure uses.
"""
import os
import platform
import subprocess

import pandas as pd


def git(*args):
    out = subprocess.run(["git", *args], capture_output=True, text=True)
    return out.stdout.strip() if out.returncode == 0 else None


def same_engine(commit):
    """'yes', 'no: <files>' or 'unknown (...)' for a segment's commit against this tree."""
    sha = commit.split("+")[0]
    if git("cat-file", "-e", f"{sha}^{{commit}}") is None:
        return f"unknown (commit {sha} not in this repository)"
    changed = git("diff", "--name-only", sha, "--", *snakemake.params.engine)
    if changed is None:
        return "unknown (git diff failed)"
    note = "; the segment's tree had uncommitted changes" if commit.endswith("+dirty") else ""
    return ("yes" if not changed else "no: " + ", ".join(changed.split())) + note


def machine():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    mem = ""
    try:
        with open("/proc/meminfo") as f:
            kb = int(next(line.split()[1] for line in f if line.startswith("MemTotal")))
        mem = f", {kb / 2**20:.0f} GiB"
    except (OSError, StopIteration, ValueError):
        pass
    return f"{os.cpu_count()} cores ({cpu}){mem}, {platform.system()} {platform.release()}"


head = git("rev-parse", "--short", "HEAD") or "unknown"
dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
cost = pd.read_csv(snakemake.input.run_cost)
fig_runs = set()
for p in snakemake.input.figures:
    fig_runs |= set(pd.read_parquet(p, columns=["run"]).run)
lever_parts = [pd.read_parquet(p, columns=["run", "cpu_time", "wall_time"]) for p in snakemake.input.levers]
lever = (pd.concat(lever_parts, ignore_index=True).drop_duplicates("run") if lever_parts
         else pd.DataFrame(columns=["run", "cpu_time", "wall_time"]))
lever_only = lever[~lever.run.isin(fig_runs)]

lines = [
    "# Provenance of the paper's figures",
    "",
    "`results/figures/fig*.{png,pdf}`, `results/tables/fig*.csv`, `results/summary.md`, "
    "`results/run_cost.md`, `results/levers.md` and `results/tables/lever_*.csv`.",
    "",
    "| | |",
    "|---|---|",
    f"| built at commit | {head}{' (with uncommitted changes)' if dirty else ''} |",
    "| config | `config/config.yaml` at that commit |",
    f"| machine | {machine()} |",
    "| versions (in every crush's cache key) | "
    + ", ".join(f"{k} {v}" for k, v in snakemake.params.versions.items()) + " |",
    f"| cache | `{snakemake.params.cache or '(none named)'}`, outside the work tree |",
    "",
    "## Segments",
    "",
]
seg_path = snakemake.params.segments
if seg_path and os.path.exists(seg_path):
    seg = pd.read_csv(seg_path, sep="\t", dtype={"commit": str, "rc": str, "args": str})
    lines += [
        "Each segment is `SNAKEMAKE_OUTPUT_CACHE=... workflow/segment.sh ARGS` (`snakemake -c2 ARGS`), "
        f"logged in `{seg_path}`. A stopped segment loses only its running jobs: the finished "
        "crushes are in the cache, and the next segment takes them from it.",
        "",
        "| # | commit | engine as this tree's | start (UTC) | end (UTC) | wall (h) | exit | jobs finished | arguments |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(seg.itertuples(), 1):
        lines.append(f"| {i} | {r.commit} | {same_engine(r.commit)} | {r.start} | {r.end} | {r.wall_s / 3600:.2f} | "
                     f"{r.rc} | {r.jobs_finished} | {r.args} |")
    lines += ["", f"In all: {len(seg)} segments, {seg.wall_s.sum() / 3600:.2f} h of wall time."]
else:
    lines += [f"No segment log at `{seg_path or '(BCM_SEGMENTS and SNAKEMAKE_OUTPUT_CACHE unset)'}`: "
              "the run was not made with workflow/segment.sh."]

lines += [
    "",
    "## CPU hours per figure",
    "",
    "The crush processes' CPU time (results/run_cost.md; a crush shared by several figures is "
    "counted under the first), and the lever validation's crushes that no figure uses.",
    "",
    "| figure | crushes | CPU h |",
    "|---|---|---|",
]
for r in cost.itertuples():
    lines.append(f"| {r.figure} | {r.crushes} | {r.process_cpu_hours:.2f} |")
lv_h = float(lever_only.cpu_time.sum()) / 3600
lines.append(f"| lever validation, crushes of no figure | {len(lever_only)} | {lv_h:.2f} |")
lines += [f"| all | {int(cost.crushes.sum()) + len(lever_only)} | {cost.process_cpu_hours.sum() + lv_h:.2f} |", ""]
with open(snakemake.output[0] + ".tmp", "w") as f:
    f.write("\n".join(lines))
os.replace(snakemake.output[0] + ".tmp", snakemake.output[0])

"""Snakemake script: what the crushes of this config cost, per figure (results/run_cost.md).

Reads the per-figure aggregates (one row per run, with the run's own wall_time, total_sweeps and
n_steps from its summary) and writes results/tables/run_cost.csv and results/run_cost.md:
crushes, CPU time, share of the total, median and longest crush, cells, sweeps per step, the runs
with a step that stopped at the sweep cap (max_sweeps) before the peak, the largest overlap of an
unbonded contact (a time-step check), and the fitted cost exponent (wall ∝ n_cells^a over the runs that failed). A run used by several figures
is counted once, under the first figure that uses it. The wall times are those of the runs'
original computation (a cache hit carries the time its result took to compute), measured inside
the crush loop: Python start-up and Numba loading (a few seconds per job) are not included.
"""
import os

import numpy as np
import pandas as pd

COLS = ["run", "wall_time", "total_sweeps", "n_steps", "n_cells", "status", "nonconverged_steps_to_peak",
        "max_overlap_over_d0"]
parts = []
for path in snakemake.input.data:
    fig = os.path.basename(path).split(".")[0]
    df = pd.read_parquet(path)
    parts.append(df.reindex(columns=COLS).assign(figure=fig))  # runs from before the overlap record: NaN
runs = pd.concat(parts, ignore_index=True).drop_duplicates("run", keep="first")
total = float(runs.wall_time.sum())
rows = []
for fig, g in runs.groupby("figure", sort=False):
    rows.append(dict(
        figure=fig, crushes=len(g), failed=int((g.status == "failed").sum()),
        cpu_hours=g.wall_time.sum() / 3600.0, share=g.wall_time.sum() / total if total > 0 else np.nan,
        median_crush_s=float(g.wall_time.median()), longest_crush_s=float(g.wall_time.max()),
        cells_min=int(g.n_cells.min()), cells_max=int(g.n_cells.max()),
        sweeps_per_step=float(g.total_sweeps.sum() / max(g.n_steps.sum(), 1)),
        runs_nonconverged_before_peak=int((g.nonconverged_steps_to_peak > 0).sum()),
        most_nonconverged_steps_before_peak=int(g.nonconverged_steps_to_peak.max()),
        largest_overlap_over_d0=float(g.max_overlap_over_d0.max()),
    ))
table = pd.DataFrame(rows)
failed = runs[(runs.status == "failed") & (runs.wall_time > 0)]
if failed.n_cells.nunique() >= 2:
    a, logc = np.polyfit(np.log(failed.n_cells), np.log(failed.wall_time), 1)
    fit = f"wall ∝ n_cells^{a:.2f} (least squares in log–log over the {len(failed)} runs that failed)"
else:
    fit = "too few distinct sizes among the failed runs for a cost exponent"
table.to_csv(snakemake.output.table, index=False, float_format="%.6g")
lines = [
    "# What the crushes cost",
    "",
    f"{len(runs)} crushes, {total / 3600.0:.3g} CPU hours in all (the sum of the runs' own wall times; "
    f"on c cores the run takes at least that divided by c: {total / 7200.0:.3g} h on 2). {fit}.",
    "",
    "| figure | crushes | failed | CPU h | share | median crush (s) | longest crush (s) | cells | sweeps/step "
    "| runs with a step at the sweep cap before the peak (most steps in one run) | largest overlap / d0 |",
    "|---|---|---|---|---|---|---|---|---|---|---|",
]
for r in table.itertuples():
    lines.append(
        f"| {r.figure} | {r.crushes} | {r.failed} | {r.cpu_hours:.3g} | {100 * r.share:.0f} % | "
        f"{r.median_crush_s:.1f} | {r.longest_crush_s:.1f} | {r.cells_min}–{r.cells_max} | {r.sweeps_per_step:.0f} "
        f"| {r.runs_nonconverged_before_peak} ({r.most_nonconverged_steps_before_peak}) | {r.largest_overlap_over_d0:.2g} |"
    )
lines += ["", "A run shared by several figures is counted under the first. Wall times are measured inside the "
          "crush loop (no Python start-up or Numba loading) and are those of the original computation, "
          "also for results taken from the cache.", ""]
with open(snakemake.output.report, "w") as f:
    f.write("\n".join(lines))
with open(snakemake.log[0], "w") as log:
    print(f"{len(runs)} crushes, {total / 3600.0:.3f} CPU h; {fit}", file=log)

"""Snakemake script: what the crushes of this config cost, per figure (results/run_cost.md).

Reads the per-figure aggregates (one row per run, with the run's own wall_time, total_sweeps and
n_steps from its summary) and writes results/tables/run_cost.csv and results/run_cost.md:
crushes, wall time and CPU time (``cpu_time``: what the crush process used, so it leaves out
any wait for a core; NaN for runs from before that record), share of the total wall time, median and longest crush, cells, sweeps per step, the runs
with a step that stopped at the sweep cap (max_sweeps) before the peak, the largest overlap of an
unbonded contact (a time-step check), and the fitted cost exponent (wall ∝ n_cells^a over the runs that failed, bcm.plan.CostModel). A run used by several figures
is counted once, under the first figure that uses it. The wall times are those of the runs'
original computation (a cache hit carries the time its result took to compute), measured inside
the crush loop: Python start-up and Numba loading (a few seconds per job) are not included.

Where the time goes (from each run's series, whose per-step ``wall_time`` sums to the run's
``solve_time``): every load step is put in one phase, in this order of precedence
* after the peak: steps after ``peak_step``;
* damage before the peak: a bond is already broken (``broken > 0``);
* near the peak, intact: σ_F >= 0.9 σp;
* loading: the rest (σ_F < 0.9 σp, no bond broken).
For a run that did not fail, the "peak" is the largest σ_F it reached, usually its last steps.
``wall_time - solve_time`` ("outside the steps") is the crush loop's own work between the solves:
stresses, overlap and energy of each step, snapshots, the post-peak checkpoints and the steps
that a rewind threw away (loading the tessellation, the limit analysis and writing the files lie
outside ``wall_time`` altogether). Across the phases it also gives the share of the steps with
σ_F within 1 % of σp and of the steps that stopped at the sweep cap (max_sweeps) without
converging. And what the same crushes would take on c cores, from each run's CPU time (its wall
time if it predates the ``cpu_time`` record; no Snakemake overhead, tessellations not counted):
started in the workflow's order (highest ``snakemake.params.priority``, the estimated cost, first:
what Snakemake does once every crush is ready), longest first (the measured times known in
advance), and in random orders (what Snakemake did without priorities), against the lower bound
max(total / c, longest crush).
"""
import os
import sys

import numpy as np
import pandas as pd

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(snakemake.input.plan))))
from bcm.plan import CostModel  # noqa: E402

COLS = ["run", "wall_time", "total_sweeps", "n_steps", "n_cells", "status", "nonconverged_steps_to_peak",
        "max_overlap_over_d0", "peak_step", "sigma_p", "cpu_time"]
parts = []
for path in snakemake.input.data:
    fig = os.path.basename(path).split(".")[0]
    df = pd.read_parquet(path)
    parts.append(df.reindex(columns=COLS).assign(figure=fig))  # runs from before the overlap record: NaN
runs = pd.concat(parts, ignore_index=True).drop_duplicates("run", keep="first")
total = float(runs.wall_time.sum())

PHASES = ["loading", "near_peak_intact", "damage_to_peak", "after_peak"]
series_of = {os.path.relpath(os.path.dirname(p), "results/crush"): p for p in snakemake.input.series}
missing = sorted(set(runs.run) - set(series_of))
if missing:
    raise SystemExit(f"run_cost: no series for {len(missing)} runs, e.g. {missing[0]!r}")


def phase_costs(run, peak_step, sigma_p):
    """(wall s, sweeps, steps) per phase of one run, in PHASES order; then the wall s of the steps that
    stopped at the sweep cap (max_sweeps, not the post-peak cap) and of those within 1 % of σp."""
    d = pd.read_parquet(series_of[run], columns=["step", "sigma_F", "broken", "sweeps", "wall_time", "converged", "capped"])
    after = d.step.to_numpy() > peak_step
    damage = ~after & (d.broken.to_numpy() > 0)
    near = ~after & ~damage & (d.sigma_F.to_numpy() >= 0.9 * sigma_p)
    loading = ~after & ~damage & ~near
    out = []
    for m in (loading, near, damage, after):
        out += [float(d.wall_time.to_numpy()[m].sum()), float(d.sweeps.to_numpy()[m].sum()), int(m.sum())]
    at_cap = ~d.converged.to_numpy() & ~d.capped.to_numpy()
    top = d.sigma_F.to_numpy() >= 0.99 * sigma_p
    return out + [float(d.wall_time.to_numpy()[at_cap].sum()), float(d.wall_time.to_numpy()[top].sum())]


cols = [f"{k}_{p}" for p in PHASES for k in ("wall", "sweeps", "steps")] + ["wall_at_sweep_cap", "wall_within_1pct"]
costs = pd.DataFrame([phase_costs(r.run, r.peak_step, r.sigma_p) for r in runs.itertuples()], columns=cols,
                     index=runs.index)
runs = pd.concat([runs, costs], axis=1)
runs["wall_outside"] = (runs.wall_time - runs[[f"wall_{p}" for p in PHASES]].sum(axis=1)).clip(lower=0.0)


def list_schedule(times, cores):
    """Makespan (s) of independent jobs started in the given order, each on the first free core."""
    load = np.zeros(cores)
    for t in times:
        load[np.argmin(load)] += t
    return float(load.max())


def longest_first(times, cores):
    """Makespan (s) of a longest-first schedule of independent jobs on ``cores`` cores."""
    return list_schedule(sorted(times, reverse=True), cores)


def fmt_hours(h):
    return f"{h:.3g}" if np.isfinite(h) else "–"


rows = []
for fig, g in runs.groupby("figure", sort=False):
    g_wall = g.wall_time.sum()

    def frac(col):  # share of this figure's wall time
        return g[col].sum() / g_wall if g_wall > 0 else np.nan

    rows.append(dict(
        figure=fig, crushes=len(g), failed=int((g.status == "failed").sum()),
        wall_hours=g.wall_time.sum() / 3600.0, share=g.wall_time.sum() / total if total > 0 else np.nan,
        process_cpu_hours=g.cpu_time.sum() / 3600.0 if g.cpu_time.notna().all() else np.nan,
        median_crush_s=float(g.wall_time.median()), longest_crush_s=float(g.wall_time.max()),
        cells_min=int(g.n_cells.min()), cells_max=int(g.n_cells.max()),
        sweeps_per_step=float(g.total_sweeps.sum() / max(g.n_steps.sum(), 1)),
        runs_nonconverged_before_peak=int((g.nonconverged_steps_to_peak > 0).sum()),
        most_nonconverged_steps_before_peak=int(g.nonconverged_steps_to_peak.max()),
        largest_overlap_over_d0=float(g.max_overlap_over_d0.max()),
        **{f"share_{p}": frac(f"wall_{p}") for p in PHASES + ["outside"]},
        n_steps=int(g.n_steps.sum()),
        **{f"steps_{p}": int(g[f"steps_{p}"].sum()) for p in PHASES},
        at_sweep_cap_share=frac("wall_at_sweep_cap"),
        within_1pct_of_peak_share=frac("wall_within_1pct"),
        **{f"sweeps_per_step_{p}": g[f"sweeps_{p}"].sum() / g[f"steps_{p}"].sum() if g[f"steps_{p}"].sum() else np.nan
           for p in PHASES},
    ))
table = pd.DataFrame(rows)
failed = runs[(runs.status == "failed") & (runs.wall_time > 0)]
model = CostModel.fit(failed.n_cells, np.zeros(len(failed)), failed.wall_time)
if model is not None:
    a = model.curves[0.0][0]
    fit = f"wall ∝ n_cells^{a:.2f} (least squares in log–log over the {len(failed)} runs that failed)"
else:
    fit = "too few distinct sizes among the failed runs for a cost exponent"
table.to_csv(snakemake.output.table, index=False, float_format="%.6g")
if runs.cpu_time.notna().all() and total > 0:
    cpu_total = float(runs.cpu_time.sum())
    cpu_line = (f"The crush processes used {cpu_total / 3600.0:.3g} h of CPU ({100 * cpu_total / total:.0f} % of their "
                f"wall time; the rest is time spent waiting for a core, so the CPU time is the cost to price with).")
else:
    cpu_line = ("Some runs predate the CPU-time record (`cpu_time` in the summary): their wall time includes any "
                "wait for a core, so on a shared machine it overstates the cost.")
lines = [
    "# What the crushes cost",
    "",
    f"{len(runs)} crushes, {total / 3600.0:.3g} h of crush wall time in all (the sum of the runs' own wall times, "
    f"{total / 7200.0:.3g} h on 2 cores). {fit}.",
    "",
    cpu_line,
    "",
    "| figure | crushes | failed | wall h | CPU h | share | median crush (s) | longest crush (s) | cells | sweeps/step "
    "| runs with a step at the sweep cap before the peak (most steps in one run) | largest overlap / d0 |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|",
]
for r in table.itertuples():
    lines.append(
        f"| {r.figure} | {r.crushes} | {r.failed} | {r.wall_hours:.3g} | {fmt_hours(r.process_cpu_hours)} | {100 * r.share:.0f} % | "
        f"{r.median_crush_s:.1f} | {r.longest_crush_s:.1f} | {r.cells_min}–{r.cells_max} | {r.sweeps_per_step:.0f} "
        f"| {r.runs_nonconverged_before_peak} ({r.most_nonconverged_steps_before_peak}) | {r.largest_overlap_over_d0:.2g} |"
    )
lines += ["", "A run shared by several figures is counted under the first. Wall times are measured inside the "
          "crush loop (no Python start-up or Numba loading) and are those of the original computation, "
          "also for results taken from the cache.", "",
          "## Where the time goes", "",
          "Share of each figure's crush wall time by phase of the crush (sweeps per step in brackets): loading "
          "(σ_F < 0.9 σp, no bond broken), near the peak with no bond broken, damage before the peak (a bond "
          "broken, up to the peak step), after the peak, and outside the load steps. The last two columns cut "
          "across the phases: the steps with σ_F within 1 % of σp, and the steps that stopped at the sweep cap "
          "(max_sweeps) unconverged. For a run that did not fail the peak is the largest σ_F it reached.", "",
          "| figure | loading | near the peak, intact | damage before the peak | after the peak | outside the steps "
          "| within 1 % of σp (any phase) | in steps that stopped at the sweep cap |",
          "|---|---|---|---|---|---|---|---|"]
for r in table.itertuples():
    cells = [f"{100 * getattr(r, 'share_' + p):.0f} % ({getattr(r, 'sweeps_per_step_' + p):.0f})"
             if np.isfinite(getattr(r, "sweeps_per_step_" + p)) else f"{100 * getattr(r, 'share_' + p):.0f} % (–)"
             for p in PHASES]
    lines.append(f"| {r.figure} | " + " | ".join(cells) + f" | {100 * r.share_outside:.0f} % "
                 f"| {100 * r.within_1pct_of_peak_share:.0f} % | {100 * r.at_sweep_cap_share:.0f} % |")
allr = runs[[f"wall_{p}" for p in PHASES] + ["wall_outside"]].sum() / total if total > 0 else None
if allr is not None:
    lines += ["", "All figures: " + ", ".join(f"{n} {100 * v:.0f} %" for n, v in zip(
        ["loading", "near the peak, intact", "damage before the peak", "after the peak", "outside the steps"], allr))
        + f"; across them, within 1 % of σp {100 * runs.wall_within_1pct.sum() / total:.0f} % and at the sweep cap "
        f"{100 * runs.wall_at_sweep_cap.sum() / total:.0f} %."]
n_wall_only = int(runs.cpu_time.isna().sum())
job_s = runs.cpu_time.fillna(runs.wall_time)  # the cost of each crush, without waiting for a core where known
longest = float(job_s.max())
basis = ("CPU time" if n_wall_only == 0 else "wall time" if n_wall_only == len(runs)
         else f"CPU time, or wall time for the {n_wall_only} runs without one")
priority = runs.run.map(snakemake.params.priority)
if priority.isna().any():
    raise SystemExit(f"run_cost: no priority for run {runs.run[priority.isna()].iloc[0]!r}")
in_workflow_order = job_s.to_numpy()[np.lexsort((runs.run.to_numpy(), -priority.to_numpy()))]
rank_corr = float(priority.rank().corr(job_s.rank())) if len(runs) > 1 else np.nan
rng = np.random.default_rng(0)  # fixed: the report is deterministic
shuffled = [rng.permutation(job_s.to_numpy()) for _ in range(100)]
lines += ["", "## On more cores", "",
          f"The same crushes as independent jobs at each run's {basis}, each started on the first free core: in the "
          f"workflow's order (a crush's Snakemake priority is its estimated cost, workflow/rules/common.smk; rank "
          f"correlation with the measured cost {rank_corr:.2f}), longest first by the measured cost (the best this "
          f"kind of schedule can do), and in 100 random orders (mean and worst; what Snakemake does without "
          f"priorities). This is an estimate: Snakemake's overhead and the tessellations are not counted. The "
          f"longest crush takes {f'{longest / 60:.1f} min' if longest >= 60 else f'{longest:.1f} s'}, so no number "
          f"of cores brings the run below that.", "",
          "| cores | workflow's order (h) | longest first (h) | random order, mean (worst) (h) "
          "| lower bound max(total/c, longest) (h) |", "|---|---|---|---|---|"]
for c in (1, 2, 4, 8, 16, 32, 64, 128):
    rand = [list_schedule(t, c) for t in shuffled]
    lines.append(f"| {c} | {list_schedule(in_workflow_order, c) / 3600:.3g} | {longest_first(job_s, c) / 3600:.3g} "
                 f"| {np.mean(rand) / 3600:.3g} ({max(rand) / 3600:.3g}) "
                 f"| {max(float(job_s.sum()) / c, longest) / 3600:.3g} |")
lines.append("")
with open(snakemake.output.report, "w") as f:
    f.write("\n".join(lines))
with open(snakemake.log[0], "w") as log:
    print(f"{len(runs)} crushes, {total / 3600.0:.3f} h of crush wall time; {fit}", file=log)

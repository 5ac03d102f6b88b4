"""Cost of one crush against n_v, at the production defaults and for the plain-NLGS baseline.

For each n_v and λ (one tessellation each, μs = 0.3, seed 1): wall time, steps,
sweeps per step and σp of a crush at the defaults (with ``--config``: the paper
workflow's ``crush:`` block, i.e. NNCG-accelerated NLGS, its sweep cap and
post-peak cap) and, on the first λ up to ``--baseline-max-nv``, of the
plain-NLGS baseline (``accel="none"``, no post-peak cap), measured in the same
run so their ratio is meaningful on a shared machine (``--jobs 2``: two crushes
at a time, largest first, so both cores carry the same load throughout). For the n_v listed in
``--reference-nv`` a tighter run (tolerance ÷ 10, same accelerated solver)
gives the σp error of the defaults. A log–log least-squares fit gives the
cost exponent of the defaults (wall ∝ n_v^a). Also measures the NLGS kernel
(ns per contact update, bench_sweep.py).

    python benchmarks/bench_crush.py [--nv 50 100 200 500 1000] [--lam 0.8 0.0] [--jobs 2]
        [--other-lam-max-nv 1000] [--baseline-max-nv 1000] [--reference-nv 500 1000] [--config config/config.yaml]
        [--md FILE] [--csv FILE] [--fig STEM]

``--md``/``--csv``/``--fig`` write the report, the table and the plot
(STEM.png, STEM.pdf), each to a temporary name, then renamed
(``snakemake -c2 benchmarks`` writes results/benchmarks.md this way).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import signal
import sys
import time

import numpy as np
import pandas as pd

# this repository's bcm/, whatever bcm is installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bcm.brazilian import CrushParams, crush  # noqa: E402
from bcm.plan import PRIORITY_COST, CostModel, Plan, load_config  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_sweep  # noqa: E402

DEFAULTS = dict(mu_s=0.3, accel="nncg", post_peak_sweeps=2000)
# the plain-NLGS baseline: the paper's method, same tolerance, no acceleration, no post-peak cap
BASELINE_OVERRIDES = dict(accel="none", post_peak_sweeps=None)
# runs that do not fail stop here (sigma_c d): the benchmark disks all fail well below it
MAX_STRESS_RATIO = 10.0


def production_settings(config: dict | None) -> dict:
    """The defaults of the paper workflow's crushes (config ``crush:`` block), mu_s = 0.3.

    Without a config, the built-in DEFAULTS (CrushParams defaults + NNCG + post-peak cap)."""
    if config is None:
        return dict(DEFAULTS)
    kw = {k: v for k, v in config["crush"].items() if k in CrushParams.names()}
    kw.update(mu_s=0.3)
    return kw


def one(task):
    """One timed crush; ``task`` = (n_v, lam, label, kwargs). Runs in a worker process."""
    nv, lam, label, kw = task
    tess = generate(0.01, n_v=nv, lam=lam, seed=1)
    kw = dict(kw, max_stress_ratio=MAX_STRESS_RATIO)
    t = time.perf_counter()
    res = crush(tess, CrushParams(**kw))
    wall = time.perf_counter() - t
    s = res.summary
    se = res.series
    pre = se[se.step <= s["peak_step"]]
    row = dict(
        n_v=nv, lam=lam, n_cells=s["n_cells"], run=label, status=s["status"], sigma_p_over_sigma_c=s["sigma_p_over_sigma_c"],
        wall_time=wall, steps=s["n_steps"], total_sweeps=s["total_sweeps"], sweeps_per_step=s["total_sweeps"] / max(1, s["n_steps"]),
        sweeps_per_step_to_peak=float(pre.sweeps.mean()) if len(pre) else float("nan"),
        nonconverged_steps_to_peak=s["nonconverged_steps_to_peak"], post_peak_capped_steps=s["post_peak_capped_steps"],
    )
    return row


def _fmt(row):
    return (f"  n_v={row['n_v']:5d} lam={row['lam']:.1f} {row['run']:9s}: {row['status']:10s} "
            f"sigma_p/sigma_c={row['sigma_p_over_sigma_c']:.4f}  {row['wall_time']:8.1f} s  {row['steps']} steps  "
            f"{row['sweeps_per_step']:.0f} sweeps/step")


def fit_exponent(nv, wall):
    """The exponent a of wall ∝ n_v^a (:meth:`bcm.plan.CostModel.fit`); NaN below two sizes."""
    model = CostModel.fit(nv, np.zeros(len(nv)), wall)
    return float("nan") if model is None else model.curves[0.0][0]


def plan_tasks(nvs, lams, baseline_max_nv, reference_nv, settings, other_lam_max_nv=None):
    """The crushes to time. Baseline and reference runs only on the first lambda (the benchmark
    disk); the other lambdas get the production settings only, up to ``other_lam_max_nv``, for
    their cost curves and the price."""
    tasks = []
    for i, lam in enumerate(lams):
        for nv in nvs:
            if i > 0 and other_lam_max_nv is not None and nv > other_lam_max_nv:
                continue
            tasks.append((nv, lam, "default", settings))
            if i == 0 and nv <= baseline_max_nv:
                tasks.append((nv, lam, "baseline", dict(settings, **BASELINE_OVERRIDES)))
            if i == 0 and nv in reference_nv:
                tasks.append((nv, lam, "reference", dict(settings, tol=settings.get("tol", CrushParams().tol) / 10)))
    return tasks


def run(nvs, baseline_max_nv, reference_nv, log=print, lams=(0.8,), settings=None, jobs=1, other_lam_max_nv=None):
    """Time every planned crush, ``jobs`` at a time (one process each, largest first so the two
    cores stay busy to the end); rows come back in plan order whatever order they finish in."""
    settings = dict(DEFAULTS) if settings is None else settings
    tasks = plan_tasks(nvs, lams, baseline_max_nv, set(reference_nv), settings, other_lam_max_nv)
    # largest first by the workflow's cost model, the baseline and the reference priced at their
    # measured multiples of the default
    cost = {"baseline": 2.5, "reference": 2.0, "default": 1.0}
    order = sorted(range(len(tasks)), key=lambda i: -PRIORITY_COST.seconds(tasks[i][0], tasks[i][1]) * cost[tasks[i][2]])
    return pd.DataFrame(pool_map(one, tasks, jobs, order=order, log=lambda n, row: log(f"[{n}/{len(tasks)}]" + _fmt(row))))


def pool_map(fn, tasks, jobs, order=None, log=None):
    """[fn(task) for task in tasks], ``jobs`` at a time in worker processes (spawned), submitted in
    ``order`` (default: task order); results in task order whatever order they finish in.
    ``log(n, result)`` is called as the n-th result comes in. With ``jobs`` <= 1, in this process."""
    order = range(len(tasks)) if order is None else order
    out = [None] * len(tasks)
    if jobs <= 1:
        for n, i in enumerate(order, 1):
            out[i] = fn(tasks[i])
            if log:
                log(n, out[i])
        return out
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    def stop(signum, frame):
        # Killed alone (kill PID, a scheduler's cancel), the parent would leave its workers
        # crushing on for as long as their task lasts: end them too. The outputs are written
        # atomically after the run, so nothing partial is left.
        for p in mp.active_children():
            p.terminate()
        os._exit(128 + signum)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as ex:
            futures = {ex.submit(fn, tasks[i]): i for i in order}
            for n, fut in enumerate(as_completed(futures), 1):
                i = futures[fut]
                out[i] = fut.result()
                if log:
                    log(n, out[i])
    finally:
        signal.signal(signal.SIGTERM, previous)
    return out


def _atomic(path, write):
    tmp = f"{path}.tmp{os.getpid()}"
    write(tmp)
    os.replace(tmp, path)


def plot(table, path_stem):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.5, 3.4))
    for lam in sorted(table.lam.unique(), reverse=True):
        for label, marker in (("default", "o"), ("baseline", "s")):
            t = table[(table.run == label) & (table.status == "failed") & (table.lam == lam)]
            if len(t):
                a = fit_exponent(t.n_v, t.wall_time)
                ax.loglog(t.n_v, t.wall_time, marker + ("-" if lam >= 0.4 else "--"), label=f"{label}, λ = {lam:g} (slope {a:.2f})")
    d = table[(table.run == "default") & (table.status == "failed") & (table.lam == table.lam.iloc[0])]
    if len(d) >= 2:  # goal line through the first default point
        nv = d.n_v.to_numpy(float)
        ax.loglog(nv, d.wall_time.iloc[0] * (nv / nv[0]) ** 1.5, "k:", lw=0.8, label=r"$\propto n_v^{1.5}$ (goal)")
    ax.set_xlabel(r"$n_v$ (cells)")
    ax.set_ylabel("wall time of one crush (s)")
    ax.legend(fontsize=6, frameon=False)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        _atomic(f"{path_stem}.{ext}", lambda p, e=ext: fig.savefig(p, dpi=200, format=e))
    plt.close(fig)


def _settings_text(settings):
    keys = ("accel", "tol", "load_step", "max_sweeps", "post_peak_sweeps")
    base = CrushParams()
    return ", ".join(f"{k} {settings.get(k, getattr(base, k))}" for k in keys)


def markdown(table, kernel, settings=None, jobs=1):
    settings = dict(DEFAULTS) if settings is None else settings
    lines = [
        "# Benchmarks",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
        f"{jobs} crush{'es' if jobs > 1 else ''} at a time, one process each, all measured in this one run "
        "(ratios are what carry over).",
        "",
        "## NLGS kernel",
        "",
        f"n_v = {kernel['nv']}, {kernel['elements']} contact elements ({kernel['points']} contact points): "
        f"{kernel['ns_element']:.1f} ns per element update = {kernel['ns_point']:.1f} ns per contact point "
        f"(interleaved order, element arrays packed in it: production); unpacked "
        f"{kernel['ns_point_unpacked']:.1f} ns per point ({kernel['ns_point_unpacked'] / kernel['ns_point']:.2f}x the packed); "
        f"body-sorted order {kernel['ns_point_sorted']:.1f} ns per point.",
        "",
        "## One crush against n_v (μs = 0.3, seed 1, d = 1 cm)",
        "",
        f"default = the paper workflow's crush settings ({_settings_text(settings)}); baseline = plain NLGS, "
        f"same tolerance, no post-peak cap; reference = default at tolerance ÷ 10 (σp error of the default "
        f"against it). Baseline and reference on the first λ only. Runs stop as no_failure at {MAX_STRESS_RATIO:g} σc.",
        "",
        "| λ | n_v | status | σp/σc | wall (s) | steps | sweeps/step | to peak | baseline wall (s) | baseline sweeps/step | speed-up | σp error vs reference |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    fits = []
    for lam in table.lam.unique():
        t = table[table.lam == lam]
        d = t[t.run == "default"].set_index("n_v")
        b = t[t.run == "baseline"].set_index("n_v")
        r = t[t.run == "reference"].set_index("n_v")
        for nv, row in d.iterrows():
            bw = b.wall_time.get(nv, float("nan"))
            bs = b.sweeps_per_step.get(nv, float("nan"))
            ref = r.sigma_p_over_sigma_c.get(nv, float("nan"))
            err = row.sigma_p_over_sigma_c / ref - 1 if math.isfinite(ref) else float("nan")
            nan = "–"
            lines.append(
                f"| {lam:g} | {nv} | {row.status} | {row.sigma_p_over_sigma_c:.4f} | {row.wall_time:.1f} | {row.steps} | "
                f"{row.sweeps_per_step:.0f} | {row.sweeps_per_step_to_peak:.0f} | "
                + (f"{bw:.1f} | {bs:.0f} | {bw / row.wall_time:.2f}" if math.isfinite(bw) else f"{nan} | {nan} | {nan}")
                + " | " + (f"{100 * err:+.2f} %" if math.isfinite(err) else nan) + " |"
            )
        df, bf = d[d.status == "failed"], b[b.status == "failed"] if len(b) else b
        a_d = fit_exponent(df.index, df.wall_time)
        a_b = fit_exponent(bf.index, bf.wall_time) if len(bf) else float("nan")
        fits.append(f"- λ = {lam:g} (n_v = {', '.join(str(v) for v in df.index)}): default a = {a_d:.2f}"
                    + (f", baseline a = {a_b:.2f}" if math.isfinite(a_b) else ""))
    lines += [
        "",
        "Fitted cost exponent (wall ∝ n_v^a, least squares in log–log over the runs that failed; goal ≤ 1.5; "
        "plot: cost_vs_nv.png):",
        "",
        *fits,
        "",
    ]
    return "\n".join(lines)


def planned_crushes(config: dict) -> pd.DataFrame:
    """The crushes of the paper figures in a workflow config, as the workflow plans them
    (:class:`bcm.plan.Plan`): one row per crush (figure, run, tess, n_v, lam, mu_s)."""
    return pd.DataFrame(Plan(config).crushes())


def price_plan(table: pd.DataFrame, config: dict):
    """The config's crushes (``planned_crushes``) with a ``cpu_s`` column priced by the cost model
    (:class:`bcm.plan.CostModel`) fitted on the failed default runs in ``table``: one power law per
    measured lambda, a crush's log-cost interpolated linearly in lambda between them (clamped
    outside), every mu_s priced as the measured 0.3. Returns (plan, model); both None without a
    curve."""
    d = table[(table.run == "default") & (table.status == "failed")]
    model = CostModel.fit(d.n_v, d.lam, d.wall_time)
    if model is None:
        return None, None
    plan = planned_crushes(config)
    plan["cpu_s"] = model.seconds(plan.n_v, plan.lam)
    return plan, model


def full_run_estimate(table: pd.DataFrame, config: dict, cores: int = 2) -> str:
    """Markdown: the full config's crushes priced with the fitted cost curves (``price_plan``)."""
    plan, model = price_plan(table, config)
    if plan is None:
        return "Full-run estimate: needs at least two failed default runs at one λ.\n"
    by = plan.groupby("figure").agg(crushes=("n_v", "size"), n_v_min=("n_v", "min"), n_v_max=("n_v", "max"), cpu_s=("cpu_s", "sum"))
    total = float(plan.cpu_s.sum())
    fit = "; ".join(f"λ = {lam:g}: wall ≈ {np.exp(b):.3g} s × n_v^{a:.2f}" for lam, (a, b) in model.curves.items())
    lines = [
        "## The full config priced with this cost curve",
        "",
        f"Cost model fitted on the failed default runs above ({fit}; log-cost interpolated linearly in λ "
        "between them). Runs that do not fail (high μs in Fig 6) go on to max_stress_ratio and cost more, "
        "and the figures' μs other than 0.3 are priced as μs = 0.3, so this is a lower bound.",
        "",
        "| figure | crushes | n_v | CPU time (h) |",
        "|---|---|---|---|",
    ]
    for fig, r in by.iterrows():
        lines.append(f"| {fig} | {int(r.crushes)} | {int(r.n_v_min)}–{int(r.n_v_max)} | {r.cpu_s / 3600:.2f} |")
    lines += ["", f"Total: {len(plan)} crushes, {total / 3600:.1f} CPU hours, i.e. about "
              f"{total / 3600 / cores:.1f} h of wall time on {cores} cores (one crush per core).", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nv", type=int, nargs="+", default=[50, 100, 200, 500, 1000])
    ap.add_argument("--lam", type=float, nargs="+", default=[0.8],
                    help="seed spacing lambda of the disks; baseline and reference on the first only")
    ap.add_argument("--other-lam-max-nv", type=int, default=None,
                    help="largest n_v run at the lambdas after the first (default: all of --nv)")
    ap.add_argument("--baseline-max-nv", type=int, default=1000)
    ap.add_argument("--reference-nv", type=int, nargs="*", default=[500, 1000])
    ap.add_argument("--kernel-nv", type=int, default=1000)
    ap.add_argument("--kernel-sweeps", type=int, default=2000)
    ap.add_argument("--jobs", type=int, default=1, help="crushes run at a time, one process each (>= 1)")
    ap.add_argument("--md", default=None, help="write the Markdown report here")
    ap.add_argument("--from-csv", default=None, help="re-report a cost table written by an earlier run (no crushes are run)")
    ap.add_argument("--config", nargs="+", default=None,
                    help="workflow config (YAML; later files merged into earlier ones, as snakemake --configfile "
                         "merges them): its crush block gives the production settings, and its paper figures are "
                         "priced with the cost curve")
    ap.add_argument("--csv", default=None, help="write the cost table here")
    ap.add_argument("--fig", default=None, help="write the cost-vs-n_v plot to STEM.png and STEM.pdf")
    args = ap.parse_args(argv)
    for name in ("nv", "reference_nv"):
        bad = [v for v in getattr(args, name) if v < 2]
        if bad:
            ap.error(f"--{name.replace('_', '-')} values must be integers >= 2, got {bad}")
    bad = [v for v in args.lam if not 0.0 <= v <= 0.85]
    if bad:
        ap.error(f"--lam values must lie in [0, 0.85] (jamming), got {bad}")
    if args.jobs < 1:
        ap.error(f"--jobs must be an integer >= 1, got {args.jobs}")
    config = load_config(*args.config) if args.config else None
    settings = production_settings(config)
    # the kernel first, on an otherwise idle machine
    kernel = bench_sweep.kernel_ns(args.kernel_nv, args.kernel_sweeps)
    print(f"NLGS kernel, n_v = {args.kernel_nv}: {kernel['ns_element']:.1f} ns per element update, "
          f"{kernel['ns_point']:.1f} ns per contact point", flush=True)
    t0 = time.perf_counter()
    if args.from_csv:
        table = pd.read_csv(args.from_csv)
        if "lam" not in table:  # tables written before lambda was a column: the benchmark disk
            table.insert(1, "lam", 0.8)
    else:
        table = run(args.nv, args.baseline_max_nv, set(args.reference_nv), log=lambda m: print(m, flush=True),
                    lams=args.lam, settings=settings, jobs=args.jobs, other_lam_max_nv=args.other_lam_max_nv)
    md = markdown(table, kernel, settings, args.jobs)
    if config is not None:
        md += "\n" + full_run_estimate(table, config)
    print(md)
    if args.csv:
        _atomic(args.csv, lambda p: table.to_csv(p, index=False))
    if args.fig:
        plot(table, args.fig)
    if args.md:
        _atomic(args.md, lambda p: open(p, "w").write(md))
    d = table[(table.run == "default") & (table.status == "failed") & (table.lam == table.lam.iloc[0])]
    print(f"benchmarks done in {time.perf_counter() - t0:.0f} s: {len(table)} crushes, "
          f"cost exponent {fit_exponent(d.n_v, d.wall_time):.2f} at lambda = {table.lam.iloc[0]:g} (failed runs)")


if __name__ == "__main__":
    main()

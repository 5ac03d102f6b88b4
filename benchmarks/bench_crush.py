"""Cost of one crush against n_v, at the production defaults and for the plain-NLGS baseline.

For each n_v (one tessellation, λ = 0.8, μs = 0.3, seed 1): wall time, steps,
sweeps per step and σp of a crush at the defaults (NNCG-accelerated NLGS,
post-peak sweep cap as in config/config.yaml) and, up to ``--baseline-max-nv``,
of the plain-NLGS baseline (``accel="none"``, no cap), measured in the same
run so their ratio is meaningful on a shared machine. For the n_v listed in
``--reference-nv`` a tighter run (tolerance ÷ 10, same accelerated solver)
gives the σp error of the defaults. A log–log least-squares fit gives the
cost exponent of the defaults (wall ∝ n_v^a). Also measures the NLGS kernel
(ns per contact update, bench_sweep.py).

    python benchmarks/bench_crush.py [--nv 50 100 200 500 1000] [--baseline-max-nv 1000]
        [--reference-nv 500 1000] [--md FILE] [--csv FILE] [--fig STEM]

``--md``/``--csv``/``--fig`` write the report, the table and the plot
(STEM.png, STEM.pdf), each to a temporary name, then renamed
(``snakemake -c2 benchmarks`` writes results/benchmarks.md this way).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time

import numpy as np
import pandas as pd

# this repository's bcm/, whatever bcm is installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bcm.brazilian import CrushParams, crush  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_sweep  # noqa: E402

DEFAULTS = dict(mu_s=0.3, accel="nncg", post_peak_sweeps=2000)
BASELINE = dict(mu_s=0.3, accel="none", post_peak_sweeps=None)


def one(tess, kw, label, nv, log):
    t = time.perf_counter()
    res = crush(tess, CrushParams(max_stress_ratio=10.0, **kw))
    wall = time.perf_counter() - t
    s = res.summary
    se = res.series
    pre = se[se.step <= s["peak_step"]]
    row = dict(
        n_v=nv, n_cells=s["n_cells"], run=label, status=s["status"], sigma_p_over_sigma_c=s["sigma_p_over_sigma_c"],
        wall_time=wall, steps=s["n_steps"], total_sweeps=s["total_sweeps"], sweeps_per_step=s["total_sweeps"] / max(1, s["n_steps"]),
        sweeps_per_step_to_peak=float(pre.sweeps.mean()) if len(pre) else float("nan"),
        nonconverged_steps_to_peak=s["nonconverged_steps_to_peak"], post_peak_capped_steps=s["post_peak_capped_steps"],
    )
    log(f"  n_v={nv:5d} {label:9s}: {row['status']:10s} sigma_p/sigma_c={row['sigma_p_over_sigma_c']:.4f}  "
        f"{wall:8.1f} s  {row['steps']} steps  {row['sweeps_per_step']:.0f} sweeps/step")
    return row


def fit_exponent(nv, wall):
    x, y = np.log(np.asarray(nv, float)), np.log(np.asarray(wall, float))
    if len(x) < 2:
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


def run(nvs, baseline_max_nv, reference_nv, log=print):
    rows = []
    for nv in nvs:
        tess = generate(0.01, n_v=nv, lam=0.8, seed=1)
        rows.append(one(tess, DEFAULTS, "default", nv, log))
        if nv <= baseline_max_nv:
            rows.append(one(tess, BASELINE, "baseline", nv, log))
        if nv in reference_nv:
            rows.append(one(tess, dict(DEFAULTS, tol=CrushParams().tol / 10), "reference", nv, log))
    return pd.DataFrame(rows)


def _atomic(path, write):
    tmp = f"{path}.tmp{os.getpid()}"
    write(tmp)
    os.replace(tmp, path)


def plot(table, path_stem):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.5, 3.4))
    for label, marker in (("default", "o"), ("baseline", "s")):
        t = table[(table.run == label) & (table.status == "failed")]
        if len(t):
            a = fit_exponent(t.n_v, t.wall_time)
            ax.loglog(t.n_v, t.wall_time, marker + "-", label=f"{label} (slope {a:.2f})")
    d = table[(table.run == "default") & (table.status == "failed")]
    if len(d) >= 2:  # goal line through the first default point
        nv = d.n_v.to_numpy(float)
        ax.loglog(nv, d.wall_time.iloc[0] * (nv / nv[0]) ** 1.5, "k:", lw=0.8, label=r"$\propto n_v^{1.5}$ (goal)")
    ax.set_xlabel(r"$n_v$ (cells)")
    ax.set_ylabel("wall time of one crush (s)")
    ax.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        _atomic(f"{path_stem}.{ext}", lambda p, e=ext: fig.savefig(p, dpi=200, format=e))
    plt.close(fig)


def markdown(table, kernel):
    d = table[table.run == "default"].set_index("n_v")
    b = table[table.run == "baseline"].set_index("n_v")
    r = table[table.run == "reference"].set_index("n_v")
    lines = [
        "# Benchmarks",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
        "one process, measured in one run (ratios are what carry over).",
        "",
        "## NLGS kernel",
        "",
        f"n_v = {kernel['nv']}, {kernel['elements']} contact elements ({kernel['points']} contact points): "
        f"{kernel['ns_element']:.1f} ns per element update = {kernel['ns_point']:.1f} ns per contact point "
        f"(interleaved order); body-sorted order {kernel['ns_point_sorted']:.1f} ns per point.",
        "",
        "## One crush against n_v (λ = 0.8, μs = 0.3, seed 1)",
        "",
        f"default = NNCG-accelerated NLGS, tol {CrushParams().tol:g}, post-peak sweep cap "
        f"{DEFAULTS['post_peak_sweeps']}; baseline = plain NLGS, same tolerance, no cap; reference = default at "
        f"tol {CrushParams().tol / 10:g} (σp error of the default against it). Runs stop as no_failure at 10 σc.",
        "",
        "| n_v | status | σp/σc | wall (s) | steps | sweeps/step | baseline wall (s) | baseline sweeps/step | speed-up | σp error vs reference |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for nv, row in d.iterrows():
        bw = b.wall_time.get(nv, float("nan"))
        bs = b.sweeps_per_step.get(nv, float("nan"))
        ref = r.sigma_p_over_sigma_c.get(nv, float("nan"))
        err = row.sigma_p_over_sigma_c / ref - 1 if math.isfinite(ref) else float("nan")
        lines.append(
            f"| {nv} | {row.status} | {row.sigma_p_over_sigma_c:.4f} | {row.wall_time:.1f} | {row.steps} | "
            f"{row.sweeps_per_step:.0f} | {bw:.1f} | {bs:.0f} | {bw / row.wall_time:.2f} | "
            + (f"{100 * err:+.2f} %" if math.isfinite(err) else "–") + " |"
        )
    df, bf = d[d.status == "failed"], b[b.status == "failed"] if len(b) else b
    a_d = fit_exponent(df.index, df.wall_time)
    a_b = fit_exponent(bf.index, bf.wall_time) if len(bf) else float("nan")
    lines += [
        "",
        f"Fitted cost exponent (wall ∝ n_v^a, least squares in log–log over the runs that failed, "
        f"n_v = {', '.join(str(v) for v in df.index)}): default a = {a_d:.2f}, baseline a = {a_b:.2f} "
        "(goal ≤ 1.5). Plot: cost_vs_nv.png.",
        "",
    ]
    return "\n".join(lines)


def planned_crushes(config: dict) -> pd.DataFrame:
    """Crushes of the paper figures in a workflow config: one row per crush (figure, n_v, mu_s).

    Fig 9 gives d and d0: n_v = round(S / d0²) with S ≈ π d²/4."""
    rows = []

    def add(fig, nv, n, mu=None):
        mu = config[fig].get("crush", {}).get("mu_s", config["crush"].get("mu_s")) if mu is None else mu
        rows.extend([dict(figure=fig, n_v=int(nv), mu_s=float(mu))] * int(n))

    add("fig4", config["fig4"]["n_v"], len(config["fig4"]["lam"]))
    add("fig5", config["fig5"]["n_v"], config["fig5"]["samples"] * len(config["fig5"]["sigma_c"]))
    for mu in config["fig6"]["mu_s"]:
        add("fig6", config["fig6"]["n_v"], config["fig6"]["samples"], mu)
    add("fig7", config["fig7"]["n_v"], config["fig7"]["samples"] * len(config["fig7"]["lam"]))
    add("fig8", config["fig8"]["n_v"], 1)
    c = config["fig9"]
    for lam in c["const_d"]["lam"]:
        for d0 in c["const_d"]["d0"]:
            add("fig9", round(math.pi * c["const_d"]["d"] ** 2 / 4 / d0**2), c["samples"])
    for lam in c["const_d0"]["lam"]:
        for d in c["const_d0"]["d"]:
            add("fig9", round(math.pi * d**2 / 4 / c["const_d0"]["d0"] ** 2), c["samples"])
    return pd.DataFrame(rows)


def full_run_estimate(table: pd.DataFrame, config: dict, cores: int = 2) -> str:
    """Markdown: the full config's crushes priced with the fitted cost of the defaults (failed runs only)."""
    d = table[(table.run == "default") & (table.status == "failed")]
    if len(d) < 2:
        return "Full-run estimate: needs at least two failed default runs.\n"
    a, logc = np.polyfit(np.log(d.n_v.astype(float)), np.log(d.wall_time), 1)
    plan = planned_crushes(config)
    plan["cpu_s"] = np.exp(logc) * plan.n_v.astype(float) ** a
    by = plan.groupby("figure").agg(crushes=("n_v", "size"), n_v_min=("n_v", "min"), n_v_max=("n_v", "max"), cpu_s=("cpu_s", "sum"))
    total = float(plan.cpu_s.sum())
    lines = [
        "## The full config priced with this cost curve",
        "",
        f"Cost model fitted on the failed default runs above: wall ≈ {np.exp(logc):.3g} s × n_v^{a:.2f}. "
        "Runs that do not fail (high μs in Fig 6) go on to max_stress_ratio and cost more, so this is a lower bound.",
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
    ap.add_argument("--baseline-max-nv", type=int, default=1000)
    ap.add_argument("--reference-nv", type=int, nargs="*", default=[500, 1000])
    ap.add_argument("--kernel-nv", type=int, default=1000)
    ap.add_argument("--kernel-sweeps", type=int, default=2000)
    ap.add_argument("--md", default=None, help="write the Markdown report here")
    ap.add_argument("--from-csv", default=None, help="re-report a cost table written by an earlier run (no crushes are run)")
    ap.add_argument("--config", default=None, help="workflow config (YAML) whose paper figures to price with the cost curve")
    ap.add_argument("--csv", default=None, help="write the cost table here")
    ap.add_argument("--fig", default=None, help="write the cost-vs-n_v plot to STEM.png and STEM.pdf")
    args = ap.parse_args(argv)
    for name in ("nv", "reference_nv"):
        bad = [v for v in getattr(args, name) if v < 2]
        if bad:
            ap.error(f"--{name.replace('_', '-')} values must be integers >= 2, got {bad}")
    kernel = bench_sweep.kernel_ns(args.kernel_nv, args.kernel_sweeps)
    print(f"NLGS kernel, n_v = {args.kernel_nv}: {kernel['ns_element']:.1f} ns per element update, "
          f"{kernel['ns_point']:.1f} ns per contact point", flush=True)
    t0 = time.perf_counter()
    if args.from_csv:
        table = pd.read_csv(args.from_csv)
    else:
        table = run(args.nv, args.baseline_max_nv, set(args.reference_nv), log=lambda m: print(m, flush=True))
    md = markdown(table, kernel)
    if args.config:
        import yaml

        with open(args.config) as fh:
            md += "\n" + full_run_estimate(table, yaml.safe_load(fh))
    print(md)
    if args.csv:
        _atomic(args.csv, lambda p: table.to_csv(p, index=False))
    if args.fig:
        plot(table, args.fig)
    if args.md:
        _atomic(args.md, lambda p: open(p, "w").write(md))
    d = table[(table.run == "default") & (table.status == "failed")]
    print(f"benchmarks done in {time.perf_counter() - t0:.0f} s: {len(table)} crushes, "
          f"cost exponent {fit_exponent(d.n_v, d.wall_time):.2f} (failed runs)")


if __name__ == "__main__":
    main()

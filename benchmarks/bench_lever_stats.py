"""Does a speed lever move the statistics a figure reports? Each setting against the first one,
on a set of independent disks.

``bench_levers.py`` holds a lever to σp disk by disk (within 0.5 % of a tight reference). The
figures report statistics: the mean σp of a set of tessellations and its Weibull modulus m. This
benchmark measures what a lever does to those. For every λ of ``--lam``, ``--samples``
tessellations (seeds ``--seed`` on, n_v = ``--n-v``, μs = ``--mu``) are crushed with each setting
of ``--settings`` (``production``: the config's crush block; ``NAME:key=value,...``: the block
with these overrides, as in ``bench_levers.py``). Per λ and setting it prints the mean σp/σc with
its interval, the Weibull m and σ_w with theirs (``figlib.weibull_fit``: unbiased MLE, censored
runs kept as censored), and against the first setting, paired by disk: the mean relative σp
difference with its bootstrap interval, the difference of m with its paired-bootstrap interval,
each also in units of the first setting's own interval half-width, and the sweeps and wall time
as ratios (same run: the sweeps are deterministic, the wall times are not).

    python benchmarks/bench_lever_stats.py [--config config/config.yaml] [--n-v 500] [--lam 0 0.8]
        [--samples 20] [--seed 1] [--mu 0.3] [--settings production "NAME:tol=3e-7,max_sweeps=10000"]
        [--jobs 2] [--csv FILE] [--stats-csv FILE]
    python benchmarks/bench_lever_stats.py --from-csv FILE    # the statistics of an earlier run's table
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import pandas as pd
import yaml

# this repository's bcm/, whatever bcm is installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bcm.brazilian import CrushParams, crush  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_crush import _atomic, pool_map  # noqa: E402
from bench_levers import parse_setting  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "workflow", "scripts"))
from figlib import mean_ci, weibull_fit, weibull_mle  # noqa: E402


def one(task):
    """One timed crush; ``task`` = (disk keywords, label, CrushParams keywords). Runs in a worker."""
    disk, label, kw = task
    tess = generate(**disk)
    t = time.perf_counter()
    s = crush(tess, CrushParams(**kw)).summary
    wall = time.perf_counter() - t
    return dict(n_v=disk["n_v"], lam=disk["lam"], seed=disk["seed"], mu_s=kw["mu_s"], setting=label,
                bond_law=kw.get("bond_law"), status=s["status"], sigma_p_over_sigma_c=s["sigma_p_over_sigma_c"],
                wall_time=wall, total_sweeps=s["total_sweeps"], n_steps=s["n_steps"])


def run_all(tasks, jobs, log=print):
    """Every crush, ``jobs`` at a time (one process each); rows in task order."""
    return pd.DataFrame(pool_map(one, tasks, jobs, log=lambda n, row: log(f"[{n}/{len(tasks)}] " + _fmt(row))))


def _fmt(r):
    return (f"n_v={r['n_v']} lam={r['lam']:.1f} seed={r['seed']} {r['setting']:14s} {r['status']:10s} "
            f"sigma_p/sigma_c={r['sigma_p_over_sigma_c']:.5f} {r['wall_time']:7.1f} s {r['total_sweeps']:9d} sweeps")


def set_stats(sp, failed, ci, n_boot, seed):
    """Mean σp/σc of the failed runs with its t-interval (``figlib.mean_ci``), and the Weibull fit (censored runs kept)."""
    x = sp[failed]
    mean, _, hi = mean_ci(x, ci)
    half = hi - mean
    w = weibull_fit(x, sp[~failed], ci=ci, n_boot=n_boot, seed=seed)
    return dict(n=len(sp), n_failed=int(failed.sum()), mean=mean, mean_half=half, m=w["m"], m_lo=w["m_lo"],
                m_hi=w["m_hi"], sigma_w=w["sigma_w"])


def paired(base, other, ci, n_boot, seed):
    """Paired by disk (both failed): the mean relative difference of σp and the difference of the
    raw Weibull MLE m, each with a bootstrap interval over the disks."""
    ok = (base.status.values == "failed") & (other.status.values == "failed")
    a = base.sigma_p_over_sigma_c.values[ok]
    b = other.sigma_p_over_sigma_c.values[ok]
    rel = b / a - 1.0
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(a), size=(n_boot, len(a)))
    rel_boot = rel[idx].mean(axis=1)
    dm_boot = np.array([weibull_mle(b[i])[0] - weibull_mle(a[i])[0] for i in idx])
    dm_boot = dm_boot[np.isfinite(dm_boot)]
    q = [(1 - ci) / 2, (1 + ci) / 2]
    return dict(n_paired=int(ok.sum()), rel=float(rel.mean()), rel_lo=float(np.quantile(rel_boot, q[0])),
                rel_hi=float(np.quantile(rel_boot, q[1])), max_abs_rel=float(np.abs(rel).max()),
                dm=float(weibull_mle(b)[0] - weibull_mle(a)[0]), dm_lo=float(np.quantile(dm_boot, q[0])),
                dm_hi=float(np.quantile(dm_boot, q[1])))


def report(df, ci=0.95, n_boot=2000, seed=0, log=print):
    """One line per λ and setting: its statistics and, after the first setting, the paired ones."""
    labels = list(dict.fromkeys(df.setting))
    out = []
    for lam, g in df.groupby("lam", sort=True):
        runs = {label: g[g.setting == label].sort_values("seed") for label in labels}
        sets = {label: set_stats(o.sigma_p_over_sigma_c.values, o.status.values == "failed", ci, n_boot, seed)
                for label, o in runs.items()}
        base, b_stats = runs[labels[0]], sets[labels[0]]
        for label in labels:
            o, st = runs[label], sets[label]
            row = dict(lam=lam, setting=label, **st, sweeps_ratio=o.total_sweeps.sum() / base.total_sweeps.sum(),
                       wall_ratio=o.wall_time.sum() / base.wall_time.sum())
            line = (f"lam={lam:.1f} {label:14s} failed {st['n_failed']}/{st['n']}: mean {st['mean']:.4f} "
                    f"± {st['mean_half']:.4f}, m {st['m']:.2f} [{st['m_lo']:.2f}, {st['m_hi']:.2f}], "
                    f"sigma_w {st['sigma_w']:.4f}; sweeps {row['sweeps_ratio']:.3f}x, wall {row['wall_ratio']:.2f}x")
            if label != labels[0]:
                p = paired(base, o, ci, n_boot, seed)
                row.update(p, rel_in_half=p["rel"] * b_stats["mean"] / b_stats["mean_half"],
                           dm_in_half=p["dm"] / ((b_stats["m_hi"] - b_stats["m_lo"]) / 2))
                line += (f"; paired ({p['n_paired']}): mean {p['rel']:+.2%} [{p['rel_lo']:+.2%}, {p['rel_hi']:+.2%}]"
                         f" = {row['rel_in_half']:+.2f} of the half-interval, max |diff| {p['max_abs_rel']:.2%};"
                         f" m {p['dm']:+.2f} [{p['dm_lo']:+.2f}, {p['dm_hi']:+.2f}] = {row['dm_in_half']:+.2f}"
                         f" of the half-interval")
            log(line)
            out.append(row)
    return pd.DataFrame(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="config/config.yaml")
    ap.add_argument("--n-v", type=int, default=500)
    ap.add_argument("--lam", type=float, nargs="+", default=[0.0, 0.8])
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--mu", type=float, default=0.3)
    ap.add_argument("--settings", nargs="+", default=["production"])
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--csv", help="write the per-run table here")
    ap.add_argument("--stats-csv", help="write the per-set statistics here")
    ap.add_argument("--from-csv", help="report a per-run table written by an earlier run (no crushes)")
    args = ap.parse_args(argv)
    for name, value, lo in (("--n-v", args.n_v, 3), ("--samples", args.samples, 3), ("--jobs", args.jobs, 1)):
        if value < lo:
            ap.error(f"{name} {value}: must be >= {lo}")
    with open(args.config) as fh:
        config = yaml.safe_load(fh)
    stats_cfg = config.get("stats", {})
    if args.from_csv:
        df = pd.read_csv(args.from_csv)
    else:
        base = {k: v for k, v in config["crush"].items() if k in CrushParams.names()}
        try:
            settings = [parse_setting(s, base) for s in args.settings]
        except ValueError as exc:
            ap.error(str(exc))
        disk = dict(d=config["d"], pole=config["pole"], boundary_sides=config.get("boundary_sides"), n_v=args.n_v)
        tasks = [(dict(disk, lam=lam, seed=args.seed + k), label, {**kw, "mu_s": args.mu})
                 for lam in args.lam for k in range(args.samples) for label, kw in settings]
        print(f"{len(tasks)} crushes: n_v = {args.n_v}, lam {args.lam}, {args.samples} seeds from {args.seed}, "
              f"mu_s = {args.mu}, law {base.get('bond_law')}; {args.jobs} at a time", flush=True)
        t0 = time.perf_counter()
        df = run_all(tasks, args.jobs, log=lambda s: print(s, flush=True))
        print(f"crushes done in {time.perf_counter() - t0:.0f} s", flush=True)
        if args.csv:
            _atomic(args.csv, lambda path: df.to_csv(path, index=False))
    st = report(df, ci=stats_cfg.get("ci", 0.95), n_boot=stats_cfg.get("n_boot", 2000), seed=stats_cfg.get("seed", 0))
    if args.stats_csv:
        _atomic(args.stats_csv, lambda path: st.to_csv(path, index=False))


if __name__ == "__main__":
    main()

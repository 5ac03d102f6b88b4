"""The post-peak sweep cap: does it leave σp unchanged, and what does it save?

For each disk of a small matrix (n_v, λ, μs, seed) one crush runs without the
cap (``post_peak_sweeps=None``) and one with it for each of ``--settings``
(``START:DROP``: ``below_peak:0`` starts the cap once a bond has broken and
σ_F is below the running peak; ``break:0.02`` also right after any step
that broke a bond, and rewinds a capped step within 2 % of the peak). Every row up to
the cap is bit-identical by construction, and a capped row never becomes the
peak (the run rewinds instead), so σp can differ only if the uncapped run
finds a later, higher peak that the capped one misses. The script prints, per
disk, σp/σc of each run, their relative difference, the wall times and the
rewinds, then a one-line summary: how many σp differ, and the total wall time
and total NLGS sweeps of each setting as ratios to the uncapped one (same run,
same machine; the sweep count is deterministic, the wall time is not).

    python benchmarks/bench_post_peak.py [--nv 50 100] [--lam 0 0.8] [--mu 0 0.3 1]
        [--seeds 1 2 | --pairs SEED:MU ...] [--settings below_peak:0 break:0.02] [--sweeps 2000]
        [--config config/config.yaml] [--csv FILE]

With ``--config`` the crushes use that workflow config's ``crush:`` settings (tolerance, sweep
cap, max_stress_ratio, ...) and its disk (d, pole, boundary_sides), so a workflow run is
reproduced bit for bit, and the config's own post-peak cap is the capped setting. E.g. the
check of six Fig 6 disks of the paper config (docs/performance.md, "The post-peak cap"):

    python benchmarks/bench_post_peak.py --config config/config.yaml --nv 500 --lam 0.8 \
        --pairs 101:0.7 101:0.8 102:0.8 104:0.8 105:0.5 107:0.9
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import time

import pandas as pd

# this repository's bcm/, whatever bcm is installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bcm.brazilian import CrushParams, InputError, crush  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_crush import _atomic, production_settings  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nv", type=int, nargs="+", default=[50, 100])
    ap.add_argument("--lam", type=float, nargs="+", default=[0.0, 0.8])
    ap.add_argument("--mu", type=float, nargs="+", default=[0.0, 0.3, 1.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--pairs", nargs="+", metavar="SEED:MU",
                    help="crush these (seed, mu_s) pairs instead of every --seeds x --mu")
    ap.add_argument("--config", help="a workflow config: its crush settings and disk, its post-peak cap")
    ap.add_argument("--settings", nargs="+", default=None,
                    help="capped runs as START:DROP (post_peak_start, post_peak_drop)")
    ap.add_argument("--sweeps", type=int, default=None,
                    help="post_peak_sweeps of the capped runs (default 2000, or the config's)")
    ap.add_argument("--max-stress-ratio", type=float, default=None, help="default 15, or the config's")
    ap.add_argument("--csv", help="write the per-disk table here")
    args = ap.parse_args(argv)
    base, disk = dict(max_stress_ratio=15.0), dict(d=0.01)
    settings, sweeps = ["below_peak:0", "break:0.02"], 2000
    if args.config:
        import yaml

        with open(args.config) as fh:
            config = yaml.safe_load(fh)
        base = production_settings(config)
        disk = dict(d=config["d"], pole=config["pole"], boundary_sides=config.get("boundary_sides"))
        settings = [f"{base.get('post_peak_start', 'break')}:{base.get('post_peak_drop', 0.02)}"]
        sweeps = base.get("post_peak_sweeps") or sweeps
    settings = args.settings or settings
    sweeps = args.sweeps if args.sweeps is not None else sweeps
    if args.max_stress_ratio is not None:
        base["max_stress_ratio"] = args.max_stress_ratio
    if args.pairs:
        pairs = []
        for spec in args.pairs:
            seed, _, mu = spec.partition(":")
            try:
                pairs.append((int(seed), float(mu)))
            except ValueError:
                ap.error(f"--pairs {spec!r}: expected SEED:MU, e.g. 101:0.7")
    else:
        pairs = [(seed, mu) for mu in args.mu for seed in args.seeds]
    capped = []
    for spec in settings:
        start, _, drop = spec.partition(":")
        try:
            kw = dict(post_peak_sweeps=sweeps, post_peak_drop=float(drop), post_peak_start=start)
            CrushParams(**kw).validate()
        except (ValueError, InputError) as exc:
            ap.error(f"--settings {spec!r}: expected START:DROP with START below_peak|break, DROP in [0, 0.5] ({exc})")
        capped.append((spec, kw))
    # load the compiled kernels once, so the first timed crush does not pay for it
    crush(generate(0.01, n_v=10, lam=0.8, seed=1), CrushParams(max_steps=5))
    rows = []
    for nv, lam, (seed, mu) in itertools.product(args.nv, args.lam, pairs):
        tess = generate(n_v=nv, lam=lam, seed=seed, **disk)
        ref = None
        for label, kw in [("uncapped", dict(post_peak_sweeps=None))] + capped:
            t = time.perf_counter()
            res = crush(tess, CrushParams(**{**base, "mu_s": mu, **kw}))
            wall = time.perf_counter() - t
            s = res.summary
            sp = s["sigma_p_over_sigma_c"]
            ref = sp if ref is None else ref
            rows.append(dict(n_v=nv, lam=lam, mu_s=mu, seed=seed, setting=label, status=s["status"], sigma_p_over_sigma_c=sp,
                             rel_diff=sp / ref - 1.0, wall_time=wall, steps=s["n_steps"], total_sweeps=s["total_sweeps"], capped_steps=s["post_peak_capped_steps"],
                             rewinds=s["post_peak_rewinds"], broken_at_peak=s["broken_bonds_at_peak"]))
            r = rows[-1]
            print(f"n_v={nv:4d} lam={lam:.1f} mu_s={mu:.1f} seed={seed}  {label:14s} {r['status']:10s} "
                  f"sigma_p/sigma_c={sp:.5f} ({r['rel_diff']:+.1e})  {wall:7.1f} s  {r['total_sweeps']:9d} sweeps  capped {r['capped_steps']:3d}  "
                  f"rewinds {r['rewinds']}  broken at peak {r['broken_at_peak']}", flush=True)
    df = pd.DataFrame(rows)
    if args.csv:
        _atomic(args.csv, lambda path: df.to_csv(path, index=False))
    unc = df[df.setting == "uncapped"]
    base, base_sw = unc.wall_time.sum(), unc.total_sweeps.sum()
    parts = []
    for label, g in df[df.setting != "uncapped"].groupby("setting", sort=False):
        parts.append(f"{label}: {int((g.rel_diff != 0).sum())}/{len(g)} sigma_p differ (max |diff| {g.rel_diff.abs().max():.1e}), "
                     f"sweeps {g.total_sweeps.sum() / base_sw:.3f}x and wall {g.wall_time.sum() / base:.2f}x uncapped, "
                     f"{int(g.rewinds.sum())} rewinds")
    print(f"summary over {len(unc)} disks (uncapped: {base:.0f} s, {base_sw} sweeps): " + "; ".join(parts))


if __name__ == "__main__":
    main()

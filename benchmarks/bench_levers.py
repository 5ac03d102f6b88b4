"""Does a speed lever move σp? Each setting against a fixed-step, tight-tolerance reference.

For every disk of the workflow config's work-precision set (``accuracy.workprecision.disk_sets``,
default ``reduced``) and every μs of ``--mu``, one crush runs with the reference settings (the
config's crush block with ``--ref-tol``, half its load step and no post-peak cap) and one with
each setting of ``--settings`` (``production``: the config's crush block as it is; ``uncapped``:
the same without the post-peak cap; ``NAME:key=value,...``: the config's block with these
overrides, values as YAML). It prints σp/σc of each run, its relative difference from the
reference's, the wall time and the NLGS sweeps, then one summary line per setting: the largest
|σp difference| and the sweeps and wall time as ratios to the first setting's (same run, same
machine: the sweep count is deterministic, the wall time is not).

    python benchmarks/bench_levers.py [--config config/config.yaml] [--disk-set reduced]
        [--mu 0 0.3 1] [--settings production uncapped] [--ref-tol 1e-8] [--csv FILE]

The levers of the paper config are validated with (docs/performance.md, "Levers"):

    python benchmarks/bench_levers.py --settings production uncapped \\
        "break_cap:post_peak_start=break" --csv results/tables/bench_levers.csv
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import pandas as pd
import yaml

# this repository's bcm/, whatever bcm is installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bcm.brazilian import CrushParams, crush  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_crush import _atomic  # noqa: E402


def parse_setting(spec: str, base: dict) -> tuple[str, dict]:
    """A --settings entry -> (label, CrushParams keywords); raises ValueError naming the entry."""
    if spec == "production":
        return spec, dict(base)
    if spec == "uncapped":
        return spec, {**base, "post_peak_sweeps": None}
    name, sep, body = spec.partition(":")
    if not sep or not name or not body:
        raise ValueError(f"--settings {spec!r}: expected production, uncapped or NAME:key=value,...")
    over = {}
    for item in body.split(","):
        key, eq, val = item.partition("=")
        if not eq or key not in CrushParams.names():
            raise ValueError(f"--settings {spec!r}: {item!r} is not key=value with a CrushParams field as key")
        try:  # a number as Python reads it (YAML 1.1 reads "1e-8" as a string)
            over[key] = float(val) if "." in val or "e" in val.lower() else int(val)
        except ValueError:
            over[key] = yaml.safe_load(val)
    kw = {**base, **over}
    CrushParams(**kw).validate()
    return name, kw


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="config/config.yaml")
    ap.add_argument("--disk-set", default="reduced")
    ap.add_argument("--mu", type=float, nargs="+", default=[0.0, 0.3, 1.0])
    ap.add_argument("--settings", nargs="+", default=["production", "uncapped"])
    ap.add_argument("--ref-tol", type=float, default=1e-8)
    ap.add_argument("--csv", help="write the per-run table here")
    args = ap.parse_args(argv)
    with open(args.config) as fh:
        config = yaml.safe_load(fh)
    sets = config["accuracy"]["workprecision"]["disk_sets"]
    if args.disk_set not in sets:
        ap.error(f"--disk-set {args.disk_set!r}: not one of {', '.join(sets)}")
    base = {k: v for k, v in config["crush"].items() if k in CrushParams.names()}
    try:
        settings = [parse_setting(s, base) for s in args.settings]
    except ValueError as exc:
        ap.error(str(exc))
    ref = {**base, "tol": args.ref_tol, "load_step": base.get("load_step", CrushParams().load_step) / 2,
           "post_peak_sweeps": None}
    disk = dict(d=config["d"], pole=config["pole"], boundary_sides=config.get("boundary_sides"))
    crush(generate(0.01, n_v=10, lam=0.8, seed=1), CrushParams(max_steps=5))  # compile before timing
    rows = []
    for spec in sets[args.disk_set]:
        tess = generate(n_v=spec["n_v"], lam=spec["lam"], seed=spec["seed"], **disk)
        for mu in args.mu:
            sp_ref = None
            for label, kw in [("reference", ref)] + settings:
                t = time.perf_counter()
                s = crush(tess, CrushParams(**{**kw, "mu_s": mu})).summary
                wall = time.perf_counter() - t
                sp = s["sigma_p_over_sigma_c"]
                sp_ref = sp if sp_ref is None else sp_ref
                rows.append(dict(n_v=spec["n_v"], lam=spec["lam"], seed=spec["seed"], mu_s=mu, setting=label,
                                 bond_law=kw.get("bond_law"), status=s["status"], sigma_p_over_sigma_c=sp,
                                 rel_diff=sp / sp_ref - 1.0, wall_time=wall, total_sweeps=s["total_sweeps"],
                                 n_steps=s["n_steps"]))
                r = rows[-1]
                print(f"n_v={spec['n_v']:4d} lam={spec['lam']:.1f} seed={spec['seed']} mu_s={mu:.1f} {label:12s} "
                      f"{r['status']:10s} sigma_p/sigma_c={sp:.5f} ({r['rel_diff']:+.2e})  {wall:7.1f} s  "
                      f"{r['total_sweeps']:9d} sweeps", flush=True)
    df = pd.DataFrame(rows)
    if args.csv:
        _atomic(args.csv, lambda path: df.to_csv(path, index=False))
    first = df[df.setting == settings[0][0]]
    parts = []
    for label, _ in settings:
        g = df[df.setting == label]
        parts.append(f"{label}: max |sigma_p - ref| {g.rel_diff.abs().max():.2%} ({int((g.rel_diff.abs() > 0.005).sum())}"
                     f"/{len(g)} above 0.5 %), sweeps {g.total_sweeps.sum() / first.total_sweeps.sum():.3f}x, "
                     f"wall {g.wall_time.sum() / first.wall_time.sum():.2f}x")
    rf = df[df.setting == "reference"]
    print(f"summary over {len(rf)} crushes of the {args.disk_set} set, law {base.get('bond_law')} "
          f"(reference tol {args.ref_tol:g}, load step /2, uncapped: {rf.wall_time.sum():.0f} s): " + "; ".join(parts))


if __name__ == "__main__":
    main()

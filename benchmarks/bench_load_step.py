"""Is σp converged in the load step? Each bond law under a sequence of halved load steps.

For one disk (``--nv``, ``--lam``, ``--seed``; the workflow config's d, pole and crush settings,
without the post-peak cap) and each μs of ``--mu``, every law of ``--laws`` is crushed at each
load step of ``--steps`` (Δ(F/d)/σc per step; refine by halving). It prints σp/σc per run and,
per (law, μs), the change of σp between the two finest steps and the ratio of σp at the
coarsest to the finest step, then a one-line verdict per law: converged when the two finest steps
agree within ``--within`` (0.5 %) at every μs.

    python benchmarks/bench_load_step.py [--config config/config.yaml] [--nv 200] [--lam 0.8]
        [--seed 1] [--mu 0 0.3] [--laws side-plastic side-brittle point point-plastic]
        [--steps 4e-3 2e-3 1e-3 5e-4] [--tol X] [--csv FILE]

docs/model.md ("Bond laws and the load step") reports its default run.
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
from bcm.params import InputError  # noqa: E402
from bcm.scenes import BOND_LAWS  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_crush import _atomic  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="config/config.yaml")
    ap.add_argument("--nv", type=int, default=200)
    ap.add_argument("--lam", type=float, default=0.8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--mu", type=float, nargs="+", default=[0.0, 0.3])
    ap.add_argument("--laws", nargs="+", default=list(BOND_LAWS), choices=BOND_LAWS)
    ap.add_argument("--steps", type=float, nargs="+", default=[4e-3, 2e-3, 1e-3, 5e-4])
    ap.add_argument("--within", type=float, default=0.005)
    ap.add_argument("--max-stress-ratio", type=float, default=30.0,
                    help="censoring load (sigma_c d) of these runs; above every peak of the plastic laws")
    ap.add_argument("--tol", type=float, help="solver tolerance of these runs (default: the config's)")
    ap.add_argument("--csv", help="write the per-run table here")
    args = ap.parse_args(argv)
    if len(args.steps) < 2 or any(s <= 0 or s > 0.5 for s in args.steps):
        ap.error("--steps: at least two load steps in (0, 0.5]")
    with open(args.config) as fh:
        config = yaml.safe_load(fh)
    base = {k: v for k, v in config["crush"].items() if k in CrushParams.names()}
    base.update(post_peak_sweeps=None, max_stress_ratio=args.max_stress_ratio)
    if args.tol is not None:
        base["tol"] = args.tol
    try:  # the ranges of CrushParams, before any crush runs
        CrushParams(**base).validate()
    except InputError as exc:
        ap.error(str(exc))
    tess = generate(config["d"], n_v=args.nv, lam=args.lam, seed=args.seed, pole=config["pole"],
                    boundary_sides=config.get("boundary_sides"))
    steps = sorted(args.steps, reverse=True)
    rows = []
    for law in args.laws:
        for mu in args.mu:
            for step in steps:
                t = time.perf_counter()
                s = crush(tess, CrushParams(**{**base, "bond_law": law, "mu_s": mu, "load_step": step})).summary
                rows.append(dict(law=law, mu_s=mu, load_step=step, status=s["status"],
                                 sigma_p_over_sigma_c=s["sigma_p_over_sigma_c"], n_steps=s["n_steps"],
                                 broken_bonds_at_peak=s["broken_bonds_at_peak"], total_sweeps=s["total_sweeps"],
                                 wall_time=time.perf_counter() - t))
                r = rows[-1]
                print(f"{law:13s} mu_s={mu:.1f} load_step={step:.1e}  {r['status']:10s} "
                      f"sigma_p/sigma_c={r['sigma_p_over_sigma_c']:.5f}  steps={r['n_steps']:6d}  "
                      f"broken at peak={r['broken_bonds_at_peak']:5d}  {r['wall_time']:6.1f} s", flush=True)
    df = pd.DataFrame(rows)
    if args.csv:
        _atomic(args.csv, lambda path: df.to_csv(path, index=False))
    verdicts = []
    for law, g in df.groupby("law", sort=False):
        ok = True
        for mu, h in g.groupby("mu_s"):
            sp = h.sort_values("load_step", ascending=False).sigma_p_over_sigma_c.to_numpy()
            last = sp[-1] / sp[-2] - 1.0
            ok &= abs(last) <= args.within
            print(f"{law:13s} mu_s={mu:.1f}: sigma_p {sp[0]:.4f} -> {sp[-1]:.4f} (coarsest/finest {sp[0] / sp[-1]:.2f}x), "
                  f"last halving {last:+.2%}")
        verdicts.append(f"{law} {'converged' if ok else 'NOT converged'}")
    print(f"summary (n_v={args.nv}, lambda={args.lam}, seed {args.seed}, load steps {steps[0]:g}..{steps[-1]:g}, "
          f"within {args.within:.1%} at the last halving): " + "; ".join(verdicts))


if __name__ == "__main__":
    main()

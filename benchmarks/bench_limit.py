"""Speed of the limit-analysis bound (bcm.limit): HiGHS interior point (the default) vs dual simplex.

Every crush of the workflow also solves this LP (the σ_LP column of its
summary), so at n_v = 1000 its cost is a sizeable part of a crush job: in the
timed full run (simplex) a crush job spent ~40 s outside the crush loop at
n_v = 1000, ~10 s at 500 and ~3 s below 300. For each disk this prints
both methods' wall time, measured one after the other in this run, their
ratio, and the agreement of status and optimum. Exit status 1 if they
disagree (status, or optimum by more than 1e-8 relative).

    python benchmarks/bench_limit.py [--nv 250 500 1000] [--mu 0.3] [--seed 1] [--lam 0.8]
"""

import argparse
import os
import sys
import time

# this repository's bcm/, whatever bcm is installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bcm.limit import limit_load  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

SIGMA_C = 1e7  # Pa; σ_LP/σc does not depend on it
PLATEN_FRICTION = 0.3  # the workflow's default


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nv", type=int, nargs="+", default=[250, 500, 1000], help="cells per disk (each >= 10)")
    ap.add_argument("--mu", type=float, nargs="+", default=[0.3], help="side friction μs (each >= 0)")
    ap.add_argument("--seed", type=int, default=1, help="tessellation seed")
    ap.add_argument("--lam", type=float, default=0.8, help="minimum seed spacing λ, in [0, 1]")
    a = ap.parse_args(argv)
    if any(n < 10 for n in a.nv):
        ap.error(f"--nv: every value must be >= 10 (got {a.nv})")
    if any(not (m >= 0.0) for m in a.mu):
        ap.error(f"--mu: every value must be >= 0 (got {a.mu})")
    if not 0.0 <= a.lam <= 1.0:
        ap.error(f"--lam: must be in [0, 1] (got {a.lam})")

    print(f"limit-analysis LP, d = 1 cm, λ = {a.lam}, seed {a.seed}, σc = {SIGMA_C:g} Pa, platen friction {PLATEN_FRICTION}")
    print("| n_v | μs | variables | constraints | status | σ_LP/σc | simplex (s) | interior point (s) | speed-up | optimum rel. difference |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    ok = True
    for nv in a.nv:
        tess = generate(0.01, n_v=nv, lam=a.lam, seed=a.seed)
        for mu in a.mu:
            res, wall = {}, {}
            for method in ("highs-ds", "highs-ipm"):
                t0 = time.perf_counter()
                res[method] = limit_load(tess, SIGMA_C, mu, PLATEN_FRICTION, method=method)
                wall[method] = time.perf_counter() - t0
            ds, ipm = res["highs-ds"], res["highs-ipm"]
            same = ds.status == ipm.status
            rel = abs(ipm.sigma_over_sigma_c / ds.sigma_over_sigma_c - 1.0) if ds.status == "bounded" == ipm.status else float("nan")
            if not same or rel > 1e-8:
                ok = False
            status = ds.status if same else f"{ds.status} / {ipm.status} (DIFFER)"
            print(f"| {nv} | {mu:g} | {ds.n_variables} | {ds.n_constraints} | {status} | {ds.sigma_over_sigma_c:.6g} | "
                  f"{wall['highs-ds']:.2f} | {wall['highs-ipm']:.2f} | {wall['highs-ds'] / wall['highs-ipm']:.1f} | {rel:.1e} |", flush=True)
    print("summary: " + ("interior point and simplex agree on every disk" if ok else "METHODS DISAGREE"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

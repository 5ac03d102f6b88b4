"""The break load of each two-cell rung in LMGC90 and in bcm, by bisection of the load factor.

For each rung of rungs.py the load factor F/F* (F* the analytic break load) is bisected on
[0, 1.001]: a factor holds when every bond point keeps its cohesion for 10 steps. The codes:
LMGC90, bcm's ``point`` law (``bcm``) and bcm's ``lmgc90`` law with LMGC90's warm start
(``bcm_lmgc90``). Writes one row per rung and code (the last factor that held, the first that
broke):

    python benchmarks/peers/lmgc90/bisect_rungs.py [--halvings 11] --csv results/tables/peer_lmgc90_rungs.csv
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import rungs  # noqa: E402


def bisect(run, name, halvings):
    lo, hi = 0.0, 1.001
    for _ in range(halvings):
        mid = 0.5 * (lo + hi)
        if run(name, mid)["broke_at"] >= 0:
            hi = mid
        else:
            lo = mid
    return lo, hi


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--halvings", type=int, default=11)
    ap.add_argument("--codes", nargs="+", default=["lmgc90", "bcm", "bcm_lmgc90"])
    ap.add_argument("--csv", type=Path, required=True)
    a = ap.parse_args(argv)
    runs = {"lmgc90": rungs.run_lmgc90, "bcm": rungs.run_bcm, "bcm_lmgc90": rungs.run_bcm_lmgc90}
    rows = []
    for name in rungs.RUNGS:
        for code in a.codes:
            lo, hi = bisect(runs[code], name, a.halvings)
            rows.append(dict(rung=name, code=code, break_load=rungs.rung(name)[2], holds=lo, breaks=hi))
            print(rows[-1], flush=True)
            pd.DataFrame(rows).to_csv(a.csv, index=False)


if __name__ == "__main__":
    main()

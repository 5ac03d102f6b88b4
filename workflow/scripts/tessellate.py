"""Snakemake script: one tessellation. Every determinant comes from params (never wildcards)."""
import os
import sys
import time

# Use the engine whose sources are this rule's `engine` input (they are in the cache key).
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(snakemake.input.engine[0]))))

from bcm.io import save_tessellation  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

p = dict(snakemake.params.tess)
p.pop("versions")
t0 = time.perf_counter()
with open(snakemake.log[0], "w") as log:
    size = {"n_v": p["n_v"]} if p["n_v"] is not None else {"d0": p["d0"]}
    tess = generate(p["d"], lam=p["lam"], seed=p["seed"], boundary_sides=p["boundary_sides"],
                    pole=p["pole"], **size)
    save_tessellation(tess, snakemake.output[0])
    print(f"{tess.n_cells} cells, {time.perf_counter() - t0:.2f} s, params {tess.params}", file=log)

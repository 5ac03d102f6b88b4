"""Snakemake script: the limit-analysis (rigid-plastic) upper bound on sigma_p of one disk.

Writes {"status", "sigma_over_sigma_c", "wall_time"} (s) as JSON. An LP failure is a result
("error: ..."), not a failed job: the bound is context for the figures, never a crush's input.
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(snakemake.input.engine[0]))))

from bcm.io import load_tessellation, write_json  # noqa: E402
from bcm.limit import limit_load  # noqa: E402

p = snakemake.params.limit
tess = load_tessellation(snakemake.input.tess)
for k in ("lam", "seed"):  # the tessellation file must be the one the params describe
    assert tess.params[k] == p["tessellation"][k], (k, tess.params[k], p["tessellation"][k])
t0 = time.perf_counter()
try:
    lim = limit_load(tess, p["sigma_c"], p["mu_s"], p["platen_friction"])
    out = {"status": lim.status, "sigma_over_sigma_c": lim.sigma_over_sigma_c}
except Exception as e:  # noqa: BLE001 - reported in the result, see the docstring
    out = {"status": f"error: {e}", "sigma_over_sigma_c": float("nan")}
out["wall_time"] = time.perf_counter() - t0
write_json(out, snakemake.output[0])
with open(snakemake.log[0], "w") as log:
    print(f"limit {out}", file=log)

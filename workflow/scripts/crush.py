"""Snakemake script: one Brazilian test. Every determinant comes from params (never wildcards)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(snakemake.input.engine[0]))))

import pandas as pd  # noqa: E402

from bcm.brazilian import CrushParams, crush  # noqa: E402
from bcm.io import load_tessellation, write_json, write_parquet  # noqa: E402
from bcm.limit import limit_load  # noqa: E402

run = snakemake.params.run
params = CrushParams(**run["crush"])
params.validate()
tess = load_tessellation(snakemake.input.tess)
# The tessellation file must be the one the params describe (guards against a stale path).
for k in ("lam", "seed"):
    assert tess.params[k] == run["tessellation"][k], (k, tess.params[k], run["tessellation"][k])

out = {os.path.basename(f).split(".", 1)[1]: f for f in snakemake.output}
with open(snakemake.log[0], "w") as log:
    sys.stderr = log  # progress lines go to the log
    res = crush(tess, params, progress=True)
    sys.stderr = sys.__stderr__
    summary = dict(res.summary)
    # Context: the rigid-plastic (limit-analysis) upper bound on sigma_p for the same disk.
    try:
        lim = limit_load(tess, params.sigma_c, params.mu_s, params.platen_friction)
        summary["limit"] = {"status": lim.status, "sigma_over_sigma_c": lim.sigma_over_sigma_c}
    except Exception as e:  # the LP is context only; never fail a crush because of it
        summary["limit"] = {"status": f"error: {e}", "sigma_over_sigma_c": float("nan")}
    summary["run"] = run
    network = res.network if res.network is not None else pd.DataFrame({"snapshot": pd.Series([], dtype=str)})
    write_parquet(res.series, out["series.parquet"])
    write_parquet(network, out["network.parquet"])
    write_parquet(res.bonds, out["bonds.parquet"])
    write_json(summary, out["summary.json"])
    print(f"status={summary['status']} sigma_p/sigma_c={summary['sigma_p_over_sigma_c']:.4f} "
          f"steps={summary['n_steps']} wall={summary['wall_time']:.1f} s limit={summary['limit']}", file=log)

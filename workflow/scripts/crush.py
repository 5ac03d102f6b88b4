"""Snakemake script: one Brazilian test. Every determinant comes from params (never wildcards)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(snakemake.input.engine[0]))))

import pandas as pd  # noqa: E402

from bcm.brazilian import CrushParams, crush  # noqa: E402
from bcm.io import load_tessellation, write_json, write_parquet  # noqa: E402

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
    try:
        res = crush(tess, params, progress=True)
    finally:  # an error's traceback goes to the job's stderr too, not only to the log
        sys.stderr = sys.__stderr__
    summary = dict(res.summary)
    summary["run"] = run
    network = res.network if res.network is not None else pd.DataFrame({"snapshot": pd.Series([], dtype=str)})
    write_parquet(res.series, out["series.parquet"])
    write_parquet(network, out["network.parquet"])
    write_parquet(res.bonds, out["bonds.parquet"])
    write_json(summary, out["summary.json"])
    print(f"status={summary['status']} sigma_p/sigma_c={summary['sigma_p_over_sigma_c']:.4f} "
          f"steps={summary['n_steps']} wall={summary['wall_time']:.1f} s", file=log)

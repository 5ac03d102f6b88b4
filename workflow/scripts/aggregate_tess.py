"""Snakemake script: Fig 1 data, the cell outlines of each tessellation as list columns."""
import os
import sys

import pandas as pd

# this project's bcm/, not an installed one
sys.path.insert(0, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
from bcm.io import read_parquet_metadata, write_parquet  # noqa: E402

rows = []
for item, path in zip(snakemake.params.runs, snakemake.input.tess):
    v = pd.read_parquet(path)
    meta = read_parquet_metadata(path)["params"]
    rows.append({**item, "n_cells": int(v.cell.nunique()), "seed": meta["seed"], "n_v": meta["n_v"],
                 "d": meta["d"], "d0": meta["d0"], "cell": v.cell.tolist(), "x": v.x.tolist(),
                 "y": v.y.tolist(), "n_short_sides": meta.get("n_short_sides"),
                 "min_side_over_d0": meta.get("min_side_over_d0")})
write_parquet(pd.DataFrame(rows), snakemake.output[0])

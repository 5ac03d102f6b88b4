"""Snakemake script: one Parquet per figure, one row per run.

Columns: the figure's labels (sweep values, sample), the scalar summary entries, the tessellation
parameters (tess_*), the crush parameters (p_*), the limit-analysis bound (limit_*, for the
figures whose aggregate has `limit` inputs), and as list columns the series (s_<col>), the
contact network (net_<col>) and the cell outlines (cells_*) when the figure needs them.
"""
import json
import os
import sys

import pandas as pd

# this project's bcm/, not an installed one
sys.path.insert(0, os.path.dirname(os.path.dirname(snakemake.scriptdir)))  # noqa: F821
from bcm.io import write_parquet  # noqa: E402

needs = snakemake.params.needs
items = snakemake.params.runs
series = iter(snakemake.input.series)
network = iter(snakemake.input.network)
tess = iter(snakemake.input.tess)
limits = iter(snakemake.input.limit)
rows = []
for item, spath in zip(items, snakemake.input.summary):
    with open(spath) as f:
        s = json.load(f)
    row = dict(item)
    row.update({k: v for k, v in s.items() if not isinstance(v, (dict, list))})
    row.update({f"tess_{k}": v for k, v in s["tessellation"].items() if not isinstance(v, (dict, list))})
    row.update({f"p_{k}": v for k, v in s["params"].items()})
    if snakemake.input.limit:
        with open(next(limits)) as f:
            row.update({f"limit_{k}": v for k, v in json.load(f).items()})
    if needs["series"]:
        df = pd.read_parquet(next(series), columns=needs["series"])
        row.update({f"s_{c}": df[c].tolist() for c in needs["series"]})
    if needs["network"]:
        df = pd.read_parquet(next(network))
        row.update({f"net_{c}": df[c].tolist() for c in df.columns})
    if needs["tess"]:
        df = pd.read_parquet(next(tess))
        row.update({"cells_cell": df.cell.tolist(), "cells_x": df.x.tolist(), "cells_y": df.y.tolist()})
    rows.append(row)
df = pd.DataFrame(rows)
for c in df.columns:  # mixed None/float columns (e.g. tess_n_v vs tess_d0) -> float
    if df[c].dtype == object and all(v is None or isinstance(v, (int, float)) for v in df[c]):
        df[c] = pd.to_numeric(df[c])
write_parquet(df, snakemake.output[0])
with open(snakemake.log[0], "w") as log:
    print(f"{len(df)} runs; status counts: {df.status.value_counts().to_dict()}", file=log)

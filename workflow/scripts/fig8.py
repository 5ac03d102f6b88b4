"""Fig 8: normal-force network just before rupture, line width proportional to the force.

Branch vectors between the centroids of touching cells (and from a cell to its platen contact)
carrying compression; tensile sides thin green. Snapshot "pre_rupture" if the disk failed,
else "peak" (title says which).
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))
import figlib  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402

figlib.style()
r = pd.read_parquet(snakemake.input.data).iloc[0]
net = pd.DataFrame({c[4:]: r[c] for c in r.index if c.startswith("net_")})
snap = "pre_rupture" if (net.get("snapshot", pd.Series(dtype=str)) == "pre_rupture").any() else "peak"
net = net[net.snapshot == snap].copy()
net["fn"] = net.fn1 + net.fn2
plat = net.kind == "platen"
net.loc[plat, "xa"] = 0.5 * (net.x1[plat] + net.x2[plat])
net.loc[plat, "ya"] = 0.5 * (net.y1[plat] + net.y2[plat])
seg = np.stack([net[["xa", "ya"]].to_numpy(), net[["xb", "yb"]].to_numpy()], axis=1) * 1e3
fn = net.fn.to_numpy()
fmax = fn.max() if len(fn) and fn.max() > 0 else 1.0
fig, ax = plt.subplots(figsize=(5.5, 5.5))
cell, x, y = (np.asarray(r[c]) for c in ("cells_cell", "cells_x", "cells_y"))
polys = figlib.cell_polygons(cell, x, y)
ax.add_collection(PolyCollection(polys, facecolors="none", edgecolors="0.8", linewidths=0.3))
comp = fn > 0
ax.add_collection(LineCollection(seg[comp], colors="k", linewidths=4.0 * fn[comp] / fmax))
ax.add_collection(LineCollection(seg[fn < 0], colors="tab:green", linewidths=0.4))
ax.autoscale_view()
ax.set_aspect("equal")
ax.grid(False)
ax.set_xlabel("x (mm)")
ax.set_ylabel("y (mm)")
ax.set_title(rf"normal forces ({snap}), $\lambda$ = {r.lam:g}, $n_v$ = {r.n_cells}, $\mu_s$ = {r.p_mu_s:g}; status {r.status}", fontsize=9)
figlib.save(fig, snakemake)
out = net[["kind", "cell_a", "cell_b", "xa", "ya", "xb", "yb", "fn", "ft", "f_c", "critical_tension", "critical_shear"]]
out.assign(snapshot=snap, fn_over_max=fn / fmax).to_csv(snakemake.output.table, index=False)

"""Fig 4: incipient cracking, compressive (red) and tensile (green) contacts, lambda = 0 and 0.8.

Snapshot "pre_rupture" (the last state before the bond graph splits) when the disk failed,
else the peak state (the panel title says which).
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
df = pd.read_parquet(snakemake.input.data)
fig, axes = plt.subplots(1, len(df), figsize=(4.5 * len(df), 4.5), squeeze=False)
rows = []
for ax, (_, r) in zip(axes[0], df.iterrows()):
    cell, x, y = (np.asarray(r[c]) for c in ("cells_cell", "cells_x", "cells_y"))
    polys = figlib.cell_polygons(cell, x, y)
    ax.add_collection(PolyCollection(polys, facecolors="0.93", edgecolors="0.6", linewidths=0.4))
    net = pd.DataFrame({c[4:]: r[c] for c in df.columns if c.startswith("net_")})
    snap = "pre_rupture" if (net.get("snapshot", pd.Series(dtype=str)) == "pre_rupture").any() else "peak"
    net = net[net.snapshot == snap]
    inter = net[net.kind != "platen"]
    fn = (inter.fn1 + inter.fn2).to_numpy()
    seg = np.stack([inter[["xa", "ya"]].to_numpy(), inter[["xb", "yb"]].to_numpy()], axis=1) * 1e3
    scale = np.abs(fn).max() if len(fn) else 1.0
    for mask, colour, label in ((fn > 0, "tab:red", "compressive"), (fn < 0, "tab:green", "tensile")):
        ax.add_collection(LineCollection(seg[mask], colors=colour, linewidths=0.3 + 3.0 * np.abs(fn[mask]) / scale, label=label))
    crit = inter.critical_tension.to_numpy(bool) | inter.critical_shear.to_numpy(bool)
    mid = seg.mean(axis=1)
    ax.plot(mid[crit, 0], mid[crit, 1], "k.", ms=3, label="critical side")
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.grid(False)
    ax.set_title(rf"$\lambda$ = {r.lam:g} ({snap}, status {r.status}, $\sigma_p/\sigma_c$ = {r.sigma_p_over_sigma_c:.2f})", fontsize=9)
    ax.set_xlabel("x (mm)")
    rows.append(dict(lam=r.lam, snapshot=snap, status=r.status, sigma_p_over_sigma_c=r.sigma_p_over_sigma_c,
                     n_compressive=int((fn > 0).sum()), n_tensile=int((fn < 0).sum()), n_critical=int(crit.sum()),
                     broken_bonds_at_peak=r.broken_bonds_at_peak, n_cells=r.n_cells))
axes[0][0].set_ylabel("y (mm)")
axes[0][-1].legend(loc="upper right", fontsize=8)
figlib.save(fig, snakemake)
pd.DataFrame(rows).to_csv(snakemake.output.table, index=False)

"""Fig 1: Voronoi meshes of the disk at lambda = 0 and 0.8."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))
import figlib  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

figlib.style()
df = pd.read_parquet(snakemake.input.data)
fig, axes = plt.subplots(1, len(df), figsize=(4 * len(df), 4), squeeze=False)
rows = []
for ax, (_, r) in zip(axes[0], df.iterrows()):
    cell, x, y = np.asarray(r.cell), np.asarray(r.x), np.asarray(r.y)
    polys = figlib.cell_polygons(cell, x, y)
    areas = np.array([0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], 1)) - np.dot(p[:, 1], np.roll(p[:, 0], 1))) for p in polys])
    ax.add_collection(PolyCollection(polys, facecolors=plt.cm.viridis(areas / areas.max()), edgecolors="k", linewidths=0.5, alpha=0.8))
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_title(rf"$\lambda$ = {r.lam:g}, $n_v$ = {r.n_cells}")
    ax.set_xlabel("x (mm)")
    ax.grid(False)
    cv = areas.std() / areas.mean()
    rows.append(dict(lam=r.lam, seed=r.seed, n_cells=r.n_cells, d=r.d, cell_area_cv=cv,
                     n_short_sides=r.n_short_sides, min_side_over_d0=r.min_side_over_d0))
axes[0][0].set_ylabel("y (mm)")
fig.suptitle("Bonded-cell meshes (colour: cell area / max)")
figlib.save(fig, snakemake)
pd.DataFrame(rows).to_csv(snakemake.output.table, index=False)

"""Fig 5: sigma_a vs eps_a for each sigma_c; inset normalised by sigma_c."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))
import figlib  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

figlib.style()
df = pd.read_parquet(snakemake.input.data).sort_values(["sample", "sigma_c_set"])
fig, ax = plt.subplots(figsize=(6, 4.5))
ins = ax.inset_axes([0.58, 0.52, 0.38, 0.42])
colours = plt.cm.viridis(np.linspace(0, 0.9, df.sigma_c_set.nunique()))
cmap = dict(zip(sorted(df.sigma_c_set.unique()), colours))
for _, r in df.iterrows():
    e, s = np.asarray(r.s_strain), np.asarray(r.s_sigma_F)
    lab = rf"$\sigma_c$ = {r.sigma_c_set / 1e6:g} MPa" + (" (no failure)" if r.status != "failed" else "")
    ax.plot(e * 1e3, s / 1e6, color=cmap[r.sigma_c_set], lw=1.2, label=lab if r["sample"] == 0 else None)
    ins.plot(e * 1e3, s / r.sigma_c_set, color=cmap[r.sigma_c_set], lw=1.0)
ax.set_xlabel(r"$\varepsilon_a$ ($10^{-3}$)")
ax.set_ylabel(r"$\sigma_a$ (MPa)")
ax.set_yscale("symlog", linthresh=0.1)
ax.legend(loc="upper left", fontsize=8)
ins.set_xlabel(r"$\varepsilon_a$ ($10^{-3}$)", fontsize=8)
ins.set_ylabel(r"$\sigma_a/\sigma_c$", fontsize=8)
ins.tick_params(labelsize=7)
r0 = df.iloc[0]
ax.set_title(rf"$\mu_s$ = {r0.p_mu_s:g}, $\lambda$ = {r0.tess_lam:g}, $n_v$ = {r0.n_cells}", fontsize=10)
figlib.save(fig, snakemake)
cols = ["sigma_c_set", "sample", "tess_seed", "n_cells", "status", "sigma_p", "sigma_p_over_sigma_c", "strain_at_peak",
        "n_steps", "nonconverged_steps_to_peak", "limit_status", "limit_sigma_over_sigma_c", "wall_time"]
df[cols].to_csv(snakemake.output.table, index=False)

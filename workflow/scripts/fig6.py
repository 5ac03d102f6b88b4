"""Fig 6: <sigma_p>/sigma_c vs mu_s with standard-deviation bars.

Runs that did not fail ("no_failure": the disk held up to max_stress_ratio x sigma_c) are
right-censored: they are not in the mean (which is over failed runs) but are drawn as open
triangles at the stress they held, and the fraction that failed is written at each point.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))
import figlib  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

figlib.style()
ci = snakemake.params.stats["ci"]
df = pd.read_parquet(snakemake.input.data)
t = figlib.fig6_table(df, ci)
# constrained layout: the legend below the axes (fig.legend "outside") gets its own room, so it can
# never cover data, whatever the values (the mu_s 0.6-1 points and their bars fill the right side)
fig, ax = plt.subplots(figsize=(5.5, 4.2), layout="constrained")
ax.errorbar(t.mu_s, t["mean"], yerr=t["std"], fmt="o-", color="tab:blue", capsize=3,
            label=r"failed runs: mean $\pm$ s.d.")
nf = df[~figlib.failed(df)]
if len(nf):
    ax.plot(nf.mu_s_set, nf.sigma_p_over_sigma_c, "^", mfc="none", color="tab:red", ms=6,
            label="did not fail (censored: held at least this)")
for _, r in t.iterrows():
    if r.fraction_failed < 1:
        ax.annotate(f"{int(r.n_failed)}/{int(r.n)}", (r.mu_s, r["mean"] if np.isfinite(r["mean"]) else 0), textcoords="offset points",
                    xytext=(4, -12), fontsize=7)
ax.plot([0, 1], [figlib.PAPER["sp_mu0"], figlib.PAPER["sp_mu1"]], "k*", ms=9, label="paper (Fig. 6 end points)")
ax.set_xlabel(r"$\mu_s$")
ax.set_ylabel(r"$\langle\sigma_p\rangle/\sigma_c$")
r0 = df.iloc[0]
ax.set_title(rf"$\sigma_c$ = {r0.p_sigma_c / 1e6:g} MPa, $\lambda$ = {r0.tess_lam:g}, $n_v$ = {int(r0.tess_n_v)}", fontsize=10)
h, lab = ax.get_legend_handles_labels()
o = sorted(range(len(lab)), key=lambda i: not lab[i].startswith("failed runs"))  # the mean first
fig.legend([h[i] for i in o], [lab[i] for i in o], fontsize=7, loc="outside lower center", ncol=3,
           columnspacing=1.2, handletextpad=0.4)
figlib.save(fig, snakemake)
t.to_csv(snakemake.output.table, index=False)

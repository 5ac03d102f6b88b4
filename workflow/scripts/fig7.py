"""Fig 7: (a) survival probability vs sigma_a (log-log) with Weibull fits for the smallest and
largest lambda; (b) Weibull modulus m vs lambda with intervals; (c) sigma_p and sigma_w vs lambda
with the prediction sigma_w Gamma(1 + 1/m).

Weibull by censoring-aware MLE with the (N-2)/(N-0.68) unbiasing factor and a Monte Carlo pivot
interval (figlib). Runs that did not fail are right-censored at the stress they held.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))
import figlib  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

figlib.style()
st = snakemake.params.stats
df = pd.read_parquet(snakemake.input.data)
t = figlib.fig7_table(df, st)
fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
ends = [t.lam.min(), t.lam.max()]
colours = {ends[0]: "tab:red", ends[1]: "tab:blue"}
ps_min = 1.0  # the smallest plotted survival probability: the fits are shown down to a third of it
for lam in ends:
    g = df[df.lam == lam]
    x = g[figlib.failed(g)].sigma_p.to_numpy()
    r = t[t.lam == lam].iloc[0]
    if len(x):
        xs, ps = figlib.median_rank_survival(x, len(g))
        ax[0].loglog(xs / 1e6, ps, "o", color=colours[lam], mfc="none", label=rf"$\lambda$ = {lam:g} ({len(x)}/{len(g)} failed)")
        ps_min = min(ps_min, ps.min())
    if np.isfinite(r.m):
        s = np.geomspace(max(x.min() * 0.7, 1e-12), x.max() * 1.3, 200) if len(x) else np.array([])
        ax[0].loglog(s / 1e6, np.exp(-((s / r.sigma_w) ** r.m)), "-", color=colours[lam], label=rf"Weibull $m$ = {r.m:.1f}")
ax[0].set_ylim(ps_min / 3, 1.5)
ax[0].set_xlabel(r"$\sigma_a$ (MPa)")
ax[0].set_ylabel(r"$P_s$")
ax[0].legend(fontsize=7)
ax[0].set_title("(a) survival probability", fontsize=10)
ok = np.isfinite(t.m)
ax[1].errorbar(t.lam[ok], t.m[ok], yerr=[(t.m - t.m_lo)[ok], (t.m_hi - t.m)[ok]], fmt="o-", capsize=3,
               label=f"MLE, unbiased, {st['ci']:.0%} CI")
ax[1].plot([0, 0.8], [figlib.PAPER["m_lam0"], figlib.PAPER["m_lam08"]], "k*", ms=9, label="paper")
ax[1].set_xlabel(r"$\lambda$")
ax[1].set_ylabel(r"Weibull modulus $m$")
ax[1].legend(fontsize=7)
ax[1].set_title("(b)", fontsize=10)
ax[2].errorbar(t.lam, t.sigma_p_mean / t.sigma_c, yerr=t.sigma_p_std / t.sigma_c, fmt="s-", capsize=3, label=r"$\langle\sigma_p\rangle$ (failed runs)")
ax[2].errorbar(t.lam, t.sigma_w / t.sigma_c, yerr=[(t.sigma_w - t.sigma_w_lo) / t.sigma_c, (t.sigma_w_hi - t.sigma_w) / t.sigma_c],
               fmt="^-", capsize=3, label=r"$\sigma_w$")
ax[2].plot(t.lam, t.sigma_p_pred / t.sigma_c, "o", mfc="none", ms=9, color="k", label=r"$\sigma_w\Gamma(1+1/m)$")
ax[2].set_xlabel(r"$\lambda$")
ax[2].set_ylabel(r"stress / $\sigma_c$")
ax[2].legend(fontsize=7)
ax[2].set_title("(c)", fontsize=10)
r0 = df.iloc[0]
fig.suptitle(rf"$n_v$ = {int(r0.tess_n_v)}, $\mu_s$ = {r0.p_mu_s:g}, $\sigma_c$ = {r0.p_sigma_c / 1e6:g} MPa", fontsize=10)
fig.tight_layout()
figlib.save(fig, snakemake)
t.to_csv(snakemake.output.table, index=False)

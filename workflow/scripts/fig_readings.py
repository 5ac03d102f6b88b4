"""The readings figure: per headline reading, (a) Fig 6's σp/σc vs μs, (b) Fig 7's Weibull m vs λ,
(c) Fig 9's size exponent b, each over the paper's values (black stars). Reads
results/tables/readings.csv (the numbers shown); the screen's readings are drawn thin in (a)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))  # noqa: F821
import figlib  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

figlib.style()
t = pd.read_csv(snakemake.input.table)  # noqa: F821
P = figlib.PAPER
fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), gridspec_kw={"width_ratios": [1.6, 1, 1]})
head = t[t.stage == "headline"]
names = list(dict.fromkeys(head.reading))
colors = dict(zip(names, plt.cm.tab10.colors))


def err(g):
    lo = np.where(np.isfinite(g.lo), g.value - g.lo, 0.0)
    hi = np.where(np.isfinite(g.hi), g.hi - g.value, 0.0)
    return np.vstack([lo, hi])


ax = axes[0]
for name, g in t[(t.stage == "screen") & t.quantity.str.match(r"sp_mu[0-9.]+$")].groupby("reading", sort=False):
    mu = g.quantity.str.removeprefix("sp_mu").astype(float)
    ax.plot(mu, g.value, "-", color="0.75", lw=0.8, zorder=1)
for name in names:
    g = head[(head.reading == name) & head.quantity.str.match(r"sp_mu[0-9.]+$")]
    mu = g.quantity.str.removeprefix("sp_mu").astype(float)
    ax.errorbar(mu, g.value, yerr=err(g), fmt="o-", capsize=3, color=colors[name], label=name, zorder=3)
ax.plot([0, 1], [P["sp_mu0"], P["sp_mu1"]], "k*", ms=11, label="paper", zorder=4)
ax.set_yscale("log")
ax.set_xlabel(r"$\mu_s$")
ax.set_ylabel(r"$\langle\sigma_p\rangle/\sigma_c$ (fractured disks)")
ax.set_title("(a) Fig 6 (grey: screen readings)", fontsize=10)
ax.legend(fontsize=6.5, loc="upper left")

ax = axes[1]
for k, name in enumerate(names):
    g = head[(head.reading == name) & head.quantity.str.startswith("m_lam")]
    lam = g.quantity.str.removeprefix("m_lam").astype(float) + 0.015 * (k - len(names) / 2)
    ax.errorbar(lam, g.value, yerr=err(g), fmt="o-", capsize=3, color=colors[name])
ax.plot([0, 0.8], [P["m_lam0"], P["m_lam08"]], "k*", ms=11)
ax.set_xlabel(r"$\lambda$")
ax.set_ylabel("Weibull modulus $m$")
ax.set_title("(b) Fig 7", fontsize=10)

ax = axes[2]
for k, name in enumerate(names):
    g = head[(head.reading == name) & (head.quantity == "b_lam0.8")]
    ax.errorbar([k], g.value, yerr=err(g), fmt="o", capsize=3, color=colors[name])
ax.axhline(P["b_lam08"], color="k", ls="--", lw=1)
ax.plot([-0.5], [P["b_lam08"]], "k*", ms=11)
ax.set_xticks(range(len(names)))
ax.set_xticklabels([n.replace("|", "\n") for n in names], fontsize=6.5)
ax.set_xlim(-0.8, len(names) - 0.5)
ax.set_ylabel(r"size exponent $b$ ($\lambda$ = 0.8)")
ax.set_title("(c) Fig 9", fontsize=10)
fig.tight_layout()
figlib.save(fig, snakemake)  # noqa: F821

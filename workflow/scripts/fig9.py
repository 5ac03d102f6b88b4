"""Fig 9: size effect. (a) sigma_p/sigma_c vs n_v at lambda = 0.8 for constant d (varying d0) and
constant d0 (varying d), power law A n_v^-b with a bootstrap interval of b; (b) lambda = 0 vs 0.8.

Means and error bars (standard deviation) over the failed runs; a point where some runs did
not fail is drawn open and annotated (k/n failed) and is left out of the fit if fewer than half
failed (its mean would be biased low).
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
P = figlib.fig9_points(df, st["ci"])
FITS = figlib.fig9_fits(P, st)


def draw_points(a, q, mk, col, label):
    """Mean ± s.d. per point: filled where every disk failed, open where some held (censored)."""
    for full in (True, False):
        qq = q[q.n_failed == q.n] if full else q[q.n_failed < q.n]
        a.errorbar(qq.n_v, qq["mean"], yerr=qq["std"], fmt=mk, color=col, mfc=col if full else "none", capsize=3,
                   label=label if full else None)


fig, ax = plt.subplots(1, 2, figsize=(11, 4.3))
# the two series meet at equal n_v (scaled copies of one disk give the same sigma_p/sigma_c): their
# k/n labels go above (constant d) and below (constant d0) the point so they do not overlap
styles = {"const_d": ("o", "tab:green", "constant d, varying $d_0$", (3, 3)),
          "const_d0": ("s", "tab:red", "constant $d_0$, varying d", (3, -10))}
for s, (mk, col, lab, offset) in styles.items():
    q = P[(P.series == s) & (P.lam == 0.8)]
    draw_points(ax[0], q, mk, col, lab)
    for _, r in q[q.n_failed < q.n].iterrows():
        ax[0].annotate(f"{r.n_failed}/{r.n}", (r.n_v, r["mean"] if np.isfinite(r["mean"]) else 1), fontsize=7, xytext=offset, textcoords="offset points")
res = FITS["lam0.8_all"]
nv = np.geomspace(P.n_v.min(), P.n_v.max(), 50)
if np.isfinite(res["b"]):
    ax[0].plot(nv, res["A"] * nv ** -res["b"], "k-", label=rf"$b$ = {res['b']:.2f} [{res['b_lo']:.2f}, {res['b_hi']:.2f}]")
ax[0].set_xscale("log")
ax[0].set_yscale("log")
ax[0].set_xlabel("$n_v$")
ax[0].set_ylabel(r"$\sigma_p/\sigma_c$")
ax[0].set_title(r"(a) $\lambda$ = 0.8", fontsize=10)
ax[0].legend(fontsize=7)
for lam, mk, col in ((0.8, "o", "tab:blue"), (0.0, "D", "tab:orange")):
    q = P[(P.series == "const_d") & (P.lam == lam)]
    if not len(q):
        continue
    draw_points(ax[1], q, mk, col, rf"$\lambda$ = {lam:g}")
    r = FITS[f"lam{lam:g}_const_d_b"]
    if np.isfinite(r["b"]):
        ax[1].plot(nv, r["A"] * nv ** -r["b"], "-", color=col, label=rf"$b$ = {r['b']:.2f} [{r['b_lo']:.2f}, {r['b_hi']:.2f}]")
ax[1].set_xscale("log")
ax[1].set_yscale("log")
ax[1].set_xlabel("$n_v$")
ax[1].set_title(r"(b) constant d: $\lambda$ = 0 vs 0.8", fontsize=10)
ax[1].legend(fontsize=7)
for a in ax:
    figlib.plain_log_ticks(a.xaxis)
    figlib.plain_log_ticks(a.yaxis)
fig.tight_layout()
figlib.save(fig, snakemake)
F = pd.DataFrame([dict(fit=name, **res) for name, res in FITS.items()])
T = P.drop(columns="values").assign(kind="point")
T = pd.concat([T, F.assign(kind="fit", ci=st["ci"])], ignore_index=True)
T.to_csv(snakemake.output.table, index=False)

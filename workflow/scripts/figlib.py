"""Shared helpers of the figure scripts: style, saving, censoring-aware statistics.

Statistics (physics-pitfalls §8):
* Weibull P_s(s) = exp(-(s/s_w)^m) by maximum likelihood, right-censored runs (status
  "no_failure": the disk held up to the largest applied stress c) contributing log P_s(c).
  The MLE of m is biased high for small N (mean m_hat/m = 1.19 at N = 9, 1.05 at N = 30); the
  reported m is m_hat * (N - 2) / (N - 0.68) (Ross's unbiasing factor).
* Its interval: parametric Monte Carlo of the pivot m_hat/m (and s_w_hat/s_w) from the fitted
  distribution with the same N and the same censoring stress: [m_hat/q_hi, m_hat/q_lo].
* Power law s_p/s_c = A n_v^-b: least squares in log-log on the per-point means of the failed
  runs, b's interval by a bootstrap of the runs within each point.
"""
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import seaborn as sns  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

PAPER = {  # the paper's headline values (Nguyen et al. 2015)
    "sp_mu0": 0.4,
    "sp_mu1": 1.2,
    "m_lam0": 6.0,
    "m_lam08": 10.0,
    "b_lam08": 0.24,
    "b_lam0": 0.3,
}


def cell_polygons(cell, x, y, scale=1e3):
    """Cell outlines from the long (cell, x, y) vertex table, scaled (default m -> mm)."""
    cell, x, y = np.asarray(cell), np.asarray(x), np.asarray(y)
    return [np.column_stack([x[cell == c], y[cell == c]]) * scale for c in np.unique(cell)]


def style():
    sns.set_theme(context="paper", style="ticks", font_scale=1.15)
    plt.rcParams.update({"figure.dpi": 150, "savefig.dpi": 300, "axes.grid": True, "grid.alpha": 0.3,
                         "legend.frameon": False, "pdf.fonttype": 42})


def save(fig, snakemake):
    fig.savefig(snakemake.output.png, bbox_inches="tight")
    fig.savefig(snakemake.output.pdf, bbox_inches="tight")
    plt.close(fig)


def failed(df):
    return df["status"] == "failed"


# ---------------------------------------------------------------- Weibull
def weibull_mle(x, cens=None):
    """Raw MLE (m_hat, s_w_hat) from failures x and right-censored values cens."""
    x = np.asarray(x, float)
    c = np.asarray([] if cens is None else cens, float)
    r = len(x)
    if r < 2 or np.ptp(x) <= 0:
        return float("nan"), float("nan")
    t = np.concatenate([x, c])
    lx = np.log(x).mean()
    lt = np.log(t)
    scale = t.max()
    lts = lt - math.log(scale)

    def score(m):
        w = np.exp(m * lts)
        return 1.0 / m + lx - (w * lt).sum() / w.sum()

    lo, hi = 1e-3, 1.0
    while score(hi) > 0 and hi < 1e4:
        hi *= 2
    if score(hi) > 0:
        return float("inf"), float(scale)
    m = brentq(score, lo, hi, xtol=1e-10)
    sw = scale * (np.exp(m * lts).sum() / r) ** (1.0 / m)
    return float(m), float(sw)


def unbias(m, n):
    return m * (n - 2.0) / (n - 0.68) if n > 2 else float("nan")


def weibull_fit(x, cens=None, ci=0.95, n_boot=2000, seed=0):
    """Unbiased m, s_w and their intervals (see module doc). Returns a dict."""
    x = np.asarray(x, float)
    c = np.asarray([] if cens is None else cens, float)
    n = len(x) + len(c)
    m_hat, sw_hat = weibull_mle(x, c)
    out = dict(n=n, n_failed=len(x), m_mle=m_hat, m=unbias(m_hat, n), sigma_w=sw_hat,
               m_lo=np.nan, m_hi=np.nan, sigma_w_lo=np.nan, sigma_w_hi=np.nan)
    if not np.isfinite(m_hat) or n < 3:
        return out
    rng = np.random.default_rng(seed)
    m0, c_level = out["m"], (c.min() if len(c) else np.inf)
    rm, rs = [], []
    for _ in range(n_boot):
        s = sw_hat * rng.weibull(m0, n)
        xf, xc = s[s < c_level], np.full(int((s >= c_level).sum()), c_level)
        mb, sb = weibull_mle(xf, xc)
        if np.isfinite(mb):
            rm.append(mb / m0)
            rs.append(sb / sw_hat)
    if len(rm) > 10:
        a = (1 - ci) / 2
        qm = np.quantile(rm, [a, 1 - a])
        qs = np.quantile(rs, [a, 1 - a])
        # pivot: m_hat/m ~ R  =>  m in [m_hat/R_hi, m_hat/R_lo]; same for s_w
        out.update(m_lo=m_hat / qm[1], m_hi=m_hat / qm[0], sigma_w_lo=sw_hat / qs[1], sigma_w_hi=sw_hat / qs[0])
    return out


def median_rank_survival(x, n):
    """P_s at each sorted failure stress of n runs (censored runs all above): 1-(i-0.3)/(n+0.4)."""
    x = np.sort(np.asarray(x, float))
    i = np.arange(1, len(x) + 1)
    return x, 1 - (i - 0.3) / (n + 0.4)


# ---------------------------------------------------------------- power law
def power_law(groups, ci=0.95, n_boot=2000, seed=0):
    """groups: list of (n_v, array of sigma_p/sigma_c of failed runs). Fit y = A n_v^-b."""
    groups = [(nv, np.asarray(y, float)) for nv, y in groups if len(y) > 0]
    if len(groups) < 2:
        return dict(b=np.nan, A=np.nan, b_lo=np.nan, b_hi=np.nan, points=len(groups))
    lnv = np.log([g[0] for g in groups])

    def fit(means):
        slope, icpt = np.polyfit(lnv, np.log(means), 1)
        return -slope, math.exp(icpt)

    b, A = fit([g[1].mean() for g in groups])
    rng = np.random.default_rng(seed)
    bs = [fit([rng.choice(y, len(y)).mean() for _, y in groups])[0] for _ in range(n_boot)]
    a = (1 - ci) / 2
    lo, hi = np.quantile(bs, [a, 1 - a])
    return dict(b=b, A=A, b_lo=lo, b_hi=hi, points=len(groups))


def mean_ci(y, ci=0.95):
    y = np.asarray(y, float)
    if len(y) < 2:
        return (float(y.mean()) if len(y) else np.nan), np.nan, np.nan
    from scipy import stats

    h = stats.t.ppf(0.5 + ci / 2, len(y) - 1) * y.std(ddof=1) / math.sqrt(len(y))
    return float(y.mean()), float(y.mean() - h), float(y.mean() + h)


def outdir(path):
    os.makedirs(os.path.dirname(path), exist_ok=True)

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


def md_cell(text):
    """``text`` for a Markdown table cell: a reading's name holds pipes, which would split the cell."""
    return str(text).replace("|", "\\|")


def cell_polygons(cell, x, y, scale=1e3):
    """Cell outlines from the long (cell, x, y) vertex table, scaled (default m -> mm)."""
    cell, x, y = np.asarray(cell), np.asarray(x), np.asarray(y)
    return [np.column_stack([x[cell == c], y[cell == c]]) * scale for c in np.unique(cell)]


def style():
    sns.set_theme(context="paper", style="ticks", font_scale=1.15)
    plt.rcParams.update({"figure.dpi": 150, "savefig.dpi": 300, "axes.grid": True, "grid.alpha": 0.3,
                         "legend.frameon": False, "pdf.fonttype": 42})


def plain_log_ticks(axis):
    """A log axis ticked at 1, 2 and 5 × 10^k and labelled as plain numbers (2, not 2×10⁰); where
    its view holds fewer than two of those (a narrow range), at evenly spaced round values. Call
    it after the data are drawn: it reads the axis's view interval."""
    from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

    lo, hi = sorted(axis.get_view_interval())
    k = np.arange(np.floor(np.log10(lo)), np.ceil(np.log10(hi)) + 1)
    ticks = np.outer(10.0 ** k, [1.0, 2.0, 5.0]).ravel()
    wide = np.count_nonzero((ticks >= lo) & (ticks <= hi)) >= 2
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)) if wide else MaxNLocator(nbins=4))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def save(fig, snakemake):
    """PNG and PDF of ``fig``, bit-identical for the same figure: the PDF carries no creation date."""
    fig.savefig(snakemake.output.png, bbox_inches="tight")
    fig.savefig(snakemake.output.pdf, bbox_inches="tight", metadata={"CreationDate": None})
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


def ratio_of_means(x, y, ci=0.95, n_boot=2000, seed=0):
    """mean(y) / mean(x) of paired samples, with a bootstrap interval resampling the pairs;
    (nan, nan, nan) for fewer than two pairs."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2:
        return np.nan, np.nan, np.nan
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(x), (n_boot, len(x)))
    boots = y[idx].mean(axis=1) / x[idx].mean(axis=1)
    lo, hi = np.quantile(boots, [(1 - ci) / 2, (1 + ci) / 2])
    return float(y.mean() / x.mean()), float(lo), float(hi)


def mean_ci(y, ci=0.95):
    y = np.asarray(y, float)
    if len(y) < 2:
        return (float(y.mean()) if len(y) else np.nan), np.nan, np.nan
    from scipy import stats

    h = stats.t.ppf(0.5 + ci / 2, len(y) - 1) * y.std(ddof=1) / math.sqrt(len(y))
    return float(y.mean()), float(y.mean() - h), float(y.mean() + h)


def outdir(path):
    os.makedirs(os.path.dirname(path), exist_ok=True)


# ---------------------------------------------------------------- the figures' statistics
# What each figure reports, computed once for its table and for the validation of a speed lever
# (lever_check.py), so that a lever is judged on exactly the numbers the figure shows.
def fig6_table(df, ci):
    """Per mu_s: runs, failed runs, mean sigma_p/sigma_c of the failed runs with its t-interval,
    s.d., range, the lowest censoring stress, and the limit-analysis bound where the rows have it."""
    import pandas as pd

    rows = []
    for mu, g in df.groupby("mu_s_set"):
        f = g[failed(g)]
        y = f.sigma_p_over_sigma_c.to_numpy()
        mean, lo, hi = mean_ci(y, ci)
        row = dict(mu_s=mu, n=len(g), n_failed=len(f), fraction_failed=len(f) / len(g), mean=mean,
                   std=float(y.std(ddof=1)) if len(y) > 1 else np.nan, ci_lo=lo, ci_hi=hi,
                   min=float(y.min()) if len(y) else np.nan, max=float(y.max()) if len(y) else np.nan,
                   censored_at_min=float(g[~failed(g)].sigma_p_over_sigma_c.min()) if len(f) < len(g) else np.nan)
        if "limit_status" in g:
            bounded = g.limit_status == "bounded"
            row.update(limit_mean_bounded=float(g[bounded].limit_sigma_over_sigma_c.mean()) if bounded.any() else np.nan,
                       limit_n_unbounded=int((~bounded).sum()))
        rows.append(row)
    return pd.DataFrame(rows)


def fig7_table(df, st):
    """Per lambda: the Weibull fit (unbiased m, sigma_w and their intervals, censored runs kept), the
    mean sigma_p of the failed runs with its s.d. and t-interval, and sigma_w Gamma(1 + 1/m)."""
    import pandas as pd

    rows = []
    for i, (lam, g) in enumerate(df.groupby("lam")):
        fmask = failed(g)
        x = g[fmask].sigma_p.to_numpy()
        c = g[~fmask].sigma_p.to_numpy()
        w = weibull_fit(x, c, ci=st["ci"], n_boot=st["n_boot"], seed=st["seed"] + i)
        sc = float(g.p_sigma_c.iloc[0])
        mean, lo, hi = mean_ci(x, st["ci"])
        pred = w["sigma_w"] * math.gamma(1 + 1 / w["m"]) if np.isfinite(w["m"]) and w["m"] > 0 else np.nan
        rows.append(dict(lam=lam, n=w["n"], n_failed=w["n_failed"], sigma_c=sc, m_mle=w["m_mle"], m=w["m"],
                         m_lo=w["m_lo"], m_hi=w["m_hi"], sigma_w=w["sigma_w"], sigma_w_lo=w["sigma_w_lo"],
                         sigma_w_hi=w["sigma_w_hi"], sigma_p_mean=mean,
                         sigma_p_std=float(x.std(ddof=1)) if len(x) > 1 else np.nan,
                         sigma_p_ci_lo=lo, sigma_p_ci_hi=hi, sigma_p_pred=pred, ci=st["ci"]))
    return pd.DataFrame(rows)


# (fit name, selection, bootstrap seed offset, only when the selection has points): the power laws
# Fig 9 draws, (a) lambda = 0.8 and (b) constant d at each lambda
FIG9_FITS = (
    ("lam0.8_all", lambda P: P.lam == 0.8, 0, False),
    ("lam0.8_const_d", lambda P: (P.lam == 0.8) & (P.series == "const_d"), 1, False),
    ("lam0.8_const_d0", lambda P: (P.lam == 0.8) & (P.series == "const_d0"), 2, False),
    ("lam0.8_const_d_b", lambda P: (P.series == "const_d") & (P.lam == 0.8), 3 + 8, True),
    ("lam0_const_d_b", lambda P: (P.series == "const_d") & (P.lam == 0.0), 3, True),
)


def fig9_points(df, ci):
    """Per (series, lam, d, d0): mean n_v, runs, failed runs, mean sigma_p/sigma_c of the failed runs
    with its s.d. and t-interval, whether the point enters the fits (at least half failed), and
    the failed runs' values (column ``values``, for the fits)."""
    import pandas as pd

    pts = []
    for (series, lam, d, d0), g in df.groupby(["series", "lam", "d", "d0"]):
        f = g[failed(g)]
        y = f.sigma_p_over_sigma_c.to_numpy()
        mean, lo, hi = mean_ci(y, ci)
        pts.append(dict(series=series, lam=lam, d=d, d0=d0, n_v=float(g.n_cells.mean()), n=len(g), n_failed=len(f),
                        mean=mean, std=float(y.std(ddof=1)) if len(y) > 1 else np.nan, ci_lo=lo, ci_hi=hi,
                        in_fit=len(f) >= 0.5 * len(g) and len(f) > 0, values=y))
    return pd.DataFrame(pts)


def fig9_fits(P, st):
    """The power laws of :data:`FIG9_FITS` on the points that enter the fits, {name: power_law()};
    a panel (b) fit whose selection has no point is left out."""
    out = {}
    for name, sel, k, needs_points in FIG9_FITS:
        s = sel(P)
        if needs_points and not s.any():
            continue
        groups = [(r.n_v, r["values"]) for _, r in P[s & P.in_fit].iterrows()]
        out[name] = power_law(groups, ci=st["ci"], n_boot=st["n_boot"], seed=st["seed"] + k)
    return out

"""results/summary.md: each headline number, ours with its interval next to the paper's."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))
import figlib  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import scipy.stats  # noqa: E402

ci = snakemake.params.stats["ci"]
t6, t7, t9 = (pd.read_csv(p) for p in snakemake.input.tables)
agg6 = pd.read_parquet(snakemake.input.fig6)
P = figlib.PAPER
cfg = agg6.iloc[0]
# The reading: the config's choice of the model's open factors, and what the readings study
# (results/readings.md, reduced sizes) measures for it and for the reading closest to the paper.
mine = dict(bond_law=cfg.p_bond_law, pole=cfg.tess_pole, platen_friction=float(cfg.p_platen_friction),
            regime="spring" if cfg.p_loading == "spring" else None)
FACTORS = ("bond_law", "pole", "platen_friction", "regime")
caveats = snakemake.params.caveats
rd_path = snakemake.params.readings
rd = pd.read_csv(rd_path) if os.path.exists(rd_path) and os.path.getsize(rd_path) > 0 else None


def fmt(v, lo=np.nan, hi=np.nan):
    """``v [lo, hi]`` to 3 significant digits; the interval left out where there is none."""
    if not np.isfinite(v):
        return "–"
    return f"{v:.3g}" + (f" [{lo:.3g}, {hi:.3g}]" if np.isfinite(lo) and np.isfinite(hi) else "")


def same_level(f, level):
    ours = mine[f] if f != "regime" else (mine["regime"] or "")
    if f == "platen_friction":
        return bool(np.isclose(float(level), float(ours)))
    return level == ours


def caveat(f, level):
    if f == "platen_friction":
        return next((v for k, v in caveats.items() if k.startswith(f + "=")
                     and np.isclose(float(k.split("=", 1)[1]), float(level))), None)
    return caveats.get(f"{f}={level}")


def differing(r):
    """(factor, its level as printed) for each factor in which reading ``r`` differs from the config's."""
    return [(f, f"{float(r[f]):g}" if f == "platen_friction" else r[f]) for f in FACTORS if not same_level(f, r[f])]


def reading_label(r):
    """A reading by the factors in which it differs from the config's, e.g. ``point, regime
    lmgc90_v2e-8 (screen)``; the stage of the readings study in brackets."""
    diff = [level if f == "bond_law" else f"{f} {level}" for f, level in differing(r)]
    return f"{', '.join(diff) if diff else 'the config’s reading'} ({r.stage})"


def why_not(r):
    """The one-line reasons a reading is not the config's: one per factor where the two differ,
    from config readings.caveats ("<factor>=<level>": reason)."""
    out = [f"{f} {level}: {caveat(f, r[f]) or 'no reason recorded (config readings.caveats)'}" for f, level in differing(r)]
    return "; ".join(out) if out else "the config's reading"


def readings_of(q):
    """This config's reading and the one closest to the paper (smallest |log(value/paper)|) for
    quantity ``q`` of the readings study, or None where the study does not measure it."""
    if rd is None:
        return None, None
    g = rd[(rd.quantity == q) & np.isfinite(rd.value) & (rd.value > 0)]
    if not len(g):
        return None, None
    is_mine = np.ones(len(g), bool)
    for f in FACTORS:
        is_mine &= np.array([same_level(f, v) for v in g[f]])
    own = g[is_mine & (g.stage == "headline").to_numpy()]
    if not len(own):
        own = g[is_mine]
    best = g.loc[(np.log(g.value / g.paper)).abs().idxmin()]
    return (own.iloc[0] if len(own) else None), best


def paired_ratio(df, mu_hi, mu_lo):
    """<sigma_p>(mu_hi) / <sigma_p>(mu_lo) over the disks that failed at both (paired by sample),
    with a bootstrap interval of the disks; and how many disks it is over, of how many."""
    a = df[np.isclose(df.mu_s_set, mu_lo)].set_index("sample")
    b = df[np.isclose(df.mu_s_set, mu_hi)].set_index("sample")
    both = a.index.intersection(b.index)
    keep = (figlib.failed(a.loc[both]) & figlib.failed(b.loc[both])).to_numpy()
    st = snakemake.params.stats
    r = figlib.ratio_of_means(a.loc[both].sigma_p_over_sigma_c.to_numpy()[keep],
                              b.loc[both].sigma_p_over_sigma_c.to_numpy()[keep], ci, st["n_boot"], st["seed"])
    return (*r, int(keep.sum()), len(both))


rows = []


def row(name, q, ours, lo, hi, paper, note=""):
    """One headline number: ours, the paper's, and the readings study's (key ``q``) beside them."""
    if not np.isfinite(ours):
        verdict = "no estimate (see note)"
    elif np.isfinite(lo) and np.isfinite(hi):
        verdict = "yes" if lo <= paper <= hi else ("no: paper below" if paper < lo else "no: paper above")
    else:
        verdict = "no interval"
    own, best = readings_of(q) if q else (None, None)
    rows.append(dict(name=name, ours=ours, lo=lo, hi=hi, paper=paper, verdict=verdict, note=note,
                     reduced=fmt(own.value, own.lo, own.hi) if own is not None else "–",
                     closest=figlib.md_cell(reading_label(best)) if best is not None else "–",
                     closest_value=fmt(best.value, best.lo, best.hi) if best is not None else "–",
                     why=why_not(best) if best is not None else "the readings study does not measure it"))


for mu, key in ((0.0, "sp_mu0"), (1.0, "sp_mu1")):
    name = f"⟨σp⟩/σc at μs = {mu:g} (Fig 6)"
    r = t6[np.isclose(t6.mu_s, mu)]
    if len(r):
        r = r.iloc[0]
        note = f"{int(r.n_failed)}/{int(r.n)} failed"
        if r.n_failed < r.n:
            note += f"; the others held >= {r.censored_at_min:.2f} (censored, not in the mean)"
        if np.isfinite(r.limit_mean_bounded):
            note += f"; mean LP bound {r.limit_mean_bounded:.2f}"
        if r.limit_n_unbounded:
            note += f"; LP unbounded for {int(r.limit_n_unbounded)}"
        row(name, key, r["mean"], r.ci_lo, r.ci_hi, P[key], note)
    else:
        row(name, key, np.nan, np.nan, np.nan, P[key], "mu_s not in this config")
ratio, lo, hi, n_pair, n_both = (paired_ratio(agg6, 1.0, 0.0) if {"mu_s_set", "sample"} <= set(agg6.columns)
                                 else (np.nan,) * 3 + (0, 0))
row("⟨σp⟩(μs = 1)/⟨σp⟩(μs = 0) (Fig 6)", "mu_ratio", ratio, lo, hi, P["sp_mu1"] / P["sp_mu0"],
    f"paired by disk, the {n_pair} of {n_both} disks that failed at both; bootstrap interval" if n_both
    else "mu_s = 0 and 1 not both in this config")
for lam, key, q in ((0.0, "m_lam0", "m_lam0"), (0.8, "m_lam08", "m_lam0.8")):
    name = f"Weibull m at λ = {lam:g} (Fig 7)"
    r = t7[np.isclose(t7.lam, lam)]
    if len(r):
        r = r.iloc[0]
        row(name, q, r.m, r.m_lo, r.m_hi, P[key], f"N = {int(r.n)} ({int(r.n_failed)} failed); MLE {r.m_mle:.2f} x (N-2)/(N-0.68)")
    else:
        row(name, q, np.nan, np.nan, np.nan, P[key], "lambda not in this config")
fits = t9[t9.kind == "fit"].set_index("fit")
for lab, key, q, name in (("lam0.8_all", "b_lam08", "b_lam0.8", "b at λ = 0.8, all (d, d0) (Fig 9a)"),
                          ("lam0_const_d_b", "b_lam0", None, "b at λ = 0, constant d (Fig 9b)")):
    if lab in fits.index:
        r = fits.loc[lab]
        row(name, q, r.b, r.b_lo, r.b_hi, P[key], f"{int(r.points)} n_v points in the fit; bootstrap interval")
    else:
        row(name, q, np.nan, np.nan, np.nan, P[key], "not in this config")

lines = [
    "# Summary: ours vs Nguyen et al. (2015)",
    "",
    f"Intervals are {ci:.0%}. sigma_p is the peak of F/d up to fracture. Runs that did not fail (status "
    f"no_failure: the disk held up to the max stress) are right-censored: the Weibull fits take them as "
    f"censored; the Fig 6 means are over the disks that failed only, and the note counts the others. "
    f"Fig 6 run settings: load_step {cfg.p_load_step:g}, tol {cfg.p_tol:g}, max_stress_ratio {cfg.p_max_stress_ratio:g}, "
    f"loading {cfg.p_loading}, platen friction {cfg.p_platen_friction:g}.",
    "",
    "## Headline numbers",
    "",
    f"These figures use bond law **{mine['bond_law']}**, pole **{mine['pole']}**, platen friction "
    f"**{mine['platen_friction']:g}** and {'the converged spring loading' if mine['regime'] else 'imposed velocity'} "
    "(config/config.yaml argues each). Beside each of our numbers: the paper's; the same reading "
    "in the readings study (results/readings.md, reduced disks); the reading of that study closest "
    "to the paper (the smallest |log(value/paper)|), named by the factors in which it differs from "
    "the config's, and why it is not the config's reading (config/config.yaml, readings.caveats).",
    "",
    "| quantity | paper | ours | paper in our interval? | this reading, reduced disks | closest reading | its value | why it is not the config's reading |",
    "|---|---|---|---|---|---|---|---|",
]
for r in rows:
    lines.append(f"| {r['name']} | {r['paper']:g} | {fmt(r['ours'], r['lo'], r['hi'])} | {r['verdict']} | "
                 f"{r['reduced']} | {r['closest']} | {r['closest_value']} | {r['why']} |")
if rd is None:
    lines += ["", "The other readings are measured by `snakemake -c2 readings`; rerun the summary after it."]
lines += ["", "Notes:", ""] + [f"- {r['name']}: {r['note']}." for r in rows if r["note"]]

# sigma_p = sigma_w Gamma(1 + 1/m): ours is the ratio <sigma_p> / (sigma_w Gamma(1+1/m)); the paper: 1.
lines += ["", "## Fig 7c: Eq. 4, ⟨σp⟩ = σ_w Γ(1 + 1/m)", "",
          "The paper finds 'excellent agreement', i.e. a ratio of 1. The interval combines the σ_w interval "
          "and the sampling error of the mean.", "",
          "| λ | ⟨σp⟩ / (σ_w Γ(1+1/m)) | interval | 1 in the interval? |", "|---|---|---|---|"]
z = scipy.stats.norm.ppf(0.5 + ci / 2)
for _, r in t7.iterrows():
    ratio = r.sigma_p_mean / r.sigma_p_pred if np.isfinite(r.sigma_p_pred) else np.nan
    se = r.sigma_p_std / math.sqrt(max(r.n_failed, 1)) if np.isfinite(r.sigma_p_std) else np.nan
    lo = (r.sigma_p_mean - z * se) / (r.sigma_w_hi * math.gamma(1 + 1 / r.m)) if np.isfinite(se) else np.nan
    hi = (r.sigma_p_mean + z * se) / (r.sigma_w_lo * math.gamma(1 + 1 / r.m)) if np.isfinite(se) else np.nan
    inside = "yes" if lo <= 1.0 <= hi else "no" if np.isfinite(lo) and np.isfinite(hi) else "no interval"
    lines.append(f"| {r.lam:g} | {ratio:.3g} | " + (f"[{lo:.3g}, {hi:.3g}]" if np.isfinite(lo) else "n/a") + f" | {inside} |")

regime = (
    f"Our figures use {'a spring-driven platen (determinate peak)' if cfg.p_loading == 'spring' else 'an imposed platen velocity'}, "
    f"NLGS converged to tol {cfg.p_tol:g} ({cfg.p_norm} norm), load step {cfg.p_load_step:g} sigma_c per step."
)
lines += ["", "## Solver regime: ours and the paper's", "", regime, ""]
if snakemake.input.work_precision:
    wp = pd.read_csv(snakemake.input.work_precision[0])
    ref = wp[wp.knob == "reference"].set_index("disk").sigma_p_over_sigma_c
    dft = wp[wp.knob == "default"]
    lines.append(
        f"Work-precision set ({wp.disk.nunique()} disks, mu_s = 0.3): the defaults are within "
        f"{100 * np.nanmax(np.abs(dft.rel_err_sigma_p)):.2g} % of the converged sigma_p (median converged sigma_p/sigma_c "
        f"{ref.median():.3g}). The paper's solver regime (imposed platen velocity, Quad norm, tol 1.666e-4, a few "
        "thousand sweeps) on the same disks:"
    )
    lines += ["", "| setting | median sigma_p/sigma_c | median converged | paper's Fig. 6 range 0.4-1.2 contains it? |", "|---|---|---|---|"]
    for name, g in wp[wp.knob == "paper"].groupby("value", sort=False):
        med = float(g.sigma_p_over_sigma_c.median())
        lines.append(f"| {name} | {med:.3g} | {ref.reindex(g.disk).median():.3g} | {'yes' if 0.4 <= med <= 1.2 else 'no'} |")
else:
    lines += ["The paper's solver regime is measured by `snakemake -c2 workprecision`; rerun the summary after it."]

# Fig 7's m at every lambda and Fig 9's exponents, each with its bootstrap interval
lines += ["", "## Fig 7: the Weibull modulus m(λ)", "",
          f"Unbiased m (MLE × (N−2)/(N−0.68)), censored disks kept; {ci:.0%} bootstrap intervals "
          f"({snakemake.params.stats['n_boot']} resamples). σ_w in units of σc. Paper: m = {P['m_lam0']:g} at "
          f"λ = 0 rising to {P['m_lam08']:g} at λ = 0.8.", "",
          "| λ | N (failed) | m | m interval | σ_w/σc | σ_w interval |", "|---|---|---|---|---|---|"]
for _, r in t7.iterrows():
    sc = r.sigma_c
    lines.append(f"| {r.lam:g} | {int(r.n)} ({int(r.n_failed)}) | {r.m:.3g} | [{r.m_lo:.3g}, {r.m_hi:.3g}] | "
                 f"{r.sigma_w / sc:.3g} | [{r.sigma_w_lo / sc:.3g}, {r.sigma_w_hi / sc:.3g}] |")
paper_b = {"lam0.8_all": P["b_lam08"], "lam0_const_d_b": P["b_lam0"]}
lines += ["", "## Fig 9: the size effect σp ∝ n_v^(−b)", "",
          f"Power laws fitted to the points where at least half the disks failed; {ci:.0%} bootstrap "
          "intervals over the disks of each point.", "",
          "| fit | points | b | b interval | paper |", "|---|---|---|---|---|"]
for _, r in t9[t9.kind == "fit"].iterrows():
    pb = paper_b.get(r.fit)
    lines.append(f"| {r.fit} | {int(r.points)} | {r.b:.3g} | [{r.b_lo:.3g}, {r.b_hi:.3g}] | "
                 f"{f'{pb:g}' if pb is not None else '–'} |")

# The settings each figure ran with: its speed lever when adopted (results/levers.md)
lines += ["", "## Settings per figure", ""]
for fig, lv in snakemake.params.levers.items():
    if not lv:
        lines.append(f"- {fig}: the config's crush settings (no lever).")
    elif lv.get("adopted"):
        where = f" at μs {lv['mu_s']}" if "mu_s" in lv else ""
        lines.append(f"- {fig}: lever {lv['crush']}{where}, adopted after its validation "
                     f"(results/levers.md, results/tables/lever_{fig}.csv).")
    else:
        lines.append(f"- {fig}: the config's crush settings; its lever {lv['crush']} is not adopted "
                     f"(its validation: results/levers.md, results/tables/lever_{fig}.csv).")
if snakemake.params.fig7_nv is not None:
    lines.append(f"- fig7: n_v = {snakemake.params.fig7_nv}, as the paper's text describes the series; "
                 "its caption gives 500 for panel (a).")
lines += ["", "Per-figure numbers: results/tables/figN.csv.", ""]
with open(snakemake.output[0], "w") as f:
    f.write("\n".join(lines))

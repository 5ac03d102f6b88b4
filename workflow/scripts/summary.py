"""results/summary.md: each headline number, ours with its interval next to the paper's."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))
import figlib  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

ci = snakemake.params.stats["ci"]
t6, t7, t9 = (pd.read_csv(p) for p in snakemake.input.tables)
agg6 = pd.read_parquet(snakemake.input.fig6)
P = figlib.PAPER
rows = []


def row(name, ours, lo, hi, paper, note=""):
    if not np.isfinite(ours):
        verdict = "no estimate (see note)"
    elif np.isfinite(lo) and np.isfinite(hi):
        verdict = "yes" if lo <= paper <= hi else ("no: paper below" if paper < lo else "no: paper above")
    else:
        verdict = "no interval"
    rows.append((name, ours, lo, hi, paper, verdict, note))


for mu, key in ((0.0, "sp_mu0"), (1.0, "sp_mu1")):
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
        row(f"<sigma_p>/sigma_c at mu_s = {mu:g} (Fig 6)", r["mean"], r.ci_lo, r.ci_hi, P[key], note)
    else:
        row(f"<sigma_p>/sigma_c at mu_s = {mu:g} (Fig 6)", np.nan, np.nan, np.nan, P[key], "mu_s not in this config")
for lam, key in ((0.0, "m_lam0"), (0.8, "m_lam08")):
    r = t7[np.isclose(t7.lam, lam)]
    if len(r):
        r = r.iloc[0]
        row(f"Weibull m at lambda = {lam:g} (Fig 7)", r.m, r.m_lo, r.m_hi, P[key],
            f"N = {int(r.n)} ({int(r.n_failed)} failed); MLE {r.m_mle:.2f} x (N-2)/(N-0.68)")
    else:
        row(f"Weibull m at lambda = {lam:g} (Fig 7)", np.nan, np.nan, np.nan, P[key], "lambda not in this config")
fits = t9[t9.kind == "fit"].set_index("fit")
for lab, key, name in (("lam0.8_all", "b_lam08", "b at lambda = 0.8, all (d, d0) combinations (Fig 9a)"),
                       ("lam0_const_d_b", "b_lam0", "b at lambda = 0, constant d (Fig 9b)")):
    if lab in fits.index:
        r = fits.loc[lab]
        row(name, r.b, r.b_lo, r.b_hi, P[key], f"{int(r.points)} n_v points in the fit; bootstrap interval")
    else:
        row(name, np.nan, np.nan, np.nan, P[key], "not in this config")
# sigma_p = sigma_w Gamma(1 + 1/m): ours is the ratio <sigma_p> / (sigma_w Gamma(1+1/m)); the paper: 1.
for _, r in t7.iterrows():
    ratio = r.sigma_p_mean / r.sigma_p_pred if np.isfinite(r.sigma_p_pred) else np.nan
    # interval from the sigma_w interval and the sampling error of the mean
    se = r.sigma_p_std / math.sqrt(max(r.n_failed, 1)) if np.isfinite(r.sigma_p_std) else np.nan
    z = 1.959963984540054 if abs(ci - 0.95) < 1e-9 else __import__("scipy.stats").stats.norm.ppf(0.5 + ci / 2)
    lo = (r.sigma_p_mean - z * se) / (r.sigma_w_hi * math.gamma(1 + 1 / r.m)) if np.isfinite(se) else np.nan
    hi = (r.sigma_p_mean + z * se) / (r.sigma_w_lo * math.gamma(1 + 1 / r.m)) if np.isfinite(se) else np.nan
    row(f"<sigma_p> / (sigma_w Gamma(1+1/m)) at lambda = {r.lam:g} (Fig 7c, Eq. 4)", ratio, lo, hi, 1.0,
        "paper: 'excellent agreement', i.e. 1")

cfg = agg6.iloc[0]
lines = [
    "# Summary: ours vs Nguyen et al. (2015)",
    "",
    f"Intervals are {ci:.0%}. sigma_p is the peak of F/d up to fracture. Runs that did not fail (status "
    f"no_failure: the disk held up to the max stress) are right-censored: the Weibull fits take them as "
    f"censored; the Fig 6 means are over the disks that failed only, and the note counts the others. "
    f"Fig 6 run settings: load_step {cfg.p_load_step:g}, tol {cfg.p_tol:g}, max_stress_ratio {cfg.p_max_stress_ratio:g}, "
    f"loading {cfg.p_loading}, platen friction {cfg.p_platen_friction:g}.",
    "",
    "| quantity | ours | interval | paper | paper's value in our interval? | note |",
    "|---|---|---|---|---|---|",
]
for name, ours, lo, hi, paper, verdict, note in rows:
    iv = f"[{lo:.3g}, {hi:.3g}]" if np.isfinite(lo) and np.isfinite(hi) else "n/a"
    lines.append(f"| {name} | {ours:.3g} | {iv} | {paper:g} | {verdict} | {note} |")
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
    lines.append("")
else:
    lines += ["The paper's solver regime is measured by `snakemake -c2 workprecision`; rerun the summary after it.", ""]
# The reading: the config's choice of the model's open factors, and what the readings study
# (results/readings.md, reduced sizes) measures for it and for the reading closest to the paper.
mine = dict(bond_law=cfg.p_bond_law, pole=cfg.tess_pole, platen_friction=float(cfg.p_platen_friction),
            regime="spring" if cfg.p_loading == "spring" else None)
lines += [
    "## The reading",
    "",
    f"These figures use bond law **{mine['bond_law']}**, pole **{mine['pole']}**, platen friction "
    f"**{mine['platen_friction']:g}** and {'the converged spring loading' if mine['regime'] else 'imposed velocity'} "
    "(config/config.yaml argues each).",
]
rd_path = snakemake.params.readings
caveats = snakemake.params.caveats


def why_not(r):
    """The one-line reasons a reading is not the config's: one per factor where the two differ,
    from config readings.caveats ("<factor>=<level>": reason)."""
    out = []
    for f in ("bond_law", "pole", "platen_friction", "regime"):
        level, ours = r[f], mine[f] if f != "regime" else (mine["regime"] or "")
        if f == "platen_friction":
            same = bool(np.isclose(float(level), float(ours)))
            text = next((v for k, v in caveats.items() if k.startswith(f + "=")
                         and np.isclose(float(k.split("=", 1)[1]), float(level))), None)
            level = f"{float(level):g}"
        else:
            same = level == ours
            text = caveats.get(f"{f}={level}")
        if not same:
            out.append(f"{f} {level}: {text or 'no reason recorded (config readings.caveats)'}")
    return "; ".join(out) if out else "the config's reading"


if os.path.exists(rd_path) and os.path.getsize(rd_path) > 0:
    rd = pd.read_csv(rd_path)
    is_mine = ((rd.bond_law == mine["bond_law"]) & (rd.pole == mine["pole"])
               & np.isclose(rd.platen_friction, mine["platen_friction"]) & (rd.regime == mine["regime"]))
    lines += [
        "The readings study (results/readings.md, reduced disks) measures the same numbers for every "
        "reading; the closest to the paper is the one with the smallest |log(ours/paper)|, and the "
        "last column says, factor by factor, why it is not the config's reading (config/config.yaml, "
        "readings.caveats).",
        "",
        "| quantity | paper | this reading (readings study) | closest reading | its value | why it is not the config's reading |",
        "|---|---|---|---|---|---|",
    ]
    for q in ["sp_mu0", "sp_mu1", "mu_ratio", "m_lam0", "m_lam0.8", "b_lam0.8"]:
        g = rd[(rd.quantity == q) & np.isfinite(rd.value) & (rd.value > 0)]
        if not len(g):
            continue
        paper = float(g.paper.iloc[0])
        own = g[is_mine.loc[g.index] & (g.stage == "headline")]
        if not len(own):
            own = g[is_mine.loc[g.index]]
        best = g.loc[(np.log(g.value / paper)).abs().idxmin()]
        fmt = lambda r: f"{r.value:.3g}" + (f" [{r.lo:.3g}, {r.hi:.3g}]" if np.isfinite(r.lo) else "")  # noqa: E731
        lines.append(f"| {q} | {paper:g} | {fmt(own.iloc[0]) if len(own) else '–'} | {figlib.md_cell(best.reading)} ({best.stage}) | "
                     f"{fmt(best)} | {why_not(best)} |")
else:
    lines += ["", "The other readings are measured by `snakemake -c2 readings`; rerun the summary after it."]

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
        lines.append(f"- {fig}: the config's crush settings; its lever {lv['crush']} is not adopted.")
if snakemake.params.fig7_nv is not None:
    lines.append(f"- fig7: n_v = {snakemake.params.fig7_nv}, as the paper's text describes the series; "
                 "its caption gives 500 for panel (a).")
lines += ["", "Per-figure numbers: results/tables/figN.csv.", ""]
with open(snakemake.output[0], "w") as f:
    f.write("\n".join(lines))

"""results/readings.md and results/tables/readings.csv: the paper's headline numbers per reading.

One row of the table per (reading, stage, quantity): the reading's factor levels, our value with
its interval, the paper's value where it gives one, and a verdict. Quantities:
* sp_mu<μ>: mean σp/σc over the disks that fractured at that μs (t interval); the disks that did
  not are right-censored and counted apart (n - n_failed), never averaged in;
* mu_ratio: sp_mu1 / sp_mu0 (the paper's "rather weak" dependence, 1.2 / 0.4 = 3), interval by a
  paired bootstrap of the disks;
* m_lam<λ>: Weibull modulus (censored MLE, unbiased, Monte Carlo interval; figlib);
* b_lam<λ>: size exponent of σp ∝ n_v^-b (figlib.power_law, bootstrap interval).
Each row also gives, over its runs, the median step of the peak (``peak_step_median``; step 1 is
the first load step) and how many runs' peak step ended at the sweep cap unconverged
(``peak_at_cap``): under imposed platen velocity at the paper's sweep cap the peak is an early,
capped step, so σp there measures what the capped iterations build, not a quasi-static peak.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))  # noqa: F821
import figlib  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

stats = snakemake.params.stats  # noqa: F821
base = snakemake.params.base  # noqa: F821
ci, n_boot, seed = stats["ci"], stats["n_boot"], stats["seed"]
df = pd.read_parquet(snakemake.input.data)  # noqa: F821
df["sp"] = df["sigma_p_over_sigma_c"]
df["ok"] = figlib.failed(df)
FACTORS = ["bond_law", "pole", "platen_friction", "regime"]
PAPER = {"sp_mu0": figlib.PAPER["sp_mu0"], "sp_mu1": figlib.PAPER["sp_mu1"],
         "mu_ratio": figlib.PAPER["sp_mu1"] / figlib.PAPER["sp_mu0"],
         "m_lam0": figlib.PAPER["m_lam0"], "m_lam0.8": figlib.PAPER["m_lam08"], "b_lam0.8": figlib.PAPER["b_lam08"]}


def verdict(v, lo, hi, paper):
    if not np.isfinite(paper):
        return ""
    if not np.isfinite(v):
        return "no estimate"
    if np.isfinite(lo) and np.isfinite(hi) and lo <= paper <= hi:
        return "agrees"
    side = "below" if paper < (lo if np.isfinite(lo) else v) else "above"
    return f"differs: paper {side}, ours/paper = {v / paper:.2f}"


# per run: the step of the peak and whether that step's solve stopped at the sweep cap
def _peak_at_cap(r):
    steps, conv = np.asarray(r.s_step), np.asarray(r.s_converged, dtype=bool)
    at = np.flatnonzero(steps == r.peak_step)
    return bool(len(at) and not conv[at[0]])


df["peak_at_cap"] = [_peak_at_cap(r) for r in df.itertuples()]
df["peak_step_1"] = df.peak_step + 1  # the series counts steps from 0; the report from 1
rows = []


def add(g, stage, quantity, value, lo, hi, n, n_failed, note=""):
    paper = PAPER.get(quantity, np.nan)
    first = g.iloc[0]
    rows.append(dict(reading=first.reading, stage=stage, **{f: first[f"r_{f}"] for f in FACTORS},
                     quantity=quantity, value=value, lo=lo, hi=hi, paper=paper, n=n, n_failed=n_failed,
                     verdict=verdict(value, lo, hi, paper), note=note, wall_time_s=float(g.wall_time.sum()),
                     peak_step_median=float(g.peak_step_1.median()), peak_at_cap=int(g.peak_at_cap.sum())))


def fig6_rows(g, stage):
    by_mu = {}
    for mu, gm in g.groupby("mu_s_set"):
        ok = gm[gm.ok]
        m, lo, hi = figlib.mean_ci(ok.sp, ci)
        cens = gm[~gm.ok]
        note = f"{len(cens)} not fractured (held >= {cens.sp.min():.3g})" if len(cens) else ""
        add(gm, stage, f"sp_mu{mu:g}", m, lo, hi, len(gm), len(ok), note)
        by_mu[mu] = gm.set_index("sample")
    if 0.0 in by_mu and 1.0 in by_mu:
        a, b = by_mu[0.0], by_mu[1.0]
        both = a.index.intersection(b.index)
        a, b = a.loc[both], b.loc[both]
        keep = (a.ok & b.ok).to_numpy()
        ratio, lo, hi = figlib.ratio_of_means(a.sp.to_numpy()[keep], b.sp.to_numpy()[keep], ci, n_boot, seed)
        add(g, stage, "mu_ratio", ratio, lo, hi, len(both), int(keep.sum()),
            "disks fractured at both mu_s" + (f"; {int((~keep).sum())} left out" if (~keep).any() else ""))


for name, g in df.groupby("reading", sort=False):
    for stage, gs in g.groupby("stage", sort=False):
        if stage == "screen":
            fig6_rows(gs, "screen")
            continue
        fig6_rows(gs[gs.set == "fig6"], "headline")
        for lam, gl in gs[gs.set == "fig7"].groupby("lam"):
            ok = gl[gl.ok]
            w = figlib.weibull_fit(ok.sp.to_numpy(), gl[~gl.ok].sp.to_numpy(), ci=ci, n_boot=n_boot, seed=seed)
            add(gl, "headline", f"m_lam{lam:g}", w["m"], w["m_lo"], w["m_hi"], len(gl), len(ok),
                f"sigma_w = {w['sigma_w']:.3g}")
        g9 = gs[gs.set == "fig9"]
        for lam, gl in g9.groupby("lam"):
            groups = [(nv, gv[gv.ok].sp.to_numpy()) for nv, gv in gl.groupby("n_cells")]
            pl = figlib.power_law(groups, ci=ci, n_boot=n_boot, seed=seed)
            add(gl, "headline", f"b_lam{lam:g}", pl["b"], pl["b_lo"], pl["b_hi"], len(gl), int(gl.ok.sum()),
                f"{pl['points']} n_v points")

table = pd.DataFrame(rows)
figlib.outdir(snakemake.output.table)  # noqa: F821
table.to_csv(snakemake.output.table, index=False)  # noqa: F821


# ---------------------------------------------------------------- the report
def cell(r, q):
    if not np.isfinite(r.value):
        return f"– ({r.n_failed}/{r.n})" if q.startswith("sp_") else "–"
    txt = f"{r.value:.3g}"
    if np.isfinite(r.lo):
        txt += f" [{r.lo:.3g}, {r.hi:.3g}]"
    if r.n_failed < r.n and q.startswith("sp_"):
        txt += f" ({r.n_failed}/{r.n})"
    return txt


def wide(stage, quantities):
    t = table[table.stage == stage]
    out = ["| reading | " + " | ".join(quantities) + " |", "|---" * (len(quantities) + 1) + "|"]
    paper = ["paper"] + [f"{PAPER[q]:.3g}" if q in PAPER else "–" for q in quantities]
    out.append("| " + " | ".join(paper) + " |")
    for name, g in t.groupby("reading", sort=True):  # by name: a law's readings together
        g = g.set_index("quantity")
        out.append(f"| {figlib.md_cell(name)} | " + " | ".join(cell(g.loc[q], q) if q in g.index else "–" for q in quantities) + " |")
    return out


lines = [
    "# Readings: which reading of the model reproduces the paper",
    "",
    "A reading is one level of each open choice: bond law | pole | platen friction | loading regime",
    f"(`readings` in config/config.yaml; base reading {base}). Each number is ours with its {ci:.0%}",
    "interval; σp/σc is the mean over the disks that fractured, with (fractured/all) when some did not",
    "(those are right-censored, never averaged in). `mu_ratio` = σp(μs = 1)/σp(μs = 0), paired by disk.",
    "",
    "## Headline numbers",
    "",
]
qs = ["sp_mu0", "sp_mu0.3", "sp_mu1", "mu_ratio", "m_lam0", "m_lam0.8", "b_lam0.8"]
lines += wide("headline", qs)
lines += ["", "Verdicts (ours against the paper, by interval):", ""]
for name, g in table[(table.stage == "headline") & table.verdict.ne("")].groupby("reading", sort=False):
    lines.append(f"- **{name}**: " + "; ".join(f"{r.quantity} {r.verdict}" for r in g.itertuples()))
lines += ["", "## Screen (one factor at a time from each law's base reading, Fig 6's set)", ""]
lines += wide("screen", ["sp_mu0", "sp_mu0.3", "sp_mu1", "mu_ratio"])
# factor effects: each screened variant against its law's base reading, per mu_s
scr = table[(table.stage == "screen") & table.quantity.str.match(r"sp_mu[0-9.]+$")]
mus = sorted(scr.quantity.unique(), key=lambda q: float(q[5:]))
lines += ["", "Factor effects in the screen: σp of each variant over σp of its law's base reading "
          f"({base['pole']}, platen friction {base['platen_friction']:g}, {base['regime']}), per μs:", "",
          "| bond law | factor | level | " + " | ".join(f"μs = {q[5:]}" for q in mus) + " |",
          "|---|---|---|" + "---|" * len(mus)]
for law, g in scr.groupby("bond_law", sort=False):
    is_base = (g.pole == base["pole"]) & np.isclose(g.platen_friction, base["platen_friction"]) & (g.regime == base["regime"])
    ref = g[is_base].set_index("quantity").value
    for f in ["pole", "platen_friction", "regime"]:
        for lev, gv in g[~is_base & (g[f].astype(str) != str(base[f]))].groupby(f, sort=False):
            v = gv.set_index("quantity").value
            cells = [f"{v[q] / ref[q]:.3g}" if q in v and q in ref and np.isfinite(v[q] / ref[q]) else "–" for q in mus]
            lines.append(f"| {law} | {f} | {lev} | " + " | ".join(cells) + " |")
# where the peak is: its step and whether the sweep cap ended that step (one row per reading and stage)
lines += ["", "## The peak step", "",
          "Per reading, over all its runs: the step of the peak (step 1 is the first load step) and the runs",
          "whose peak step ended at the sweep cap without converging. A peak in the first steps at the",
          "cap is what the capped iterations build while the platens' velocity is taken up, not a",
          "quasi-static peak (docs/peers.md).", "",
          "| reading | stage | runs | peak step, median [range] | peak step at the sweep cap |", "|---|---|---|---|---|"]
for (name, stage), g in df.drop_duplicates(["run", "reading", "stage"]).groupby(["reading", "stage"], sort=True):
    lines.append(f"| {figlib.md_cell(name)} | {stage} | {len(g)} | {g.peak_step_1.median():g} "
                 f"[{int(g.peak_step_1.min())}, {int(g.peak_step_1.max())}] | {int(g.peak_at_cap.sum())}/{len(g)} |")
# the fracture definition: runs whose fragments carried the peak again after the split
lines += ["", "## Failure definition", "",
          "σp is the largest σ_F up to the step at which the disk splits into two fragments of at least",
          f"{df.p_fracture_fraction.iloc[0]:.0%} of its cells each. Where the stress falls after that split, the running maximum of the run",
          "is the same number; where the jammed fragments carry the peak load again, the running maximum",
          "would measure the rubble instead. Runs of each law:", "",
          "| bond law | runs | fractured | fragments carried σp again | never fractured |", "|---|---|---|---|---|"]
runs = df.drop_duplicates("run")  # a crush shared by two sets (or by the screen and a headline set) once
for law, g in runs.groupby("r_bond_law"):
    lines.append(f"| {law} | {len(g)} | {int(g.fractured.sum())} | {int(g.rubble_carried_peak.sum())} | "
                 f"{int((~g.fractured).sum())} |")
hours = runs.groupby("r_bond_law").wall_time.sum() / 3600
lines += ["", f"{len(runs)} crushes; crush-loop time per bond law (h, one core): "
          + ", ".join(f"{k} {v:.2f}" for k, v in hours.items()) + ".", ""]
with open(snakemake.output.report, "w") as f:  # noqa: F821
    f.write("\n".join(lines) + "\n")
with open(snakemake.log[0], "w") as f:  # noqa: F821
    print(f"{len(df)} runs, {df.reading.nunique()} readings, {len(table)} rows", file=f)

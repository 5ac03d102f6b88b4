"""Snakemake script: does a figure's speed lever move what the figure reports? (docs/accuracy.md,
"Speed levers").

The validation disks of the figure are crushed twice, with the figure's settings (the reference)
and with its lever (bcm.plan.Plan.lever_sets). Each statistic the figure reports is computed from
each set of runs by the figure's own code (figlib.fig6_table, fig7_table, fig9_points,
fig9_fits) and compared:

* ``shift_in_half``: (lever - reference) / the reference's 95 % half-interval on the side of the
  shift (Weibull and bootstrap intervals are asymmetric); the contract: |shift_in_half| <= 0.2.
* ``mean_shift``: for a set's mean sigma_p, the relative shift; the contract: |mean_shift| <= 1 %.
* per disk (both runs failed), |sigma_p(lever) / sigma_p(reference) - 1|: median and worst,
  reported, not part of the contract;
* the CPU-time and sweep ratios of the set, lever over reference.

One row per (set, statistic); ``passes`` is the contract on that row, ``lever_passes`` (every
row) is the figure's verdict. Writes the table (CSV) and a Markdown section of the levers report.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(snakemake.input.lib)))  # noqa: F821
import figlib  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

fig = snakemake.params.fig  # noqa: F821
st = snakemake.params.stats  # noqa: F821
contract = snakemake.params.contract  # noqa: F821
lever = snakemake.params.lever  # noqa: F821
ref = pd.read_parquet(snakemake.input.reference)  # noqa: F821
lev = pd.read_parquet(snakemake.input.lever)  # noqa: F821
SET_KEYS = {"fig6": ["mu_s_set"], "fig7": ["lam"], "fig9": ["series", "lam", "d", "d0"]}[fig]
if len(ref) != len(lev) or not (ref[SET_KEYS + ["sample"]].values == lev[SET_KEYS + ["sample"]].values).all():
    raise ValueError(f"{fig}: the reference and lever runs are not the same disks in the same order")


def set_name(values):
    return " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in zip(SET_KEYS, values))


def statistics(df):
    """{(set, statistic): (value, lo, hi, is a set's mean)} as the figure reports them."""
    out = {}
    if fig == "fig6":
        for _, r in figlib.fig6_table(df, st["ci"]).iterrows():
            out[(set_name([r.mu_s]), "mean sigma_p/sigma_c")] = (r["mean"], r.ci_lo, r.ci_hi, True)
    elif fig == "fig7":
        for _, r in figlib.fig7_table(df, st).iterrows():
            name = set_name([r.lam])
            sc = r.sigma_c
            out[(name, "mean sigma_p/sigma_c")] = (r.sigma_p_mean / sc, r.sigma_p_ci_lo / sc, r.sigma_p_ci_hi / sc, True)
            out[(name, "Weibull m")] = (r.m, r.m_lo, r.m_hi, False)
            out[(name, "sigma_w/sigma_c")] = (r.sigma_w / sc, r.sigma_w_lo / sc, r.sigma_w_hi / sc, False)
    else:
        P = figlib.fig9_points(df, st["ci"])
        for _, r in P.iterrows():
            out[(set_name([r.series, r.lam, r.d, r.d0]), "mean sigma_p/sigma_c")] = (r["mean"], r.ci_lo, r.ci_hi, True)
        for name, res in figlib.fig9_fits(P, st).items():
            out[(f"fit {name}", "power-law b")] = (res["b"], res["b_lo"], res["b_hi"], False)
    return out


def per_set(df_ref, df_lev):
    """Paired per-disk errors and cost ratios of one set of disks."""
    ok = (figlib.failed(df_ref).values & figlib.failed(df_lev).values)
    rel = np.abs(df_lev.sigma_p.values[ok] / df_ref.sigma_p.values[ok] - 1.0)
    return dict(n=len(df_ref), n_failed_reference=int(figlib.failed(df_ref).sum()),
                n_failed_lever=int(figlib.failed(df_lev).sum()), n_paired=int(ok.sum()),
                disk_median_abs=float(np.median(rel)) if len(rel) else np.nan,
                disk_worst_abs=float(rel.max()) if len(rel) else np.nan,
                cpu_ratio=float(df_lev.cpu_time.sum() / df_ref.cpu_time.sum()),
                sweeps_ratio=float(df_lev.total_sweeps.sum() / df_ref.total_sweeps.sum()))


S_ref, S_lev = statistics(ref), statistics(lev)
sets = {set_name(k): (g.index, k) for k, g in ref.groupby(SET_KEYS, sort=False)}
whole = per_set(ref, lev)
rows = []
for (name, stat), (v, lo, hi, is_mean) in S_ref.items():
    lv = S_lev[(name, stat)][0]
    if np.isnan(v) and np.isnan(lv):  # not reported by the figure either way (a fit without points)
        continue
    shift = lv - v
    half = (hi - v) if shift >= 0 else (v - lo)
    in_half = shift / half if half > 0 else np.nan
    mean_shift = shift / v if is_mean else np.nan
    ok = bool(np.isfinite(in_half) and abs(in_half) <= contract["max_shift_in_half"]
              and (not is_mean or abs(mean_shift) <= contract["max_mean_shift"]))
    paired = per_set(ref.loc[sets[name][0]], lev.loc[sets[name][0]]) if name in sets else whole
    rows.append(dict(figure=fig, set=name, statistic=stat, reference=v, reference_lo=lo, reference_hi=hi,
                     lever=lv, shift=shift, half_interval=half, shift_in_half=in_half, mean_shift=mean_shift,
                     passes=ok, **paired))
T = pd.DataFrame(rows)
T["lever_passes"] = bool(T.passes.all())
T["lever_settings"] = ",".join(f"{k}={v}" for k, v in lever["crush"].items())
T["adopted"] = lever["adopted"]
T.to_csv(snakemake.output.table, index=False)  # noqa: F821

verdict = "passes" if T.passes.all() else f"FAILS on {int((~T.passes).sum())} of {len(T)} statistics"
lines = [f"## {fig}: {T.lever_settings.iloc[0]} — {verdict}", "",
         f"{len(ref)} disks crushed with and without the lever; adopted in the config: "
         f"{'yes' if lever['adopted'] else 'no'}. Over all of them: CPU {whole['cpu_ratio']:.2f}x, sweeps "
         f"{whole['sweeps_ratio']:.2f}x; per disk |diff| median {whole['disk_median_abs']:.2%}, worst "
         f"{whole['disk_worst_abs']:.2%} ({whole['n_paired']} disks failed both ways).", "",
         "| set | statistic | reference [95 %] | lever | shift in half-intervals | mean shift | worst disk | CPU | passes |",
         "|---|---|---|---|---|---|---|---|---|"]
for r in T.itertuples():
    ms = f"{r.mean_shift:+.2%}" if np.isfinite(r.mean_shift) else "–"
    lines.append(f"| {r.set} | {r.statistic} | {r.reference:.4g} [{r.reference_lo:.4g}, {r.reference_hi:.4g}] | "
                 f"{r.lever:.4g} | {r.shift_in_half:+.2f} | {ms} | {r.disk_worst_abs:.2%} | {r.cpu_ratio:.2f}x | "
                 f"{'yes' if r.passes else '**no**'} |")
tmp = snakemake.output.report + ".tmp"  # noqa: F821
with open(tmp, "w") as fh:
    fh.write("\n".join(lines) + "\n")
os.replace(tmp, snakemake.output.report)  # noqa: F821

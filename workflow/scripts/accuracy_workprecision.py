"""Work–precision report (Snakemake script; rules workprecision_disk and workprecision).

* rule ``workprecision_disk`` (one disk): every setting of the config on that disk
  → ``results/accuracy/workprecision/{disk}.parquet`` (+ ``{disk}_curves.parquet``).
* rule ``workprecision`` (aggregate): ``results/tables/work_precision.csv``,
  ``results/figures/work_precision.{png,pdf}``, ``results/accuracy/work_precision_report.md``.

Parameters come only through ``params`` (``cfg`` = config["accuracy"]["workprecision"],
``disk`` = the disk spec); see the accuracy block of config/config.yaml.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

_HERE = Path(snakemake.scriptdir) if "snakemake" in globals() else Path(__file__).resolve().parent  # noqa: F821
# the helpers next to this script, and this project's bcm/ (the sources hashed into the cache keys)
# rather than whichever bcm is installed
sys.path[:0] = [str(_HERE), str(_HERE.parents[1])]
from accuracy_common import figure, fmt, log_to, markdown_table, save_figure, write_table  # noqa: E402

from accuracy_lib import cfg_for_disk, choose_default, run_workprecision_disk  # noqa: E402

FLOOR = 1e-5  # errors below this are drawn at the floor (log axes)
KNOB_STYLE = {"tol": "C0", "load_step": "C1", "max_sweeps": "C2", "spring_period": "C4", "joint": "C5", "paper": "C3"}


def run_disk(disk, cfg, out_table, out_curves):
    table, curves = run_workprecision_disk(disk, cfg, log=lambda m: print(m, flush=True))
    write_table(table, out_table)
    write_table(curves, out_curves)


def _group_scatter(t: pd.DataFrame) -> pd.DataFrame:
    ref = t[t.knob == "reference"]
    g = ref.groupby(["n_v", "lam"]).sigma_p_over_sigma_c
    return pd.DataFrame(dict(n=g.size(), mean=g.mean(), cv=g.std(ddof=1) / g.mean())).reset_index()


def _lines(t: pd.DataFrame, errcol: str):
    """knob -> DataFrame(value, err (median over disks), err_max, wall (median)) sorted by wall."""
    out = {}
    for knob, sub in t[t.knob.isin(list(KNOB_STYLE))].groupby("knob"):
        g = sub.groupby("value").agg(err=(errcol, lambda x: float(np.nanmedian(np.abs(x))) if np.isfinite(x).any() else np.nan),
                                     err_max=(errcol, lambda x: float(np.nanmax(np.abs(x))) if np.isfinite(x).any() else np.nan),
                                     wall=("wall_time", "median"))
        out[knob] = g.sort_values("wall").reset_index()
    return out


def plot(t: pd.DataFrame, paths):
    fig, axes = figure(1, 2, (11.5, 4.8))
    scat = _group_scatter(t)
    cv = float(np.nanmedian(scat.cv)) if len(scat) else float("nan")
    refine = float(np.nanmax(np.abs(t[t.knob == "refinement"].rel_err_sigma_p))) if (t.knob == "refinement").any() else float("nan")
    for ax, errcol, title in ((axes[0, 0], "rel_err_sigma_p", r"peak stress $\sigma_p$ ($\sigma_F$)"),
                              (axes[0, 1], "curve_err", r"stress–strain curve to the peak (RMS / $\sigma_p$)")):
        data = t.copy()
        if errcol == "rel_err_sigma_p":  # the paper's regime against the converged (spring) reference
            data.loc[data.knob == "paper", errcol] = data.loc[data.knob == "paper", "rel_err_sigma_p_vs_spring_ref"]
        for knob, g in _lines(data, errcol).items():
            if not np.isfinite(g.err).any():
                continue
            y = np.maximum(g.err, FLOOR)
            ax.plot(g.wall, y, "-o" if knob != "paper" else "--X", color=KNOB_STYLE[knob], ms=5, lw=1.3,
                    label=("paper regime (velocity, LMGC90-like)" if knob == "paper" else knob))
            for _, r in g.iterrows():
                ax.annotate(str(r["value"]).replace("lmgc90_", ""), (r.wall, max(r.err, FLOOR)), fontsize=6,
                            xytext=(3, 2), textcoords="offset points", color=KNOB_STYLE[knob])
        d = data[data.knob == "default"]
        if len(d) and np.isfinite(d[errcol]).any():
            ax.plot([d.wall_time.median()], [max(float(np.nanmedian(np.abs(d[errcol]))), FLOOR)], "*", ms=16,
                    color="k", label="default (production)", zorder=5)
        r2 = data[data.knob == "refinement"]
        if len(r2) and np.isfinite(r2[errcol]).any():
            ax.plot([r2.wall_time.median()], [max(float(np.nanmedian(np.abs(r2[errcol]))), FLOOR)], "D", ms=7,
                    color="0.4", label="refinement (next-tightest) vs reference")
        rf = data[data.knob == "reference"]
        if len(rf):
            ax.axvline(rf.wall_time.median(), color="0.6", lw=0.8, ls=":", label="reference cost")
        if errcol == "rel_err_sigma_p" and math.isfinite(cv):
            ax.axhline(cv, color="k", lw=0.8, ls="--", label=f"sample-to-sample scatter (CV {cv:.2f})")
        ax.axhline(FLOOR, color="0.8", lw=0.6)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per crush, s (median over disks)")
        ax.set_ylabel("relative error vs reference (median over disks)")
        ax.set_title(title, fontsize=10)
    axes[0, 0].legend(fontsize=7, frameon=False, loc="lower left")
    nv = ", ".join(str(x) for x in sorted(t.n_v.dropna().unique()))
    fig.suptitle(f"Work–precision, mu_s = {t.p_mu_s.dropna().iloc[0] if 'p_mu_s' in t else '?'}, n_v = {nv}, "
                 f"{t.disk.nunique()} disks; refinement moves sigma_p by <= {fmt(refine, '.1e')} "
                 f"(lower left is better; errors < {FLOOR:g} drawn at the floor)", fontsize=9)
    save_figure(fig, *paths)


def report(t: pd.DataFrame, cfg: dict, path):
    lines = ["# Work–precision report", ""]
    scat = _group_scatter(t)
    cv = float(np.nanmedian(scat.cv)) if len(scat) else float("nan")
    lines += [f"Disks: {t.disk.nunique()} ({', '.join(sorted(t.disk.unique()))}); base {cfg.get('base')}.",
              f"Reference: {cfg['reference']} (on top of the CrushParams defaults); refinement (next-tightest): {cfg['refinement']}."]
    if cfg.get("large"):
        nv = cfg["large"]["min_n_v"]
        big = cfg_for_disk(cfg, {"n_v": nv})
        lines += [f"Disks with n_v >= {nv} run a lean set: reference {big['reference']}, refinement {big['refinement']}, "
                  f"knobs {big['knobs']}, paper regime {sorted(big['paper'])}."]
    lines += [""]
    ref = t[t.knob == "reference"][["disk", "status", "sigma_p_over_sigma_c", "sigma_p_over_lp", "nonconverged_steps", "wall_time"]]
    rf2 = t[t.knob == "refinement"].set_index("disk").rel_err_sigma_p
    dft = t[t.knob == "default"].set_index("disk")
    ref = ref.assign(refinement_moves=ref.disk.map(rf2), default_err=ref.disk.map(dft.rel_err_sigma_p),
                     default_curve_err=ref.disk.map(dft.curve_err), default_wall=ref.disk.map(dft.wall_time),
                     default_steps=ref.disk.map(dft.n_steps))
    lines += ["## Reference, its convergence, and the error of the defaults", "", markdown_table(ref), ""]
    lines += [f"Sample-to-sample scatter of the converged sigma_p (CV per (n_v, lam) group, {len(scat)} groups):", "",
              markdown_table(scat), "", f"median CV = {fmt(cv)}; the defaults must carry an error well below it "
              f"(< {cfg.get('scatter_fraction', 0.2)} x CV = {fmt(cfg.get('scatter_fraction', 0.2) * cv)}).", ""]
    worst_def = float(np.nanmax(np.abs(dft.rel_err_sigma_p))) if len(dft) else float("nan")
    worst_ref = float(np.nanmax(np.abs(rf2))) if len(rf2) else float("nan")
    lines += [f"**Default settings: worst |sigma_p error| = {fmt(worst_def)} over the disks; the last refinement "
              f"moves sigma_p by <= {fmt(worst_ref)}.**", ""]
    lines += ["## Cheapest value per knob with error < scatter_fraction x scatter", ""]
    for knob in cfg.get("knobs", {}):
        lines.append(f"- {knob}: {choose_default(t, knob, cv, cfg.get('scatter_fraction', 0.2))}")
    lines.append("")
    pap = t[t.knob == "paper"]
    if len(pap):
        conv = t[t.knob == "reference"].set_index("disk").sigma_p_over_sigma_c
        pap = pap.assign(converged=pap.disk.map(conv))
        g = pap.groupby("value").agg(sigma_p_over_sigma_c=("sigma_p_over_sigma_c", "median"),
                                     min=("sigma_p_over_sigma_c", "min"), max=("sigma_p_over_sigma_c", "max"),
                                     over_converged=("rel_err_sigma_p_vs_spring_ref", "median"),
                                     peak_step=("peak_step", "median"), nonconverged=("nonconverged_steps", "median"),
                                     wall=("wall_time", "median")).reset_index()
        lines += ["## The paper's solver regime (imposed platen velocity, Quad norm, tol 1.666e-4, 3000 sweeps)", "",
                  f"Converged (reference) sigma_p/sigma_c: median {fmt(float(conv.median()))}, range "
                  f"{fmt(float(conv.min()))}–{fmt(float(conv.max()))}.", "", markdown_table(g), "",
                  "`over_converged` = sigma_p(regime)/sigma_p(converged spring reference) − 1. Under imposed velocity "
                  "the rigid cells meet the platen speed at once: the peak comes in the first steps and is the "
                  "collapse load plus an impact term ~ M v / h, cut by whatever the finite sweeps resolve — it "
                  "moves with the platen speed, tolerance and sweep cap, i.e. it is a property of the solver "
                  "regime, not of the material.", ""]
    conv_rows = t[(t.p_loading == "spring") & t.sigma_p_over_lp.notna() & (t.nonconverged_steps_to_peak == 0)]
    if len(conv_rows):
        q = conv_rows.sigma_p_over_lp.quantile([0, 0.1, 0.5, 0.9, 1]).to_dict()
        lines += ["## sigma_p / sigma_LP (spring loading, rows with no non-converged step to the peak)", "",
                  f"n = {len(conv_rows)}: min {fmt(q[0])}, 10 % {fmt(q[0.1])}, median {fmt(q[0.5])}, "
                  f"90 % {fmt(q[0.9])}, max {fmt(q[1])}.", ""]
        bylp = t[t.sigma_p_over_lp.notna()].groupby("knob").sigma_p_over_lp.agg(["min", "median", "max"]).reset_index()
        lines += [markdown_table(bylp), ""]
    Path(path).write_text("\n".join(lines) + "\n")


def aggregate(tables, out_csv, figs, out_md, cfg):
    t = pd.concat([pd.read_parquet(p) for p in tables], ignore_index=True)
    for c in ("rel_err_sigma_p", "curve_err", "rel_err_sigma_p_vs_spring_ref", "sigma_p_over_lp", "wall_time"):
        if c in t:
            t[c] = pd.to_numeric(t[c], errors="coerce")
    write_table(t, out_csv)
    plot(t, figs)
    report(t, cfg, out_md)


if "snakemake" in globals():
    sm = snakemake  # noqa: F821
    log_to(sm.log[0] if len(sm.log) else None)
    if sm.params.mode == "disk":
        run_disk(dict(sm.params.disk), dict(sm.params.cfg), sm.output.table, sm.output.curves)
    else:
        aggregate(list(sm.input.tables), sm.output.csv, [sm.output.png, sm.output.pdf], sm.output.report, dict(sm.params.cfg))

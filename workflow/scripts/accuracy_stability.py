"""Stability matrix (Snakemake script; rules stability_case and stability).

* rule ``stability_case``: one case in a child process with a timeout
  → ``results/accuracy/stability/{case}.json`` (status "timeout" if killed; a
  failing case is a row with its error message, never a crash of the workflow).
* rule ``stability`` (aggregate): ``results/tables/stability.csv``,
  ``results/figures/stability.{png,pdf}`` (one page), ``results/accuracy/stability_report.md``.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

_HERE = Path(snakemake.scriptdir) if "snakemake" in globals() else Path(__file__).resolve().parent  # noqa: F821
# the helpers next to this script, and this project's bcm/ (the sources hashed into the cache keys)
# rather than whichever bcm is installed
sys.path[:0] = [str(_HERE), str(_HERE.parents[1])]
from accuracy_common import figure, fmt, log_to, markdown_table, run_with_timeout, save_figure, write_json, write_table  # noqa: E402

from accuracy_lib import run_stability_case  # noqa: E402


def run_case(case, cfg, out):
    kw = dict(energy_tol=cfg.get("energy_tol", 1e-2), overlap_tol=cfg.get("overlap_tol", 0.05), lp_tol=cfg.get("lp_tol", 0.01))
    status, value, wall = run_with_timeout(run_stability_case, (case,), kw, timeout=case["timeout"])
    if status == "ok":
        row = value
    else:
        row = dict(case=case["name"], group=case["group"], status=status, error=value, total_wall_time=wall,
                   ok=False, clear_error=True, overrides=repr(case["params"]))
    print(json.dumps({k: row.get(k) for k in ("case", "status", "sigma_p_over_sigma_c", "ok", "error")}, default=str), flush=True)
    write_json(row, out)


COLS = ["case", "group", "status", "ok", "error", "n_v", "lam", "seed", "overrides", "pre_broken", "min_side_over_d0",
        "sigma_p_over_sigma_c", "sigma_lp_over_sigma_c", "lp_status", "sigma_p_over_lp", "n_steps", "nonconverged_steps",
        "nonconverged_steps_to_peak", "max_overlap_over_d0", "energy_excess_cells_rel", "min_work_rel", "max_ke_cells",
        "max_work", "energy_excess_total_rel", "force_imbalance_at_peak", "dt_over_tstar", "p_sigma_c", "p_loading",
        "wall_time", "total_wall_time", "ok_finite", "ok_energy", "ok_overlap", "ok_lp", "clear_error", "broken_bonds",
        "fragments"]


def plot(t: pd.DataFrame, paths):
    fig, axes = figure(3, 2, (8.27, 11.0))
    y = np.arange(len(t))
    lab = t.case.tolist()
    col = np.where(t.status == "error", "C3", np.where(t.ok.astype(bool), "C0", "C1"))

    def barh(ax, vals, title, log=False):
        v = pd.to_numeric(vals, errors="coerce").to_numpy(dtype=float)
        ax.barh(y, np.where(np.isfinite(v), v if not log else np.maximum(v, 1e-12), 0), color=col)
        for i, s in enumerate(t.status):
            if s in ("error", "timeout"):
                ax.text(0.02, i, s, transform=ax.get_yaxis_transform(), va="center", fontsize=6, color="C3")
        ax.set_yticks(y, lab, fontsize=6)
        ax.invert_yaxis()
        if log:
            ax.set_xscale("log")
        ax.set_title(title, fontsize=9)

    barh(axes[0, 0], t.sigma_p_over_sigma_c, r"$\sigma_p/\sigma_c$ (blue ok, orange check failed, red error)")
    barh(axes[0, 1], t.sigma_p_over_lp, r"$\sigma_p/\sigma_{LP}$ (blank: LP unbounded)")
    axes[0, 1].axvline(1.0, color="k", lw=0.8, ls="--")
    barh(axes[1, 0], t.max_overlap_over_d0, "max overlap / d0 (log)", log=True)
    barh(axes[1, 1], t.energy_excess_cells_rel, "max(KE_cells − W⁺) / max|W| (log)", log=True)
    nsteps = pd.to_numeric(t.n_steps, errors="coerce")
    barh(axes[2, 0], pd.to_numeric(t.nonconverged_steps, errors="coerce") / nsteps, "fraction of non-converged steps")
    barh(axes[2, 1], t.total_wall_time, "wall time, s (log)", log=True)
    sc = t[t.group == "sigma_c"]
    if len(sc):
        ins = axes[0, 0].inset_axes([0.55, 0.05, 0.42, 0.3])
        ins.semilogx(pd.to_numeric(sc.p_sigma_c), pd.to_numeric(sc.sigma_p_over_sigma_c), "o-", ms=3)
        ins.set_xlabel(r"$\sigma_c$, Pa (fixed dt)", fontsize=6)
        ins.tick_params(labelsize=6)
    fig.suptitle("Stability matrix: finite outputs, overlap, energy balance, limit-load check, cost", fontsize=10)
    save_figure(fig, *paths)


def report(t: pd.DataFrame, path):
    lines = ["# Stability matrix", ""]
    bad = t[~t.ok.astype(bool) & ~(t.status == "error")]
    lines += [f"{len(t)} cases, {int(t.ok.astype(bool).sum())} pass every check, {int((t.status == 'error').sum())} stop "
              f"with a clear error, {len(bad)} fail a check: {', '.join(bad.case) if len(bad) else 'none'}.", ""]
    show = [c for c in ("case", "status", "sigma_p_over_sigma_c", "sigma_p_over_lp", "nonconverged_steps", "n_steps",
                        "max_overlap_over_d0", "energy_excess_cells_rel", "min_side_over_d0", "dt_over_tstar",
                        "total_wall_time", "ok") if c in t]
    lines += [markdown_table(t[show]), ""]
    sc = t[t.group == "sigma_c"]
    if len(sc):
        mid = sc[pd.to_numeric(sc.p_sigma_c) == 1e7]
        if len(mid):
            ref = float(mid.sigma_p_over_sigma_c.iloc[0])
            dev = (pd.to_numeric(sc.sigma_p_over_sigma_c) / ref - 1).abs()
            lines += ["Scale-freedom (fixed dt): |sigma_p/sigma_c − value at 1e7| per sigma_c: "
                      + ", ".join(f"{fmt(float(a))}: {fmt(float(b), '.2e')}" for a, b in zip(sc.p_sigma_c, dev)), ""]
    err = t[t.status.isin(["error", "timeout"])]
    for _, r in err.iterrows():
        lines.append(f"- {r.case}: {r.status}: {r.error}")
    Path(path).write_text("\n".join(lines) + "\n")


def aggregate(files, out_csv, figs, out_md):
    rows = [json.loads(Path(f).read_text()) for f in files]
    t = pd.DataFrame(rows)
    for c in COLS:
        if c not in t:
            t[c] = np.nan
    t = t[COLS + [c for c in t.columns if c not in COLS]]
    t["ok"] = t["ok"].fillna(False).astype(bool)
    write_table(t, out_csv)
    plot(t, figs)
    report(t, out_md)


if "snakemake" in globals():
    sm = snakemake  # noqa: F821
    log_to(sm.log[0] if len(sm.log) else None)
    if sm.params.mode == "case":
        run_case(dict(sm.params.case), dict(sm.params.cfg), sm.output.json)
    else:
        aggregate(list(sm.input.cases), sm.output.csv, [sm.output.png, sm.output.pdf], sm.output.report)

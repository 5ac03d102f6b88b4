"""results/peers/lmgc90.md and the σ_F(ε) overlay, from the tables compare.py wrote.

    python benchmarks/peers/lmgc90/report.py --disks results/tables/peer_lmgc90.csv \
        --first results/tables/peer_lmgc90_first_step.csv --series-dir results/peers/series \
        --md results/peers/lmgc90.md --fig results/peers/lmgc90_overlay.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd


KEY = ["n_v", "seed", "mu_s", "strain_step"]


def joined(a: pd.DataFrame, b: pd.DataFrame, sa: str, sb: str) -> pd.DataFrame:
    return a.merge(b, on=KEY, suffixes=(sa, sb)).set_index(KEY)


def disk_table(df: pd.DataFrame, code: str = "bcm", label: str = "bcm `point`", lmgc90: pd.DataFrame | None = None) -> str:
    """LMGC90 (the rows of ``lmgc90``, default ``df``'s) against bcm's rows ``code``, disk by disk."""
    lm = df if lmgc90 is None else lmgc90
    j = joined(lm[lm.code == "lmgc90"], df[df.code == code], "_l", "_b")
    j["ratio"] = j.sigma_p_over_sigma_c_b / j.sigma_p_over_sigma_c_l
    lines = [f"| μs | platen step (d) | disks | LMGC90 σp/σc, median [range] | {label} σp/σc, median [range] | "
             "bcm / LMGC90 per disk: median [range] | peak step LMGC90; bcm | peak step capped LMGC90; bcm |",
             "|---|---|---|---|---|---|---|---|"]
    for (mu, st), g in j.groupby(level=["mu_s", "strain_step"]):
        def mr(x):
            return f"{x.median():.3f} [{x.min():.3f}, {x.max():.3f}]"
        lines.append(
            f"| {mu:g} | {st:g} | {len(g)} | {mr(g.sigma_p_over_sigma_c_l)} | {mr(g.sigma_p_over_sigma_c_b)} | "
            f"{mr(g.ratio)} | {', '.join(str(x) for x in g.peak_step_l)}; {', '.join(str(x) for x in g.peak_step_b)} | "
            f"{int(g.peak_capped_l.sum())}/{len(g)}; {int(g.peak_capped_b.sum())}/{len(g)} |")
    return "\n".join(lines)


def variant_table(main: pd.DataFrame, other: pd.DataFrame, code: str, label: str) -> str:
    """σp of a variant run over the main run's, same code, disk by disk."""
    j = joined(main[main.code == code], other[other.code == code], "_m", "_v")
    j["ratio"] = j.sigma_p_over_sigma_c_v / j.sigma_p_over_sigma_c_m
    lines = [f"| μs | platen step (d) | disks | {label} / main: median [range] |", "|---|---|---|---|"]
    for (mu, st), g in j.groupby(level=["mu_s", "strain_step"]):
        lines.append(f"| {mu:g} | {st:g} | {len(g)} | {g.ratio.median():.3f} [{g.ratio.min():.3f}, {g.ratio.max():.3f}] |")
    return "\n".join(lines)


def loss_table(df: pd.DataFrame, code: str = "bcm", label: str = "bcm", lmgc90: pd.DataFrame | None = None) -> str:
    lm = df if lmgc90 is None else lmgc90
    if "lost1_tension" not in df:
        return ""
    lines = ["| μs | platen step (d) | step-1 losses LMGC90: noctc + slide (of its bond points) | "
             f"{label}: tension + shear (of its bond points) |", "|---|---|---|---|"]
    j = joined(lm[lm.code == "lmgc90"], df[df.code == code], "_l", "_b")
    for (mu, st), g in j.groupby(level=["mu_s", "strain_step"]):
        lines.append(f"| {mu:g} | {st:g} | {int(g.lost1_tension_l.sum())} + {int(g.lost1_shear_l.sum())} "
                     f"({int(g.bond_points_l.sum())}) | {int(g.lost1_tension_b.sum())} + {int(g.lost1_shear_b.sum())} "
                     f"({int(g.bond_points_b.sum())}) |")
    return "\n".join(lines)


def speed_table(df: pd.DataFrame) -> str:
    lines = ["| code | crushes | steps | sweeps | wall per crush, median (s) | CPU per step (ms) | CPU per sweep (µs) | "
             "CPU per contact point and sweep (ns) |", "|---|---|---|---|---|---|---|---|"]
    for code, g in df.groupby("code"):
        lines.append(f"| {code} | {len(g)} | {g.n_steps.sum()} | {g.sweeps.sum()} | {g.wall.median():.2f} | "
                     f"{1e3 * g.cpu.sum() / g.n_steps.sum():.1f} | {1e6 * g.cpu.sum() / g.sweeps.sum():.1f} | "
                     f"{(g.cpu_ns_per_contact_sweep * g.sweeps).sum() / g.sweeps.sum():.0f} |")
    return "\n".join(lines)


def first_table(df: pd.DataFrame) -> str:
    lines = ["| μs | tol | sweep cap | code | cells scaled by | σ_F/σc of step 1 | sweeps | converged |",
             "|---|---|---|---|---|---|---|---|"]
    for _, r in df.sort_values(["mu_s", "max_sweeps", "code", "scale"]).iterrows():
        sc = f"{r.scale:.6f}" if r.code == "lmgc90" else "1 (exact)"
        lines.append(f"| {r.mu_s:g} | {r.tol:g} | {r.max_sweeps} | {r.code} | {sc} | {r.sigma_p_over_sigma_c:.4f} | "
                     f"{r.peak_sweeps} | {not r.peak_capped} |")
    return "\n".join(lines)


def overlay(series_dir: Path, fig: Path, df: pd.DataFrame, law_series_dir: Path | None = None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lm = df[df.code == "lmgc90"]
    pick = lm[(lm.n_v == 100) & (lm.seed == 1) & (lm.mu_s == 0.3) & (lm.strain_step == 2e-8)]
    r = (pick if len(pick) else lm).iloc[0]
    stem = f"nv{r.n_v}_s{r.seed}_mu{r.mu_s:g}_st{r.strain_step:g}.csv"
    fig.parent.mkdir(parents=True, exist_ok=True)
    f, ax = plt.subplots(figsize=(5, 3.5))
    for code, style, label in (("lmgc90", "-", "LMGC90"), ("bcm", "--", "bcm, point law"),
                               ("bcm_lmgc90", ":", "bcm, lmgc90 law")):
        where = law_series_dir if code == "bcm_lmgc90" and law_series_dir is not None else series_dir
        p = where / f"{code}_{stem}"
        if p.exists():
            s = pd.read_csv(p)
            ax.plot(s.strain, s.sigma_F / 1e7, style, marker=".", label=label)
    ax.set_xlabel("ε")
    ax.set_ylabel("σ_F / σc")
    ax.set_title(f"n_v = {r.n_v}, seed {r.seed}, μs = {r.mu_s:g}, step {r.strain_step:g} d", fontsize=9)
    ax.legend()
    f.tight_layout()
    f.savefig(fig, dpi=120)
    return stem


def provenance() -> str:
    import datetime
    import os
    import subprocess

    def git(*args):
        try:
            return subprocess.run(["git", *args], capture_output=True, text=True, check=True).stdout.strip()
        except Exception:
            return "unknown"

    prefix = os.environ.get("LMGC90_PREFIX", "(the cache of ensure_lmgc90.sh)")
    return f"""

## Provenance

Written {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC} from the tables above; bcm at
commit {git("rev-parse", "--short", "HEAD")}; LMGC90 3.0.0 built by
benchmarks/peers/lmgc90/ensure_lmgc90.sh into {prefix} (the directory name carries the first
12 hex digits of the source archive's sha256); {os.cpu_count()} cores. The commands are those of
workflow/rules/peers.smk (`snakemake -c2 peers`) and of docs/peers.md.
"""


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--disks", type=Path, required=True)
    ap.add_argument("--first", type=Path, nargs="+", required=True)
    ap.add_argument("--series-dir", type=Path, required=True)
    ap.add_argument("--md", type=Path, required=True)
    ap.add_argument("--fig", type=Path, required=True)
    ap.add_argument("--noscale", type=Path, default=None, help="LMGC90's first step without the 1 + 1e-6 scale")
    ap.add_argument("--order", type=Path, default=None, help="both codes with their other contact order")
    ap.add_argument("--rungs", type=Path, default=None, help="bisect_rungs.py's table")
    ap.add_argument("--recup", type=Path, default=None, help="LMGC90 finding last step's contacts by position")
    ap.add_argument("--bcm-extrapolate1", type=Path, default=None, help="bcm with its own warm start (extrapolate 1)")
    ap.add_argument("--stray-cohesive", type=Path, default=None, help="LMGC90 with its stray contacts cohesive")
    ap.add_argument("--law", type=Path, default=None, help="bcm's lmgc90 law on the disks (code bcm_lmgc90)")
    ap.add_argument("--law-series-dir", type=Path, default=None, help="the series of those crushes (default: --series-dir)")
    a = ap.parse_args(argv)
    disks = pd.read_csv(a.disks)
    first = pd.concat([pd.read_csv(f) for f in a.first], ignore_index=True)
    if a.noscale is not None and a.noscale.exists():
        first = pd.concat([first, pd.read_csv(a.noscale)], ignore_index=True)
    stem = overlay(a.series_dir, a.fig, disks, a.law_series_dir)
    extra = ""
    if a.recup is not None and a.recup.exists():
        rc = pd.read_csv(a.recup)
        j = joined(disks[disks.code == "bcm"], rc[rc.code == "lmgc90"], "_b", "_l")
        lines = ["| μs | platen step (d) | disks | LMGC90 by position / by ids: median [range] | "
                 "bcm / LMGC90 by position: median [range] | peak step LMGC90 by position; bcm |", "|---|---|---|---|---|---|"]
        m = joined(disks[disks.code == "lmgc90"], rc[rc.code == "lmgc90"], "_m", "_v")
        for (mu, st), g in j.groupby(level=["mu_s", "strain_step"]):
            gm = m.xs((mu, st), level=["mu_s", "strain_step"])
            r1 = gm.sigma_p_over_sigma_c_v / gm.sigma_p_over_sigma_c_m
            r2 = g.sigma_p_over_sigma_c_b / g.sigma_p_over_sigma_c_l
            lines.append(f"| {mu:g} | {st:g} | {len(g)} | {r1.median():.3f} [{r1.min():.3f}, {r1.max():.3f}] | "
                         f"{r2.median():.3f} [{r2.min():.3f}, {r2.max():.3f}] | "
                         f"{', '.join(str(x) for x in g.peak_step_l)}; {', '.join(str(x) for x in g.peak_step_b)} |")
        extra += ("\n\n## LMGC90 finding last step's contacts by position (RecupRloc(1e-8 m))\n\n"
                  "By default LMGC90 finds a contact of the last step by its candidate vertex and antagonist "
                  "segment ids (mod_PLPLx.f90, recup_rloc_PLPLx); a bonded side whose contact comes back under "
                  "other ids restarts as a new contact, without cohesion.\n\n" + "\n".join(lines))
    if a.order is not None and a.order.exists():
        od = pd.read_csv(a.order)
        extra += ("\n\n## The other contact order (LMGC90 reversed, bcm in storage order)\n\n"
                  + variant_table(disks, od, "lmgc90", "LMGC90 reversed") + "\n\n"
                  + variant_table(disks, od, "bcm", "bcm storage order"))
    if a.bcm_extrapolate1 is not None and a.bcm_extrapolate1.exists():
        extra += ("\n\n## bcm with its own warm start (extrapolate 1)\n\n"
                  + variant_table(disks, pd.read_csv(a.bcm_extrapolate1), "bcm", "bcm, extrapolate 1"))
    if a.stray_cohesive is not None and a.stray_cohesive.exists():
        extra += ("\n\n## LMGC90 with its stray contacts of step 1 cohesive (LMGC90 as it is)\n\n"
                  + variant_table(disks, pd.read_csv(a.stray_cohesive), "lmgc90", "LMGC90, stray cohesive"))
    if a.law is not None and a.law.exists():
        law = pd.read_csv(a.law)
        label = "bcm `lmgc90`"
        extra += ("\n\n## bcm's `lmgc90` law beside LMGC90\n\n"
                  "bcm with LMGC90's status rule (bcm.simulation, `lmgc90_status`), the settings above; "
                  "LMGC90 as in the disk table (contacts of the last step found by vertex and segment ids):\n\n"
                  + disk_table(law, "bcm_lmgc90", label, lmgc90=disks)
                  + "\n\nHow the bond points lost their cohesion at the end of step 1, summed over the disks:\n\n"
                  + loss_table(law, "bcm_lmgc90", label, lmgc90=disks))
        if a.recup is not None and a.recup.exists():
            extra += ("\n\nThe same against LMGC90 finding last step's contacts by position (RecupRloc(1e-8 m)), "
                      "so that a bonded point keeps its cohesion across steps as bcm's bonds do:\n\n"
                      + disk_table(law, "bcm_lmgc90", label, lmgc90=pd.read_csv(a.recup)))
    rung_text = ""
    if a.rungs is not None and a.rungs.exists():
        rg = pd.read_csv(a.rungs)
        lines = ["| rung | analytic break load F* (N/m) | code | holds at F/F* | breaks at F/F* |", "|---|---|---|---|---|"]
        for _, r in rg.iterrows():
            lines.append(f"| {r.rung} | {r.break_load:.4g} | {r.code} | {r.holds:.5f} | {r.breaks:.5f} |")
        rung_text = "\n\n## The two-cell rungs (bisect_rungs.py)\n\n" + "\n".join(lines)
    text = f"""# LMGC90 beside bcm

The same disks, cells, contact points, masses and platen speed in both codes (benchmarks/peers/lmgc90;
how and why: docs/peers.md). bcm runs its `point` law with plain NLGS, the same Quad tolerance,
sweep cap and check interval, a break velocity of 1e-6 × the platen speed (LMGC90 has no slip
threshold) and LMGC90's warm start (no extrapolation); LMGC90 runs with each cell scaled by
1 + 1e-6 about its centroid and its stray step-1 contacts frictional. Velocity loading; σp is
the largest σ_F up to the fracture step (two fragments of at least 10 % of the cells).

{rung_text.strip()}

## The first step of an n_v = 100 disk

{first_table(first)}

## The disks

{disk_table(disks)}

How the bond points lost their cohesion at the end of step 1, summed over the disks:

{loss_table(disks)}{extra}

## Speed, both codes in the same run

{speed_table(disks)}

CPU seconds: LMGC90's are the process time of its NLGS calls (prep, sweeps, checks, post) per
step; bcm's are its crush loop's (`cpu_time`: the solves and the per-step bookkeeping), so bcm's
are an upper bound. `bcm_default` is bcm at its converged default (spring loading,
side-plastic, NNCG, tol 1e-7), the time to a converged σp, with σp not comparable to the
velocity-driven rows. The cores were shared with another run, which inflates wall times; the
CPU times are the comparable ones. Overlay: {a.fig.name} ({stem}).
"""
    a.md.parent.mkdir(parents=True, exist_ok=True)
    a.md.write_text(text + provenance())


if __name__ == "__main__":
    main()

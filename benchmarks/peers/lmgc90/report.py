"""results/peers/lmgc90.md and the σ_F(ε) overlay, from the tables compare.py wrote.

    python benchmarks/peers/lmgc90/report.py --disks results/tables/peer_lmgc90.csv \
        --first results/tables/peer_lmgc90_first_step.csv --series-dir results/peers/series \
        --md results/peers/lmgc90.md --fig results/figures/peer_lmgc90_overlay.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd


def disk_table(df: pd.DataFrame) -> str:
    key = ["n_v", "seed", "mu_s", "strain_step"]
    lm = df[df.code == "lmgc90"].set_index(key)
    bc = df[df.code == "bcm"].set_index(key)
    j = lm.join(bc, lsuffix="_lmgc90", rsuffix="_bcm", how="inner")
    j["ratio"] = j.sigma_p_over_sigma_c_bcm / j.sigma_p_over_sigma_c_lmgc90
    lines = ["| μs | platen step (d) | disks | LMGC90 σp/σc | bcm `point` σp/σc | bcm / LMGC90: median [range] | "
             "peak step LMGC90 / bcm | peak step capped LMGC90 / bcm |", "|---|---|---|---|---|---|---|---|"]
    for (mu, st), g in j.groupby(level=["mu_s", "strain_step"]):
        lines.append(
            f"| {mu:g} | {st:g} | {len(g)} | {', '.join(f'{x:.4f}' for x in g.sigma_p_over_sigma_c_lmgc90)} | "
            f"{', '.join(f'{x:.4f}' for x in g.sigma_p_over_sigma_c_bcm)} | {g.ratio.median():.4f} "
            f"[{g.ratio.min():.4f}, {g.ratio.max():.4f}] | "
            f"{', '.join(str(a) + '/' + str(b) for a, b in zip(g.peak_step_lmgc90, g.peak_step_bcm))} | "
            f"{sum(g.peak_capped_lmgc90)}/{len(g)} / {sum(g.peak_capped_bcm)}/{len(g)} |")
    return "\n".join(lines)


def speed_table(df: pd.DataFrame) -> str:
    lines = ["| code | crushes | steps | sweeps | wall per crush (s, median) | µs per step | µs per sweep | "
             "ns per contact point and sweep |", "|---|---|---|---|---|---|---|---|"]
    for code, g in df.groupby("code"):
        solve = g.solve_time.sum()
        lines.append(f"| {code} | {len(g)} | {g.n_steps.sum()} | {g.sweeps.sum()} | {g.wall.median():.2f} | "
                     f"{1e6 * solve / g.n_steps.sum():.0f} | {1e6 * solve / g.sweeps.sum():.1f} | "
                     f"{(g.ns_per_contact_sweep * g.sweeps).sum() / g.sweeps.sum():.0f} |")
    return "\n".join(lines)


def first_table(df: pd.DataFrame) -> str:
    lines = ["| μs | sweep cap | code | σ_F/σc of step 1 | sweeps | converged |", "|---|---|---|---|---|---|"]
    for _, r in df.sort_values(["mu_s", "max_sweeps", "code"]).iterrows():
        lines.append(f"| {r.mu_s:g} | {r.max_sweeps} | {r.code} | {r.sigma_p_over_sigma_c:.4f} | {r.peak_sweeps} | "
                     f"{not r.peak_capped} |")
    return "\n".join(lines)


def overlay(series_dir: Path, fig: Path, df: pd.DataFrame):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = df[(df.code == "lmgc90")].sort_values(["strain_step", "mu_s"]).iloc[-1]
    stem = f"nv{r.n_v}_s{r.seed}_mu{r.mu_s:g}_st{r.strain_step:g}.csv"
    fig.parent.mkdir(parents=True, exist_ok=True)
    f, ax = plt.subplots(figsize=(5, 3.5))
    for code, style in (("lmgc90", "-"), ("bcm", "--")):
        p = series_dir / f"{code}_{stem}"
        if p.exists():
            s = pd.read_csv(p)
            ax.plot(s.strain, s.sigma_F / 1e7, style, marker=".", label=code)
    ax.set_xlabel("ε")
    ax.set_ylabel("σ_F / σc")
    ax.set_title(f"n_v = {r.n_v}, seed {r.seed}, μs = {r.mu_s:g}, step {r.strain_step:g} d", fontsize=9)
    ax.legend()
    f.tight_layout()
    f.savefig(fig, dpi=120)
    return stem


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--disks", type=Path, required=True)
    ap.add_argument("--first", type=Path, required=True)
    ap.add_argument("--series-dir", type=Path, required=True)
    ap.add_argument("--md", type=Path, required=True)
    ap.add_argument("--fig", type=Path, required=True)
    a = ap.parse_args(argv)
    disks = pd.read_csv(a.disks)
    first = pd.read_csv(a.first)
    stem = overlay(a.series_dir, a.fig, disks)
    text = f"""# LMGC90 beside bcm

The same disks, cells, contact points, masses and platen speed in both codes (benchmarks/peers/lmgc90;
how and why: docs/peers.md). bcm runs its `point` law with plain NLGS, the same Quad tolerance,
sweep cap and check interval, and a break velocity of 1e-6 × the platen speed (LMGC90 has no
slip threshold). Velocity loading; σp is the largest σ_F up to the fracture step.

## The first step of an n_v = 100 disk

{first_table(first)}

## The disks

{disk_table(disks)}

## Speed, both codes in the same run

{speed_table(disks)}

Timings are of the solve (the contact search and the NLGS of each step); the cores were shared
with other jobs, so only the ratio in one run is meaningful. Overlay: {a.fig.name} ({stem}).
"""
    a.md.parent.mkdir(parents=True, exist_ok=True)
    a.md.write_text(text)


if __name__ == "__main__":
    main()

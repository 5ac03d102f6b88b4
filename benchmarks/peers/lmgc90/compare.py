"""bcm beside LMGC90 on the same disks: σp per disk and the cost of both codes, one run.

For each disk (n_v, seed, λ (default 0.8); d 1 cm), μs and step (``--loading velocity``: the platen
step, d; ``--loading spring``: the load step, Δ(F/d)/σc per step while the disk is rigid) it
crushes the disk in LMGC90 (driver.py) and in bcm with the ``point`` law (code ``bcm``) or the
``lmgc90`` law (code ``bcm_lmgc90``), with plain NLGS, the same tol, sweep cap and check
interval (``break_velocity_factor`` as given, default 1e-6: LMGC90 has no slip threshold), and
writes one row per code and crush:

    python benchmarks/peers/lmgc90/compare.py --nv 100 --seeds 1 --mu 0 0.3 --steps 2e-7 \
        [--tol 1e-6] [--max-sweeps 3000] [--max-steps 400] [--first-step] --csv OUT.csv

``--first-step`` solves only step 1, to the tolerance given (use a small ``--tol`` and a large
``--max-sweeps``): the first step solved to convergence in both codes.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import driver  # noqa: E402
from bcm.brazilian import CrushParams, crush  # noqa: E402
from bcm.tessellation import generate  # noqa: E402


def params_for(mu, step, tol, max_sweeps, max_steps, bvf, order="interleaved", loading="velocity"):
    """``step``: the platen step (d) under velocity loading, the load step (Δ(F/d)/σc) under spring loading."""
    kw = dict(strain_step=step) if loading == "velocity" else dict(load_step=step)
    return CrushParams(sigma_c=1e7, mu_s=mu, bond_law="point", platen_friction=0.3, loading=loading,
                       tol=tol, max_sweeps=max_sweeps, accel="none", max_steps=max_steps,
                       break_velocity_factor=bvf, order=order, **kw)


# bcm's codes and the bond law each runs: the `point` law (bcm's reading of IQS_MOHR_DS_CLB) and
# the `lmgc90` law (LMGC90's status rule as its source reads)
BCM_CODES = {"bcm": "point", "bcm_lmgc90": "lmgc90"}


def row_of(series, summ, code, base, cap):
    pk = series.loc[series.step == summ["peak_step"]].iloc[0]
    sweeps = int(series.sweeps.sum())
    solve = float(series.wall_time.sum())
    cpts = float((series.sweeps * series.contacts).sum())
    # CPU seconds of the solves: LMGC90's NLGS per step (process time of the LMGC90 process); bcm's
    # whole crush loop (its summary's cpu_time: the solves and the per-step bookkeeping)
    cpu = float(series.solve_cpu.sum()) if "solve_cpu" in series else float(summ.get("cpu_time", float("nan")))
    return dict(base, code=code, sigma_p_over_sigma_c=summ["sigma_p_over_sigma_c"], peak_step=int(summ["peak_step"]) + 1,
                peak_capped=bool(not pk.converged and int(pk.sweeps) >= cap), peak_sweeps=int(pk.sweeps),
                n_steps=len(series), nonconverged=int((~series.converged).sum()), sweeps=sweeps,
                wall=float(summ["wall_time"]), solve_time=solve, us_per_step=1e6 * solve / len(series),
                us_per_sweep=1e6 * solve / max(sweeps, 1), ns_per_contact_sweep=1e9 * solve / max(cpts, 1),
                contacts_step1=int(series.contacts.iloc[0]), cpu=cpu,
                cpu_us_per_sweep=1e6 * cpu / max(sweeps, 1), cpu_ns_per_contact_sweep=1e9 * cpu / max(cpts, 1))


def bcm_crush(tess, p, extrapolate):
    """bcm's crush with its warm start's extrapolation set (CrushParams leaves it at the scene
    default, 1: the last increment added; LMGC90's RecupRloc starts from the last impulses, 0)."""
    import bcm.brazilian as bz

    if extrapolate is None:
        return crush(tess, p)
    orig = bz.build

    def build(tess_, params_):
        scene, k = orig(tess_, params_)
        scene.solver.extrapolate = float(extrapolate)
        return scene, k

    bz.build = build
    try:
        return bz.crush(tess, p)
    finally:
        bz.build = orig


def save(where, series, code, base):
    if where is None:
        return
    where.mkdir(parents=True, exist_ok=True)
    step = f"st{base['strain_step']:g}" if base.get("loading", "velocity") == "velocity" else f"ls{base['load_step']:g}"
    name = f"{code}_nv{base['n_v']}_s{base['seed']}_mu{base['mu_s']:g}_{step}.csv"
    series[[c for c in ("step", "strain", "strain_platen", "sigma_F", "sigma_spring", "sweeps", "converged", "contacts", "broken", "broken_points",
                        "lost_points", "lost_noctc", "lost_slide", "lost_unmatched", "rematched_stick")
            if c in series]].to_csv(
        where / name, index=False)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nv", type=int, nargs="+", default=[100])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--lam", type=float, default=0.8)
    ap.add_argument("--mu", type=float, nargs="+", default=[0.0, 0.3])
    ap.add_argument("--loading", choices=("velocity", "spring"), default="velocity")
    ap.add_argument("--steps", type=float, nargs="+", default=None,
                    help="platen steps, d (velocity; default 2e-7), or load steps, Δ(F/d)/σc (spring; default 2e-3)")
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--max-sweeps", type=int, nargs="+", default=[3000], help="sweep caps (each is a run)")
    ap.add_argument("--max-steps", type=int, default=400)
    ap.add_argument("--bvf", type=float, default=1e-6, help="bcm's break_velocity_factor")
    ap.add_argument("--scale", type=float, default=driver.SCALE)
    ap.add_argument("--first-step", action="store_true")
    ap.add_argument("--lmgc90-order", choices=("detection", "reverse"), default="detection",
                    help="LMGC90's contact loop: in detection order or reversed")
    ap.add_argument("--lmgc90-recup-tol", type=float, default=None,
                    help="m: LMGC90 finds last step's contacts by position (RecupRloc(tol)), not by vertex ids")
    ap.add_argument("--bcm-order", choices=("interleaved", "storage"), default="interleaved")
    ap.add_argument("--bcm-extrapolate", type=float, default=None,
                    help="bcm's warm-start extrapolation (default: bcm's own, 1; LMGC90's is 0)")
    ap.add_argument("--stray", choices=("cohesive", "frictional"), default="cohesive",
                    help="LMGC90's stray contacts of step 1: cohesive (as LMGC90 does) or frictional (bcm's bonds only)")
    ap.add_argument("--codes", nargs="+", default=["lmgc90", "bcm"])
    ap.add_argument("--series-dir", type=Path, default=None, help="write each crush's series here")
    ap.add_argument("--csv", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.steps is None:
        a.steps = [2e-7] if a.loading == "velocity" else [2e-3]
    rows = []
    prefix = driver.lmgc90_prefix() if "lmgc90" in a.codes else None
    for nv in a.nv:
        for seed in a.seeds:
            tess = generate(0.01, n_v=nv, lam=a.lam, seed=seed)
            for mu in a.mu:
                for st, cap in ((st, cap) for st in a.steps for cap in a.max_sweeps):
                    ms = 1 if a.first_step else a.max_steps
                    p = params_for(mu, st, a.tol, cap, ms, a.bvf, a.bcm_order, a.loading)
                    base = dict(n_v=nv, lam=a.lam, seed=seed, mu_s=mu, loading=a.loading,
                                strain_step=st if a.loading == "velocity" else float("nan"),
                                load_step=st if a.loading == "spring" else float("nan"), tol=a.tol, max_sweeps=cap,
                                first_step=a.first_step, scale=a.scale, bvf=a.bvf, stray=a.stray,
                                bcm_extrapolate=a.bcm_extrapolate if a.bcm_extrapolate is not None else 1.0,
                                lmgc90_order=a.lmgc90_order, bcm_order=a.bcm_order,
                                lmgc90_recup_tol=a.lmgc90_recup_tol if a.lmgc90_recup_tol is not None else float("nan"))
                    if "lmgc90" in a.codes:
                        series, summ = driver.crush_lmgc90(tess, p, scale=a.scale, steps=ms, prefix=prefix,
                                                            stray=a.stray, order=a.lmgc90_order,
                                                            recup_tol=a.lmgc90_recup_tol)
                        rows.append(row_of(series, summ, "lmgc90", base, cap))
                        lost = summ["lost_step1"]
                        if "lost_unmatched" in series:  # points lost by the contact's re-identification
                            rows[-1].update(lost_unmatched=int(series.lost_unmatched.sum()),
                                            lost_total=int(series.lost_points.sum()))
                        rows[-1].update(lost1_tension=lost.get("noctc", 0),
                                        lost1_shear=lost.get("slifw", 0) + lost.get("slibw", 0),
                                        bond_points=summ["bond_points_step1"])
                        save(a.series_dir, series, "lmgc90", base)
                        print(rows[-1], flush=True)
                    for code, law in BCM_CODES.items():
                        if code not in a.codes:
                            continue
                        t0 = time.perf_counter()
                        res = bcm_crush(tess, dataclasses.replace(p, bond_law=law), a.bcm_extrapolate)
                        res.summary["wall_time"] = time.perf_counter() - t0
                        s = res.series.copy()
                        rows.append(row_of(s, res.summary, code, base, cap))
                        b1 = res.bonds[res.bonds.break_step == 0]
                        rows[-1].update(lost1_tension=int((b1.break_mode == "tension").sum()),
                                        lost1_shear=int((b1.break_mode == "shear").sum()), bond_points=len(res.bonds))
                        save(a.series_dir, s, code, base)
                        print(rows[-1], flush=True)
                    if "bcm_default" in a.codes and st == a.steps[0] and cap == a.max_sweeps[0]:
                        # bcm at its converged default (spring loading, side-plastic, NNCG, tol 1e-7):
                        # the time to a converged σp, for the speed table
                        q = CrushParams(sigma_c=1e7, mu_s=mu)
                        t0 = time.perf_counter()
                        res = crush(tess, q)
                        res.summary["wall_time"] = time.perf_counter() - t0
                        rows.append(row_of(res.series, res.summary, "bcm_default", dict(base, strain_step=float("nan")),
                                           q.max_sweeps))
                        print(rows[-1], flush=True)
                    pd.DataFrame(rows).to_csv(a.csv, index=False)


if __name__ == "__main__":
    main()

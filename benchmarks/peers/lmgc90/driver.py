"""Run a bcm crush, or a two-cell scene, in LMGC90 (the paper's engine) as a peer.

From a bcm :class:`~bcm.tessellation.Tessellation` and :class:`~bcm.brazilian.CrushParams`
(``loading="velocity"`` or ``"spring"``) :func:`crush_spec` writes the LMGC90 2D model as a plain spec that
``lmgc_side.py`` turns into a DATBOX and runs under the LMGC90 build's Python (a subprocess:
that venv holds numpy and pylmgc90 only):

* every cell an RBDY2 with one POLYG contactor (its vertices, density ``params.density``; LMGC90
  computes the mass as ρ π avrd² with avrd = sqrt(area / π), i.e. ρ·area, and the inertia from the
  polygon, as bcm does);
* the platens: two POLYG rectangles (1.5 d wide, 0.25 d thick) whose faces lie on bcm's platen
  lines; the bottom one fixed, the top one
  - velocity loading: driven at ``-strain_step · d / dt`` (LMGC90 moves a driven body by its
    imposed velocity, so the platen travels ``strain_step · d`` in step 1 as bcm's does);
  - spring loading: x and rotation held, y tied to bcm's driver by bcm's spring (its stiffness,
    driver speed and platen mass from :func:`bcm.brazilian.build`). LMGC90 has no spring
    dof; ``lmgc_side.py`` sets the dof's inverse mass to bcm's effective 1/(m + kθ²h²) once and
    adds each step's spring force to Fext before the free velocity (lmgc_side.spring_force), which
    is bcm's implicit θ-method spring step for step;
* between cells IQS_MOHR_DS_CLB with ``cohn = σc``, ``coht = μs σc``, ``stfr = dyfr = μs``
  (the cohesive cone's slope is coht/cohn: mod_tact_behav.f90, get_fric; each PLPLx point
  carries cohn times half the side: mod_nlgs.f90, prep_nlgs, ``get_length``), and IQS_CLB with
  ``fric = platen_friction`` between a cell and a platen; alert distance ``alert_factor · d0``;
* NLGS (Stored_Delassus_Loops), Quad norm at ``params.tol``, ``params.relax``, convergence checked
  every ``check_every`` sweeps up to ``max_sweeps``; θ = 0.5 and bcm's dt.

:data:`UNMATCHED` lists what cannot be set alike in the two codes. Each cell is scaled by
``scale`` (default 1 + 1e-6) about its centroid before it is written: pylmgc90 writes coordinates
as ``%14.7E`` (about 1e-10 m of noise at d = 1 cm) and LMGC90 adds ``max(0, g)/h`` to every
contact's free velocity, cohesive ones included (mod_nlgs.f90, prep_nlgs), so without the overlap
bond points start up to ±1e-10 m apart; docs/peers.md measures it.

:func:`crush_lmgc90` returns a series with bcm's column names (those that LMGC90 has) and a
summary with bcm's σp keys, and writes ``series.parquet`` and ``summary.json``.

    python benchmarks/peers/lmgc90/driver.py --nv 100 --mu-s 0 --strain-step 2e-7 --out DIR
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
sys.path.insert(0, str(REPO))
from bcm.brazilian import CrushParams, build  # noqa: E402
from bcm.params import InputError  # noqa: E402

SCALE = 1.0 + 1e-6

# Settings of a velocity-driven bcm crush that LMGC90 cannot take alike, and what each does.
UNMATCHED = {
    "bond_law": "LMGC90 has its own status rule (cohesion to the contacts of step 1, lost on an end-of-step "
                "noctc/slifw/slibw); bcm's nearest is 'point' (a shear break needs slip faster than break_velocity)",
    "break_velocity_factor": "none in LMGC90 (no slip threshold)",
    "accel": "LMGC90 NLGS has no NNCG: compare at accel='none'",
    "order": "LMGC90 sweeps its contacts in detection order (bcm: 'interleaved' colour classes or 'storage')",
    "norm": "LMGC90's Quad check needs QuadDV, QuadDVR and MeanDVoR below tol, on a separate check pass "
            "(mod_nlgs.f90, check_convergence_nlgs); bcm's 'quad' is its QuadDVR on the last sweep",
    "extrapolate": "LMGC90 warm-starts from the last step's impulses (RecupRloc); bcm extrapolates by the last "
                   "increment (extrapolate = 1)",
    "gap term": "LMGC90 adds max(0, g)/h (mod_nlgs.f90, prep_nlgs), bcm max(0, g)/(θh); equal on closed contacts",
    "input precision": "8 significant digits in BODIES.DAT (%14.7E); removed by the 1 + 1e-6 scale",
    "platen geometry": "a POLYG rectangle (PLPLx contacts) instead of bcm's half-plane (one contact per vertex)",
    "loading='spring'": "bcm's implicit spring, reproduced step for step (lmgc_side.spring_force); the "
                        "max_stress_ratio stop tests the spring force at the step's end in bcm, at t + θh in LMGC90",
    "post_peak_sweeps": "no post-peak cap in the peer run",
    "contact identity": "LMGC90 finds a contact of the last step by its vertex and segment ids (mod_PLPLx.f90, "
                        "recup_rloc_PLPLx): a bonded side found again under other ids loses its cohesion; "
                        "recup_tol finds contacts by position instead (RecupRloc(tol))",
    "detection": "bcm never detects bonded pairs and skips polygon pairs while the disk is one body; LMGC90 "
                 "detects every pair within the alert distance, and stray vertex contacts of step 1 get "
                 "cohesion too (mod_nlgs.f90, prep_nlgs: Mstck for every contact of step 1)",
}


def lmgc90_prefix(build_if_missing: bool = True) -> Path | None:
    """The LMGC90 build (LMGC90_PREFIX, else ensure_lmgc90.sh), or None when there is none."""
    env = os.environ.get("LMGC90_PREFIX")
    if env:
        return Path(env)
    script = HERE / "ensure_lmgc90.sh"
    if not build_if_missing:
        key = _archive_key()
        if key is None:
            return None
        p = Path(os.environ.get("BCM_PEERS_CACHE", Path.home() / ".cache/bcm-peers")) / f"lmgc90-{key}"
        return p if (p / ".built").exists() and (p / "venv/bin/python").exists() else None
    out = subprocess.run(["bash", str(script)], check=True, capture_output=True, text=True)
    return Path(out.stdout.strip().splitlines()[-1])


def _archive_key() -> str | None:
    import hashlib

    for d in (os.environ.get("LMGC90_PEER_DIR"), REPO.parent / "shared/peers/lmgc90", "/work/shared/peers/lmgc90"):
        if d and (Path(d) / "lmgc90-src.tar.xz").exists():
            h = hashlib.sha256((Path(d) / "lmgc90-src.tar.xz").read_bytes()).hexdigest()
            return h[:12]
    return None


def check_spec(spec: dict):
    """Clear early errors naming the field."""
    for k in ("bodies", "laws", "see", "dt", "theta", "steps", "solver"):
        if k not in spec:
            raise InputError(f"spec.{k} is missing")
    if not (isinstance(spec["dt"], float) and spec["dt"] > 0 and math.isfinite(spec["dt"])):
        raise InputError(f"spec.dt must be a finite number > 0, got {spec['dt']!r}")
    if not (isinstance(spec["steps"], int) and spec["steps"] >= 1):
        raise InputError(f"spec.steps must be an integer >= 1, got {spec['steps']!r}")
    for i, b in enumerate(spec["bodies"]):
        v = np.asarray(b["vertices"], float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
            raise InputError(f"spec.bodies[{i}].vertices must be >= 3 finite [x, y] pairs")
        if len(b["color"]) != 5:
            raise InputError(f"spec.bodies[{i}].color must have 5 characters, got {b['color']!r}")
    sc = spec.get("scale", 1.0)
    if not (1.0 <= sc <= 1.001):
        raise InputError(f"spec.scale must be in [1, 1.001], got {sc!r}")


def run_spec(spec: dict, work: Path | None = None, prefix: Path | None = None, timeout: float | None = None) -> dict:
    """Run a spec in LMGC90; returns result.json's content plus ``wall`` (s, the subprocess)."""
    check_spec(spec)
    prefix = prefix or lmgc90_prefix()
    py = Path(prefix) / "venv/bin/python"
    tmp = None
    if work is None:
        tmp = tempfile.TemporaryDirectory(prefix="lmgc90-")
        work = Path(tmp.name)
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    (work / "spec.json").write_text(json.dumps(spec))
    t0 = time.perf_counter()
    p = subprocess.run([str(py), str(HERE / "lmgc_side.py"), str(work / "spec.json"), str(work / "run")],
                       capture_output=True, text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"LMGC90 run failed (rc {p.returncode}):\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
    res = json.loads((work / "run/result.json").read_text())
    res["wall"] = wall
    res["contacts_dump"] = {}
    for f in (work / "run").glob("contacts_*.json"):
        res["contacts_dump"][int(f.stem.split("_")[1])] = json.loads(f.read_text())
    if tmp is not None:
        tmp.cleanup()
    return res


def solver_spec(params: CrushParams) -> dict:
    return dict(type="Stored_Delassus_Loops", norm="Quad ", tol=float(params.tol), relax=float(params.relax),
                check_every=int(params.check_every), max_sweeps=int(params.max_sweeps))


def crush_spec(tess, params: CrushParams, *, scale: float = SCALE, steps: int | None = None,
               record_contacts=(), frictional_pairs=()) -> tuple[dict, dict]:
    """(spec, constants) of the LMGC90 model of a crush of ``tess`` (velocity or spring loading).

    ``frictional_pairs``: cell pairs (i < j) that share no side but are in contact at step 1 (stray
    vertex contacts within the alert distance, which LMGC90 would make cohesive). Their cells get a
    colour of their own, and the see table of each such pair is IQS_CLB at μs instead of
    IQS_MOHR_DS_CLB. Only step 1 hands out cohesion, and a contact that forms later under
    IQS_MOHR_DS_CLB is Coulomb at stfr = dyfr = μs (mod_tact_behav.f90, get_fric), so the colours
    change nothing else."""
    _, k = build(tess, params)  # bcm's own constants: dt, d, d0, driver velocity, stiffness, platen mass
    d, d0, dt = k["d"], k["d0"], k["dt"]
    ytop = float(tess.boundary[:, 1].max())
    ybot = float(tess.boundary[:, 1].min())
    w, th = 1.5 * d, 0.25 * d
    rho = float(params.density)
    own = sorted({c for pr in frictional_pairs for c in pr})
    if len(own) > 9999:
        raise InputError("frictional_pairs: at most 9999 cells can have a colour of their own")
    colour = {c: f"C{k:04d}" for k, c in enumerate(own)}
    bodies = [dict(vertices=tess.cell_vertices(c).tolist(), color=colour.get(c, "CELLx"), density=rho)
              for c in range(tess.n_cells)]
    bodies.append(dict(vertices=[[-w / 2, ybot - th], [w / 2, ybot - th], [w / 2, ybot], [-w / 2, ybot]],
                       color="WALLx", density=rho, drive={"velocity": [0.0, 0.0, 0.0]}))
    top = dict(vertices=[[-w / 2, ytop], [w / 2, ytop], [w / 2, ytop + th], [-w / 2, ytop + th]],
               color="WALLx", density=rho, drive={"velocity": [0.0, -k["driver_velocity"], 0.0]})
    if params.loading == "spring":
        # bcm's platen: x and rotation fixed, y on the spring (mass platen_mass_ratio x disk mass;
        # the rectangle's own mass is replaced: lmgc_side.spring_inv_mass)
        top["drive"] = {"velocity": [0.0, None, 0.0]}
        top["spring"] = dict(dof=2, stiffness=float(k["stiffness"]), driver_velocity=-float(k["driver_velocity"]),
                             mass=float(k["platen_mass"]))
    bodies.append(top)
    sc, mu = float(params.sigma_c), float(params.mu_s)
    laws = {"cohes": dict(law="IQS_MOHR_DS_CLB", cohn=sc, coht=mu * sc, stfr=mu, dyfr=mu),
            "plate": dict(law="IQS_CLB", fric=float(params.platen_friction))}
    alert = float(params.alert_factor * d0)
    see = [dict(cd="CELLx", an="CELLx", law="cohes", alert=alert), dict(cd="CELLx", an="WALLx", law="plate", alert=alert)]
    if own:
        laws["fric_"] = dict(law="IQS_CLB", fric=mu)
        stray = {tuple(sorted(pr)) for pr in frictional_pairs}
        for i, a in enumerate(own):
            see.append(dict(cd=colour[a], an="CELLx", law="cohes", alert=alert))
            see.append(dict(cd=colour[a], an="WALLx", law="plate", alert=alert))
            for b in own[i:]:
                law = "fric_" if (a, b) in stray else "cohes"
                see.append(dict(cd=colour[a], an=colour[b], law=law, alert=alert))
    n = tess.n_cells
    strain_per_step = params.strain_step if params.loading == "velocity" else k["driver_velocity"] * dt / d
    max_strain_steps = int(math.ceil(params.max_strain / strain_per_step))
    nsteps = steps if steps is not None else min(params.max_steps, max_strain_steps)
    spec = dict(bodies=bodies, laws=laws, see=see, dt=float(dt), theta=0.5, steps=int(nsteps),
                solver=solver_spec(params), scale=float(scale), record_contacts=list(record_contacts),
                stop=dict(platen_bottom=n, platen_top=n + 1, cells=n, d=float(d),
                          stop_fraction=float(params.stop_fraction), fracture_fraction=float(params.fracture_fraction),
                          max_strain_steps=max_strain_steps, velocity_scale=float(k["driver_velocity"]),
                          max_spring_force=(float(params.max_stress_ratio * params.sigma_c * d)
                                            if params.loading == "spring" else None)))
    return spec, k


def lmgc90_series(res: dict, params: CrushParams, k: dict) -> pd.DataFrame:
    """The LMGC90 run as a bcm series (bcm's column names; NaN where LMGC90 has no such value)."""
    s = res["series"]
    reac = np.asarray(s["reac"])  # (steps, 2 platens: bottom, top, 3)
    d = k["d"]
    f_bot = -reac[:, 0, 1]  # the disk pushes the bottom platen down: its reaction is -y
    f_top = reac[:, 1, 1]
    F = 0.5 * (f_top + f_bot)
    step = np.asarray(s["step"])
    t = np.asarray(s["time"])
    # the platen's imposed displacement (velocity) or the driver's (spring), as bcm's series
    strain = step * params.strain_step if params.loading == "velocity" else k["driver_velocity"] * t / d
    bonded0 = res["bonded_pairs_step1"]
    df = pd.DataFrame(dict(
        step=step - 1, time=np.asarray(s["time"]), strain=strain, strain_platen=strain, sigma_F=F / d,
        sigma_top=f_top / d, sigma_bottom=f_bot / d, sigma_contacts=np.nan, sigma_cells=np.nan,
        broken=bonded0 - np.asarray(s["bonded_pairs"]), broken_points=res["cohesive_law_step1"] - np.asarray(s["cohesive"]),
        components=np.asarray(s["components"]), sweeps=np.asarray(s["sweeps"]), last_change=np.nan,
        error_estimate=np.nan, converged=np.asarray(s["converged"], bool), capped=False,
        contacts=np.asarray(s["contacts"]), cohesive_contacts=np.asarray(s["cohesive"]),
        wall_time=np.asarray(s["solve_time"]), sweep_time=np.asarray(s["sweep_time"]),
        large_fragments=np.asarray(s["largest_fragments"]),
    ))
    if "solve_cpu" in s:  # CPU time of the NLGS (prep, sweeps, checks, post) and of the sweeps alone
        df["solve_cpu"] = np.asarray(s["solve_cpu"])
        df["sweep_cpu"] = np.asarray(s["sweep_cpu"])
    df["broken_now"] = np.diff(np.concatenate([[0], df.broken.to_numpy()]))
    if "lost_now" in s:  # points that lost cohesion in the step: by end-of-step status, and those at rest
        df["lost_points"] = [sum(d.values()) for d in s["lost_now"]]
        df["lost_noctc"] = [d.get("noctc", 0) for d in s["lost_now"]]
        df["lost_slide"] = [d.get("slifw", 0) + d.get("slibw", 0) for d in s["lost_now"]]
        df["lost_at_rest"] = np.asarray(s["lost_still"])
        df["lost_unmatched"] = [d.get("not detected", 0) for d in s["lost_now"]]
        # of the contacts that replace them: how many stick (a matched Mstck point that sticks keeps it)
        df["rematched_stick"] = [d.get("stick", 0) for d in s["new_in_lost_pairs"]]
    df["sigma_spring"] = np.nan
    if "platen_top_y" in s:  # the top platen's node (its centroid, th/2 above its face)
        y0 = res["platen_top_y0"]
        df["strain_platen"] = (y0 - np.asarray(s["platen_top_y"])) / d
        if params.loading == "spring":  # bcm's sigma_spring: k (driver - platen displacement) at the step's end
            df["sigma_spring"] = k["stiffness"] * (k["driver_velocity"] * t - (y0 - np.asarray(s["platen_top_y"]))) / d
    if "spring_force" in s:  # the spring force the step used (at t + θh), pushing down on the disk
        df["spring_force_step"] = -np.asarray(s["spring_force"])[:, 0]
    return df


def summarize(series: pd.DataFrame, params: CrushParams, wall: float, code: str) -> dict:
    """bcm's σp keys from a series: σp the largest σ_F up to the fracture step (two fragments of
    at least fracture_fraction of the cells; the whole run if none)."""
    sc = params.sigma_c
    frac = series.index[series.large_fragments >= 2] if "large_fragments" in series else []
    upto = series.loc[: frac[0]] if len(frac) else series
    i = int(upto.sigma_F.idxmax())
    pk = series.loc[i]
    return dict(
        code=code, sigma_p=float(pk.sigma_F), sigma_p_over_sigma_c=float(pk.sigma_F / sc), peak_step=int(pk.step),
        peak_step_sweeps=int(pk.sweeps), peak_step_converged=bool(pk.converged),
        strain_at_peak=float(pk.strain), n_steps=int(len(series)), fracture_step=int(series.step[frac[0]]) if len(frac) else -1,
        nonconverged_steps=int((~series.converged).sum()), total_sweeps=int(series.sweeps.sum()),
        wall_time=float(wall), solve_time=float(series.wall_time.sum()),
        sweep_time=float(series.sweep_time.sum()) if "sweep_time" in series else float("nan"),
    )


def stray_pairs(tess, params: CrushParams, *, scale: float = SCALE, prefix=None) -> set:
    """Cell pairs in contact in LMGC90 at step 1 that share no side (one step, one sweep)."""
    spec, _ = crush_spec(tess, params, scale=scale, steps=1)
    spec["solver"] = {**spec["solver"], "max_sweeps": 1}
    res = run_spec(spec, prefix=prefix)
    sides = {(int(a), int(b)) for a, b in zip(tess.sides.cell_i, tess.sides.cell_j)}
    return {tuple(p) for p in res["pairs_step1"]} - sides


def crush_lmgc90(tess, params: CrushParams, out: Path | None = None, *, scale: float = SCALE, steps=None,
                 prefix=None, work=None, stray: str = "cohesive", order: str = "detection",
                 recup_tol: float | None = None) -> tuple[pd.DataFrame, dict]:
    """Crush ``tess`` in LMGC90. ``stray``: 'cohesive' (LMGC90 as it is: every contact of step 1
    cohesive) or 'frictional' (the stray contacts of step 1 made IQS_CLB: bcm's bonds only)."""
    if stray not in ("cohesive", "frictional"):
        raise InputError(f"stray must be 'cohesive' or 'frictional', got {stray!r}")
    fr = sorted(stray_pairs(tess, params, scale=scale, prefix=prefix)) if stray == "frictional" else []
    if order not in ("detection", "reverse"):
        raise InputError(f"order must be 'detection' or 'reverse', got {order!r}")
    spec, k = crush_spec(tess, params, scale=scale, steps=steps, frictional_pairs=fr)
    spec["solver"]["order"] = order
    if recup_tol is not None:
        if not (isinstance(recup_tol, float) and 0 < recup_tol < 0.01 * k["d0"]):
            raise InputError(f"recup_tol must be a number in (0, 0.01 d0) m, got {recup_tol!r}")
        spec["solver"]["recup_tol"] = recup_tol
    res = run_spec(spec, work=work, prefix=prefix)
    series = lmgc90_series(res, params, k)
    summary = summarize(series, params, res["wall"], "lmgc90")
    sides = {(int(a), int(b)) for a, b in zip(tess.sides.cell_i, tess.sides.cell_j)}
    pairs1 = {tuple(p) for p in res["pairs_step1"]}
    summary.update(cell_contacts_step1=int(res["cohesive_step1"]), bond_points_step1=int(res["cohesive_law_step1"]), bonded_pairs_step1=len(pairs1),
                   stray_pairs_step1=len(pairs1 - sides), sides_not_detected=len(sides - pairs1))
    summary.update(lost_step1=res.get("lost_step1", {}), recup_tol=recup_tol, order=order)
    summary.update(stray=stray, frictional_pairs=[list(p) for p in fr])
    summary.update(scale=scale, n_cells=tess.n_cells, tessellation=dict(tess.params), unmatched=UNMATCHED,
                   derived={kk: float(v) for kk, v in k.items()})
    if out is not None:
        from bcm.io import write_json, write_parquet

        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        write_parquet(series, out / "series.parquet", {"summary": summary})
        write_json(summary, out / "summary.json")
    return series, summary


def main(argv=None):
    from bcm.tessellation import generate

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nv", type=int, default=100)
    ap.add_argument("--lam", type=float, default=0.8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--d", type=float, default=0.01)
    ap.add_argument("--mu-s", type=float, default=0.3)
    ap.add_argument("--sigma-c", type=float, default=1e7)
    ap.add_argument("--platen-friction", type=float, default=0.3)
    ap.add_argument("--loading", choices=("velocity", "spring"), default="velocity")
    ap.add_argument("--strain-step", type=float, default=2e-7, help="velocity loading: platen step, d")
    ap.add_argument("--load-step", type=float, default=2e-3, help="spring loading: Δ(F/d)/σc per step")
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--max-sweeps", type=int, default=3000)
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--scale", type=float, default=SCALE)
    ap.add_argument("--stray", choices=("cohesive", "frictional"), default="cohesive",
                    help="the stray contacts of step 1: cohesive (LMGC90 as it is) or frictional (bcm's bonds only)")
    ap.add_argument("--recup-tol", type=float, default=None,
                    help="m: find last step's contacts by position (RecupRloc(tol)) instead of by vertex ids")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    tess = generate(a.d, n_v=a.nv, lam=a.lam, seed=a.seed)
    params = CrushParams(sigma_c=a.sigma_c, mu_s=a.mu_s, bond_law="point", platen_friction=a.platen_friction,
                         loading=a.loading, strain_step=a.strain_step, load_step=a.load_step, tol=a.tol,
                         max_sweeps=a.max_sweeps,
                         accel="none")
    _, summ = crush_lmgc90(tess, params, a.out, scale=a.scale, steps=a.steps, stray=a.stray, recup_tol=a.recup_tol)
    print(json.dumps({k: v for k, v in summ.items() if k not in ("unmatched", "tessellation", "derived")}, indent=1))


if __name__ == "__main__":
    main()

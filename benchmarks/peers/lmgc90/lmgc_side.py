"""Run one 2D rigid-polygon model in LMGC90 from a plain JSON spec; write plain result files.

Runs under the LMGC90 build's own Python (numpy and pylmgc90 only; see ensure_lmgc90.sh):

    $PREFIX/venv/bin/python lmgc_side.py SPEC.json WORKDIR

The spec (written by :mod:`driver` from a bcm tessellation or a two-cell scene) holds
SI values only:

* ``bodies``: list of ``{"vertices": [[x, y], ...] (absolute, CCW), "color": 5 chars,
  "density": kg/m^3, "drive": null | {"velocity": [vx|null, vy|null, w|null]} |
  {"force": [fx, fy, torque]}, "spring": null | {"dof": 1 | 2, "stiffness": N/m^2,
  "driver_velocity": m/s, "mass": kg/m}}``; each body is an RBDY2 with one POLYG contactor,
  its node at the polygon's centroid (computed here in double precision). A ``spring`` body
  has its other two dofs velocity-driven (``drive``) and its ``dof`` (1-based: 1 x, 2 y) tied
  to a driver by bcm's implicit spring (:func:`spring_force`);
* ``laws``: ``{name: {"law": "IQS_MOHR_DS_CLB" | "IQS_CLB", params...}}``;
* ``see``: list of ``{"cd": color, "an": color, "law": name, "alert": m}`` (PLPLx);
* ``dt``, ``theta``, ``steps``; ``solver``: ``{"type", "norm", "tol", "relax",
  "check_every", "max_sweeps", "order" (optional: "detection", the default, or "reverse"),
  "recup_tol" (optional, m: match last step's contacts by position, RecupRloc(tol))}``;
* ``scale``: each polygon is scaled by this factor about its centroid before it is written
  (1 + 1e-6 in the crush: the input-precision fix, docs/peers.md);
* ``stop`` (optional): ``{"platen_top": i, "platen_bottom": j, "cells": n, "d": m,
  "stop_fraction", "fracture_fraction", "max_strain_steps"}``, the crush's stop rule;
* ``record_contacts``: steps (1-based) at which to dump every PLPLx contact.

Writes WORKDIR/result.json (per-step series, each a list) and, when asked, contacts_<step>.json.
The NLGS loop is ExPrep, then ExIter(check_every) and AfterIterCheck until converged or
max_sweeps, then ExPost: the loop of pylmgc90's ExSolver (ChiPy/kernel/wrap_nlgs.f90,
ExSolver), written out so that the sweeps are counted and timed.
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np


def centroid(v):
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    a = 0.5 * c.sum()
    return np.array([((x + xn) * c).sum(), ((y + yn) * c).sum()]) / (6.0 * a), a


def build_datbox(spec, work):
    from pylmgc90 import pre

    bodies = pre.avatars()
    mats = pre.materials()
    mods = pre.models()
    tacts = pre.tact_behavs()
    svs = pre.see_tables()
    mod = pre.model(name="rigid", physics="MECAx", element="Rxx2D", dimension=2)
    mods.addModel(mod)
    matcache = {}
    scale = float(spec.get("scale", 1.0))
    for b in spec["bodies"]:
        rho = float(b["density"])
        if rho not in matcache:
            mat = pre.material(name=f"M{len(matcache):04d}", materialType="RIGID", density=rho)
            mats.addMaterial(mat)
            matcache[rho] = mat
        v = np.asarray(b["vertices"], dtype=np.float64)
        c, _ = centroid(v)
        local = (v - c) * scale
        body = pre.rigidPolygon(model=mod, material=matcache[rho], center=c, generation_type="full",
                                vertices=local, color=b["color"])
        drv = b.get("drive")
        if b.get("spring") and not (drv and "velocity" in drv
                                     and sum(x is not None for x in drv["velocity"]) == 2
                                     and drv["velocity"][int(b["spring"]["dof"]) - 1] is None):
            raise ValueError("a spring body needs its two other dofs velocity-driven and its own free")
        if drv:
            kind, vals = next(iter(drv.items()))
            dofty = {"velocity": "vlocy", "force": "force"}[kind]
            for comp, val in enumerate(vals, start=1):
                if val is not None:
                    body.imposeDrivenDof(component=comp, dofty=dofty, ct=float(val))
        bodies.addAvatar(body)
    laws = {}
    for name, p in spec["laws"].items():
        p = dict(p)
        law = p.pop("law")
        laws[name] = pre.tact_behav(name=name, law=law, **p)
        tacts.addBehav(laws[name])
    for s in spec["see"]:
        svs.addSeeTable(pre.see_table(CorpsCandidat="RBDY2", candidat="POLYG", colorCandidat=s["cd"],
                                      behav=laws[s["law"]], CorpsAntagoniste="RBDY2", antagoniste="POLYG",
                                      colorAntagoniste=s["an"], alert=float(s["alert"])))
    datbox = os.path.join(work, "DATBOX")
    os.makedirs(datbox, exist_ok=True)
    pre.writeDatbox(2, mats, mods, bodies, tacts, svs, datbox_path=datbox, gravy=[0.0, 0.0, 0.0])


def spring_force(sp, t, x, v, h, theta):
    """The external force on a spring-driven dof for one step of LMGC90's Moreau integrator that
    reproduces bcm's implicit spring (bcm/simulation.py, free_velocity).

    bcm solves m (v+ - v) = h k (x_d(t + θh) - x_θ) + P with x_θ = x + θh((1-θ)v + θv+), i.e. a body
    of mass m + kθ²h² under the explicit force k (x_d(t + θh) - x - θ(1-θ)h v) + its momentum m v.
    LMGC90 computes Vfree = Vbegin + inv_mass h Fext (mod_RBDY2.f90, comp_free_vlocy_RBDY2) and
    V = Vfree + inv_mass Ireac (comp_dof_RBDY2). With inv_mass = 1/(m + kθ²h²) on the dof (set once
    after ComputeMass) the two agree when Fext = k (x_d(t + θh) - x - θ h v): the -kθ²h v absorbs the
    larger mass's extra momentum. ``x`` is the dof's displacement since t = 0 (Xbeg_, where the
    driver starts), ``v`` its velocity at the start of the step (Vbeg_), ``t`` the time at the start."""
    k = float(sp["stiffness"])
    xd = float(sp["driver_velocity"]) * (t + theta * h)
    return k * (xd - x - theta * h * v)


def spring_inv_mass(sp, h, theta):
    return 1.0 / (float(sp["mass"]) + float(sp["stiffness"]) * theta * theta * h * h)


def status_names(chipy):
    """Integer status code -> LMGC90's 5-letter name (parameters_getContactStatusNames, 1-based)."""
    return {i + 1: n for i, n in enumerate(chipy.parameters_getContactStatusNames())}


def contacts(chipy):
    """PLPLx contacts of the last StockRloc: bodies (0-based), status codes, rows of get_all."""
    n = chipy.inter_handler_2D_getNb(chipy.PLPLx_ID)
    if n == 0:
        return np.zeros((0, 2), int), np.zeros(0, int), np.zeros((0, 11)), np.zeros(0, int)
    allv = np.asarray(chipy.inter_handler_2D_getAll(chipy.PLPLx_ID))
    idata = np.asarray(chipy.inter_handler_2D_getAllIdata(chipy.PLPLx_ID))
    # idata columns: cdmodel, anmodel, icdbdy, ianbdy, cdtac, antac, icdtac, iantac, icdsci, iansci,
    # lawnb, status, nb_internal (mod_inter_handler_2D.f90, get_all_idata); rows of allv: coor(2),
    # t(2), n(2), rlt, rln, vlt, vln, gapTT (get_all), the reactions as forces (impulse / h)
    bods = idata[:, [2, 3]].astype(int) - 1
    return bods, idata[:, 11].astype(int), allv, idata[:, 10].astype(int)


def idata_keys(chipy):
    """A key per PLPLx contact that persists from step to step: bodies, contactors, sides/vertices."""
    idata = np.asarray(chipy.inter_handler_2D_getAllIdata(chipy.PLPLx_ID))
    return idata[:, [2, 3, 6, 7, 8, 9]].astype(int).tolist()


def components(n_cells, pairs):
    parent = list(range(n_cells))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in pairs:
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
    lab = np.array([find(i) for i in range(n_cells)])
    return np.unique(lab, return_counts=True)[1]


def run(spec, work):
    os.makedirs(work, exist_ok=True)
    os.chdir(work)
    build_datbox(spec, work)
    from pylmgc90 import chipy

    chipy.Initialize()
    chipy.checkDirectories()
    chipy.utilities_DisableLogMes()
    chipy.SetDimension(2)
    dt = float(spec["dt"])
    chipy.TimeEvolution_SetTimeStep(dt)
    chipy.Integrator_InitTheta(float(spec["theta"]))
    chipy.ReadDatbox(deformable=False)
    chipy.ComputeMass()
    theta = float(spec["theta"])
    # spring-driven dofs: the mass of bcm's implicit spring on the dof (the other two are
    # velocity-driven, and ComputeMass left their inv_mass 0: comp_mass_one_body)
    springs = [(i + 1, b["spring"]) for i, b in enumerate(spec["bodies"]) if b.get("spring")]
    for ib, sp in springs:
        inv = np.zeros(3)
        inv[int(sp["dof"]) - 1] = spring_inv_mass(sp, dt, theta)
        chipy.RBDY2_PutBodyInvMass(ib, inv)
    codes = status_names(chipy)
    mstck = [k for k, v in codes.items() if v == "Mstck"]
    mstck = mstck[0] if mstck else None
    sv = spec["solver"]
    stype, norm, tol, relax = sv["type"], sv["norm"], float(sv["tol"]), float(sv["relax"])
    every, cap = int(sv["check_every"]), int(sv["max_sweeps"])
    nb = len(spec["bodies"])
    stop = spec.get("stop")
    rec_steps = set(int(s) for s in spec.get("record_contacts", []))
    series = {k: [] for k in ("step", "time", "sweeps", "converged", "solve_time", "sweep_time", "contacts",
                              "cohesive", "bonded_pairs", "components", "largest_fragments", "QuadDV",
                              "QuadDVR", "MeanDVoR")}
    series["reac"] = []  # per body (fx, fy, m) the contact force on each body (Reac_ is a force), N/m
    series["coor"] = []
    series["vel"] = []
    bonded0, cohesive0, pairs1, cohesive_law0, lost1 = None, 0, [], 0, {}
    prev_coh = None  # keys of the points cohesive at the end of the last step
    coh_law = 1 + list(spec["laws"]).index("cohes") if "cohes" in spec["laws"] else -1
    vscale = float(stop.get("velocity_scale", 0.0)) if stop else 0.0
    y0 = float(chipy.RBDY2_GetBodyVector("Coor_", stop["platen_top"] + 1)[1]) if stop else float("nan")
    peak, split_seen = -np.inf, False
    for step in range(1, int(spec["steps"]) + 1):
        chipy.IncrementStep()
        chipy.ComputeFext()  # zeroes Fext, adds gravity and force-driven dofs (comp_Fext_RBDY2)
        fsp = []
        for ib, sp in springs:
            # 'Fext_' adds to the Fext just computed (mod_RBDY2.f90, put_vector_RBDY2), which
            # ComputeFreeVelocity then uses (comp_free_vlocy_RBDY2); Xbeg_ and Vbeg_ are the
            # state at the start of this step (IncrementStep copies nothing over them)
            j = int(sp["dof"]) - 1
            f = np.zeros(3)
            f[j] = spring_force(sp, (step - 1) * dt, float(chipy.RBDY2_GetBodyVector("Xbeg_", ib)[j]),
                                float(chipy.RBDY2_GetBodyVector("Vbeg_", ib)[j]), dt, theta)
            chipy.RBDY2_PutBodyVector("Fext_", ib, f)
            fsp.append(float(f[j]))
        if springs:  # per step, the force of each spring in the step (N/m, the dof's sign)
            series.setdefault("spring_force", []).append(fsp)
        chipy.ComputeBulk()
        chipy.ComputeFreeVelocity()
        chipy.SelectProxTactors()
        rt = sv.get("recup_tol")  # None: by vertex and segment ids (recup_rloc_PLPLx); else by position
        chipy.RecupRloc() if rt is None else chipy.RecupRloc(float(rt))
        t0, c0 = time.perf_counter(), time.process_time()
        chipy.nlgs_SetCheckType(norm, tol, relax)
        chipy.nlgs_ExPrep(stype)
        if sv.get("order", "detection") == "reverse":  # the contact loop run backwards (reverse_nlgs)
            chipy.nlgs_ReverseContactOrder()
        sweeps, conv, tsweep, csweep = 0, False, 0.0, 0.0
        while sweeps < cap:
            n = min(every, cap - sweeps)
            ts, cs = time.perf_counter(), time.process_time()
            chipy.nlgs_ExIter(n)
            tsweep += time.perf_counter() - ts
            csweep += time.process_time() - cs
            sweeps += n
            if chipy.nlgs_AfterIterCheck() == 0:
                conv = True
                break
        chipy.nlgs_ExPost()
        t1, c1 = time.perf_counter(), time.process_time()
        chipy.StockRloc()
        chipy.ComputeDof()
        chipy.UpdateStep()
        try:
            norms = chipy.nlgs_GetAllNormCheck()  # pragma: no cover (optional)
        except AttributeError:
            norms = None
        bods, st, allv, lawnb = contacts(chipy)
        coh = st == mstck if mstck is not None else np.zeros(len(st), bool)
        cells = stop["cells"] if stop else nb
        cc = (bods[:, 0] < cells) & (bods[:, 1] < cells)
        pairs = {tuple(sorted(p)) for p in bods[coh & cc].tolist()}
        # points that lose their cohesion in this step, by the status of the end-of-step solve, and
        # how many of them end the step still (|v_t|, |v_n| below 1e-6 x the platen speed)
        keys = [tuple(r) for r in idata_keys(chipy)] if len(st) else []
        now = {k for k, c in zip(keys, coh) if c}
        was = prev_coh if prev_coh is not None else {k for k, c, l in zip(keys, cc, lawnb) if c and l == coh_law}
        lost_now, lost_still = {}, 0
        idx = {k: i for i, k in enumerate(keys)}
        for k in was - now:
            i = idx.get(k)
            name = codes.get(int(st[i]), str(st[i])) if i is not None else "not detected"
            lost_now[name] = lost_now.get(name, 0) + 1
            if i is not None and abs(allv[i, 8]) < 1e-6 * vscale and abs(allv[i, 9]) < 1e-6 * vscale:
                lost_still += 1
        # the contacts of this step, new under the key, between two cells that had a cohesive point
        # of the last step under a key now gone: LMGC90 found the contact again under other vertex
        # or segment ids, and restarted it without cohesion (mod_PLPLx.f90, recup_rloc_PLPLx)
        gone = {tuple(sorted((w[0], w[1]))) for w in was - now if w not in idx}
        new_status = {}
        for k, i in idx.items():
            if prev_coh is not None and k not in was and tuple(sorted((k[0], k[1]))) in gone:
                nm = codes.get(int(st[i]), str(st[i]))
                new_status[nm] = new_status.get(nm, 0) + 1
        series.setdefault("new_in_lost_pairs", []).append(new_status)
        prev_coh = now
        series.setdefault("lost_now", []).append(lost_now)
        series.setdefault("lost_still", []).append(lost_still)
        if bonded0 is None:  # every contact of step 1 was given cohesion (prep_nlgs, Nstep == 1)
            pairs1 = sorted({tuple(sorted(p)) for p in bods[cc].tolist()})
            bonded0 = len(pairs1)
            cohesive0 = int(cc.sum())
            cohesive_law0 = int((cc & (lawnb == coh_law)).sum())
            # how the step-1 bond points lost their cohesion: the status of the end-of-step solve
            lost = st[cc & (lawnb == coh_law) & ~coh]
            lost1 = {codes.get(int(k), str(k)): int((lost == k).sum()) for k in np.unique(lost)}
        comp = components(cells, pairs)
        frac = stop["fracture_fraction"] if stop else 0.1
        series["step"].append(step)
        series["time"].append(step * dt)
        series["sweeps"].append(sweeps)
        series["converged"].append(conv)
        series["solve_time"].append(t1 - t0)
        series["sweep_time"].append(tsweep)
        series.setdefault("solve_cpu", []).append(c1 - c0)
        series.setdefault("sweep_cpu", []).append(csweep)
        series["contacts"].append(int(len(st)))
        series["cohesive"].append(int(coh.sum()))
        series["bonded_pairs"].append(len(pairs))
        series["components"].append(int(len(comp)))
        series["largest_fragments"].append(int(np.sum(comp >= frac * cells)))
        for k in ("QuadDV", "QuadDVR", "MeanDVoR"):
            series[k].append(float("nan"))
        series["reac"].append([list(np.asarray(chipy.RBDY2_GetBodyVector("Reac_", i + 1)) ) for i in range(nb)]
                              if not stop else
                              [list(np.asarray(chipy.RBDY2_GetBodyVector("Reac_", i + 1)))
                               for i in (stop["platen_bottom"], stop["platen_top"])])
        if stop:
            series.setdefault("platen_top_y", []).append(float(chipy.RBDY2_GetBodyVector("Coor_", stop["platen_top"] + 1)[1]))
        if not stop:
            series["coor"].append([list(np.asarray(chipy.RBDY2_GetBodyVector("Coor_", i + 1))) for i in range(nb)])
            series["vel"].append([list(np.asarray(chipy.RBDY2_GetBodyVector("V____", i + 1))) for i in range(nb)])
        if step in rec_steps:
            with open(os.path.join(work, f"contacts_{step}.json"), "w") as f:
                json.dump(dict(bodies=bods.tolist(), status=[codes.get(int(s), str(s)) for s in st],
                               rows=allv.tolist()), f)
        if stop:
            F = 0.5 * (series["reac"][-1][1][1] - series["reac"][-1][0][1])  # (bottom, top): top pushed up
            sig = F / stop["d"]
            peak = max(peak, sig)
            split = len(comp) > 1
            if split and sig < stop["stop_fraction"] * peak:
                break
            if step >= stop["max_strain_steps"]:
                break
            # bcm's spring mode gives up once the spring force exceeds max_stress_ratio σc d
            if springs and stop.get("max_spring_force") and abs(fsp[0]) > stop["max_spring_force"]:
                break
    with open(os.path.join(work, "result.json"), "w") as f:
        json.dump(dict(series=series, status_codes={str(k): v for k, v in codes.items()},
                       bonded_pairs_step1=bonded0, cohesive_step1=cohesive0, pairs_step1=pairs1, cohesive_law_step1=cohesive_law0, lost_step1=lost1,
                       platen_top_y0=y0), f)


if __name__ == "__main__":
    spec_path, work = sys.argv[1], sys.argv[2]
    with open(spec_path) as f:
        spec = json.load(f)
    run(spec, os.path.abspath(work))

"""Brazilian test: a bonded-cell disk crushed between two rigid platens.

Geometry: the disk polygon of a :class:`~bcm.tessellation.Tessellation`
lies between a fixed bottom platen (a wall with normal +y through the
polygon's lowest point) and a top platen (normal -y through its highest
point); with ``pole="flat"`` both platens touch a flat side of width
π d / boundary_sides, so the pole cells carry two contact points each
(this blocks the zero-cost spin mechanism of μs = 0; docs/model.md, "Tessellation").

Loading (``loading``):

* ``"spring"`` (default, determinate): the top platen (mass
  ``platen_mass_ratio`` × disk mass, only its y motion free) is tied by a
  linear spring to a driver moving down at constant speed. The spring is the
  loading frame's compliance; it is an explicit physical parameter set by
  ``spring_period`` (period of a body of the disk's mass on the spring, in
  time steps — the disk's, not the platen's, mass, so that the platen mass is
  a pure inertia and does not change the driver speed, nor with it the break
  velocity). The driver speed is set so that, while the disk is rigid, the
  platen force grows by ``load_step`` × σc d per step. The peak is then the
  spring force at which the cells first form a mechanism, independent of the
  solver's sweep cap once converged. Measured at tol 1e-7 (work-precision
  set): period 20 / 80 moves σp by −1.1 … +0.3 % / +0.08 … +0.50 %; platen mass × 100 or
  × 0.01 moves it by < 0.2 % (n_v = 40, μs = 0.3).
* ``"velocity"``: the paper's plain mode — the top platen moves down by
  ``strain_step`` × d per step. With rigid cells the force is whatever the
  solver's finite iterations produce, so σp depends on tolerance, sweep cap
  and step (docs/accuracy.md, "The paper's solver regime"); kept for comparison.

Failure. The paper's σp is "the stress peak" at which "the stress ... falls off
abruptly when fracture is triggered". Here the disk has *fractured* at the first
step that ends with its bond graph split into two fragments of at least
``fracture_fraction`` (default 0.1) of the cells each; σp is the largest σ_F up
to and including that step (the bonds that split it broke at its end, so its
force was carried intact). Detached rim cells and small chips are not a
fracture. The load the fragments carry afterwards is reported apart
(``sigma_after_fracture_max_over_sigma_c``); a run stops once σ_F falls below
``stop_fraction`` · σp after its bond graph split (a disk can also crumble into
pieces smaller than ``fracture_fraction`` without a fracture step; it has failed
too), or once the fractured disk's jammed
fragments carry σp again (``rubble_carried_peak``). A run that never fractures
reports the largest σ_F it reached, with its status (``no_failure`` etc.).

Strain ε = N δy / d with δy the driver's (or platen's) displacement per step.
Stresses (compression positive, Pa), all recorded every step:

* ``sigma_F = F / d``, F the mean of the two platens' normal forces (Eq. 1);
  the figures use this measure;
* ``sigma_contacts = (1/S) Σ f_y ℓ_y`` over inter-cell contacts (branch vector
  between centroids) and platen contacts (arm from the cell centroid to the
  contact point): in a quasi-static state it equals F·d/S exactly, i.e.
  ``sigma_F · d²/S`` (S the polygon area);
* ``sigma_cells``: the paper's Eq. 2 sum over inter-cell contacts only; it
  differs from ``sigma_contacts`` by a rim term of relative order d0/d.

The summary's ``sigma_p_contacts`` and ``sigma_p_cells`` are the largest of these
over the steps σp is taken from (up to the fracture step, the whole run if the disk
did not fracture), so that the load the rubble carries after fracture is in none
of the three strengths.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd

from . import __version__
from .progress import ProgressLine
from .params import CrushParams  # noqa: F401 (bcm.brazilian.CrushParams: the crush's parameters)
from .scenes import Control, InputError, Material, Scene, SolverSettings, Wall
from .simulation import Simulation, critical_flags


@dataclass
class CrushResult:
    series: pd.DataFrame
    summary: dict
    network: pd.DataFrame | None
    bonds: pd.DataFrame


def build(tess, params: CrushParams):
    """Scene and loading constants for a crush of ``tess`` (validated)."""
    params.validate()
    d = float(tess.params["d"])
    d0 = float(tess.params["d0"])
    polys = [tess.cell_vertices(c) for c in range(tess.n_cells)]
    S = float(np.sum(tess.areas()))
    rho = params.density
    dt = params.dt if params.dt is not None else params.dt_factor * d0 * math.sqrt(rho / params.sigma_c)
    ytop = float(tess.boundary[:, 1].max())
    ybot = float(tess.boundary[:, 1].min())
    m_disk = rho * S
    m_p = params.platen_mass_ratio * m_disk
    if params.loading == "spring":
        k = m_disk * (2.0 * math.pi / (params.spring_period * dt)) ** 2
        v_d = params.load_step * params.sigma_c * d / (k * dt)
        top = Wall((0.0, ytop), (0.0, -1.0), params.platen_friction, Control("spring", dof="y", stiffness=k, driver_velocity=-v_d), mass=m_p)
    else:
        k = 0.0
        v_d = params.strain_step * d / dt
        top = Wall((0.0, ytop), (0.0, -1.0), params.platen_friction, Control("velocity", velocity=(0.0, -v_d, 0.0)))
    bottom = Wall((0.0, ybot), (0.0, 1.0), params.platen_friction, Control("fixed"))
    vbreak = params.break_velocity_factor * v_d
    sides = tess.sides
    scene = Scene(
        polygons=polys,
        material=Material(params.sigma_c, params.mu_s, params.bond_law),
        solver=SolverSettings(
            dt=dt, tol=params.tol, max_sweeps=params.max_sweeps, check_every=params.check_every, norm=params.norm,
            strict=params.strict, alert=params.alert_factor * d0, break_velocity=vbreak, vscale=1e-3 * vbreak,
            relax=params.relax, order=params.order, accel=params.accel,
        ),
        walls=[bottom, top],
        density=rho,
        bond_sides=(sides.cell_i, sides.cell_j, sides.p0, sides.p1),
        steps=params.max_steps,
    )
    consts = dict(d=d, d0=d0, S=S, dt=dt, stiffness=k, driver_velocity=v_d, platen_mass=m_p, disk_mass=m_disk,
                  break_velocity=vbreak, platen_gap=ytop - ybot)
    return scene, consts


def stresses(sim: Simulation, S: float):
    """(sigma_contacts, sigma_cells) in Pa, compression positive, at the last step."""
    P, X = sim.element_impulses()
    ne = sim.ne
    a = sim.ea[:ne]
    b = sim.eb[:ne]
    wall = sim.is_wall[a]
    pos = sim.pos_m
    Py = P[:, :, 1].sum(axis=1)
    # inter-cell: branch vector between centroids times the force on b
    branch_y = pos[b, 1] - pos[a, 1]
    inter = float(np.sum((branch_y * Py)[~wall]))
    # platen contacts: arm from the cell's centroid to the contact point
    arm_y = X[:, :, 1] - pos[b, 1][:, None]
    rim = float(np.sum((arm_y * P[:, :, 1]).sum(axis=1)[wall]))
    h = sim.s.dt
    return (inter - rim) / (S * h), inter / (S * h)


def _snapshot(sim: Simulation, label: str, step: int):
    ne = sim.ne
    h = sim.s.dt
    a = sim.ea[:ne].copy()
    b = sim.eb[:ne].copy()
    bond = sim.bond_of[:ne].copy()
    nw = sim.is_wall[a]
    npoly = len(sim.polys)
    kind = np.where(bond >= 0, "bond", np.where(nw, "platen", "contact"))
    fc = np.where(bond >= 0, sim.coh_impulse[:ne] / h, 0.0)
    fn1 = sim.r[:ne, 0] / h
    fn2 = np.where(sim.npts[:ne] == 2, sim.r[:ne, 1] / h, 0.0)
    ft = sim.r[:ne, 2] / h
    # the breaking rules' own tests (on the impulses), so the figures show the sides they see
    crit_n = np.empty(ne, dtype=np.bool_)
    crit_t = np.empty(ne, dtype=np.bool_)
    critical_flags(ne, sim.npts, sim.r, sim.coh_impulse, sim.mu, crit_n, crit_t)
    return pd.DataFrame(
        dict(
            snapshot=label, step=step, kind=kind, cell_a=np.where(nw, -1, a), cell_b=b,
            platen=np.where(nw, np.where(a == npoly, "bottom", "top"), ""), npts=sim.npts[:ne].copy(),
            x1=sim.pts[:ne, 0, 0], y1=sim.pts[:ne, 0, 1], x2=sim.pts[:ne, 1, 0], y2=sim.pts[:ne, 1, 1],
            nx=sim.J[:ne, 0, 0], ny=sim.J[:ne, 0, 1], fn1=fn1, fn2=fn2, ft=ft, f_c=fc, bond=bond,
            critical_tension=crit_n, critical_shear=crit_t,
            xa=np.where(nw, np.nan, sim.pos_m[a, 0]), ya=np.where(nw, np.nan, sim.pos_m[a, 1]),
            xb=sim.pos_m[b, 0], yb=sim.pos_m[b, 1],
        )
    )


@dataclass
class _RunState:
    """What the crush loop accumulates (copied with the simulation at a checkpoint)."""

    y_top0: float
    rows: list = field(default_factory=list)
    peak: float = -np.inf
    peak_step: int = -1
    work: float = 0.0
    snap_peak: pd.DataFrame | None = None
    snap_prev: pd.DataFrame | None = None
    snap_pre: pd.DataFrame | None = None
    fracture_step: int = -1  # first step that ended with two large fragments (-1: none yet)
    after_fracture_max: float = -np.inf  # largest σ_F after the fracture step (the rubble's load)

    def copy(self):
        return replace(self, rows=list(self.rows))


def large_fragments(sim: Simulation, fraction: float) -> int:
    """Number of bonded fragments holding at least ``fraction`` of the disk's cells."""
    counts = np.bincount(sim.labels[sim.polys])
    return int(np.sum(counts >= fraction * len(sim.polys)))


def crush(tess, params: CrushParams | None = None, *, progress: bool = False, observer=None) -> CrushResult:
    """Run a Brazilian test on ``tess``. Returns series, summary, network and bond table.

    ``observer`` (study code): an object whose ``start(sim)``, if it has one, is called once
    before the first step (it may break bonds with :meth:`Simulation.break_bonds`), and whose
    ``after_step(sim, info)``, if it has one, after every step solved (rewound ones included),
    with the :class:`~bcm.simulation.StepInfo`; it reads the simulation and must not change it.
    """
    params = params or CrushParams()
    scene, k = build(tess, params)
    sim = scene.compile()
    on_start = getattr(observer, "start", None)
    on_step = getattr(observer, "after_step", None)
    if on_start is not None:
        on_start(sim)
    d, S, dt = k["d"], k["S"], k["dt"]
    sc = params.sigma_c
    top, bottom = sim.walls[1], sim.walls[0]
    st = _RunState(y_top0=float(sim.pos[top, 1]))
    status = "max_steps"
    t_start = time.perf_counter()
    cpu_start = time.process_time()  # this process's CPU time: the cost, whatever else runs on the cores
    bar = ProgressLine(progress)
    capped_from = None  # (checkpoint of sim and run state) while the post-peak cap is on
    cap_allowed = params.post_peak_sweeps is not None
    rearm_above = -np.inf  # after a rewind a break starts the cap only past a new peak above this
    rewinds = 0
    all_sweeps = 0  # of every step solved, the capped steps a rewind throws away included
    while len(st.rows) < params.max_steps:
        y_before = float(sim.pos[top, 1])
        info = sim.step()
        all_sweeps += info.sweeps
        if on_step is not None:
            on_step(sim, info)
        f_top = -sim.wall_force(top)[1]  # compressive force pushed down on the disk
        f_bot = sim.wall_force(bottom)[1]
        F = 0.5 * (f_top + f_bot)
        s_cont, s_cells = stresses(sim, S)
        dy = y_before - float(sim.pos[top, 1])
        st.work += f_top * dy
        t = sim.t
        driver = k["driver_velocity"] * t
        if params.loading == "spring":
            f_spring = k["stiffness"] * (driver - (st.y_top0 - float(sim.pos[top, 1])))
        else:
            f_spring = np.nan
        if capped_from is not None and F / d >= (1.0 - params.post_peak_drop) * st.peak:
            # the stress recovers: back to the checkpoint (taken before the cap), on uncapped
            sim, st = capped_from
            capped_from = None
            # the uncapped rerun repeats the same steps: no cap on a break before a new peak
            rearm_above = st.peak
            rewinds += 1
            continue
        row = dict(
            step=info.step, time=t, strain=driver / d, strain_platen=(st.y_top0 - float(sim.pos[top, 1])) / d,
            sigma_F=F / d, sigma_top=f_top / d, sigma_bottom=f_bot / d, sigma_contacts=s_cont, sigma_cells=s_cells,
            sigma_spring=f_spring / d, broken=int(np.sum(~sim.bond_intact)), broken_now=info.n_broken_now,
            components=sim.n_components, sweeps=info.sweeps, last_change=info.last_change,
            error_estimate=info.error_estimate, converged=info.converged, capped=capped_from is not None,
            contacts=info.n_elements, overlap=sim.max_overlap(), kinetic_energy=sim.kinetic_energy(), work=st.work,
            wall_time=info.wall_time,
        )
        st.rows.append(row)
        snap = _snapshot(sim, "pre_rupture", info.step) if params.snapshots else None
        if st.fracture_step < 0:
            if F / d > st.peak:
                st.peak, st.peak_step = F / d, info.step
                if params.snapshots:
                    st.snap_peak = snap.assign(snapshot="peak")
            if sim.n_components > 1 and large_fragments(sim, params.fracture_fraction) >= 2:
                st.fracture_step = info.step
                st.snap_pre = st.snap_prev  # the last state before the fracture (a chip is none)
        else:
            st.after_fracture_max = max(st.after_fracture_max, F / d)
        st.snap_prev = snap
        bar.show(
            f"step {info.step:6d}  eps={row['strain']:.3e}  sigma/sigma_c={F / d / sc:7.4f}  peak={st.peak / sc:7.4f}  "
            f"sweeps={info.sweeps:5d}  broken={row['broken']}" + ("  (post-peak cap)" if capped_from is not None else "")
        )
        # failed: the bond graph has split and the load has fallen; a disk may crumble into small
        # pieces without ever holding two large fragments (no fracture step), and has failed too
        dropped_apart = sim.n_components > 1 and F / d < params.stop_fraction * st.peak
        if not params.full_curve and dropped_apart:
            status = "failed"
            break
        if not params.full_curve and st.fracture_step >= 0 and st.after_fracture_max >= st.peak:
            status = "failed"  # fractured, and the jammed fragments carry the peak load again
            break
        if row["strain"] >= params.max_strain:
            status = "failed" if st.fracture_step >= 0 or dropped_apart else "max_strain"
            break
        if params.loading == "spring" and f_spring / d > params.max_stress_ratio * sc:
            status = "no_failure"
            break
        # after a rewind only a real drop (or a new peak) starts the cap again: each rewind is then
        # followed by at least one more uncapped step, so the run cannot loop
        dropped = row["broken"] > 0 and F / d < (1.0 - params.post_peak_drop) * st.peak
        broke = params.post_peak_start == "break" and info.n_broken_now > 0 and st.peak > rearm_above
        if cap_allowed and capped_from is None and (dropped or broke):
            capped_from = (copy.deepcopy(sim), st.copy())
            sim.s = sim.s.replace(max_sweeps=min(params.post_peak_sweeps, params.max_sweeps))
    bar.close()
    wall = time.perf_counter() - t_start
    cpu = time.process_time() - cpu_start
    series = pd.DataFrame(st.rows)
    summary = _summary(tess, params, k, sim, series, st.peak_step, st.fracture_step, status, wall, cpu, all_sweeps)
    summary["post_peak_capped_steps"] = int(series.capped.sum()) if len(series) else 0
    summary["fractured"] = st.fracture_step >= 0
    summary["fracture_step"] = int(st.fracture_step)
    summary["sigma_after_fracture_max_over_sigma_c"] = float(st.after_fracture_max / sc) if st.fracture_step >= 0 and np.isfinite(st.after_fracture_max) else float("nan")
    summary["rubble_carried_peak"] = bool(st.after_fracture_max >= st.peak)
    summary["post_peak_rewinds"] = rewinds
    network = None
    if params.snapshots:
        if st.snap_pre is None and status == "failed" and st.snap_peak is not None:
            st.snap_pre = st.snap_peak.assign(snapshot="pre_rupture")  # crumbled: the peak is its last whole state
        parts = [x for x in (st.snap_peak, st.snap_pre) if x is not None]
        network = pd.concat(parts, ignore_index=True) if parts else None
    bonds = sim.bond_table().rename(columns={"body_a": "cell_i", "body_b": "cell_j"})
    return CrushResult(series, summary, network, bonds)


def _summary(tess, params, k, sim, series, peak_step, fracture_step, status, wall, cpu, all_sweeps):
    import numba

    pre = series[series.step <= peak_step] if peak_step >= 0 else series
    # the steps σp is taken from: up to the fracture (module docstring, "Failure")
    upto = series[series.step <= fracture_step] if fracture_step >= 0 else series
    ipk_c = int(upto.sigma_contacts.idxmax()) if len(upto) else 0
    sc = params.sigma_c
    peak = series.loc[series.step == peak_step].iloc[0] if peak_step >= 0 else None
    out = dict(
        status=status,
        sigma_p=float(peak.sigma_F) if peak is not None else float("nan"),
        sigma_p_over_sigma_c=float(peak.sigma_F) / sc if peak is not None else float("nan"),
        strain_at_peak=float(peak.strain) if peak is not None else float("nan"),
        sigma_p_contacts=float(series.sigma_contacts.iloc[ipk_c]),
        strain_at_peak_contacts=float(series.strain.iloc[ipk_c]),
        sigma_p_cells=float(upto.sigma_cells.max()),
        contacts_to_F_ratio_at_peak=float(peak.sigma_contacts / peak.sigma_F) if peak is not None and peak.sigma_F > 0 else float("nan"),
        d2_over_S=k["d"] ** 2 / k["S"],
        peak_step=int(peak_step),
        n_steps=int(len(series)),
        bonds=int(sim.n_bonds),
        broken_bonds=int(np.sum(~sim.bond_intact)),
        # broken before the peak step's load was carried (its own breaks come from its end velocities)
        broken_bonds_at_peak=int(peak.broken - peak.broken_now) if peak is not None else 0,
        fragments=int(sim.fragments()),
        fragments_2plus_cells=int(sim.fragments(min_cells=2)),
        nonconverged_steps=int((~series.converged).sum()),
        nonconverged_steps_to_peak=int((~pre.converged).sum()),
        total_sweeps=int(all_sweeps),  # every step solved, the rewound capped steps included
        rewound_sweeps=int(all_sweeps - series.sweeps.sum()),
        max_sweeps_in_a_step=int(series.sweeps.max()),
        max_error_estimate_to_peak=float(pre.error_estimate.replace(np.inf, np.nan).max()) if len(pre) else float("nan"),
        error_estimate_at_peak=float(peak.error_estimate) if peak is not None else float("nan"),
        max_kinetic_energy=float(series.kinetic_energy.max()),
        # rigid contacts: overlap of unbonded contacts beyond round-off means too large a time step
        max_overlap_over_d0=float(series.overlap.max() / k["d0"]) if len(series) else 0.0,
        wall_time=float(wall),
        cpu_time=float(cpu),  # s of CPU used by the crush loop; wall_time minus this is waiting for a core
        solve_time=float(series.wall_time.sum()),
        n_cells=int(tess.n_cells),
        tessellation=dict(tess.params),
        params=asdict(params),
        derived={k2: float(v) for k2, v in k.items()},
        version=__version__,
        numba_version=numba.__version__,
        numpy_version=np.__version__,
    )
    return out


__all__ = ["CrushParams", "CrushResult", "crush", "build", "stresses", "InputError"]

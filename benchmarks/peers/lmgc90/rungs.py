"""The two-cell rungs of the LMGC90 ladder: one scene, posed alike in bcm and in LMGC90.

Two unit squares (L = 1 m, σc = 100 Pa, density 2500 kg/m³, dt = 1e-3 s): A fixed, B bonded
to it along their common side and loaded at its centroid by a constant force and torque.
The analytic break loads (statics of a rigid block on two cohesive points, each
``f_n >= -σc L/2``, ``|f_t| <= μ (f_n + σc L/2)``):

* ``tension``: B right of A, pulled along +x: F* = σc L;
* ``off_centre``: the same pull applied at height e above B's centroid (torque -F e):
  F* = σc L / (1 + 2|e|/L);
* ``shear``: B on top of A under a preload N0 = 50 N/m, pushed along +x at height h = 0.5 above
  the interface (at its centroid): sliding at T* = μ (N0 + σc L), μ = 0.5;
* ``shear_flat``: the same pushed at the interface (h = 0): T* = μ (N0 + σc L);
* ``tipping``: the same with h = 2 (torque -T (h - L/2)): the trailing point reaches -σc L/2 first,
  T* = L/(2h) (N0 + σc L).

:func:`run_bcm`, :func:`run_bcm_lmgc90` and :func:`run_lmgc90` apply ``factor`` × the break load for ``steps`` steps and
report whether a bond point lost its cohesion, at which step, and how far B moved.
"""

from __future__ import annotations

import numpy as np

SQ = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
L = 1.0
SIGMA_C = 100.0
DENSITY = 2500.0
DT = 1e-3
N0 = 50.0

RUNGS = ("tension", "off_centre", "shear", "shear_flat", "tipping")
HEIGHT = {"shear": 0.5, "shear_flat": 0.0, "tipping": 2.0}  # of the push above the interface


def lmgc90_shear_load(name: str, mu: float = 0.5) -> float:
    """The shear break load of LMGC90's rule on the shear rungs: NLGS gives the first point of the
    side (the leading one, normal force N0/2 + T h/L) the side's whole tangential force, and that
    point loses its cohesion once it is on its cone, mu (f_n + sigma_c L/2) = T, without any slip:
    T = mu (N0/2 + sigma_c L/2) / (1 - mu h/L)."""
    h = HEIGHT[name]
    return mu * (N0 / 2 + SIGMA_C * L / 2) / (1 - mu * h / L)


def rung(name: str, mu: float = 0.5, e: float = 0.25):
    """(offset of B, unit load (fx, fy, torque) per unit of the break load, the break load, preload)."""
    if name == "tension":
        return (1.0, 0.0), (1.0, 0.0, 0.0), SIGMA_C * L, (0.0, 0.0, 0.0)
    if name == "off_centre":
        return (1.0, 0.0), (1.0, 0.0, -e), SIGMA_C * L / (1 + 2 * abs(e) / L), (0.0, 0.0, 0.0)
    if name in HEIGHT:
        h = HEIGHT[name]
        ts = (mu if h == 0 else min(mu, L / (2 * h))) * (N0 + SIGMA_C * L)
        return (0.0, 1.0), (1.0, 0.0, -(h - 0.5)), ts, (0.0, -N0, 0.0)
    raise ValueError(f"rung must be one of {RUNGS}, got {name!r}")


def load(name: str, factor: float, mu: float = 0.5):
    off, unit, fs, pre = rung(name, mu)
    return off, tuple(pre[i] + factor * fs * unit[i] for i in range(3)), fs


def run_bcm(name: str, factor: float, *, mu: float = 0.5, steps: int = 10, bond_law: str = "point",
            break_velocity: float = 1e-9, extrapolate: float = 1.0):
    """The rung in bcm. ``extrapolate=0`` is LMGC90's warm start (the last step's impulses as
    they are)."""
    from bcm.scenes import Control, Material, Scene, SolverSettings

    off, f, fs = load(name, factor, mu)
    sim = Scene(
        polygons=[SQ, SQ + off],
        material=Material(sigma_c=SIGMA_C, mu_s=mu, bond_law=bond_law),
        solver=SolverSettings(dt=DT, tol=1e-10, max_sweeps=20000, break_velocity=break_velocity,
                              extrapolate=extrapolate),
        density=DENSITY, bonds="shared",
        controls={0: Control("fixed"), 1: Control("force", force=tuple(float(x) for x in f))},
    ).compile()
    x0 = sim.pos[1].copy()
    broke, moved_at_break, converged = -1, float("nan"), []
    for n in range(steps):
        converged.append(sim.step().converged)
        if broke < 0 and not np.all(sim.bond_intact):
            broke = n
            moved_at_break = float(np.linalg.norm(sim.pos[1] - x0))
    nbe = sim.n_bond_elements
    return dict(broke_at=broke, points=int(sim.n_bonds), intact=int(sim.bond_intact.sum()),
                moved=float(np.linalg.norm(sim.pos[1] - x0)), moved_at_break=moved_at_break,
                bond_forces=(sim.r[:nbe] / DT).tolist(),  # N/m per bond element of the last step: (n, n2, t)
                modes=sorted(set(sim.bond_table().break_mode) - {""}), converged=converged,
                load=fs * factor, break_load=fs)


def run_bcm_lmgc90(name: str, factor: float, **kw):
    """The rung in bcm under its ``lmgc90`` law, with LMGC90's warm start (no extrapolation)."""
    return run_bcm(name, factor, bond_law="lmgc90", extrapolate=0.0, **kw)


def lmgc90_spec(name: str, factor: float, *, mu: float = 0.5, steps: int = 10, tol: float = 1e-10,
                max_sweeps: int = 20000):
    off, f, fs = load(name, factor, mu)
    b = SQ + off
    record = sorted(set(range(1, steps + 1)))
    return dict(
        bodies=[dict(vertices=SQ.tolist(), color="CELLx", density=DENSITY, drive={"velocity": [0.0, 0.0, 0.0]}),
                dict(vertices=b.tolist(), color="CELLx", density=DENSITY, drive={"force": [float(x) for x in f]})],
        laws={"cohes": dict(law="IQS_MOHR_DS_CLB", cohn=SIGMA_C, coht=mu * SIGMA_C, stfr=mu, dyfr=mu)},
        see=[dict(cd="CELLx", an="CELLx", law="cohes", alert=0.05)],
        dt=DT, theta=0.5, steps=int(steps), scale=1.0, record_contacts=record,
        solver=dict(type="Stored_Delassus_Loops", norm="Quad ", tol=tol, relax=1.0, check_every=10,
                    max_sweeps=max_sweeps),
    ), fs


def run_lmgc90(name: str, factor: float, *, mu: float = 0.5, steps: int = 10, prefix=None):
    from driver import run_spec  # noqa: F401 (imported with this directory on sys.path)

    spec, fs = lmgc90_spec(name, factor, mu=mu, steps=steps)
    c0 = np.asarray(rung(name, mu)[0]) + 0.5  # B's centroid at the start
    res = run_spec(spec, prefix=prefix)
    s = res["series"]
    coh = np.asarray(s["cohesive"])
    first = int(coh[0]) if len(coh) else 0
    lost = np.nonzero(coh < 2)[0]
    coor = np.asarray(s["coor"])
    return dict(broke_at=int(lost[0]) if len(lost) else -1, points=2, intact=int(coh[-1]),
                cohesive_after_step1=first, moved=float(np.linalg.norm(coor[-1, 1, :2] - c0)),
                contacts=res["contacts_dump"].get(1), dumps=res["contacts_dump"], load=fs * factor, break_load=fs,
                sweeps=list(s["sweeps"]), converged=list(s["converged"]), wall=res["wall"])


# The tension rung under spring loading: B (right of A) pulled along +x by a spring from a driver
# moving at RAMP_V; B's y and rotation held (bcm's spring control clamps the other dofs). While
# the bond holds B is at rest and the side carries the spring force of the step, k v (t + θh),
# which grows by k v h = 0.3 N/m (0.3 % of σc L) per step. With B's rotation held the split of the
# load between the side's two points is indeterminate: both codes' NLGS leave it all on the point
# they visit first, which reaches -σc L/2 at a load of σc L/2 and loses its cohesion there (bcm's
# point law and LMGC90 alike break a point that sits at -f_c): step 168, load 50.25 N/m.
RAMP_K, RAMP_V = 1e4, 0.03  # N/m², m/s


def ramp_load(n: int) -> float:
    """The spring force of step n (1-based) while B is at rest: k v (t_{n-1} + θh), θ = 0.5."""
    return RAMP_K * RAMP_V * (n - 0.5) * DT


def run_bcm_spring_ramp(steps: int, *, mu: float = 0.5, break_velocity: float = 1e-9):
    from bcm.scenes import Control, Material, Scene, SolverSettings

    sim = Scene(
        polygons=[SQ, SQ + (1.0, 0.0)],
        material=Material(sigma_c=SIGMA_C, mu_s=mu, bond_law="point"),
        solver=SolverSettings(dt=DT, tol=1e-10, max_sweeps=20000, break_velocity=break_velocity),
        density=DENSITY, bonds="shared",
        controls={0: Control("fixed"), 1: Control("spring", dof="x", stiffness=RAMP_K, driver_velocity=RAMP_V)},
    ).compile()
    x0 = float(sim.pos[1, 0])
    broke, xs = -1, []
    for n in range(steps):
        sim.step()
        xs.append(float(sim.pos[1, 0]) - x0)
        if not np.all(sim.bond_intact):
            broke = n
            break
    return dict(broke_at=broke, x=xs)


def run_lmgc90_spring_ramp(steps: int, *, mu: float = 0.5, prefix=None):
    from driver import run_spec  # noqa: F401 (imported with this directory on sys.path)

    b = SQ + (1.0, 0.0)
    spec = dict(
        bodies=[dict(vertices=SQ.tolist(), color="CELLx", density=DENSITY, drive={"velocity": [0.0, 0.0, 0.0]}),
                dict(vertices=b.tolist(), color="CELLx", density=DENSITY, drive={"velocity": [None, 0.0, 0.0]},
                     spring=dict(dof=1, stiffness=RAMP_K, driver_velocity=RAMP_V, mass=DENSITY * L * L))],
        laws={"cohes": dict(law="IQS_MOHR_DS_CLB", cohn=SIGMA_C, coht=mu * SIGMA_C, stfr=mu, dyfr=mu)},
        see=[dict(cd="CELLx", an="CELLx", law="cohes", alert=0.05)],
        dt=DT, theta=0.5, steps=int(steps), scale=1.0,
        solver=dict(type="Stored_Delassus_Loops", norm="Quad ", tol=1e-10, relax=1.0, check_every=10,
                    max_sweeps=20000),
        stop=None,
    )
    res = run_spec(spec, prefix=prefix)
    s = res["series"]
    coh = np.asarray(s["cohesive"])
    lost = np.nonzero(coh < 2)[0]
    coor = np.asarray(s["coor"])
    return dict(broke_at=int(lost[0]) if len(lost) else -1, x=list(coor[:, 1, 0] - 1.5),
                reac=[r[1] for r in s["reac"]], spring_force=[f[0] for f in s["spring_force"]],
                converged=list(s["converged"]), wall=res["wall"])

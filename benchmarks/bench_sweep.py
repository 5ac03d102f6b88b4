"""Speed of the production NLGS sweep and of a default crush.

Prints (1) ns per contact-element update and per contact point of the NLGS
sweep on a real n_v = 1000 disk after 150 load steps (0.3 σc, the linear range,
where nearly every side takes the closed-sticking fast path: near a peak a
third of the sides run the exact local solve; docs/performance.md, "The kernel"), for the
interleaved order with the element arrays packed in it (production), the same
order unpacked, and the body-sorted order, measured in the same run; (2) the
wall time of a default n_v = 500 crush.

    python benchmarks/bench_sweep.py [--nv 1000] [--crush-nv 500] [--sweeps 2000]
"""

import argparse
import os
import sys
import time

import numpy as np

# this repository's bcm/, whatever bcm is installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bcm.brazilian import CrushParams, build, crush  # noqa: E402
from bcm.solver import interleaved_order, nlgs  # noqa: E402
from bcm.tessellation import generate  # noqa: E402


def loaded_sim(nv, seed=1, steps=150, bond_law="side-plastic"):
    tess = generate(0.01, n_v=nv, lam=0.8, seed=seed)
    scene, _ = build(tess, CrushParams(mu_s=0.3, load_step=2e-3, bond_law=bond_law))
    sim = scene.compile()
    for _ in range(steps):
        sim.step()
    return sim


def packed_arrays(sim, order):
    """The element arrays nlgs takes (ea, eb, npts, J, W, Wi, gv, coh, mu) and the impulses,
    gathered into ``order`` as Simulation._solve does (the production layout)."""
    o = order[: sim.ne]
    arrays = [np.ascontiguousarray(a[: sim.ne][o]) for a in (sim.ea, sim.eb, sim.npts, sim.J, sim.W, sim.Wi, sim.gv, sim.coh_impulse, sim.mu)]
    return arrays, np.ascontiguousarray(sim.r[: sim.ne][o])


def time_sweeps(sim, order, sweeps, repeats=15, packed=False):
    """Best wall time of ``sweeps`` plain NLGS sweeps (the kernel; NNCG adds an O(elements)
    extrapolation every second sweep) from the simulation's state, over ``repeats`` runs
    (the minimum is robust to a busy machine).

    ``packed``: the element arrays gathered into ``order`` first and swept sequentially,
    as :meth:`bcm.simulation.Simulation.step` does (the gather is not timed: it runs once
    per step, against hundreds of sweeps)."""
    ne = sim.ne
    s = sim.s
    if packed:
        arrays, r_start = packed_arrays(sim, order)
        order = None  # storage order, as Simulation._solve sweeps the packed arrays
    else:
        arrays = [sim.ea, sim.eb, sim.npts, sim.J, sim.W, sim.Wi, sim.gv, sim.coh_impulse, sim.mu]
        r_start = sim.r
    best = np.inf
    for _ in range(repeats):
        r = r_start.copy()
        vel = sim.vel.copy()
        t = time.perf_counter()
        # tol = 0: exactly `sweeps` sweeps
        nlgs(ne, order, *arrays, r, vel, sim.inv_m, 0.0, sweeps, 10, False, s.vscale, 1.0)
        best = min(best, time.perf_counter() - t)
    return best


def kernel_ns(nv, sweeps):
    """ns per element update and per contact point of the NLGS sweep on a loaded n_v disk:
    the production layout (element arrays packed in the interleaved order), the same order
    unpacked, and the body-sorted order."""
    sim = loaded_sim(nv)
    ne = sim.ne
    npoints = int(sim.npts[:ne].sum())
    inter = np.empty(ne, dtype=np.int64)
    ncol = interleaved_order(ne, sim.ea, sim.eb, sim.nb, inter)
    sorted_ = None  # storage order (the order "storage" of the solver settings)
    time_sweeps(sim, inter, 10, 1)  # compile
    t_p = time_sweeps(sim, inter, sweeps, packed=True)
    t_i = time_sweeps(sim, inter, sweeps)
    t_s = time_sweeps(sim, sorted_, sweeps)
    per = lambda t, n: t * 1e9 / (sweeps * n)  # noqa: E731
    return dict(nv=nv, elements=ne, points=npoints, colours=ncol, sweeps=sweeps,
                ns_element=per(t_p, ne), ns_point=per(t_p, npoints),
                ns_element_unpacked=per(t_i, ne), ns_point_unpacked=per(t_i, npoints),
                ns_element_sorted=per(t_s, ne), ns_point_sorted=per(t_s, npoints))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nv", type=int, default=1000)
    ap.add_argument("--crush-nv", type=int, default=500)
    ap.add_argument("--sweeps", type=int, default=2000)
    args = ap.parse_args()
    k = kernel_ns(args.nv, args.sweeps)
    print(f"n_v = {args.nv}: {k['elements']} contact elements ({k['points']} contact points, {k['colours']} colours), {args.sweeps} sweeps, best of 15")
    print(f"  interleaved, packed (production): {k['ns_element']:6.1f} ns per element update, {k['ns_point']:6.1f} ns per contact point")
    print(f"  interleaved, unpacked           : {k['ns_element_unpacked']:6.1f} ns per element update, {k['ns_point_unpacked']:6.1f} ns per contact point")
    print(f"  body-sorted order               : {k['ns_element_sorted']:6.1f} ns per element update, {k['ns_point_sorted']:6.1f} ns per contact point")
    print(f"  speed-up of packing = {k['ns_element_unpacked'] / k['ns_element']:.2f}")
    tess = generate(0.01, n_v=args.crush_nv, lam=0.8, seed=1)
    for label, kw in (("default (NNCG)", {}), ("plain NLGS", dict(accel="none"))):
        t = time.perf_counter()
        res = crush(tess, CrushParams(**kw))
        s = res.summary
        print(
            f"{label} crush, n_v = {args.crush_nv} (mu_s = 0.3, seed 1): {time.perf_counter() - t:.1f} s wall, "
            f"{s['n_steps']} steps, {s['total_sweeps']} sweeps ({s['total_sweeps'] / s['n_steps']:.0f} per step), "
            f"sigma_p/sigma_c = {s['sigma_p_over_sigma_c']:.3f}, non-converged steps {s['nonconverged_steps']} "
            f"({s['nonconverged_steps_to_peak']} up to the peak)"
        )


if __name__ == "__main__":
    main()

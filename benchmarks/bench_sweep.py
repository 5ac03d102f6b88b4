"""Speed of the production NLGS sweep and of a default crush.

Prints (1) ns per contact-element update and per contact point of the NLGS
sweep on a real n_v = 1000 disk after 150 load steps (0.3 σc, the linear range,
where nearly every side takes the closed-sticking fast path: near a peak a
third of the sides run the exact local solve, and before the local-solve
hint a sweep cost 1.7-1.9x as much per point there; README, Speed), for the
interleaved (default) and the body-sorted contact order, measured in the
same run; (2) the wall time of a default n_v = 500 crush.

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


def loaded_sim(nv, seed=1, steps=150):
    tess = generate(0.01, n_v=nv, lam=0.8, seed=seed)
    scene, _ = build(tess, CrushParams(mu_s=0.3, load_step=2e-3))
    sim = scene.compile()
    for _ in range(steps):
        sim.step()
    return sim


def time_sweeps(sim, order, sweeps, repeats=5):
    ne = sim.ne
    s = sim.s
    best = np.inf
    for _ in range(repeats):
        r = sim.r.copy()
        vel = sim.vel.copy()
        t = time.perf_counter()
        # tol = 0: exactly `sweeps` sweeps
        nlgs(ne, order, sim.ea, sim.eb, sim.npts, sim.J, sim.W, sim.Wi, sim.gv, sim.coh, sim.mu, r, vel, sim.inv_m,
             0.0, sweeps, 10, False, s.vscale, 1.0)
        best = min(best, time.perf_counter() - t)
    return best


def kernel_ns(nv, sweeps):
    """ns per element update and per contact point of the NLGS sweep on a loaded n_v disk (both orders)."""
    sim = loaded_sim(nv)
    ne = sim.ne
    npoints = int(sim.npts[:ne].sum())
    inter = np.empty(ne, dtype=np.int64)
    ncol = interleaved_order(ne, sim.ea, sim.eb, sim.nb, inter)
    sorted_ = np.arange(ne, dtype=np.int64)
    time_sweeps(sim, inter, 10, 1)  # compile
    t_i = time_sweeps(sim, inter, sweeps)
    t_s = time_sweeps(sim, sorted_, sweeps)
    return dict(nv=nv, elements=ne, points=npoints, colours=ncol, sweeps=sweeps,
                ns_element=t_i * 1e9 / (sweeps * ne), ns_point=t_i * 1e9 / (sweeps * npoints),
                ns_element_sorted=t_s * 1e9 / (sweeps * ne), ns_point_sorted=t_s * 1e9 / (sweeps * npoints))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nv", type=int, default=1000)
    ap.add_argument("--crush-nv", type=int, default=500)
    ap.add_argument("--sweeps", type=int, default=2000)
    args = ap.parse_args()
    k = kernel_ns(args.nv, args.sweeps)
    print(f"n_v = {args.nv}: {k['elements']} contact elements ({k['points']} contact points, {k['colours']} colours), {args.sweeps} sweeps, best of 5")
    print(f"  interleaved order : {k['ns_element']:6.1f} ns per element update, {k['ns_point']:6.1f} ns per contact point")
    print(f"  body-sorted order : {k['ns_element_sorted']:6.1f} ns per element update, {k['ns_point_sorted']:6.1f} ns per contact point")
    print(f"  ratio sorted / interleaved = {k['ns_element_sorted'] / k['ns_element']:.2f}")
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

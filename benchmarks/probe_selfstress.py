"""Probe: how much of NLGS's remaining work on a step is self-stress (issue 5).

Loads an n_v disk (λ, μs = 0.3, seed 1, CrushParams defaults) for ``--steps`` steps, runs
``--sweeps`` NNCG sweeps of the next step from the warm start, then NNCG on to tol 1e-11 from
there. The distance between the two iterates is split, orthogonally, into its part in the range
of H (the impulse fields with resultants on the cells, which the energy ½ rᵀ W r + qᵀ r sees) and
its self-stress part (null space of Hᵀ: no resultant on any cell). It also prints the energy gap,
and what one Galerkin step of ``probe_coarse.py``'s smooth stress fields does to both.

    python benchmarks/probe_selfstress.py [--nv 500] [--lam 0.8] [--steps 600] [--sweeps 20] [--grid 4,8]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np
from scipy.sparse.linalg import splu

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from probe_coarse import galerkin_step, project, stress_space  # noqa: E402
from probe_krylov import free_row_velocity, row_system  # noqa: E402

from bcm.brazilian import CrushParams, build  # noqa: E402
from bcm.simulation import apply_all  # noqa: E402
from bcm.solver import nlgs  # noqa: E402
from bcm.tessellation import generate  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nv", type=int, default=500)
    ap.add_argument("--lam", type=float, default=0.8)
    ap.add_argument("--steps", type=int, default=600, help="load steps before the probed one (>= 1)")
    ap.add_argument("--sweeps", type=int, default=20, help="NNCG sweeps before the split (>= 1)")
    ap.add_argument("--grid", default="4,8", help="comma-separated grid sizes of the coarse step")
    args = ap.parse_args(argv)
    grids = [int(g) for g in args.grid.split(",")]
    if args.nv < 2 or args.steps < 1 or args.sweeps < 1 or min(grids) < 2:
        ap.error(f"--nv >= 2, --steps >= 1, --sweeps >= 1, every --grid >= 2; got {args.nv}, {args.steps}, {args.sweeps}, {grids}")
    tess = generate(0.01, n_v=args.nv, lam=args.lam, seed=1)
    scene, _ = build(tess, CrushParams(mu_s=0.3))
    sim = scene.compile()
    for _ in range(args.steps):
        sim.step()
    sim.prepare_step()
    rows, H, W = row_system(sim)
    u_free = free_row_velocity(sim, rows, H)

    def solve(r, vel, tol, sweeps):
        nlgs(sim.ne, sim.order, sim.ea, sim.eb, sim.npts, sim.J, sim.W, sim.Wi, sim.gv, sim.coh, sim.mu, r, vel,
             sim.inv_m, tol, sweeps, 10, False, sim.s.vscale, 1.0, 1)

    r = sim.r[: sim.ne].copy()
    vel = sim.vfree.copy()
    apply_all(sim.ne, sim.ea, sim.eb, sim.J, r, vel, sim.inv_m)
    solve(r, vel, 1e-7, args.sweeps)
    x = np.array([r[e, k] for e, k in rows])
    r_end, v_end = r.copy(), vel.copy()
    solve(r_end, v_end, 1e-11, 2_000_000)
    x_end = np.array([r_end[e, k] for e, k in rows])

    used = np.asarray(abs(H).sum(axis=0)).ravel() > 0
    Hc = H[:, used]
    lu = splu((Hc.T @ Hc).tocsc())

    def split(z):
        """(|range part|, |self-stress part|) of an impulse field z, Euclidean."""
        rng = Hc @ lu.solve(Hc.T @ z)
        return np.linalg.norm(rng), np.linalg.norm(z - rng)

    def energy(z):
        return 0.5 * z @ (W @ z) + u_free @ z

    print(f"n_v = {args.nv}, λ = {args.lam}, step {args.steps + 1}: {len(rows)} impulse rows, {used.sum()} body "
          f"velocities => at least {len(rows) - used.sum()} independent self-stresses")
    gap = energy(x) - energy(x_end)
    print(f"  after {args.sweeps} NNCG sweeps, distance to NNCG's converged answer: range part %.2e, self-stress part %.2e; "
          f"energy gap {gap:.2e}" % split(x_end - x))
    for G in grids:
        dx = galerkin_step(sim, rows, H, W, u_free, stress_space(sim, rows, G), x)
        xn = project(sim, rows, x + dx)
        print(f"  Galerkin step, G = {G}: range part %.2e, self-stress part %.2e; energy gap after it {energy(x + dx) - energy(x_end):.2e}, "
              f"projected {energy(xn) - energy(x_end):.2e} ({int(np.sum(xn != x + dx))} rows clipped)" % split(dx))


if __name__ == "__main__":
    main()

"""Probe: how many iterations a Krylov solve of one step needs, against NLGS sweeps.

A lead for a faster solver (issue 5), not a production path. Loads an n_v disk
(λ = 0.8, μs = 0.3, seed 1, defaults) for ``--steps`` steps, sets up the next
step with :meth:`bcm.simulation.Simulation.prepare_step` (what ``step`` runs before NLGS), and solves it

* with NLGS (plain and NNCG) from the warm start at several tolerances, and
* with conjugate gradients on the linear system of the rows that are not at
  a limit in a tightly converged reference (the active set frozen: rows at
  the tensile limit or on the friction cone keep the reference impulse),
  from the same warm start.

For each it prints the iterations needed to bring the largest relative
velocity of the free rows, max |u_A| (m/s), below a set of thresholds, and the
relative error of the top platen's impulse. Freezing the active set is what an
active-set method would have to find; the probe measures the linear part only.

    python benchmarks/probe_krylov.py [--nv 500] [--steps 600]
"""

from __future__ import annotations

import argparse
import copy
import os
import sys

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import cg

# this repository's bcm/, whatever bcm is installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bcm.brazilian import CrushParams, build  # noqa: E402
from bcm.simulation import apply_all  # noqa: E402
from bcm.solver import nlgs  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

THRESHOLDS = (1.5e-5, 3.5e-6, 1.5e-7, 1.5e-8, 1e-10)


def run_nlgs(sim, r0, tol, accel, max_sweeps=2_000_000):
    ne = sim.ne
    r = r0.copy()
    vel = sim.vfree.copy()
    apply_all(ne, sim.ea, sim.eb, sim.J, r, vel, sim.inv_m)
    sweeps = nlgs(ne, sim.order, sim.ea, sim.eb, sim.npts, sim.J, sim.W, sim.Wi, sim.gv, sim.coh, sim.mu, r, vel,
                  sim.inv_m, tol, max_sweeps, 10, False, sim.s.vscale, 1.0, accel)[0]
    return r, sweeps


def loaded_states(nv, lam, steps, sigma_c=1e7):
    """Crush an n_v disk (λ, μs = 0.3, seed 1, CrushParams defaults) and yield, at each of the
    increasing ``steps``, (step, its StepInfo, σ_F/σc, a deep copy of the simulation)."""
    tess = generate(0.01, n_v=nv, lam=lam, seed=1)
    scene, k = build(tess, CrushParams(mu_s=0.3, sigma_c=sigma_c))
    sim = scene.compile()
    done = 0
    for target in steps:
        while done < target:
            info = sim.step()
            done += 1
        F = -sim.wall_force(sim.walls[1])[1]
        yield target, info, F / k["d"] / sigma_c, copy.deepcopy(sim)


def row_system(sim):
    """Rows (element, unknown), H (rows × 3 bodies) and W = H M⁻¹ Hᵀ of the current elements."""
    rows = [(e, k) for e in range(sim.ne) for k in ((0, 1, 2) if sim.npts[e] == 2 else (0, 2))]
    I, C, V = [], [], []
    for i, (e, k) in enumerate(rows):
        jx, jy, ja, jb = sim.J[e, k]
        a, b = sim.ea[e], sim.eb[e]
        I += [i] * 6
        C += [3 * b, 3 * b + 1, 3 * b + 2, 3 * a, 3 * a + 1, 3 * a + 2]
        V += [jx, jy, jb, -jx, -jy, -ja]
    H = sp.csr_matrix((V, (I, C)), shape=(len(rows), 3 * sim.nb))
    W = (H @ sp.diags(sim.inv_m.reshape(-1)) @ H.T).tocsr()
    return rows, H, W


def limit_rows(sim, rows, x, eps=1e-9):
    """Rows at a limit: normals at the tensile limit, tangents on the friction cone."""
    at = np.zeros(len(rows), dtype=bool)
    idx = {ek: i for i, ek in enumerate(rows)}
    for i, (e, k) in enumerate(rows):
        c = sim.coh[e]
        if k < 2:
            at[i] = x[i] + c <= eps * (abs(x[i]) + c + 1e-300)
        else:
            nn = x[idx[(e, 0)]] + (x[idx[(e, 1)]] if sim.npts[e] == 2 else 0.0) + sim.npts[e] * c
            at[i] = abs(x[i]) >= sim.mu[e] * nn * (1 - eps)
    return at


def free_row_velocity(sim, rows, H):
    """Relative velocity of each row at zero impulse (m/s): H v_free, plus the gap term of the normal rows."""
    gv = np.array([sim.gv[e, k] if k < 2 else 0.0 for e, k in rows])
    return H @ sim.vfree.reshape(-1) + gv


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nv", type=int, default=500)
    ap.add_argument("--steps", type=int, default=600, help="load steps before the probed one (>= 1)")
    args = ap.parse_args(argv)
    if args.nv < 2 or args.steps < 1:
        ap.error(f"--nv must be >= 2 and --steps >= 1, got {args.nv}, {args.steps}")
    tess = generate(0.01, n_v=args.nv, lam=0.8, seed=1)
    scene, _ = build(tess, CrushParams(mu_s=0.3))
    sim = scene.compile()
    for _ in range(args.steps):
        sim.step()
    sim.prepare_step()  # the next step, set up exactly as Simulation.step does
    r0 = sim.r[: sim.ne].copy()
    rows, H, W = row_system(sim)
    pick = lambda r: np.array([r[e, k] for e, k in rows])  # noqa: E731
    u_free = free_row_velocity(sim, rows, H)
    top = sim.walls[1]
    top_rows = np.array([sim.ea[e] == top and k < 2 for e, k in rows])

    r_ref, sw_ref = run_nlgs(sim, r0, 1e-11, 1)
    x_ref = pick(r_ref)
    fixed = limit_rows(sim, rows, x_ref)
    free = ~fixed
    f_ref = x_ref[top_rows].sum()
    print(f"n_v = {args.nv}, step {args.steps + 1}: {sim.ne} elements, {len(rows)} unknowns, {fixed.sum()} at a limit; "
          f"reference: NNCG to tol 1e-11, {sw_ref} sweeps, max |u_A| = {np.abs((u_free + W @ x_ref)[free]).max():.1e} m/s")

    def report(label, x, its):
        print(f"  {label:26s}: {its:6d} iterations, max |u_A| = {np.abs((u_free + W @ x)[free]).max():.2e}, "
              f"platen impulse error {x[top_rows].sum() / f_ref - 1:+.1e}")

    for tol in (1e-6, 1e-7, 1e-8):
        for accel, name in ((0, "plain NLGS"), (1, "NNCG")):
            r, sw = run_nlgs(sim, r0, tol, accel)
            report(f"{name}, tol {tol:g}", pick(r), sw)

    x0 = pick(r0)
    W_ff = W[free][:, free]
    b = -(u_free[free] + W[free][:, fixed] @ x_ref[fixed])
    hist = []

    def track(xk):
        x = x0.copy()
        x[free] = xk
        x[fixed] = x_ref[fixed]
        hist.append((np.abs((u_free + W @ x)[free]).max(), x))

    cg(W_ff, b, x0=x0[free], rtol=1e-14, maxiter=20 * len(rows), callback=track)
    for thr in THRESHOLDS:
        hit = next((i for i, (u, _) in enumerate(hist) if u < thr), None)
        if hit is None:
            print(f"  CG, frozen active set     : max |u_A| < {thr:.1e} not reached in {len(hist)} iterations")
        else:
            report(f"CG, frozen set, < {thr:.1e}", hist[hit][1], hit + 1)


if __name__ == "__main__":
    main()

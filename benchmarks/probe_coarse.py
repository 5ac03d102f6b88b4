"""Probe: a coarse-space correction of smooth stress fields between NNCG sweeps (issue 5).

Gauss-Seidel carries a load increment about one cell per sweep, and the slow error modes are
smooth over the whole disk (README, Speed: no contact order changes the rate). In the impulse
(dual) problem, min ½ rᵀ W r + qᵀ r with W = H M⁻¹ Hᵀ, the directions W barely sees are impulse
fields with small resultants on every cell: the side forces of a smooth stress field σ(x)
(a uniform σ has none on an interior cell). This probe builds such a coarse space, P: for each
bilinear hat φ_j of a G × G grid over the disk and each stress component, the impulses
f = φ_j(x) σ n ℓ of every cell-cell side (x: midpoint of the two cell centres, n and t from the
side's Jacobian rows, ℓ from its two points' lever arms; the normal part split over the two
points), and corrects the sweeps' iterate every ``--every`` sweeps by the Galerkin step

    y = -(P_Fᵀ W_FF P_F)⁺ P_Fᵀ ũ_F,  r_F ← r_F + α P_F y

on the rows F that are not at a limit (open, tensile or friction), ũ the rows' relative
velocities, the step projected on the admissible set and halved (α) until the dual objective
decreases. NNCG then goes on from the
corrected iterate (restarted). The convergence test is the engine's (tol on a plain sweep).

For each probed step of an n_v disk (λ, μs = 0.3, seed 1, CrushParams defaults) it prints the
sweeps to tol with NNCG run straight, with NNCG restarted every ``--every`` sweeps (the control:
what the restarts alone cost) and with the coarse correction, the number of corrections, and the
relative difference of the top platen's impulse against the straight run (a different point of
the hyperstatic solution set would show there; README, Speed, session 5 and 8).

    python benchmarks/probe_coarse.py [--nv 500] [--lam 0.8] [--steps 300,900,1100,1160] [--grid 4,8] [--every 20]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from probe_krylov import free_row_velocity, limit_rows, loaded_states, row_system  # noqa: E402

from bcm.simulation import apply_all  # noqa: E402
from bcm.solver import nlgs  # noqa: E402

MAX_SWEEPS = 400_000


def stress_space(sim, rows, grid):
    """P (rows × 3 G²): the impulses of bilinear-hat stress fields on the cell-cell sides."""
    walls = set(int(w) for w in sim.walls)
    cells = np.array([b for b in range(sim.nb) if b not in walls])
    xy = sim.pos[cells, :2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    h = (hi - lo) / (grid - 1)
    I, C, V = [], [], []
    for i, (e, k) in enumerate(rows):
        a, b = int(sim.ea[e]), int(sim.eb[e])
        if a in walls or b in walls or sim.npts[e] != 2:
            continue
        x = 0.5 * (sim.pos[a, :2] + sim.pos[b, :2])
        n = sim.J[e, 0, :2]
        t = sim.J[e, 2, :2]
        ell = abs(sim.J[e, 0, 3] - sim.J[e, 1, 3])
        d = n if k < 2 else t
        w = 0.5 * ell if k < 2 else ell
        # traction component d·σn for σ = E_xx, E_yy, E_xy (symmetric)
        comps = (d[0] * n[0], d[1] * n[1], d[0] * n[1] + d[1] * n[0])
        s = (x - lo) / h
        i0 = np.clip(np.floor(s).astype(int), 0, grid - 2)
        f = s - i0
        for di in (0, 1):
            for dj in (0, 1):
                phi = (f[0] if di else 1 - f[0]) * (f[1] if dj else 1 - f[1])
                if phi == 0.0:
                    continue
                node = (i0[0] + di) * grid + (i0[1] + dj)
                for c, val in enumerate(comps):
                    I.append(i)
                    C.append(3 * node + c)
                    V.append(w * phi * val)
    return sp.csr_matrix((V, (I, C)), shape=(len(rows), 3 * grid * grid))


def project(sim, rows, x):
    """x projected on the admissible set, row by row: normals ≥ -c, then |tangent| ≤ μN."""
    y = x.copy()
    idx = {ek: i for i, ek in enumerate(rows)}
    for i, (e, k) in enumerate(rows):
        if k < 2:
            y[i] = max(y[i], -sim.coh[e])
    for i, (e, k) in enumerate(rows):
        if k == 2:
            nn = y[idx[(e, 0)]] + (y[idx[(e, 1)]] if sim.npts[e] == 2 else 0.0) + sim.npts[e] * sim.coh[e]
            lim = sim.mu[e] * nn
            y[i] = min(max(y[i], -lim), lim)
    return y


def galerkin_step(sim, rows, H, W, u_free, P, x):
    """The coarse correction dx of iterate x: y = -(P_Fᵀ W_FF P_F)⁺ P_Fᵀ ũ_F on the rows F not at
    a limit (the pseudo-inverse drops eigenvalues below 1e-10 of the largest), zero elsewhere."""
    free = ~limit_rows(sim, rows, x)
    Pf = P[free]
    Pf = Pf[:, np.asarray(abs(Pf).sum(axis=0)).ravel() > 0]
    u = (u_free + W @ x)[free]
    B = (H[free].T @ Pf).toarray()  # body-velocity change of each coarse field
    A = B.T @ (sim.inv_m.reshape(-1)[:, None] * B)
    lam, V = np.linalg.eigh(A)
    cut = lam > 1e-10 * lam.max()
    y = -(V[:, cut] @ ((V[:, cut].T @ (Pf.T @ u)) / lam[cut]))
    dx = np.zeros(len(rows))
    dx[free] = Pf @ y
    return dx


def solve(sim, r0, tol, every=0, P=None, rows=None, H=None, W=None, u_free=None):
    """NNCG to ``tol`` from r0; every ``every`` sweeps a restart, and a coarse correction if P."""
    ne = sim.ne
    r = r0.copy()
    vel = sim.vfree.copy()
    apply_all(ne, sim.ea, sim.eb, sim.J, r, vel, sim.inv_m)
    total, corrections, t_coarse = 0, 0, 0.0
    chunk = every if every else MAX_SWEEPS
    while total < MAX_SWEEPS:
        sweeps, _, _, conv, bad = nlgs(ne, sim.order, sim.ea, sim.eb, sim.npts, sim.J, sim.W, sim.Wi, sim.gv, sim.coh,
                                       sim.mu, r, vel, sim.inv_m, tol, chunk, 10, False, sim.s.vscale, 1.0, 1)
        total += sweeps
        if conv or bad >= 0 or not every:
            return r, total, corrections, t_coarse, conv
        if P is not None:
            t = time.perf_counter()
            x = np.array([r[e, k] for e, k in rows])
            dx = galerkin_step(sim, rows, H, W, u_free, P, x)
            # projected step, halved until the dual objective ½xᵀWx + u_freeᵀx decreases
            f0 = 0.5 * x @ (W @ x) + u_free @ x
            al = 1.0
            for _ in range(6):
                xn = project(sim, rows, x + al * dx)
                if 0.5 * xn @ (W @ xn) + u_free @ xn < f0:
                    break
                al *= 0.5
            else:
                al = 0.0
            if al > 0.0:
                x = xn
                for (e, k), val in zip(rows, x):
                    r[e, k] = val
                vel = sim.vfree.copy()
                apply_all(ne, sim.ea, sim.eb, sim.J, r, vel, sim.inv_m)
                corrections += 1
            t_coarse += time.perf_counter() - t
    return r, total, corrections, t_coarse, False


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nv", type=int, default=500)
    ap.add_argument("--lam", type=float, default=0.8)
    ap.add_argument("--steps", default="300,900,1100,1160", help="comma-separated load steps to probe (increasing)")
    ap.add_argument("--grid", default="4,8", help="comma-separated grid sizes G (G × G hats, 3 G² coarse fields)")
    ap.add_argument("--every", type=int, default=20, help="sweeps between coarse corrections")
    ap.add_argument("--tol", type=float, default=1e-7)
    args = ap.parse_args(argv)
    steps = sorted(int(s) for s in args.steps.split(","))
    grids = [int(g) for g in args.grid.split(",")]
    if args.nv < 2 or steps[0] < 1 or min(grids) < 2 or args.every < 2:
        ap.error(f"--nv >= 2, every step >= 1, every --grid >= 2, --every >= 2; got {args.nv}, {steps}, {grids}, {args.every}")
    for target, info, stress, probe in loaded_states(args.nv, args.lam, steps):
        probe.prepare_step()
        r0 = probe.r[: probe.ne].copy()
        rows, H, W = row_system(probe)
        u_free = free_row_velocity(probe, rows, H)
        top = probe.walls[1]
        top_rows = np.array([probe.ea[e] == top and kk < 2 for e, kk in rows])
        pick = lambda r: np.array([r[e, kk] for e, kk in rows])  # noqa: E731
        x0 = pick(r0)
        nat = limit_rows(probe, rows, x0).sum()
        print(f"step {target + 1} (σ_F/σc = {stress:.3f}, last step {info.sweeps} sweeps, "
              f"{len(rows)} rows, {nat} at a limit at the warm start):", flush=True)
        t = time.perf_counter()
        r_ref, sw_ref, _, _, conv = solve(probe, r0, args.tol)
        t_ref = time.perf_counter() - t
        f_ref = pick(r_ref)[top_rows].sum()
        print(f"  NNCG straight             : {sw_ref:7d} sweeps ({t_ref:.2f} s){'' if conv else ' NOT converged'}", flush=True)
        r_c, sw_c, _, _, conv = solve(probe, r0, args.tol, every=args.every, rows=rows)
        print(f"  NNCG restarted every {args.every:3d}  : {sw_c:7d} sweeps, platen impulse {pick(r_c)[top_rows].sum() / f_ref - 1:+.1e}"
              f"{'' if conv else ' NOT converged'}", flush=True)
        for G in grids:
            P = stress_space(probe, rows, G)
            t = time.perf_counter()
            r_g, sw_g, ncorr, t_coarse, conv = solve(probe, r0, args.tol, every=args.every, P=P, rows=rows, H=H, W=W, u_free=u_free)
            wall = time.perf_counter() - t
            print(f"  coarse G = {G:2d} ({3 * G * G:4d} fields): {sw_g:7d} sweeps ({sw_g / sw_ref:.2f}x), {ncorr} corrections, "
                  f"platen impulse {pick(r_g)[top_rows].sum() / f_ref - 1:+.1e}{'' if conv else ' NOT converged'} "
                  f"[{wall:.1f} s, {t_coarse:.1f} s of it in the Python coarse step]", flush=True)


if __name__ == "__main__":
    main()

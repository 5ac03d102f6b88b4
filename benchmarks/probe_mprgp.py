"""Probe: a bound-constrained conjugate-gradient solve (MPRGP) of one step, against NNCG.

A lead for a faster solver (issue 5), not a production path. README (Speed) names an
MPRGP-type bound-constrained CG as the candidate whose iteration count grows like
√κ rather than κ. This probe measures it on real steps of a crush.

Setup. Loads an n_v disk (λ = 0.8, μs = 0.3, seed 1, defaults) and stops at each of ``--steps``.
There it sets up the next step with :meth:`bcm.simulation.Simulation.prepare_step`
and writes the step's contact problem in the unknowns x (one per row: each contact point's normal
impulse, and each element's tangential impulse):

    min ½ xᵀ W x + qᵀ x,  W = H M⁻¹ Hᵀ,  q = H v_free + gap terms,
    r_n ≥ -c (normal rows),  |r_t| ≤ s = μ Σ_p (r_p + c) (tangential rows).

With the friction bound s held fixed (Tresca) this is a box-constrained convex QP. Its
KKT conditions are the solver's contact laws with that bound. The outer loop updates s from the
normal impulses until it stops changing, which makes the fixed point the Coulomb law.

Each box QP is solved by MPRGP (Dostál & Schöberl 2005: CG on the free set, expansion steps
along the reduced free gradient, proportioning steps that release active rows), on W scaled to a
unit diagonal (Jacobi). The MPRGP result is then handed to NNCG (the engine's solver, tol 1e-7),
whose convergence test on a plain sweep is what the engine accepts.

The probe compares the cost of that pair with NNCG from the engine's warm start, in sweep
equivalents: one W product counts as ``mv_cost`` sweeps, a measured ratio of the two times
(scipy CSR product against one Numba sweep, unpacked as in `probe_krylov.run_nlgs`, i.e. ~15 % slower
than the engine's packed sweep: the counts in sweeps are a little low). It also reports the top platen's impulse.

    python benchmarks/probe_mprgp.py [--nv 500] [--steps 300,900,1100,1160]
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from probe_krylov import free_row_velocity, loaded_states, row_system, run_nlgs  # noqa: E402



def mprgp(Amv, q, x, lo, hi, abar, tol, maxit, wnu, gamma=1.0):
    """MPRGP for min ½xᵀAx + qᵀx on lo ≤ x ≤ hi, from x (projected).

    Stops when |wnu·ν| ≤ tol, where ν is the projected gradient (free gradient + chopped gradient).
    Returns (x, products of A, iterations, |ν|).
    """
    x = np.clip(x, lo, hi)
    g = Amv(x) + q
    nmv = 1

    def split(x, g):
        free = (x > lo) & (x < hi)
        phi = np.where(free, g, 0.0)
        # a row held at lo = hi (tangent of an open side, s = 0) can move neither way
        beta = np.where(lo == hi, 0.0, np.where(x <= lo, np.minimum(g, 0.0), np.where(x >= hi, np.maximum(g, 0.0), 0.0)))
        return phi, beta

    def max_step(x, d):
        # the largest a with lo <= x - a d <= hi
        with np.errstate(divide="ignore", invalid="ignore"):
            return min(np.where(d > 0, (x - lo) / d, np.inf).min(), np.where(d < 0, (x - hi) / d, np.inf).min())

    phi, beta = split(x, g)
    p = phi.copy()
    it = 0
    nu = np.linalg.norm(wnu * (phi + beta))
    while it < maxit and nu > tol:
        it += 1
        # reduced free gradient: how far the free rows can move in one step of length abar
        pt = np.where(phi > 0, np.minimum((x - lo) / abar, phi), np.maximum((x - hi) / abar, phi))
        if beta @ beta <= gamma * gamma * (pt @ phi):
            Ap = Amv(p)
            nmv += 1
            pAp = p @ Ap
            if pAp <= 0.0:
                break
            acg = (g @ p) / pAp
            af = max_step(x, p)
            if acg <= af:  # conjugate gradient step
                x = x - acg * p
                g = g - acg * Ap
                phi, beta = split(x, g)
                p = phi - ((phi @ Ap) / pAp) * p
            else:  # expansion step
                x = x - af * p
                g = g - af * Ap
                phi, _ = split(x, g)
                x = np.clip(x - abar * phi, lo, hi)
                g = Amv(x) + q
                nmv += 1
                phi, beta = split(x, g)
                p = phi.copy()
        else:  # proportioning step: release rows whose gradient points into the box
            d = beta
            Ad = Amv(d)
            nmv += 1
            a = min((g @ d) / (d @ Ad), max_step(x, d))
            x = x - a * d
            g = g - a * Ad
            phi, beta = split(x, g)
            p = phi.copy()
        nu = np.linalg.norm(wnu * (phi + beta))
    return x, nmv, it, nu


def probe_state(sim, mv_cost, inner_tols, tol=1e-7):
    sim.prepare_step()
    r0 = sim.r[: sim.ne].copy()
    rows, H, W = row_system(sim)
    ne = sim.ne
    el = np.array([e for e, _ in rows])
    kk = np.array([k for _, k in rows])
    normal = kk < 2
    q = free_row_velocity(sim, rows, H)
    c = sim.coh[el]
    mu = sim.mu[el]
    top = sim.walls[1]
    top_rows = (sim.ea[el] == top) & normal

    def to_r(x):
        r = np.zeros((ne, 3))
        r[el, kk] = x
        return r

    def pick(r):
        return r[el, kk]

    # Jacobi scaling: y = D^½ x, Ã = D^-½ W D^-½ (unit diagonal)
    dW = W.diagonal()
    s_ = 1.0 / np.sqrt(dW)
    At = (sp.diags(s_) @ W @ sp.diags(s_)).tocsr()
    # largest eigenvalue by power iteration (Gershgorin's bound is up to ~2x high: shorter expansion steps)
    v = np.random.default_rng(0).standard_normal(At.shape[0])
    for _ in range(50):
        v = At @ v
        lam_max = np.linalg.norm(v)
        v /= lam_max
    lam_max *= 1.05
    abar = 1.9 / lam_max
    qt = s_ * q

    def tangential_bounds(x):
        # s_e = μ Σ_p (r_p + c) of the element, from the normal rows of x
        N = np.zeros(ne)
        np.add.at(N, el[normal], x[normal] + c[normal])
        sb = np.maximum(mu * N[el], 0.0)
        lo = np.where(normal, -c, -sb)
        hi = np.where(normal, np.inf, sb)
        return lo, hi

    t = time.perf_counter()
    r_nn, sw_nn = run_nlgs(sim, r0, tol, 1)
    t_nn = time.perf_counter() - t
    f_nn = pick(r_nn)[top_rows].sum()
    u_scale = np.sqrt(np.sum((dW * pick(r_nn)) ** 2))  # the Quad norm's velocity scale
    print(f"  NNCG from the warm start: {sw_nn} sweeps ({t_nn:.2f} s); {ne} elements, {len(rows)} rows, "
          f"{int(normal.sum())} normal")
    for inner in inner_tols:
        x = pick(r0)
        nmv = its = 0
        t = time.perf_counter()
        for outer in range(50):
            lo, hi = tangential_bounds(x)
            y, m, i, nu = mprgp(lambda v: At @ v, qt, x / s_, lo / s_, hi / s_, abar, inner * u_scale, 20000, 1.0 / s_)
            x_new = y * s_
            nmv += m
            its += i
            lo2, hi2 = tangential_bounds(x_new)
            change = np.abs(hi2[~normal] - hi[~normal]).max() / (np.abs(hi2[~normal]).max() + 1e-300)
            x = x_new
            if change < inner:
                break
        t_m = time.perf_counter() - t
        r_m = to_r(x)
        r_p, sw_p = run_nlgs(sim, r_m, tol, 1)
        f_p = pick(r_p)[top_rows].sum()
        cost = nmv * mv_cost + sw_p
        print(f"  MPRGP to |ν| ≤ {inner:.0e}·|u|: {outer + 1} Tresca rounds, {its} iterations, {nmv} products "
              f"({t_m:.2f} s), then NNCG {sw_p} sweeps: {cost:.0f} sweep equivalents = {cost / max(sw_nn, 1):.2f}× "
              f"NNCG; platen impulse vs NNCG {f_p / f_nn - 1:+.1e}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nv", type=int, default=500)
    ap.add_argument("--steps", default="300,900,1100,1160", help="comma-separated load steps to probe (increasing)")
    ap.add_argument("--lam", type=float, default=0.8)
    args = ap.parse_args(argv)
    steps = sorted(int(s) for s in args.steps.split(","))
    if args.nv < 2 or steps[0] < 1:
        ap.error(f"--nv must be >= 2 and every step >= 1, got {args.nv}, {steps}")
    # one W product in sweeps: time both on the first probed state
    mv_cost = None
    for target, info, stress, sim in loaded_states(args.nv, args.lam, steps):
        probe = copy.deepcopy(sim)
        if mv_cost is None:
            probe.prepare_step()
            _, _, W = row_system(probe)
            v = np.ones(W.shape[0])
            t = time.perf_counter()
            for _ in range(200):
                W @ v
            t_mv = (time.perf_counter() - t) / 200
            r0 = probe.r[: probe.ne].copy()
            t = time.perf_counter()
            _, sw = run_nlgs(probe, r0, 0.0, 0, max_sweeps=200)
            t_sw = (time.perf_counter() - t) / sw
            mv_cost = t_mv / t_sw
            print(f"n_v = {args.nv}, λ = {args.lam}: one W product {t_mv * 1e6:.0f} µs, one sweep {t_sw * 1e6:.0f} µs: "
                  f"a product counts {mv_cost:.2f} sweeps")
            probe = copy.deepcopy(sim)
        print(f"step {target + 1} (σ_F/σc = {stress:.3f}, last step {info.sweeps} sweeps, "
              f"broken {int(np.sum(~sim.bond_intact))}):")
        probe_state(probe, mv_cost, (1e-6, 1e-7, 1e-8))


if __name__ == "__main__":
    main()

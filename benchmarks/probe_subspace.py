"""Probe: projected Gauss–Seidel with subspace minimisation (PGS-SM) for the crush step.

A lead for a faster solver (issue 5), measured and not adopted; kept so that the measurement can
be rerun. NLGS converges slowly on a large bonded network because the error lives in smooth
long-wavelength modes, but the *active set* — which normal rows sit at the tensile limit
``r = -c`` and which tangential rows sit on the Coulomb bound ``±μ N`` — is found by a few sweeps.
On that set the step is linear and a sparse direct solve answers it at once (Silcowitz, Niebe &
Erleben 2010). Here:

* after 20 NNCG sweeps, the rows are classified from the iterate (free: closed normals and
  sticking tangents; fixed: open normals at ``-c``, sliding tangents frozen at ``±μ N``);
* on the free rows F the probe solves ``M (v - v_free) = G_Fᵀ x + G_Cᵀ r_C``, ``G_F v + b_F = 0``
  with the augmented-Lagrangian (method of multipliers) iteration, penalty 1/(ε W_ii), on a
  sparse Cholesky-like factorisation of ``M + G_Fᵀ ρ G_F`` (SuperLU, symmetric mode). A bonded
  network is hyperstatic, so x is not unique; the iteration leaves the self-stress of the NLGS
  iterate alone (the limit is the solution nearest to it in the W_ii-weighted norm);
* a primal–dual active-set update flips the rows that violate their law and solves again (up
  to 8 rounds), keeping the round with the smallest violation;
* one plain NLGS sweep then checks the result with the solver's own convergence norm: the step is
  converged only when that sweep's Quad norm is below the tolerance, and a solve that does not
  lower it is undone. Otherwise 20 more NNCG sweeps and another solve (the wait doubles after each
  undone solve).

``python benchmarks/probe_subspace.py [--disks 200:0.8:1 200:0:1 ...]`` crushes each disk
(n_v:λ:seed, d = 0.01 m, the default CrushParams with the post-peak cap at 2000) with NNCG and
with PGS-SM and prints σp, wall time and sweeps per step of both.

Measured (session 5, n_v = 200, one process per disk, two at a time), σp/σc against the
work-precision references (λ = 0.8 s1: 3.319, s2: 2.349; λ = 0 s1: 1.434):

* on the linear part of the loading one solve per step converges it (21–31 sweeps instead of
  ~300), but near the peak — many sides at their strength, the network close to a mechanism —
  the active-set rounds oscillate (violation 1e-5 … 1e-1 after 8 rounds), most solves are undone
  and the step falls back to sweeps;
* λ = 0.8 s1: 3.3238 (+0.14 %), 51 s against NNCG's 17 s; λ = 0 s1: 1.4119 (−1.5 %) against
  NNCG's 1.4377 (+0.26 %), 58 s against 68 s; with an earlier version (one active-set round per
  solve, no retry after an undone solve) λ = 0 s1 gave 1.4249 (−0.6 %) and λ = 0.8 s2 2.4147
  (+2.8 %, NNCG −1.3 %);
* so the hyperstatic self-stress the solver picks moves σp by up to 1.5 % on a disk where every
  NLGS variant agrees to 0.3 %: a different solver is a different load path, and "the same
  converged answer" has to be shown disk by disk, not assumed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.sparse.linalg import splu

# this repository's bcm/, whatever bcm is installed
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from bcm import simulation  # noqa: E402
from bcm.brazilian import CrushParams, crush  # noqa: E402
from bcm.simulation import apply_all  # noqa: E402
from bcm.solver import nlgs  # noqa: E402
from bcm.tessellation import generate  # noqa: E402

# Penalty of the multiplier iteration relative to W_ii: small enough that a few iterations
# converge on every mode, large enough that the factorisation stays accurate (condition ~ 1/ε).
EPSILON = 1e-7
MAX_ALM_ITERATIONS = 8
FREE, FIXED = 0, 1


@njit(cache=True)
def classify(ne, npts, r, coh, mu, state, value):
    """Active set of the current impulses: per row (e, k), FREE or FIXED with its value.

    Open normal rows (at the tensile limit, ``r + c <= 0`` to round-off) are fixed at ``-c``;
    a tangential row on the Coulomb bound is fixed at ``±μ N`` of the current normals; the
    unused normal row of a one-point element is fixed at 0. Returns the number of free rows.
    """
    nfree = 0
    for e in range(ne):
        c = coh[e]
        nn = 0.0
        for k in range(2):
            i = 3 * e + k
            if k == 1 and npts[e] == 1:
                state[i] = FIXED
                value[i] = 0.0
                continue
            rk = r[e, k]
            nn += rk + c
            if rk + c <= 1e-9 * (abs(rk) + c):
                state[i] = FIXED
                value[i] = -c
            else:
                state[i] = FREE
                value[i] = rk
                nfree += 1
        i = 3 * e + 2
        rt = r[e, 2]
        lim = mu[e] * nn
        if nn <= 0.0:
            state[i] = FIXED
            value[i] = 0.0
        elif abs(rt) >= lim - 1e-9 * (abs(rt) + lim):
            state[i] = FIXED
            value[i] = lim if rt > 0.0 else -lim
        else:
            state[i] = FREE
            value[i] = rt
            nfree += 1
    return nfree


@njit(cache=True)
def jacobian_triplets(ne, npts, ea, eb, J, rows, cols, vals):
    """COO entries of G (row 3e + k, column 3 body + dof): u_row = Σ G v. Returns the count."""
    n = 0
    for e in range(ne):
        a = ea[e]
        b = eb[e]
        for k in range(3):
            if k == 1 and npts[e] == 1:
                continue
            i = 3 * e + k
            for d in range(2):
                rows[n] = i
                cols[n] = 3 * a + d
                vals[n] = -J[e, k, d]
                n += 1
                rows[n] = i
                cols[n] = 3 * b + d
                vals[n] = J[e, k, d]
                n += 1
            rows[n] = i
            cols[n] = 3 * a + 2
            vals[n] = -J[e, k, 2]
            n += 1
            rows[n] = i
            cols[n] = 3 * b + 2
            vals[n] = J[e, k, 3]
            n += 1
    return n


@njit(cache=True)
def violations(ne, npts, coh, mu, state, value, u, wd, viol):
    """Per-row violation of the laws by a solve, in velocity units (m/s), like the Quad norm's
    W_ii Δr: a free normal row below the tensile limit by W_ii (-(r + c)); a free tangential row
    outside the cone by W_ii (|r_t| - μ N); an open row that closes by -ũ; a sliding row whose
    velocity does not oppose its impulse by r_t u_t / |r_t|. Returns the sum of squares."""
    tot = 0.0
    for e in range(ne):
        c = coh[e]
        nn = 0.0
        for k in range(2):
            i = 3 * e + k
            viol[i] = 0.0
            if k == 1 and npts[e] == 1:
                continue
            if state[i] == FREE:
                viol[i] = max(-(value[i] + c), 0.0) * wd[i]
            else:
                viol[i] = max(-u[i], 0.0)
            nn += value[i] + c
        i = 3 * e + 2
        lim = mu[e] * max(nn, 0.0)
        if state[i] == FREE:
            viol[i] = max(abs(value[i]) - lim, 0.0) * wd[i]
        elif value[i] != 0.0 and lim > 0.0:
            viol[i] = max(u[i] if value[i] > 0.0 else -u[i], 0.0)
        else:
            viol[i] = 0.0
        for k in range(3):
            tot += viol[3 * e + k] ** 2
    return tot


@njit(cache=True)
def update_active_set(ne, npts, coh, mu, state, value, viol, thr):
    """Primal–dual active-set update: flip the rows whose violation exceeds ``thr``.

    A free normal row below the tensile limit becomes open (at ``-c``); an open row that closes
    becomes free; a free tangential row outside the cone becomes sliding; a sliding row whose
    velocity does not oppose its impulse becomes free. Sliding values are re-frozen at ±μ N of
    the new normals. Returns the number of rows changed.
    """
    changed = 0
    for e in range(ne):
        c = coh[e]
        nn = 0.0
        for k in range(2):
            i = 3 * e + k
            if k == 1 and npts[e] == 1:
                continue
            if viol[i] > thr:
                changed += 1
                if state[i] == FREE:
                    state[i] = FIXED
                    value[i] = -c
                else:
                    state[i] = FREE
            nn += value[i] + c
        i = 3 * e + 2
        lim = mu[e] * max(nn, 0.0)
        sgn = 1.0 if value[i] > 0.0 else (-1.0 if value[i] < 0.0 else 0.0)
        if viol[i] > thr:
            changed += 1
            if state[i] == FREE:
                state[i] = FIXED
                value[i] = sgn * lim
            else:
                state[i] = FREE
        elif state[i] == FIXED:
            value[i] = sgn * lim
    return changed


def solve(ne, npts, ea, eb, J, W, gv, coh, mu, r, vfree, inv_m, tol, max_rounds=8):
    """Subspace solves with active-set updates, in place on ``r`` (ne, 3).

    Returns (free rows, rounds, rows changed by the last round, smallest violation merit).
    ``vfree`` (nb, 3) are the free velocities, ``inv_m`` (nb, 3) the inverse masses (0 for
    imposed degrees of freedom). ``tol``: the solver's tolerance; the multiplier iteration
    stops once the RMS constraint velocity on the free rows, relative to the RMS of W_ii x_i,
    is below tol/100, and the rounds once the violations' merit (same units) is below 0.3 tol.
    The caller rebuilds the body velocities from ``r``.
    """
    nrow = 3 * ne
    nb = vfree.shape[0]
    state = np.empty(nrow, dtype=np.int64)
    value = np.empty(nrow)
    classify(ne, npts, r, coh, mu, state, value)
    cap = 12 * nrow
    rows = np.empty(cap, dtype=np.int64)
    cols = np.empty(cap, dtype=np.int64)
    vals = np.empty(cap)
    n = jacobian_triplets(ne, npts, ea, eb, J, rows, cols, vals)
    G = sp.csr_matrix((vals[:n], (rows[:n], cols[:n])), shape=(nrow, 3 * nb))
    im = inv_m.ravel()
    dof = im > 0.0
    Gv = G[:, dof]
    gap = np.zeros(nrow)
    gap[0::3] = gv[:ne, 0]
    gap[1::3] = gv[:ne, 1]
    b_all = G[:, ~dof] @ vfree.ravel()[~dof] + gap
    wd_all = W[:ne].reshape(ne, 9)[:, [0, 4, 8]].ravel()
    m = 1.0 / im[dof]
    mv = m * vfree.ravel()[dof]
    res = np.inf
    changed = 0
    rounds = 0
    nfree = 0
    viol = np.empty(nrow)
    best_merit = np.inf
    best = value.copy()
    for rounds in range(1, max_rounds + 1):
        free = state == FREE
        nfree = int(free.sum())
        if nfree == 0:
            break
        GF = Gv[free]
        wdiag = wd_all[free]
        rho = 1.0 / (EPSILON * wdiag)
        bF = b_all[free]
        K = sp.diags(m) + (GF.T @ sp.diags(rho) @ GF)
        # K is SPD: no pivoting, symmetric ordering (40x less fill than SuperLU's defaults here)
        lu = splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
        base = mv + Gv[~free].T @ value[~free]
        x = value[free]
        for _ in range(MAX_ALM_ITERATIONS):
            v = lu.solve(base + GF.T @ (x - rho * bF))
            uF = GF @ v + bF
            x = x - rho * uF
            scale = np.sqrt(np.sum((wdiag * x) ** 2)) + 1e-300
            res = float(np.sqrt(np.sum(uF * uF)) / scale)
            if res <= 1e-2 * tol:
                break
        value[free] = x
        u = Gv @ v + b_all
        wr = np.sqrt(np.sum((wd_all * value) ** 2)) + 1e-300
        merit = np.sqrt(violations(ne, npts, coh, mu, state, value, u, wd_all, viol)) / wr
        if merit < best_merit:
            best_merit = merit
            best = value.copy()
        if merit <= 0.3 * tol:
            break
        # flip the clear violations first: rows above a tenth of the largest (PDAS oscillates
        # when every row with a round-off violation flips at once) and above the tolerance's share
        thr = max(0.1 * viol.max(), 0.3 * tol * wr / np.sqrt(nrow))
        changed = update_active_set(ne, npts, coh, mu, state, value, viol, thr)
        if changed == 0:
            break
    value = best
    r[:ne] = value.reshape(ne, 3)
    return nfree, rounds, changed, best_merit


SUBSPACE_FIRST_SWEEPS = 20  # NNCG sweeps before the first solve of a step
SUBSPACE_BETWEEN_SWEEPS = 20  # NNCG sweeps between solves (doubles after an undone solve)
SUBSPACE_MAX_SOLVES = 30  # solves per step at most, then sweeps only


def pgs_sm(ne, order, ea, eb, npts, J, W, Wi, gv, coh, mu, r, vel, inv_m, tol, max_sweeps, check_every, bound,
           vscale, relax, accel=0):
    """Drop-in for :func:`bcm.solver.nlgs` (same arguments and returns): NNCG sweeps alternating
    with subspace solves. The free velocities are recovered from ``vel`` (which includes the warm
    start's impulses) by taking the impulses back out."""
    vfree = vel.copy()
    apply_all(ne, ea, eb, J, -r[:ne], vfree, inv_m)

    def sweeps(n, every, acc):
        return nlgs(ne, order, ea, eb, npts, J, W, Wi, gv, coh, mu, r, vel, inv_m, tol, n, every, bound, vscale,
                    relax, acc)

    sw, Q, err, conv, bad = sweeps(min(SUBSPACE_FIRST_SWEEPS, max_sweeps), check_every, 1)
    total = sw
    solves = 0
    wait = SUBSPACE_BETWEEN_SWEEPS
    while not conv and bad < 0 and total < max_sweeps:
        n = max_sweeps
        if solves < SUBSPACE_MAX_SOLVES:
            r_keep = r[:ne].copy()
            vel_keep = vel.copy()
            q_keep = Q
            solve(ne, npts, ea, eb, J, W, gv, coh, mu, r, vfree, inv_m, tol)
            solves += 1
            STATS["solves"] += 1
            vel[:] = vfree
            apply_all(ne, ea, eb, J, r, vel, inv_m)
            sw, Q, err, conv, bad = sweeps(1, 1, 0)
            total += sw
            if not Q < q_keep:  # the solve did not help: undo it, wait longer before the next
                r[:ne] = r_keep
                vel[:] = vel_keep
                Q, err, conv, bad = q_keep, q_keep, False, -1
                STATS["undone"] += 1
                wait *= 2
                n = wait
            elif conv or bad >= 0 or total >= max_sweeps:
                break
            else:
                n = SUBSPACE_BETWEEN_SWEEPS
        sw, Q, err, conv, bad = sweeps(min(n, max_sweeps - total), check_every, 1)
        total += sw
    return total, Q, err, conv, bad


STATS = dict(solves=0, undone=0)


def run(nv, lam, seed, method):
    tess = generate(0.01, n_v=nv, lam=lam, seed=seed)
    simulation.nlgs = pgs_sm if method == "pgs-sm" else nlgs
    STATS.update(solves=0, undone=0)
    t0 = time.perf_counter()
    try:
        res = crush(tess, CrushParams(accel="nncg", post_peak_sweeps=2000))
    finally:
        simulation.nlgs = nlgs
    s = res.summary
    return dict(sigma=s["sigma_p_over_sigma_c"], wall=time.perf_counter() - t0, steps=s["n_steps"],
                sweeps=s["total_sweeps"] / s["n_steps"], nonconv=s["nonconverged_steps_to_peak"], **STATS)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--disks", nargs="+", default=["200:0.8:1", "200:0:1"], help="n_v:lambda:seed (default %(default)s)")
    a = ap.parse_args(argv)
    crush(generate(0.01, n_v=10, lam=0.8, seed=1), CrushParams(max_steps=3))  # compile outside the timings
    print("| disk | NNCG σp/σc | PGS-SM σp/σc | difference | NNCG wall (s) | PGS-SM wall (s) | sweeps/step NNCG → PGS-SM | solves (undone) |")
    print("|---|---|---|---|---|---|---|---|")
    for spec in a.disks:
        nv, lam, seed = spec.split(":")
        base = run(int(nv), float(lam), int(seed), "nncg")
        ss = run(int(nv), float(lam), int(seed), "pgs-sm")
        print(f"| n_v {nv}, λ {lam}, s{seed} | {base['sigma']:.4f} | {ss['sigma']:.4f} | "
              f"{100 * (ss['sigma'] / base['sigma'] - 1):+.2f} % | {base['wall']:.1f} | {ss['wall']:.1f} | "
              f"{base['sweeps']:.0f} → {ss['sweeps']:.0f} | {ss['solves']} ({ss['undone']}) |", flush=True)


if __name__ == "__main__":
    main()

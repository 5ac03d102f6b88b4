"""Nonlinear Gauss–Seidel (NLGS) for the Moreau–Jean contact-dynamics step.

Unknowns are impulses over one step h (N·s/m). For each element the local
problem is ``u = q + W r`` with ``q`` the relative velocity due to
everything else, ``W`` the 3×3 local Delassus matrix, and the laws:

* normal rows (per point p): ``r_p + c >= 0``, ``ũ_p >= 0``,
  ``(r_p + c) ũ_p = 0`` with ``ũ_p = u_p + max(g_p, 0)/(θ h)`` and the
  cohesive impulse ``c = f_c h`` (0 once a bond is broken) — Signorini with
  the cone shifted by the cohesion;
* tangential row: ``|r_t| <= μ N`` with ``N = Σ_p (r_p + c)`` (the side's
  total normal impulse plus ``npts·c``, i.e. the paper's μs(f1n+f2n+2fc));
  ``u_t = 0`` while strictly inside, ``r_t u_t <= 0`` on the boundary.

The local problem is solved exactly by enumerating its cases (each point
closed/open × stick/slide±) and taking the first consistent one, in a fixed
order. Contacts are updated in a fixed order, so results are deterministic.

Convergence norm. After sweep k the "Quad" quantity of LMGC90 is
``Q_k = sqrt(Σ (W_ii Δr_i)²) / sqrt(Σ (W_ii r_i)²)`` (RMS velocity change
caused by the sweep relative to the RMS velocity scale of the impulses; the
denominator is floored by ``vscale`` per row so an unloaded system converges).
A small Q_k does not bound the error when Gauss–Seidel converges slowly. With
``norm="bound"`` (default) the solver estimates the contraction rate
``ρ = (Q_k / Q_{k-m})^{1/m}`` over the last ``m = check_every`` sweeps and
stops when ``Q_k / (1 - ρ) <= tol`` — for a linearly converging iteration
that is an upper estimate of the remaining distance to the fixed point, in
the same relative units. With ``norm="quad"`` it stops when ``Q_k <= tol``
(LMGC90's test, checked every ``check_every`` sweeps).
"""

from __future__ import annotations

import numpy as np
from numba import njit

EPS_REL = 1e-10
ROUNDOFF = 1e-13  # Q below this is round-off: the iterate is a fixed point


@njit(cache=True)
def _solve3(A, b):
    """Cramer's rule for 3×3; returns (ok, x)."""
    d = (
        A[0, 0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
        - A[0, 1] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
        + A[0, 2] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0])
    )
    x = np.zeros(3)
    scale = abs(A[0, 0] * A[1, 1] * A[2, 2]) + abs(A[0, 1] * A[1, 2] * A[2, 0]) + abs(A[0, 2] * A[1, 0] * A[2, 1])
    if d == 0.0 or abs(d) < 1e-14 * scale:
        return False, x
    x[0] = (
        b[0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
        - A[0, 1] * (b[1] * A[2, 2] - A[1, 2] * b[2])
        + A[0, 2] * (b[1] * A[2, 1] - A[1, 1] * b[2])
    ) / d
    x[1] = (
        A[0, 0] * (b[1] * A[2, 2] - A[1, 2] * b[2])
        - b[0] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
        + A[0, 2] * (A[1, 0] * b[2] - b[1] * A[2, 0])
    ) / d
    x[2] = (
        A[0, 0] * (A[1, 1] * b[2] - b[1] * A[2, 1])
        - A[0, 1] * (A[1, 0] * b[2] - b[1] * A[2, 0])
        + b[0] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0])
    ) / d
    return True, x


@njit(cache=True)
def local_point(qn, qt, wnn, wnt, wtt, c, mu):
    """Exact 2×2 Signorini–Coulomb solve with cohesion shift c. Returns (r_n, r_t)."""
    scale_u = abs(qn) + abs(qt) + 1e-300
    tol_u = EPS_REL * scale_u
    # open: the point separates (or stays apart) with the normal impulse at -c
    if qn - wnn * c >= -tol_u:
        return -c, 0.0
    det = wnn * wtt - wnt * wnt
    if det > 0.0:
        rn = -(wtt * qn - wnt * qt) / det
        rt = -(wnn * qt - wnt * qn) / det
        nn = rn + c
        if nn >= -EPS_REL * (abs(rn) + c) and abs(rt) <= mu * nn + EPS_REL * (abs(rt) + mu * abs(nn)):
            return rn, rt
    for sgn in (1.0, -1.0):
        den = wnn + sgn * mu * wnt
        if den <= 0.0:
            continue
        rn = -(qn + sgn * mu * c * wnt) / den
        nn = rn + c
        if nn < -EPS_REL * (abs(rn) + c):
            continue
        rt = sgn * mu * nn
        ut = qt + wnt * rn + wtt * rt
        if sgn * ut <= tol_u:
            return rn, rt
    # No consistent case within round-off (near-degenerate W): project the stick solution.
    rn = max(-qn / wnn, -c) if wnn > 0.0 else -c
    lim = mu * (rn + c)
    rt = -qt / wtt if wtt > 0.0 else 0.0
    return rn, min(max(rt, -lim), lim)


@njit(cache=True)
def local_side(q, W, c, mu, r):
    """Exact solve for a two-point side with one shared tangential unknown.

    ``q`` (3,) includes the gap terms on the normal rows. Writes the result
    into ``r``. Cases are tried in the order: both points closed, point 2
    open, point 1 open, both open; for each, stick then slide±.
    """
    scale_u = abs(q[0]) + abs(q[1]) + abs(q[2]) + 1e-300
    tol_u = EPS_REL * scale_u
    A = np.empty((3, 3))
    b = np.empty(3)
    for ns in range(4):
        open0 = ns == 2 or ns == 3
        open1 = ns == 1 or ns == 3
        for ts in range(3):
            for p in range(2):
                isopen = open0 if p == 0 else open1
                if isopen:
                    A[p, 0] = 1.0 if p == 0 else 0.0
                    A[p, 1] = 1.0 if p == 1 else 0.0
                    A[p, 2] = 0.0
                    b[p] = -c
                else:
                    A[p, 0] = W[p, 0]
                    A[p, 1] = W[p, 1]
                    A[p, 2] = W[p, 2]
                    b[p] = -q[p]
            if ts == 0:
                A[2, 0] = W[2, 0]
                A[2, 1] = W[2, 1]
                A[2, 2] = W[2, 2]
                b[2] = -q[2]
            else:
                sg = 1.0 if ts == 1 else -1.0
                A[2, 0] = -sg * mu
                A[2, 1] = -sg * mu
                A[2, 2] = 1.0
                b[2] = 2.0 * sg * mu * c
            ok, x = _solve3(A, b)
            if not ok:
                continue
            u0 = q[0] + W[0, 0] * x[0] + W[0, 1] * x[1] + W[0, 2] * x[2]
            u1 = q[1] + W[1, 0] * x[0] + W[1, 1] * x[1] + W[1, 2] * x[2]
            ut = q[2] + W[2, 0] * x[0] + W[2, 1] * x[1] + W[2, 2] * x[2]
            tol_r = EPS_REL * (abs(x[0]) + abs(x[1]) + c + 1e-300)
            if open0:
                if u0 < -tol_u:
                    continue
            elif x[0] + c < -tol_r:
                continue
            if open1:
                if u1 < -tol_u:
                    continue
            elif x[1] + c < -tol_r:
                continue
            nn = x[0] + x[1] + 2.0 * c
            if ts == 0:
                if abs(x[2]) > mu * nn + EPS_REL * (abs(x[2]) + mu * abs(nn)) + tol_r * mu:
                    continue
            else:
                sg = 1.0 if ts == 1 else -1.0
                if nn < -tol_r or sg * ut > tol_u:
                    continue
            r[0] = x[0]
            r[1] = x[1]
            r[2] = x[2]
            return True
    # Near-degenerate W (a side of vanishing length): fall back to the two
    # points solved one after the other with the shared friction budget.
    for p in range(2):
        qq = q[p] + W[p, 1 - p] * r[1 - p] + W[p, 2] * r[2]
        r[p] = max(-qq / W[p, p], -c) if W[p, p] > 0.0 else -c
    lim = mu * (r[0] + r[1] + 2.0 * c)
    rt = -(q[2] + W[2, 0] * r[0] + W[2, 1] * r[1]) / W[2, 2] if W[2, 2] > 0.0 else 0.0
    r[2] = min(max(rt, -lim), lim)
    return False


@njit(cache=True)
def _rel_vel(J, e, k, vel, a, b):
    return (
        J[e, k, 0] * (vel[b, 0] - vel[a, 0])
        + J[e, k, 1] * (vel[b, 1] - vel[a, 1])
        + J[e, k, 3] * vel[b, 2]
        - J[e, k, 2] * vel[a, 2]
    )


@njit(cache=True)
def apply_impulse(J, e, a, b, dr0, dr1, dr2, vel, inv_m):
    """Add the velocity change of impulse increments (dr0, dr1, dr2) of element e."""
    fx = J[e, 0, 0] * dr0 + J[e, 1, 0] * dr1 + J[e, 2, 0] * dr2
    fy = J[e, 0, 1] * dr0 + J[e, 1, 1] * dr1 + J[e, 2, 1] * dr2
    ma = J[e, 0, 2] * dr0 + J[e, 1, 2] * dr1 + J[e, 2, 2] * dr2
    mb = J[e, 0, 3] * dr0 + J[e, 1, 3] * dr1 + J[e, 2, 3] * dr2
    vel[a, 0] -= inv_m[a, 0] * fx
    vel[a, 1] -= inv_m[a, 1] * fy
    vel[a, 2] -= inv_m[a, 2] * ma
    vel[b, 0] += inv_m[b, 0] * fx
    vel[b, 1] += inv_m[b, 1] * fy
    vel[b, 2] += inv_m[b, 2] * mb


@njit(cache=True)
def nlgs(ne, order, ea, eb, npts, J, W, gv, coh, mu, r, vel, inv_m, tol, max_sweeps, check_every, bound, vscale):
    """Run NLGS sweeps in place on ``r`` and ``vel`` (``vel`` must already
    include the warm-start impulses ``r``).

    Returns (sweeps, Q, error_estimate, converged, bad_element) where
    bad_element >= 0 names the first element whose impulse became non-finite.
    """
    q = np.empty(3)
    w = np.empty((3, 3))
    rr = np.empty(3)
    hist = np.full(check_every + 1, np.inf)
    Q = np.inf
    err = np.inf
    nrows = 0
    for e in range(ne):
        nrows += 1 + npts[e]
    floor2 = vscale * vscale * nrows
    for sweep in range(1, max_sweeps + 1):
        dv2 = 0.0
        wr2 = 0.0
        for oi in range(ne):
            e = order[oi]
            a = ea[e]
            b = eb[e]
            if npts[e] == 1:
                un = _rel_vel(J, e, 0, vel, a, b)
                ut = _rel_vel(J, e, 2, vel, a, b)
                r0 = r[e, 0]
                r2 = r[e, 2]
                qn = un - W[e, 0, 0] * r0 - W[e, 0, 2] * r2 + gv[e, 0]
                qt = ut - W[e, 2, 0] * r0 - W[e, 2, 2] * r2
                n0, n2 = local_point(qn, qt, W[e, 0, 0], W[e, 0, 2], W[e, 2, 2], coh[e], mu[e])
                d0 = n0 - r0
                d2 = n2 - r2
                r[e, 0] = n0
                r[e, 2] = n2
                apply_impulse(J, e, a, b, d0, 0.0, d2, vel, inv_m)
                dv2 += (W[e, 0, 0] * d0) ** 2 + (W[e, 2, 2] * d2) ** 2
                wr2 += (W[e, 0, 0] * n0) ** 2 + (W[e, 2, 2] * n2) ** 2
            else:
                for k in range(3):
                    q[k] = _rel_vel(J, e, k, vel, a, b)
                    for m in range(3):
                        w[k, m] = W[e, k, m]
                for k in range(3):
                    q[k] -= w[k, 0] * r[e, 0] + w[k, 1] * r[e, 1] + w[k, 2] * r[e, 2]
                q[0] += gv[e, 0]
                q[1] += gv[e, 1]
                for k in range(3):
                    rr[k] = r[e, k]
                local_side(q, w, coh[e], mu[e], rr)
                d0 = rr[0] - r[e, 0]
                d1 = rr[1] - r[e, 1]
                d2 = rr[2] - r[e, 2]
                r[e, 0] = rr[0]
                r[e, 1] = rr[1]
                r[e, 2] = rr[2]
                apply_impulse(J, e, a, b, d0, d1, d2, vel, inv_m)
                dv2 += (w[0, 0] * d0) ** 2 + (w[1, 1] * d1) ** 2 + (w[2, 2] * d2) ** 2
                wr2 += (w[0, 0] * rr[0]) ** 2 + (w[1, 1] * rr[1]) ** 2 + (w[2, 2] * rr[2]) ** 2
        if not np.isfinite(dv2):
            for e in range(ne):
                for k in range(3):
                    if not np.isfinite(r[e, k]):
                        return sweep, np.nan, np.nan, False, e
            return sweep, np.nan, np.nan, False, 0
        Q = np.sqrt(dv2 / max(wr2, floor2)) if dv2 > 0.0 else 0.0
        for k in range(check_every):
            hist[k] = hist[k + 1]
        hist[check_every] = Q
        if Q <= ROUNDOFF:
            # the sweep changed nothing above round-off: a fixed point
            return sweep, Q, Q, True, -1
        if sweep % check_every != 0 and sweep != max_sweeps:
            continue
        if bound:
            if hist[0] < np.inf and hist[0] > 0.0:
                rho = (Q / hist[0]) ** (1.0 / check_every)
                err = Q / (1.0 - rho) if rho < 1.0 else np.inf
            else:
                err = np.inf
        else:
            err = Q
        if err <= tol:
            return sweep, Q, err, True, -1
    return max_sweeps, Q, err, False, -1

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
``norm="bound"`` the solver estimates the contraction rate
``ρ = (Q̂_new / Q̂_old)^{1/m}`` from the maxima Q̂ of Q over the last two
windows of ``m = check_every`` sweeps and stops when ``Q̂_new / (1 - ρ) <= tol`` — for a linearly converging iteration
that is an upper estimate of the remaining distance to the fixed point, in
the same relative units. With ``norm="quad"`` (the default) it stops when ``Q_k <= tol``
(LMGC90's test, checked every ``check_every`` sweeps). On the bonded disks
"bound" is 5–15× more expensive for the same σp (its rate estimate is
pessimistic on the non-monotone sweeps of a hyperstatic network); the
accuracy of the default is measured against the limit-analysis bound and
under refinement (docs/accuracy.md).
"""

from __future__ import annotations

import numpy as np
from numba import njit

EPS_REL = 1e-10
ROUNDOFF = 1e-13  # Q below this is round-off: the iterate is a fixed point
# NNCG extrapolates after every NNCG_PERIOD-th sweep. Measured on single steps of the
# n_v = 200 and 500 crushes (tol 1e-7, 16 states from the linear phase to the peak): period 2
# needs 1.3-2.4x fewer sweeps than 10 (the convergence-check window it used to share) and
# is never worse than 1 or 3; period 1 (the textbook NNCG) is up to 1.7x worse near the peak.
NNCG_PERIOD = 2


@njit(cache=True)
def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20)


@njit(cache=True)
def _solve3(a00, a01, a02, a10, a11, a12, a20, a21, a22, b0, b1, b2):
    """Cramer's rule for a 3×3 system (no allocation); returns (ok, x0, x1, x2)."""
    d = _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22)
    scale = abs(a00 * a11 * a22) + abs(a01 * a12 * a20) + abs(a02 * a10 * a21)
    if d == 0.0 or abs(d) < 1e-14 * scale:
        return False, 0.0, 0.0, 0.0
    x0 = _det3(b0, a01, a02, b1, a11, a12, b2, a21, a22) / d
    x1 = _det3(a00, b0, a02, a10, b1, a12, a20, b2, a22) / d
    x2 = _det3(a00, a01, b0, a10, a11, b1, a20, a21, b2) / d
    return True, x0, x1, x2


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
def _side_case(k, q0, q1, q2, w00, w01, w02, w11, w12, w22, c, mu, tol_u):
    """Case ``k`` = 3 * ns + ts of the two-point side problem: ns = 0 both points closed,
    1 point 2 open, 2 point 1 open, 3 both open; ts = 0 stick, 1 slide +, 2 slide −.
    Returns (consistent, r0, r1, r2)."""
    ns = k // 3
    ts = k - 3 * ns
    open0 = ns == 2 or ns == 3
    open1 = ns == 1 or ns == 3
    if open0:
        a00, a01, a02, b0 = 1.0, 0.0, 0.0, -c
    else:
        a00, a01, a02, b0 = w00, w01, w02, -q0
    if open1:
        a10, a11, a12, b1 = 0.0, 1.0, 0.0, -c
    else:
        a10, a11, a12, b1 = w01, w11, w12, -q1
    sg = 0.0 if ts == 0 else (1.0 if ts == 1 else -1.0)
    if ts == 0:
        a20, a21, a22, b2 = w02, w12, w22, -q2
    else:
        a20, a21, a22, b2 = -sg * mu, -sg * mu, 1.0, 2.0 * sg * mu * c
    ok, x0, x1, x2 = _solve3(a00, a01, a02, a10, a11, a12, a20, a21, a22, b0, b1, b2)
    if not ok:
        return False, x0, x1, x2
    tol_r = EPS_REL * (abs(x0) + abs(x1) + c + 1e-300)
    if open0:
        if q0 + w00 * x0 + w01 * x1 + w02 * x2 < -tol_u:
            return False, x0, x1, x2
    elif x0 + c < -tol_r:
        return False, x0, x1, x2
    if open1:
        if q1 + w01 * x0 + w11 * x1 + w12 * x2 < -tol_u:
            return False, x0, x1, x2
    elif x1 + c < -tol_r:
        return False, x0, x1, x2
    nn = x0 + x1 + 2.0 * c
    if ts == 0:
        if abs(x2) > mu * nn + EPS_REL * (abs(x2) + mu * abs(nn)) + tol_r * mu:
            return False, x0, x1, x2
    else:
        ut = q2 + w02 * x0 + w12 * x1 + w22 * x2
        if nn < -tol_r or sg * ut > tol_u:
            return False, x0, x1, x2
    return True, x0, x1, x2


@njit(cache=True)
def local_side(q0, q1, q2, w00, w01, w02, w11, w12, w22, c, mu, r0, r1, r2, hint=-1):
    """Exact solve for a two-point side with one shared tangential unknown.

    ``q`` includes the gap terms on the normal rows; ``r`` is the current
    iterate (used only by the degenerate fallback). Cases (``_side_case``) are
    tried in the order: both points closed, point 2 open, point 1 open, both
    open; for each, stick then slide±. ``hint`` (0–11, -1 none) is tried first:
    the case this side's last enumerated solve found, which near a peak (a third of
    the sides at a tensile or friction limit) saves most of the enumeration.
    The case's solution is the same arithmetic either way; only where two cases
    are consistent within round-off can the hint pick the later one. Returns
    (case found or -1, r0, r1, r2).
    """
    tol_u = EPS_REL * (abs(q0) + abs(q1) + abs(q2) + 1e-300)
    if hint >= 0:
        ok, x0, x1, x2 = _side_case(hint, q0, q1, q2, w00, w01, w02, w11, w12, w22, c, mu, tol_u)
        if ok:
            return hint, x0, x1, x2
    for k in range(12):
        if k == hint:
            continue
        ok, x0, x1, x2 = _side_case(k, q0, q1, q2, w00, w01, w02, w11, w12, w22, c, mu, tol_u)
        if ok:
            return k, x0, x1, x2
    # Near-degenerate W (a side of vanishing length): the two points one
    # after the other, then the shared friction budget.
    x0 = max(-(q0 + w01 * r1 + w02 * r2) / w00, -c) if w00 > 0.0 else -c
    x1 = max(-(q1 + w01 * x0 + w12 * r2) / w11, -c) if w11 > 0.0 else -c
    lim = mu * (x0 + x1 + 2.0 * c)
    x2 = -(q2 + w02 * x0 + w12 * x1) / w22 if w22 > 0.0 else 0.0
    return -1, x0, x1, min(max(x2, -lim), lim)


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
def _sweep(ne, order, ea, eb, npts, J, W, Wi, gv, coh, mu, r, bod, relax, measure, hint):
    """One NLGS sweep in place; returns (Σ (W_ii Δr_i)², Σ (W_ii r_i)²), or (0, 0)
    without ``measure`` (the sweeps between convergence checks skip the sums).

    ``order``: the elements' sweep order, or None to sweep them in storage order.
    ``bod`` (nb, 8): per body, its velocity (vx, vy, ω) in columns 0-2 and the
    diagonal of its (effective) inverse mass in columns 3-5, so that one update
    reads and writes each of its two bodies in one cache line; each body's
    velocity is loaded once and reused for the impulse's velocity change.
    ``hint`` (ne,): per two-point side, the case of its last enumerated local
    solve (-1: none yet), tried first by ``local_side`` and updated here."""
    dv2 = 0.0
    wr2 = 0.0
    for oi in range(ne):
        # order None (the packed arrays, swept in storage order) is a separate compiled
        # specialisation: without the indirect index the sweep is ~1.14x faster per update
        if order is None:
            e = oi
        else:
            e = order[oi]
        a = ea[e]
        b = eb[e]
        vax = bod[a, 0]
        vay = bod[a, 1]
        vaw = bod[a, 2]
        vbw = bod[b, 2]
        dx = bod[b, 0] - vax
        dy = bod[b, 1] - vay
        if npts[e] == 1:
            un = J[e, 0, 0] * dx + J[e, 0, 1] * dy + J[e, 0, 3] * vbw - J[e, 0, 2] * vaw
            ut = J[e, 2, 0] * dx + J[e, 2, 1] * dy + J[e, 2, 3] * vbw - J[e, 2, 2] * vaw
            r0 = r[e, 0]
            r2 = r[e, 2]
            # fast path, as for a side: the point stays closed and sticking, r = r - W⁻¹ ũ
            # with the packed 2×2 inverse (no division, W not read)
            ok = False
            if Wi[e, 6] > 0.0:
                u0 = un + gv[e, 0]
                n0 = r0 - (Wi[e, 0] * u0 + Wi[e, 1] * ut)
                n2 = r2 - (Wi[e, 1] * u0 + Wi[e, 2] * ut)
                ok = n0 + coh[e] > 0.0 and abs(n2) < mu[e] * (n0 + coh[e])
            if not ok:
                qn = un - W[e, 0, 0] * r0 - W[e, 0, 2] * r2 + gv[e, 0]
                qt = ut - W[e, 2, 0] * r0 - W[e, 2, 2] * r2
                n0, n2 = local_point(qn, qt, W[e, 0, 0], W[e, 0, 2], W[e, 2, 2], coh[e], mu[e])
            if relax != 1.0:
                n0 = max(r0 + relax * (n0 - r0), -coh[e])
                lim = mu[e] * (n0 + coh[e])
                n2 = min(max(r2 + relax * (n2 - r2), -lim), lim)
            d0 = n0 - r0
            d1 = 0.0
            d2 = n2 - r2
            r[e, 0] = n0
            r[e, 2] = n2
            if measure:
                dv2 += (Wi[e, 7] * d0) ** 2 + (Wi[e, 9] * d2) ** 2
                wr2 += (Wi[e, 7] * n0) ** 2 + (Wi[e, 9] * n2) ** 2
            # the velocity change of (d0, 0, d2): row 1 of J is not read
            fx = J[e, 0, 0] * d0 + J[e, 2, 0] * d2
            fy = J[e, 0, 1] * d0 + J[e, 2, 1] * d2
            ma = J[e, 0, 2] * d0 + J[e, 2, 2] * d2
            mb = J[e, 0, 3] * d0 + J[e, 2, 3] * d2
        else:
            r0 = r[e, 0]
            r1 = r[e, 1]
            r2 = r[e, 2]
            c = coh[e]
            u0 = J[e, 0, 0] * dx + J[e, 0, 1] * dy + J[e, 0, 3] * vbw - J[e, 0, 2] * vaw + gv[e, 0]
            u1 = J[e, 1, 0] * dx + J[e, 1, 1] * dy + J[e, 1, 3] * vbw - J[e, 1, 2] * vaw + gv[e, 1]
            u2 = J[e, 2, 0] * dx + J[e, 2, 1] * dy + J[e, 2, 3] * vbw - J[e, 2, 2] * vaw
            # fast path: the side stays closed and sticking, r = r - W⁻¹ ũ
            # (W itself is only read when the side changes state)
            ok = False
            if Wi[e, 6] > 0.0:
                n0 = r0 - (Wi[e, 0] * u0 + Wi[e, 1] * u1 + Wi[e, 2] * u2)
                n1 = r1 - (Wi[e, 1] * u0 + Wi[e, 3] * u1 + Wi[e, 4] * u2)
                n2 = r2 - (Wi[e, 2] * u0 + Wi[e, 4] * u1 + Wi[e, 5] * u2)
                ok = n0 + c > 0.0 and n1 + c > 0.0 and abs(n2) < mu[e] * (n0 + n1 + 2.0 * c)
            if not ok:
                w00 = W[e, 0, 0]
                w01 = W[e, 0, 1]
                w02 = W[e, 0, 2]
                w11 = W[e, 1, 1]
                w12 = W[e, 1, 2]
                w22 = W[e, 2, 2]
                q0 = u0 - w00 * r0 - w01 * r1 - w02 * r2
                q1 = u1 - w01 * r0 - w11 * r1 - w12 * r2
                q2 = u2 - w02 * r0 - w12 * r1 - w22 * r2
                k, n0, n1, n2 = local_side(q0, q1, q2, w00, w01, w02, w11, w12, w22, c, mu[e], r0, r1, r2, hint[e])
                if k >= 0:
                    hint[e] = k
            if relax != 1.0:
                n0 = max(r0 + relax * (n0 - r0), -c)
                n1 = max(r1 + relax * (n1 - r1), -c)
                lim = mu[e] * (n0 + n1 + 2.0 * c)
                n2 = min(max(r2 + relax * (n2 - r2), -lim), lim)
            d0 = n0 - r0
            d1 = n1 - r1
            d2 = n2 - r2
            r[e, 0] = n0
            r[e, 1] = n1
            r[e, 2] = n2
            if measure:
                g0 = Wi[e, 7]
                g1 = Wi[e, 8]
                g2 = Wi[e, 9]
                dv2 += (g0 * d0) ** 2 + (g1 * d1) ** 2 + (g2 * d2) ** 2
                wr2 += (g0 * n0) ** 2 + (g1 * n1) ** 2 + (g2 * n2) ** 2
            # the impulse increment's velocity change (apply_impulse, on the loaded velocities)
            fx = J[e, 0, 0] * d0 + J[e, 1, 0] * d1 + J[e, 2, 0] * d2
            fy = J[e, 0, 1] * d0 + J[e, 1, 1] * d1 + J[e, 2, 1] * d2
            ma = J[e, 0, 2] * d0 + J[e, 1, 2] * d1 + J[e, 2, 2] * d2
            mb = J[e, 0, 3] * d0 + J[e, 1, 3] * d1 + J[e, 2, 3] * d2
        bod[a, 0] = vax - bod[a, 3] * fx
        bod[a, 1] = vay - bod[a, 4] * fy
        bod[a, 2] = vaw - bod[a, 5] * ma
        bod[b, 0] += bod[b, 3] * fx
        bod[b, 1] += bod[b, 4] * fy
        bod[b, 2] = vbw + bod[b, 5] * mb
    return dv2, wr2


@njit(cache=True)
def pack_bodies(vel, inv_m):
    """The (nb, 8) body array the sweeps work on (:func:`_sweep`): velocity (vx, vy, ω) in
    columns 0-2, the diagonal of the (effective) inverse mass in columns 3-5."""
    nb = vel.shape[0]
    bod = np.zeros((nb, 8))
    for b in range(nb):
        for d in range(3):
            bod[b, d] = vel[b, d]
            bod[b, 3 + d] = inv_m[b, d]
    return bod


@njit(cache=True)
def nlgs(ne, order, ea, eb, npts, J, W, Wi, gv, coh, mu, r, vel, inv_m, tol, max_sweeps, check_every, bound, vscale, relax, accel=0):
    """Run NLGS sweeps in place on ``r`` and ``vel`` (``vel`` must already
    include the warm-start impulses ``r``).

    ``Wi`` (ne, 10): the packed inverse and diagonal of each two-point W (from
    :func:`side_inverse`) for the common case of a closed, sticking side;
    ``relax`` is the over-relaxation factor ω (1 = plain NLGS): each local
    solution is applied as r + ω (r_loc - r), projected back onto the
    admissible set (shifted cone).

    ``accel = 1`` wraps the sweeps in the nonsmooth nonlinear conjugate
    gradient (NNCG) of Silcowitz, Niebe & Erleben (2010): after every
    ``NNCG_PERIOD``-th sweep, with g_k the change made by that sweep,
    r ← r + β p, p ← g_k + β p, β = |g_k|²/|g_{k-1}|² (W-diagonal weights;
    restart p = g_k when β > 1). The convergence test is
    made on the plain sweep's change, before any extrapolation, so a
    converged r is always the projected output of a sweep; so is the r
    returned at the sweep cap, where no extrapolation follows the last sweep
    (an extrapolated iterate can sit outside the cone by 1e-5 of the largest
    normal impulse near a peak).

    Each two-point side remembers, over this call's sweeps, which case of the
    exact local solve it was last in, and tries that case first (``local_side``):
    near a peak a third of the sides sit at a tensile or friction limit and miss
    the closed-sticking fast path, and the full 12-case enumeration was then
    about half of the sweep's time (docs/performance.md, "The kernel").

    Returns (sweeps, Q, error_estimate, converged, bad_element) where
    bad_element >= 0 names the first element whose impulse became non-finite.
    """
    # the sweeps work on one (nb, 8) array of velocity and inverse mass per body (see _sweep)
    bod = pack_bodies(vel, inv_m)
    out = _nlgs(ne, order, ea, eb, npts, J, W, Wi, gv, coh, mu, r, bod, tol, max_sweeps, check_every, bound, vscale, relax, accel)
    for b in range(vel.shape[0]):
        for d in range(3):
            vel[b, d] = bod[b, d]
    return out


@njit(cache=True)
def _nlgs(ne, order, ea, eb, npts, J, W, Wi, gv, coh, mu, r, bod, tol, max_sweeps, check_every, bound, vscale, relax, accel):
    """The sweeps of :func:`nlgs`, on the packed body array ``bod``."""
    # Q of the last 2m sweeps (m = check_every): the rate is estimated from
    # the envelopes (maxima) of the two halves, robust to non-monotone sweeps.
    m2 = 2 * check_every
    hist = np.full(m2, np.inf)
    Q = np.inf
    err = np.inf
    nrows = 0
    for e in range(ne):
        nrows += 1 + npts[e]
    floor2 = vscale * vscale * nrows
    na = ne if accel else 0
    nba = bod.shape[0] if accel else 0
    r_before = np.empty((na, 3))
    p = np.zeros((na, 3))
    vel_before = np.empty((nba, 3))
    vp = np.zeros((nba, 3))
    g2_prev = 0.0
    hint = np.full(ne, -1, dtype=np.int64)  # local-solve case per side, kept over this call's sweeps
    for sweep in range(1, max_sweeps + 1):
        # Only the sweeps that end a window of check_every are measured, and with NNCG
        # every NNCG_PERIOD-th ("bound" needs the change of every sweep for its rate estimate).
        check = sweep % check_every == 0 or sweep == max_sweeps
        # never after the last sweep: what is returned is then a sweep's projected output
        extrap = accel and sweep % NNCG_PERIOD == 0 and sweep < max_sweeps
        if extrap:
            r_before[:ne] = r[:ne]
            vel_before[:] = bod[:, :3]
        dv2, wr2 = _sweep(ne, order, ea, eb, npts, J, W, Wi, gv, coh, mu, r, bod, relax, check or bound or extrap, hint)
        if check or bound:
            if not np.isfinite(dv2):
                for e in range(ne):
                    for k in range(3):
                        if not np.isfinite(r[e, k]):
                            return sweep, np.nan, np.nan, False, e
                return sweep, np.nan, np.nan, False, 0
            Q = np.sqrt(dv2 / max(wr2, floor2)) if dv2 > 0.0 else 0.0
            hist[(sweep - 1) % m2] = Q
            if Q <= ROUNDOFF:
                # the sweep changed nothing above round-off: a fixed point
                return sweep, Q, Q, True, -1
            if check:
                if bound:
                    if sweep >= m2:
                        old_max = 0.0
                        new_max = 0.0
                        for j in range(check_every):
                            old_max = max(old_max, hist[(sweep + j) % m2])
                            new_max = max(new_max, hist[(sweep + check_every + j) % m2])
                        rho = (new_max / old_max) ** (1.0 / check_every) if old_max > 0.0 else 1.0
                        err = new_max / (1.0 - rho) if rho < 1.0 else np.inf
                    else:
                        err = np.inf
                else:
                    err = Q
                if err <= tol:
                    return sweep, Q, err, True, -1
        if extrap:
            g2_prev = _nncg_step(ne, nba, r, r_before, p, bod, vel_before, vp, dv2, g2_prev)
    return max_sweeps, Q, err, False, -1


@njit(cache=True)
def _nncg_step(ne, nb, r, r_before, p, vel, vel_before, vp, g2, g2_prev):
    """NNCG update after a sweep whose change is r - r_before (weighted norm² g2).

    The velocity change of the direction p, M⁻¹ H p, is kept per body in
    ``vp``: the sweep's own velocity change vel - vel_before is M⁻¹ H g, so
    the extrapolation costs O(bodies), with no contact-by-contact products.
    """
    beta = g2 / g2_prev if g2_prev > 0.0 else 2.0
    if beta > 1.0:  # restart: steepest (plain sweep) direction
        beta = 0.0
    for e in range(ne):
        for k in range(3):
            g = r[e, k] - r_before[e, k]
            pk = beta * p[e, k]
            r[e, k] += pk
            p[e, k] = g + pk
    for b in range(nb):
        for k in range(3):
            dv = beta * vp[b, k]
            vp[b, k] = vel[b, k] - vel_before[b, k] + dv
            vel[b, k] += dv
    return g2


@njit(cache=True)
def interleaved_order(ne, ea, eb, nb, order):
    """Contact order in which consecutive updates share no body.

    Greedy colouring: each element takes the smallest colour not yet used at
    either of its bodies; elements are then visited colour by colour (stable
    within a colour). Independent consecutive updates let the CPU overlap
    them instead of waiting on the previous update's body velocities.
    Deterministic. Walls count as bodies like any other, so the contacts of
    one platen spread over many colours (the last colour collects overflow).
    """
    maxc = 64
    used = np.zeros((nb, maxc), dtype=np.bool_)
    color = np.empty(ne, dtype=np.int64)
    ncol = 0
    for e in range(ne):
        a = ea[e]
        b = eb[e]
        c = 0
        while c < maxc - 1 and (used[a, c] or used[b, c]):
            c += 1
        color[e] = c
        used[a, c] = True
        used[b, c] = True
        if c + 1 > ncol:
            ncol = c + 1
    count = np.zeros(ncol + 1, dtype=np.int64)
    for e in range(ne):
        count[color[e] + 1] += 1
    for c in range(ncol):
        count[c + 1] += count[c]
    for e in range(ne):
        order[count[color[e]]] = e
        count[color[e]] += 1
    return ncol


@njit(cache=True)
def side_inverse(ne, npts, W, Wi):
    """Packed symmetric inverse of each two-point W and its diagonal:
    (i00, i01, i02, i11, i12, i22, ok, w00, w11, w22); for a one-point element
    the inverse of its 2×2 (normal, tangential) block, (i_nn, i_nt, i_tt, -, -, -, ok,
    w_nn, 0, w_tt).

    ok = 1 when W is well conditioned enough for the closed-and-sticking fast
    path; otherwise the exact case enumeration is always used.
    """
    for e in range(ne):
        Wi[e, 6] = 0.0
        if npts[e] == 1:
            # one-point element: rows 0 (normal) and 2 (tangential) of W
            wnn, wnt, wtt = W[e, 0, 0], W[e, 0, 2], W[e, 2, 2]
            Wi[e, 7] = wnn
            Wi[e, 8] = 0.0
            Wi[e, 9] = wtt
            det = wnn * wtt - wnt * wnt
            if det > 1e-12 * wnn * wtt:
                Wi[e, 0] = wtt / det
                Wi[e, 1] = -wnt / det
                Wi[e, 2] = wnn / det
                Wi[e, 6] = 1.0
            continue
        if npts[e] != 2:
            continue
        a00, a01, a02 = W[e, 0, 0], W[e, 0, 1], W[e, 0, 2]
        Wi[e, 7] = a00
        Wi[e, 8] = W[e, 1, 1]
        Wi[e, 9] = W[e, 2, 2]
        a11, a12, a22 = W[e, 1, 1], W[e, 1, 2], W[e, 2, 2]
        c00 = a11 * a22 - a12 * a12
        c01 = a02 * a12 - a01 * a22
        c02 = a01 * a12 - a02 * a11
        det = a00 * c00 + a01 * c01 + a02 * c02
        if not det > 1e-12 * a00 * a11 * a22:
            continue
        Wi[e, 0] = c00 / det
        Wi[e, 1] = c01 / det
        Wi[e, 2] = c02 / det
        Wi[e, 3] = (a00 * a22 - a02 * a02) / det
        Wi[e, 4] = (a02 * a01 - a00 * a12) / det
        Wi[e, 5] = (a00 * a11 - a01 * a01) / det
        Wi[e, 6] = 1.0

"""Rigid-block limit analysis of a bonded-cell disk between platens: an upper bound on σp.

The linear program (Livesley's formulation) maximises the platen force over all statically
admissible force states: every cell is in equilibrium and every interface force satisfies its
yield conditions. Any quasi-static contact-dynamics state is one of them, so the platen force of a
converged CD crush never exceeds the LP's optimum: σp ≤ σ_LP = F_LP / d. (In plasticity's terms
each admissible state is a lower bound on the collapse load, the static theorem, and the LP's
optimum, the largest of them, is that collapse load; against the CD peak it is an upper bound.)
Solved with HiGHS, interior point with crossover by default: on a bounded n_v = 1000 disk ~8-10x
faster than the dual simplex, ~4 s against ~36 s, same optimum; an unbounded LP takes as long
either way (docs/performance.md#the-lp-method).

maximise F subject to
* equilibrium of each cell (Σ f_x = Σ f_y = 0, Σ moments about the centroid = 0);
* each bonded side: two normal forces n1, n2 >= -f_c (f_c = σc L/2) at its end
  points and one tangential force t at its midpoint with
  |t| <= μs (n1 + n2 + 2 f_c) — the same side law as the engine;
* each platen contact point (cell vertices lying on a platen): n >= 0,
  |t| <= μ_platen n;
* the top platen's total normal force equals F.

With associated (cone-shaped) yield conditions the LP's optimum is the exact rigid-plastic
collapse load; the CD model's non-associated friction and brittle bond loss can only lower the
peak, so σp ≤ σ_LP. At high μs the LP is often unbounded (frictional struts can carry any load);
that is reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import coo_matrix


@dataclass
class LimitResult:
    status: str  # "bounded" | "unbounded" | "infeasible" | "error"
    force: float  # N/m, limit platen force (nan unless bounded)
    sigma: float  # Pa, force / d (the σ_F measure of the crush)
    sigma_over_sigma_c: float
    n_variables: int
    n_constraints: int
    message: str


def platen_points(tess, tol_rel: float = 1e-9):
    """Cell vertices touching the top and bottom platens: (cell, x, y, side) with side +1 top, -1 bottom."""
    ytop = tess.boundary[:, 1].max()
    ybot = tess.boundary[:, 1].min()
    d = float(tess.params["d"])
    out = []
    for c in range(tess.n_cells):
        for x, y in tess.cell_vertices(c):
            if abs(y - ytop) <= tol_rel * d:
                out.append((c, x, y, 1))
            elif abs(y - ybot) <= tol_rel * d:
                out.append((c, x, y, -1))
    return out


LP_METHODS = ("highs-ipm", "highs-ds", "highs")


def limit_load(tess, sigma_c: float, mu_s: float, platen_friction: float, intact=None,
               method: str = "highs-ipm") -> LimitResult:
    """Limit platen force of ``tess``: the largest over the statically admissible force states, an
    upper bound on the platen force of any quasi-static crush of it (module docstring).

    ``method``: the HiGHS algorithm (one of ``LP_METHODS``; ``"highs-ds"`` is the
    dual simplex, ``"highs"`` lets HiGHS choose; on these disks it takes as long as the dual simplex).

    ``intact`` (bool per side, default all True): a side whose bond is broken
    stays in the LP as what it is in the engine — a cohesionless unilateral
    Coulomb interface (f_c = 0, friction μs) — not removed.
    """
    if method not in LP_METHODS:
        raise ValueError(f"method: {method!r} is not one of {', '.join(LP_METHODS)}")
    sides = tess.sides
    nb = len(sides.cell_i)
    bonded = np.ones(nb, dtype=bool) if intact is None else np.asarray(intact, dtype=bool)
    cen = tess.centroids()
    d = float(tess.params["d"])
    rows, cols, vals = [], [], []

    def add_force(cell, var, fx, fy, px, py):
        # unit variable `var` exerts force (fx, fy) at (px, py) on `cell`
        rx, ry = px - cen[cell, 0], py - cen[cell, 1]
        for k, v in ((0, fx), (1, fy), (2, rx * fy - ry * fx)):
            if v != 0.0:
                rows.append(3 * cell + k)
                cols.append(var)
                vals.append(v)

    nvar = 0
    lb, ub = [], []
    a_ub_rows, a_ub_cols, a_ub_vals, b_ub = [], [], [], []
    nineq = 0
    for s in range(nb):
        a, b = int(sides.cell_i[s]), int(sides.cell_j[s])
        p0, p1 = sides.p0[s], sides.p1[s]
        tv = p1 - p0
        L = float(np.hypot(*tv))
        n = np.array([tv[1], -tv[0]]) / L  # a's outward normal, from a to b
        t = np.array([-n[1], n[0]])
        m = 0.5 * (p0 + p1)
        fc = 0.5 * sigma_c * L if bonded[s] else 0.0
        v1, v2, vt = nvar, nvar + 1, nvar + 2
        nvar += 3
        for var, p, dvec in ((v1, p0, n), (v2, p1, n), (vt, m, t)):
            add_force(b, var, dvec[0], dvec[1], p[0], p[1])
            add_force(a, var, -dvec[0], -dvec[1], p[0], p[1])
        lb += [-fc, -fc, None]
        ub += [None, None, None]
        for sg in (1.0, -1.0):  # sg*t - mu (n1 + n2) <= 2 mu fc
            a_ub_rows += [nineq] * 3
            a_ub_cols += [vt, v1, v2]
            a_ub_vals += [sg, -mu_s, -mu_s]
            b_ub.append(2.0 * mu_s * fc)
            nineq += 1
    top_vars = []
    for cell, x, y, side in platen_points(tess):
        nv, tvv = nvar, nvar + 1
        nvar += 2
        nrm = np.array([0.0, -1.0 if side > 0 else 1.0])
        tan = np.array([-nrm[1], nrm[0]])
        add_force(cell, nv, nrm[0], nrm[1], x, y)
        add_force(cell, tvv, tan[0], tan[1], x, y)
        lb += [0.0, None]
        ub += [None, None]
        for sg in (1.0, -1.0):
            a_ub_rows += [nineq, nineq]
            a_ub_cols += [tvv, nv]
            a_ub_vals += [sg, -platen_friction]
            b_ub.append(0.0)
            nineq += 1
        if side > 0:
            top_vars.append(nv)
    fvar = nvar
    nvar += 1
    lb.append(0.0)
    ub.append(None)
    neq = 3 * tess.n_cells
    # top platen total normal force equals F
    for v in top_vars:
        rows.append(neq)
        cols.append(v)
        vals.append(1.0)
    rows.append(neq)
    cols.append(fvar)
    vals.append(-1.0)
    neq += 1
    A_eq = coo_matrix((vals, (rows, cols)), shape=(neq, nvar)).tocsr()
    A_ub = coo_matrix((a_ub_vals, (a_ub_rows, a_ub_cols)), shape=(nineq, nvar)).tocsr()
    cost = np.zeros(nvar)
    cost[fvar] = -1.0
    res = linprog(cost, A_ub=A_ub, b_ub=np.asarray(b_ub), A_eq=A_eq, b_eq=np.zeros(neq), bounds=list(zip(lb, ub)), method=method)
    status = {0: "bounded", 2: "infeasible", 3: "unbounded"}.get(res.status, "error")
    force = float(res.x[fvar]) if res.status == 0 else float("nan")
    return LimitResult(status, force, force / d, force / d / sigma_c, nvar, neq + nineq, str(res.message))

"""Moreau–Jean time stepping of a compiled scene.

One step of length h with the θ-method (θ = 0.5 by default):

1. predicted configuration ``q_m = q + (1-θ) h v`` — contacts are detected
   and their geometry (points, normals, gaps) evaluated there (as in LMGC90);
2. free velocity ``v_free = v + h M⁻¹ F_ext`` (no gravity term when there is
   none); imposed degrees of freedom take their imposed velocity; a
   degree of freedom tied to a driver by a spring of stiffness k is treated
   implicitly: its effective mass is ``m + k θ² h²``;
3. NLGS for the end-of-step velocity ``v = v_free + M⁻¹ H r`` with warm
   start (bonds from their own history, other contacts matched by key);
4. bonds whose side is at a threshold *and* actually opens or slides faster
   than ``break_velocity`` lose their cohesion (irreversibly);
5. ``q ← q + h ((1-θ) v_old + θ v)``.

Bond laws (``Material.bond_law``). Every law shifts the Coulomb cone by the
cohesion: a bonded point's normal impulse is bounded below by ``-f_c h`` with
f_c = σc L/2 per point (Sec. II: "the tensile threshold is given by f_c = σc L/2"),
and loss of cohesion is irreversible. A point is *at the tensile threshold* when
its normal impulse sits at ``-f_c h`` (:func:`at_tension_limit`, the one test the
breaking rules and the network snapshots share).

* ``side-plastic``: a side is one element, its two normal impulses and one shared
  tangential impulse bounded by ``μs (f1n + f2n + 2 f_c) h`` ("a side-side contact
  may lose its cohesion only when the total tangential force ... reaches the
  sliding threshold μs(f1n + f2n + 2fc)"). A side at a threshold keeps its
  cohesion, and so holds its threshold force, until it moves: a point at the
  tensile threshold opens faster than ``break_velocity``, or a side at the shear
  threshold slides faster than it (Sec. V: "the force at such a critical contact
  cannot exceed its tensile threshold"; it "will generally not open unless
  collectively with other contacts").
* ``side-brittle``: the same side element; a side loses its cohesion at the end
  of any step whose converged solution has one of its points at the tensile
  threshold ("a side-side contact can lose its cohesion for normal force
  f_n = -σc L/2 reached at any of the two contact points"), or its tangential
  impulse on the shear threshold. At μs = 0 the shear threshold is zero and holds
  at every step, so there only a slide (tangential speed above
  ``break_velocity``) breaks a side on shear.
* ``point``: LMGC90's IQS_MOHR_DS_CLB, the paper's code: each end point of a
  side is its own cohesive contact with its own tangential impulse and shifted
  cone ``|f_t,p| <= μs (f_n,p + f_c)``; a point whose step ends open (at the
  tensile threshold) or sliding (on its cone and moving tangentially faster than
  ``break_velocity``) loses its cohesion, the other point keeps its own. The
  slide needs the motion because the two points of a side share one tangential
  direction: rigid motion gives them the same tangential velocity, and how a
  sticking side's tangential force is split between them is indeterminate. A broken point stays in the solve as a frictional unilateral point while
  its side's other point holds; once both have broken, the cells meet through
  ordinary detected contacts.
* ``lmgc90``: the point law's units and cones, with LMGC90's status rule for
  IQS_MOHR_DS_CLB as its source reads (src/Core/kernel/mod_nlgs.f90, LMGC90 3.0.0):
  every bond point is cohesive from the first step (``prep_nlgs``: status Mstck
  at Nstep 1, lines 1544–1552) and keeps its cohesion only while its end-of-step
  local status is stick (``solve_nlgs``, lines 4311–4316); ``noctc`` or a slide
  status takes it for good (:func:`lmgc90_status`). The status comes from the
  point's shifted free velocities alone (``mu_SC_std_solver_``, lines
  5309–5382): no slip is needed to slide, a stick prediction outside the cone
  suffices, and at the tensile threshold with no opening velocity (the tie at
  -f_c) an exact zero ``vvlocfreen`` reads noctc, so the point loses (in floating
  point that tie, like one on the cone's edge, is decided by round-off). The
  statuses are those of one more NLGS sweep after convergence, which also
  updates the impulses, as LMGC90's ``solve_nlgs(i_post)``
  (:func:`lmgc90_post_sweep`). Stray vertex contacts of the first step, which
  LMGC90 also makes cohesive, stay frictional, as the peer driver sets them
  (docs/peers.md).
* ``point-plastic``: the point law's units and cones, with the plastic rule for
  tension: a point at the tensile threshold keeps its cohesion, and holds its
  threshold force, until it opens faster than ``break_velocity`` (as a
  ``side-plastic`` side does). Under the rigid cells of the model the laws that
  break at the threshold (``side-brittle``, ``point``) give a σp that falls as the
  load step is refined (docs/model.md, "Bond laws and the load step").

A side whose cohesion is gone interacts from the next step on through ordinary
detected contacts (unilateral, Coulomb friction μs).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from . import contacts as ct
from .solver import _rel_vel, _sweep, apply_impulse, interleaved_order, nlgs, pack_bodies, side_inverse


class SimulationError(RuntimeError):
    """Raised on non-finite state or (in strict mode) a non-converged step."""


@njit(cache=True)
def free_velocity(vel, inv_m0, imposed, v_imposed, f_ext, has_force, h, theta, t, sp_body, sp_dof, sp_k, sp_x0, sp_v, pos, ang, out_v, out_inv_m):
    nb = vel.shape[0]
    for b in range(nb):
        for d in range(3):
            out_inv_m[b, d] = inv_m0[b, d]
            if imposed[b, d]:
                out_v[b, d] = v_imposed[b, d]
            elif has_force:
                out_v[b, d] = vel[b, d] + h * inv_m0[b, d] * f_ext[b, d]
            else:
                out_v[b, d] = vel[b, d]
    for s in range(sp_body.shape[0]):
        b = sp_body[s]
        d = sp_dof[s]
        m = 1.0 / inv_m0[b, d]
        k = sp_k[s]
        q = pos[b, d] if d < 2 else ang[b]
        xd = sp_x0[s] + sp_v[s] * (t + theta * h)
        meff = m + k * theta * theta * h * h
        mom = m * vel[b, d] + h * f_ext[b, d] + h * k * (xd - q - theta * (1.0 - theta) * h * vel[b, d])
        out_v[b, d] = mom / meff
        out_inv_m[b, d] = 1.0 / meff


CRITICAL_REL = 1e-9  # a normal impulse within this relative distance of -f_c h is at the threshold


@njit(cache=True)
def at_tension_limit(r, c):
    """True when normal impulse ``r`` sits at the tensile limit ``-c`` (c > 0: cohesive)."""
    return c > 0.0 and r + c <= CRITICAL_REL * (abs(r) + c)


@njit(cache=True)
def at_shear_limit(rt, lim):
    """True when tangential impulse ``rt`` sits on the friction bound ``lim`` (>= 0)."""
    return abs(rt) >= lim - CRITICAL_REL * (abs(rt) + abs(lim))


@njit(cache=True)
def normal_budget(r, e, npts, c):
    """The element's normal impulse plus its cohesion, npts (r_n + c) summed: what μs
    multiplies in its shear bound."""
    return r[e, 0] + c if npts[e] == 1 else r[e, 0] + r[e, 1] + 2.0 * c


@njit(cache=True)
def critical_flags(ne, npts, r, coh, mu, out_tension, out_shear):
    """Per element, whether a cohesive point sits at the tensile threshold and whether the
    tangential impulse sits on the shear bound: the tests the breaking rules apply."""
    for e in range(ne):
        c = coh[e]
        t = False
        for p in range(npts[e]):
            t = t or at_tension_limit(r[e, p], c)
        out_tension[e] = t
        out_shear[e] = c > 0.0 and at_shear_limit(r[e, 2], mu[e] * normal_budget(r, e, npts, c))


@njit(cache=True)
def gap_terms(ne, npts, gap, coh, gap_tol, h, theta, gv):
    """Velocity allowance max(g - gap_tol, 0)/(θ h) of each normal row.

    Cohesive rows (coh > 0) get none: they are glued, and the tiny separations that
    integration drift gives them are not compatible with rigid motion — in a
    hyperstatic network such requests have no solution and NLGS creeps
    along a self-stress forever. For the same reason a gap below
    ``gap_tol`` counts as closed.
    """
    for e in range(ne):
        for p in range(2):
            g = gap[e, p] if (p < npts[e] and coh[e] == 0.0) else 0.0
            gv[e, p] = max(g - gap_tol, 0.0) / (theta * h)


@njit(cache=True)
def apply_all(ne, ea, eb, J, r, vel, inv_m):
    for e in range(ne):
        apply_impulse(J, e, ea[e], eb[e], r[e, 0], r[e, 1], r[e, 2], vel, inv_m)


LAW_PLASTIC, LAW_BRITTLE, LAW_POINT, LAW_POINT_PLASTIC, LAW_LMGC90 = 0, 1, 2, 3, 4
BREAK_TENSION, BREAK_SHEAR, BREAK_IMPOSED = 1, 2, 3  # bond_break_mode (0: intact)
LAW_CODES = {"side-plastic": LAW_PLASTIC, "side-brittle": LAW_BRITTLE, "point": LAW_POINT,
             "point-plastic": LAW_POINT_PLASTIC, "lmgc90": LAW_LMGC90}
POINT_UNIT_LAWS = (LAW_POINT, LAW_POINT_PLASTIC, LAW_LMGC90)  # a side is two one-point bond units
STATUS_STICK, STATUS_NOCTC, STATUS_SLIDE = 0, 1, 2  # lmgc90_status


@njit(cache=True)
def lmgc90_status(qn, qt, wnn, wnt, wtt, c, mu):
    """LMGC90's local status of a cohesive point: STATUS_NOCTC, STATUS_SLIDE or STATUS_STICK
    (``mu_SC_std_solver_``, mod_nlgs.f90: noctc at line 5329, slides at 5352 and 5361, stick
    at 5370).

    ``qn``, ``qt``: the point's free velocities (m/s, normal positive opening), u - W r;
    ``wnn``, ``wnt``, ``wtt``: its Delassus block; ``c``: its cohesive impulse f_c h; ``mu``:
    the cone's slope. LMGC90 works on the shifted unknown r_n + c, whose free velocities are
    f = q - c W e_n (``vvlocfreen``, ``vvlocfreet``: ``covfreen = -c WWnn``, ``covfreet =
    -c Wtn``, lines 1580-1581). No contact when ``fn >= 0``; otherwise the stick prediction
    -W⁻¹ f (scaled by det W > 0) slides when it lies outside the cone, on either side, and
    sticks inside it and on its edge. The comparisons are LMGC90's, without tolerance: at the
    tensile threshold with no opening velocity (the tie at -f_c) an exact zero reads noctc and
    the point loses its cohesion, a stick prediction exactly on the cone's edge sticks, and
    otherwise a tie goes the way the iterate's last digits put it. A point that sits on its
    cone while nothing slides is such a tie: its stick prediction is the cone's edge to within
    the solver's convergence, and which side of the edge it ends on is decided there, in
    LMGC90 as here (docs/peers.md, "The two-cell rungs").
    """
    fn = qn - wnn * c
    ft = qt - wnt * c
    if fn >= 0.0:
        return STATUS_NOCTC
    dft = -(wnn * ft - wnt * fn)
    dfn = -(-wnt * ft + wtt * fn)
    if dft + mu * dfn < 0.0 or dft - mu * dfn > 0.0:
        return STATUS_SLIDE
    return STATUS_STICK


@njit(cache=True)
def lmgc90_post_sweep(ne, order, ea, eb, npts, J, W, Wi, gv, coh, mu, r, vel, inv_m, relax, bond_of, out_bond, out_mode):
    """LMGC90's closing sweep of a step (``solve_nlgs(i_post)``, after convergence) under
    ``bond_law: lmgc90``: one more NLGS sweep over the elements in ``order``, updating ``r`` and
    ``vel`` in place, in which each cohesive bond point takes the status of its local solve
    (:func:`lmgc90_status`, from its free velocities at its turn in the sweep; its new impulse is
    bcm's local solve's, :func:`bcm.solver.local_point`, which LMGC90 takes from the same solve
    as the status: the two differ only on a tie within 1e-10). The points whose
    status is not stick lose their cohesion: mode 1 (tension) for noctc, 2 (shear) for a slide.
    The bond elements are one-point units (rows 0 normal, 2 tangential). The sweep is not counted
    in the step's ``sweeps``, as LMGC90 does not count its post pass. Returns how many."""
    nb = vel.shape[0]
    bod = pack_bodies(vel, inv_m)
    one = np.empty(1, dtype=np.int64)
    hint = np.full(ne, -1, dtype=np.int64)
    nbrk = 0
    for oi in range(ne):
        e = order[oi]
        i = bond_of[e]
        c = coh[e]
        if i >= 0 and c > 0.0:
            a = ea[e]
            b = eb[e]
            dx = bod[b, 0] - bod[a, 0]
            dy = bod[b, 1] - bod[a, 1]
            un = J[e, 0, 0] * dx + J[e, 0, 1] * dy + J[e, 0, 3] * bod[b, 2] - J[e, 0, 2] * bod[a, 2]
            ut = J[e, 2, 0] * dx + J[e, 2, 1] * dy + J[e, 2, 3] * bod[b, 2] - J[e, 2, 2] * bod[a, 2]
            wnn = W[e, 0, 0]
            wnt = W[e, 0, 2]
            wtt = W[e, 2, 2]
            qn = un + gv[e, 0] - wnn * r[e, 0] - wnt * r[e, 2]
            qt = ut - wnt * r[e, 0] - wtt * r[e, 2]
            status = lmgc90_status(qn, qt, wnn, wnt, wtt, c, mu[e])
            if status != STATUS_STICK:
                out_bond[nbrk] = i
                out_mode[nbrk] = BREAK_TENSION if status == STATUS_NOCTC else BREAK_SHEAR
                nbrk += 1
        one[0] = e
        _sweep(1, one, ea, eb, npts, J, W, Wi, gv, coh, mu, r, bod, relax, False, hint)
    for b in range(nb):
        for d in range(3):
            vel[b, d] = bod[b, d]
    return nbrk


@njit(cache=True)
def detect_breaks(ne, ea, eb, npts, J, r, coh, mu, bond_of, vel, vbreak, law, out_bond, out_mode):
    """Bond units that lose their cohesion this step, by the bond law ``law``
    (module docstring); mode 1 tension, 2 shear. Returns how many."""
    nbrk = 0
    holds = law == LAW_PLASTIC or law == LAW_POINT_PLASTIC  # a critical point holds until it opens
    for e in range(ne):
        i = bond_of[e]
        c = coh[e]
        if i < 0 or c <= 0.0:
            continue
        a = ea[e]
        b = eb[e]
        mode = 0
        for p in range(npts[e]):
            if at_tension_limit(r[e, p], c) and (not holds or _rel_vel(J, e, p, vel, a, b) > vbreak):
                mode = 1
        if mode == 0 and at_shear_limit(r[e, 2], mu[e] * normal_budget(r, e, npts, c)):
            # side-brittle: reaching the side's bound breaks it, except at mu = 0, where the bound
            # is zero and always reached. Elsewhere the point must slide: the plastic law's rule,
            # and the point law's, whose two points of a side have the same tangential row, so
            # how the side's tangential impulse is split between them (and which point sits on
            # its cone while the side sticks) is the solver's choice, not the model's
            if (law == LAW_BRITTLE and mu[e] > 0.0) or abs(_rel_vel(J, e, 2, vel, a, b)) > vbreak:
                mode = 2
        if mode > 0:
            out_bond[nbrk] = i
            out_mode[nbrk] = mode
            nbrk += 1
    return nbrk


@dataclass
class StepInfo:
    """Per-step solver record."""

    step: int
    sweeps: int
    last_change: float  # Quad norm of the last sweep's change (what the tolerance is tested on; not a residual)
    error_estimate: float  # Q/(1-ρ) (norm="bound") or Q (norm="quad")
    converged: bool
    n_elements: int
    n_broken_now: int
    wall_time: float


# The compiled scene, as :meth:`bcm.scenes.Scene.compile` hands it over: name -> what it holds
# (SI units; nb bodies = polygons then walls, nbond bond units, nside bonded sides).
SCENE_FIELDS = {
    # bodies
    "pos": "(nb, 2) centroid position, m",
    "ang": "(nb,) rotation from the reference orientation, rad (counter-clockwise)",
    "vel": "(nb, 3) velocity (vx, vy m/s; omega rad/s)",
    "inv_m0": "(nb, 3) inverse mass and inverse moment of inertia per unit depth (0: not free)",
    "mass": "(nb,) mass per unit depth, kg/m",
    "imposed": "(nb, 3) bool: velocity imposed on this degree of freedom",
    "v_imposed": "(nb, 3) the imposed velocities",
    "f_ext": "(nb, 3) external force and torque per unit depth, N/m and N",
    "lverts": "(total vertices, 2) polygon vertices about their centroid, m (CCW)",
    "vstart": "(nb + 1,) CSR start of each body's vertices in lverts (walls: none)",
    "radius": "(nb,) bounding radius about the centroid, m (walls 0)",
    "polys": "(npoly,) body indices of the polygons",
    "walls": "(nwall,) body indices of the walls",
    "is_wall": "(nb,) bool",
    "wall_normal": "(nb, 2) a wall's unit normal (into the half-plane the polygons are in)",
    "wall_mu": "(nb,) a wall's friction coefficient",
    "size": "median polygon size, m (sets the automatic alert distance)",
    # material and bonds
    "mu_s": "friction of bonded and broken sides",
    "sigma_c": "tensile strength of a side, Pa",
    "bond_law": "one of bcm.scenes.BOND_LAWS",
    "n_bonds": "number of bond units (sides; under a point law two per side)",
    "n_sides": "number of bonded sides",
    "bond_npts": "(nbond,) contact points of a unit: 2 (a side) or 1 (a point)",
    "bond_side": "(nbond,) the side a unit belongs to",
    "bond_a": "(nbond,) first body", "bond_b": "(nbond,) second body",
    "bond_la": "(nbond, 2, 2) the unit's two points in body a's frame, m",
    "bond_lb": "(nbond, 2, 2) the same points in body b's frame, m",
    "bond_ln": "(nbond, 2) the side's unit normal at rest, from a into b",
    "bond_length": "(nbond,) side length L, m",
    "bond_fc": "(nbond,) tensile threshold per point f_c = σc L / 2, N/m",
    # detection
    "adj_start": "(nb + 1,) CSR start of each body's bonded neighbours",
    "adj_body": "(2 nside,) bonded neighbour", "adj_bond": "(2 nside,) the side bonding them",
    "always_detect": "bool: polygon-polygon detection from the first step",
    # loading springs (one row per spring-driven degree of freedom)
    "sp_body": "(nsp,) body", "sp_dof": "(nsp,) degree of freedom (0 x, 1 y, 2 rotation)",
    "sp_k": "(nsp,) stiffness per unit depth, N/m²", "sp_x0": "(nsp,) driver position at t = 0",
    "sp_v": "(nsp,) driver velocity",
}


class Simulation:
    """A compiled scene advanced by Moreau–Jean steps.

    Built by :meth:`bcm.scenes.Scene.compile`; holds plain NumPy arrays
    (structure of arrays) that the Numba kernels update in place: the scene's
    (:data:`SCENE_FIELDS`), the bond state (``bond_intact``, ``side_intact``,
    ``bond_break_step``, ``bond_break_mode``, warm-start ``bond_r``/``bond_dr``) and the
    last step's contact elements (``ne`` rows of ``ea``, ``eb``, ``npts``, ``J``, ``r``,
    ``coh_impulse`` (f_c h of a bonded point, 0 for others, N·s/m), ``mu``, ``gap``,
    ``pts``, ``key``, ``bond_of``) at its predicted configuration ``pos_m``, ``ang_m``.
    ``s``: the resolved solver settings, read-only.
    """

    def __init__(self, arrays: dict, settings):
        missing = sorted(set(SCENE_FIELDS) - set(arrays))
        unknown = sorted(set(arrays) - set(SCENE_FIELDS))
        if missing or unknown:
            raise TypeError(f"compiled scene: missing fields {missing}, unknown fields {unknown} (SCENE_FIELDS)")
        self.s = settings
        for name in SCENE_FIELDS:
            setattr(self, name, arrays[name])
        self.pos_m, self.ang_m = self.pos.copy(), self.ang.copy()
        self.n_bond_elements = 0
        nb = self.pos.shape[0]
        self.nb = nb
        self.t = 0.0
        self.step_index = 0
        self.has_force = bool(np.any(self.f_ext != 0.0))
        self.bond_r = np.zeros((self.n_bonds, 3))
        self.bond_dr = np.zeros((self.n_bonds, 3))
        self.bond_intact = np.ones(self.n_bonds, dtype=np.bool_)
        self.law_code = LAW_CODES[self.bond_law]
        # sides that hold cohesion at one point at least: the bond units themselves under a
        # side law (the same array), the pairs of point units under the point law
        self.point_units = self.law_code in POINT_UNIT_LAWS
        self.side_intact = np.ones(self.n_sides, dtype=np.bool_) if self.point_units else self.bond_intact
        self.bond_break_step = np.full(self.n_bonds, -1, dtype=np.int64)
        self.bond_break_mode = np.zeros(self.n_bonds, dtype=np.int64)
        self.prev_key = np.empty(0, dtype=np.int64)
        self.prev_r = np.empty((0, 3))
        self.prev_dr = np.empty((0, 3))
        self._alloc(max(16, 2 * self.n_bonds + 4 * len(self.polys) + 64))
        self.wv = np.empty_like(self.lverts)
        self.vfree = np.empty_like(self.vel)
        self.inv_m = np.empty_like(self.inv_m0)
        self.n_components = self._components()
        # Polygon-polygon detection only when something can meet: several bonded
        # bodies, or polygons near each other without a bond between them (a
        # scene with partial bonds); switched on for good at the first break.
        self.detect_polygons = self.always_detect or self.n_components > 1 or self._unbonded_neighbours()
        self.ne = 0

    # -- storage --------------------------------------------------------
    def _alloc(self, cap):
        self.cap = cap
        self.ea = np.zeros(cap, dtype=np.int64)
        self.eb = np.zeros(cap, dtype=np.int64)
        self.npts = np.ones(cap, dtype=np.int64)
        self.J = np.zeros((cap, 3, 4))
        self.W = np.zeros((cap, 3, 3))
        self.Wi = np.zeros((cap, 10))
        self.gap = np.zeros((cap, 2))
        self.gv = np.zeros((cap, 2))
        self.pts = np.zeros((cap, 2, 2))
        self.key = np.zeros(cap, dtype=np.int64)
        self.bond_of = np.full(cap, -1, dtype=np.int64)
        self.r = np.zeros((cap, 3))
        self.r_base = np.zeros((cap, 3))
        self.coh_impulse = np.zeros(cap)
        self.mu = np.zeros(cap)
        self.order = np.arange(cap, dtype=np.int64)

    def _components(self):
        """Connected components of the polygons under intact bonds."""
        n = self.nb
        keep = self.bond_intact
        g = coo_matrix((np.ones(int(keep.sum())), (self.bond_a[keep], self.bond_b[keep])), shape=(n, n))
        ncomp, labels = connected_components(g, directed=False)
        self.labels = labels
        # walls are isolated nodes: count polygon components only
        return len(np.unique(labels[self.polys]))

    def contact_elements(self, pos, ang, alert, *, bonds=True, polygons=True):
        """Fill the element arrays at configuration (pos, ang): intact bonds (if
        ``bonds``), polygon–wall contacts and (if ``polygons``) polygon–polygon
        contacts with gap < ``alert``, growing the storage as needed.
        Returns (element count, bond element count)."""
        ct.world_vertices(pos, ang, self.vstart, self.lverts, self.wv)
        while True:
            args = (self.ea, self.eb, self.npts, self.J, self.gap, self.pts, self.key, self.bond_of)
            ne = 0
            if bonds:
                ne = ct.bond_elements(
                    self.n_bonds, self.bond_a, self.bond_b, self.bond_la, self.bond_lb, self.bond_ln, self.bond_npts,
                    self.bond_side, self.side_intact, pos, ang, 0, *args,
                )
            nbe = ne
            ne = ct.wall_elements(self.walls, self.wall_normal, self.polys, self.radius, self.vstart, self.wv, pos, alert, ne, self.cap, *args)
            if ne >= 0 and polygons:
                ne = ct.polygon_elements(
                    self.polys, self.radius, self.vstart, self.wv, pos, alert, self.adj_start, self.adj_body,
                    self.adj_bond, self.side_intact, ne, self.cap, *args,
                )
            if ne >= 0:
                return ne, nbe
            self._alloc(2 * self.cap)

    def _unbonded_neighbours(self) -> bool:
        """True when two polygons without a bond are within the alert distance at start."""
        ne, _ = self.contact_elements(self.pos, self.ang, self.s.alert, bonds=False)
        return bool(np.any(~self.is_wall[self.ea[:ne]]))

    # -- one step -------------------------------------------------------
    def _build(self, pos_m, ang_m):
        s = self.s
        ne, nbe = self.contact_elements(pos_m, ang_m, s.alert, polygons=self.detect_polygons)
        self.ne = ne
        self.n_bond_elements = nbe
        # material per element
        bo = self.bond_of[:nbe]
        # a broken point of a side that still holds at its other point: cohesion 0
        self.coh_impulse[:nbe] = np.where(self.bond_intact[bo], self.bond_fc[bo] * s.dt, 0.0)
        self.coh_impulse[nbe:ne] = 0.0
        self.mu[:nbe] = self.mu_s
        isw = self.is_wall[self.ea[nbe:ne]]
        self.mu[nbe:ne] = np.where(isw, self.wall_mu[self.ea[nbe:ne]], self.mu_s)

    def prepare_step(self):
        """Everything a step does before NLGS: contacts at the predicted
        configuration, free velocities, W and its packed inverses, gap terms,
        warm start and contact order. Returns the predicted (pos, ang)."""
        s = self.s
        h, th = s.dt, s.theta
        pos_m = self.pos + (1.0 - th) * h * self.vel[:, :2]
        ang_m = self.ang + (1.0 - th) * h * self.vel[:, 2]
        self._build(pos_m, ang_m)
        ne = self.ne
        free_velocity(
            self.vel, self.inv_m0, self.imposed, self.v_imposed, self.f_ext, self.has_force, h, th, self.t,
            self.sp_body, self.sp_dof, self.sp_k, self.sp_x0, self.sp_v, self.pos, self.ang, self.vfree, self.inv_m,
        )
        ct.delassus(ne, self.ea, self.eb, self.npts, self.J, self.inv_m, self.W)
        side_inverse(ne, self.npts, self.W, self.Wi)
        gap_terms(ne, self.npts, self.gap, self.coh_impulse, 1e-3 * s.alert, h, th, self.gv)
        ct.warm_start(
            ne, self.key, self.r, self.r_base, self.prev_key, self.prev_r, self.prev_dr, self.bond_of, self.bond_r,
            self.bond_dr, s.extrapolate,
        )
        if s.order == "interleaved":
            interleaved_order(ne, self.ea, self.eb, self.nb, self.order)
        else:
            self.order[:ne] = np.arange(ne)
        return pos_m, ang_m

    def _solve(self, ne, vel):
        """NLGS on this step's elements, laid out in sweep order.

        The element arrays are gathered into the order NLGS visits them (once per
        step, a few sweeps' worth of memory traffic), so the sweeps walk memory
        sequentially; then the impulses are scattered back. The same updates run in
        the same order on the same numbers, so the result is bit-identical to
        sweeping the unpacked arrays through ``order`` (a test asserts it). Measured:
        1.1x faster per sweep at n_v = 1000, 1.2x at 2000, 2.2x at 4000, where the
        unpacked element data no longer fit in cache (docs/performance.md, "The kernel")."""
        s = self.s
        args = (s.tol, s.max_sweeps, s.check_every, s.norm == "bound", s.vscale, s.relax, 1 if s.accel == "nncg" else 0)
        if s.order == "storage":  # already sequential: sweep in the order the elements are built
            return nlgs(ne, None, self.ea, self.eb, self.npts, self.J, self.W, self.Wi, self.gv, self.coh_impulse, self.mu,
                        self.r, vel, self.inv_m, *args)
        o = self.order[:ne]
        r = self.r[o]
        sweeps, Q, err, conv, bad = nlgs(
            ne, None, self.ea[o], self.eb[o], self.npts[o], self.J[o], self.W[o], self.Wi[o], self.gv[o],
            self.coh_impulse[o], self.mu[o], r, vel, self.inv_m, *args,
        )
        self.r[o] = r
        return sweeps, Q, err, conv, (int(o[bad]) if bad >= 0 else bad)

    def step(self) -> StepInfo:
        s = self.s
        t0 = time.perf_counter()
        h, th = s.dt, s.theta
        pos_m, ang_m = self.prepare_step()
        ne = self.ne
        v_old = self.vel.copy()
        vel = self.vfree.copy()
        apply_all(ne, self.ea, self.eb, self.J, self.r, vel, self.inv_m)
        sweeps, Q, err, conv, bad = self._solve(ne, vel)
        if bad >= 0 or not np.all(np.isfinite(vel)):
            e = max(bad, 0)
            raise SimulationError(
                f"non-finite impulse at step {self.step_index}, contact element {e} "
                f"(bodies {self.ea[e]} and {self.eb[e]}, bond {self.bond_of[e]})"
            )
        if not conv and s.strict:
            raise SimulationError(
                f"step {self.step_index} did not converge: error estimate {err:.3g} > tol {s.tol:g} "
                f"after {sweeps} sweeps (strict mode)"
            )
        nbe = self.n_bond_elements
        out_b = np.empty(max(nbe, 1), dtype=np.int64)
        out_m = np.empty(max(nbe, 1), dtype=np.int64)
        if self.law_code == LAW_LMGC90:
            o = self.order[:ne] if s.order == "interleaved" else np.arange(ne)
            nbrk = lmgc90_post_sweep(ne, o, self.ea, self.eb, self.npts, self.J, self.W, self.Wi, self.gv,
                                     self.coh_impulse, self.mu, self.r, vel, self.inv_m, s.relax, self.bond_of,
                                     out_b, out_m)
        # keep impulses for the warm start of the next step
        bi = self.bond_of[:nbe]
        self.bond_r[bi] = self.r[:nbe]
        self.bond_dr[bi] = self.r[:nbe] - self.r_base[:nbe]
        ks = self.key[nbe:ne]
        o = np.argsort(ks, kind="stable")
        self.prev_key = ks[o].copy()
        self.prev_r = self.r[nbe:ne][o].copy()
        self.prev_dr = self.prev_r - self.r_base[nbe:ne][o]
        # bond breaking from the end-of-step velocities (lmgc90: the statuses of its closing sweep)
        if self.law_code != LAW_LMGC90:
            nbrk = detect_breaks(ne, self.ea, self.eb, self.npts, self.J, self.r, self.coh_impulse, self.mu, self.bond_of,
                                 vel, s.break_velocity, self.law_code, out_b, out_m)
        if nbrk:
            self.break_bonds(out_b[:nbrk], out_m[:nbrk])
        # positions
        self.pos += h * ((1.0 - th) * v_old[:, :2] + th * vel[:, :2])
        self.ang += h * ((1.0 - th) * v_old[:, 2] + th * vel[:, 2])
        self.vel = vel
        self.pos_m, self.ang_m = pos_m, ang_m
        self.t += h
        info = StepInfo(self.step_index, int(sweeps), float(Q), float(err), bool(conv), ne, int(nbrk), time.perf_counter() - t0)
        self.step_index += 1
        return info

    def break_bonds(self, bonds, modes=None):
        """Take the cohesion of bond units ``bonds`` (indices into the bond table) for good.

        The one way a bond is broken: the breaking rules call it at the end of a step, and study
        code may call it between steps (a pre-broken bond: before the first). ``modes``: per
        bond 1 tension, 2 shear; default 3, imposed. Recorded with the current step index (the
        step that breaks them, or the next one to run)."""
        idx = np.asarray(bonds, dtype=np.int64)
        self.bond_intact[idx] = False
        if self.point_units:
            self.side_intact[:] = self.bond_intact.reshape(-1, 2).any(axis=1)
        self.bond_break_step[idx] = self.step_index
        self.bond_break_mode[idx] = BREAK_IMPOSED if modes is None else modes
        self.bond_r[idx] = 0.0
        self.bond_dr[idx] = 0.0
        self.n_components = self._components()
        self.detect_polygons = True

    # -- observables ----------------------------------------------------
    def element_impulses(self):
        """Impulse vectors (N·s/m) on body b of each active element, per point.

        Returns (P (ne, 3, 2): impulse vectors for normal point 1, normal
        point 2 and the tangential unknown; X (ne, 3, 2): their points).
        """
        ne = self.ne
        n = self.J[:ne, 0, :2]
        t = self.J[:ne, 2, :2]
        P = np.zeros((ne, 3, 2))
        P[:, 0] = self.r[:ne, 0, None] * n
        P[:, 1] = self.r[:ne, 1, None] * n
        P[:, 2] = self.r[:ne, 2, None] * t
        X = np.empty((ne, 3, 2))
        X[:, 0] = self.pts[:ne, 0]
        X[:, 1] = self.pts[:ne, 1]
        X[:, 2] = 0.5 * (self.pts[:ne, 0] + self.pts[:ne, 1])
        return P, X

    def bond_table(self):
        """One row per bond unit (a side; under the point law an end point of a side): its side,
        point (-1: the whole side), bodies, side length, intact, break step and mode ("",
        "tension", "shear", "imposed": by :meth:`break_bonds` from outside the step)."""
        point = np.tile([0, 1], self.n_sides) if self.point_units else np.full(self.n_bonds, -1)
        return pd.DataFrame(
            dict(bond=np.arange(self.n_bonds), side=self.bond_side, point=point, body_a=self.bond_a, body_b=self.bond_b,
                 length=self.bond_length,
                 intact=self.bond_intact, break_step=self.bond_break_step,
                 break_mode=np.array(["", "tension", "shear", "imposed"])[self.bond_break_mode])
        )

    def wall_force(self, w: int) -> np.ndarray:
        """Total contact force (N/m) exerted BY wall body ``w`` on the polygons, last step."""
        P, _ = self.element_impulses()
        sel = self.ea[: self.ne] == w
        return P[sel].sum(axis=(0, 1)) / self.s.dt

    def max_overlap(self) -> float:
        """Largest interpenetration (m, >= 0) of the unbonded contacts of the last step, at its
        predicted configuration: a rigid-contact state should have none beyond round-off and
        the gap allowance, so a growing value means the time step is too large."""
        ne = self.ne
        valid = (np.arange(2)[None, :] < self.npts[:ne, None]) & (self.bond_of[:ne, None] < 0)
        return max(float(np.max(np.where(valid, -self.gap[:ne], 0.0), initial=0.0)), 0.0)

    def kinetic_energy(self, bodies=None) -> float:
        """Kinetic energy per unit depth (J/m) of ``bodies`` (default all; imposed or fixed
        degrees of freedom count for nothing)."""
        sel = slice(None) if bodies is None else np.asarray(bodies)
        im = self.inv_m0[sel]
        m = np.where(im > 0, 1.0 / np.where(im > 0, im, 1.0), 0.0)
        return 0.5 * float(np.sum(m * self.vel[sel] ** 2))

    def fragments(self, min_cells: int = 1) -> int:
        """Number of bonded components (fragments) with at least ``min_cells`` polygons."""
        lab = self.labels[self.polys]
        _, counts = np.unique(lab, return_counts=True)
        return int(np.sum(counts >= min_cells))


def body_radius(lverts, vstart):
    """Bounding radius of each polygon about its centroid (0 for walls)."""
    nb = len(vstart) - 1
    r = np.zeros(nb)
    for b in range(nb):
        v = lverts[vstart[b] : vstart[b + 1]]
        if len(v):
            r[b] = math.sqrt(float(np.max(np.sum(v * v, axis=1))))
    return r


def run_scene(sim: Simulation, steps: int, progress=None):
    """Advance ``sim`` by ``steps`` steps; return (series, bodies, bonds, summary).

    ``series``: one row per step (solver record, kinetic energy, broken
    bonds); ``bodies``: final position, angle and velocity of every body;
    ``bonds``: bond table with break step and mode; ``summary``: counts,
    non-converged steps, sweeps, wall time. ``progress(text)`` if given is
    called after every step with a status line.
    """
    rows = []
    t0 = time.perf_counter()
    for _ in range(steps):
        info = sim.step()
        rows.append(
            dict(
                step=info.step, time=sim.t, sweeps=info.sweeps, last_change=info.last_change,
                error_estimate=info.error_estimate, converged=info.converged, contacts=info.n_elements,
                broken=int(np.sum(~sim.bond_intact)), broken_now=info.n_broken_now,
                kinetic_energy=sim.kinetic_energy(), wall_time=info.wall_time,
            )
        )
        if progress is not None:
            progress(f"step {info.step + 1}/{steps}  sweeps={info.sweeps}  broken={rows[-1]['broken']}  KE={rows[-1]['kinetic_energy']:.3e} J/m")
    wall = time.perf_counter() - t0
    series = pd.DataFrame(rows)
    kind = np.where(sim.is_wall, "wall", "polygon")
    bodies = pd.DataFrame(
        dict(body=np.arange(sim.nb), kind=kind, x=sim.pos[:, 0], y=sim.pos[:, 1], angle=sim.ang,
             vx=sim.vel[:, 0], vy=sim.vel[:, 1], omega=sim.vel[:, 2])
    )
    bonds = sim.bond_table()
    conv = series.converged if len(series) else pd.Series([], dtype=bool)
    summary = dict(
        steps=int(steps), bodies=int(sim.nb), bonds=int(sim.n_bonds), broken_bonds=int(np.sum(~sim.bond_intact)),
        fragments=int(sim.fragments()), nonconverged_steps=int((~conv).sum()),
        total_sweeps=int(series.sweeps.sum()) if len(series) else 0,
        max_error_estimate=float(series.error_estimate.max()) if len(series) else 0.0,
        final_kinetic_energy=sim.kinetic_energy(), wall_time=wall, settings=sim.s.as_dict(),
    )
    return series, bodies, bonds, summary

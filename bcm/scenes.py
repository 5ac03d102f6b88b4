"""General scenes: convex polygons, bonds, walls, controls, material, solver.

A :class:`Scene` is plain data, buildable from Python or from a YAML/JSON
file (:func:`Scene.from_dict`, :func:`load_scene`). All validation happens
here, before any computation, and raises :class:`InputError` naming the bad
field and its valid range. :meth:`Scene.compile` turns the scene into the
structure-of-arrays :class:`~bcm.simulation.Simulation`.

Conventions: SI units; bodies are numbered polygons first (in the order
given), then walls. A wall is the half-plane behind the line through
``point`` with outward unit ``normal``; walls translate but never rotate.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .geometry import is_convex_ccw, mass_properties
from .params import BOND_LAWS  # noqa: F401 (bcm.scenes.BOND_LAWS, as the scene format names the laws)
from .params import Material  # noqa: F401 (bcm.scenes.Material, as the scene format names it)
from .params import SCENE_SOLVER, SOLVER, InputError, check
from .params import check_number as _finite_number
from .params import require as _require
from .simulation import Simulation, body_radius

DOFS = ("x", "y", "theta")


@dataclass
class Control:
    """How a body is driven.

    kind: ``free``; ``fixed`` (all velocities zero); ``velocity`` (imposed
    ``velocity`` = (vx m/s, vy m/s, ω rad/s), an entry ``None`` leaves that
    degree of freedom free); ``force`` (constant ``force`` = (fx N/m,
    fy N/m, torque N)); ``spring`` (degree of freedom ``dof`` tied by a
    spring of ``stiffness`` (N/m² for x/y) to a driver that starts at the
    body's position and moves at ``driver_velocity``; other DOFs fixed).
    """

    kind: str = "free"
    velocity: tuple | None = None
    force: tuple | None = None
    dof: str = "y"
    stiffness: float | None = None
    driver_velocity: float = 0.0

    def validate(self, where: str):
        kinds = ("free", "fixed", "velocity", "force", "spring")
        _require(self.kind in kinds, f"{where}.kind must be one of {kinds}, got {self.kind!r}")
        if self.kind == "velocity":
            _require(
                self.velocity is not None and len(self.velocity) == 3,
                f"{where}.velocity must be [vx, vy, omega] (null for a free component)",
            )
            for n, v in zip(DOFS, self.velocity):
                _finite_number(f"{where}.velocity.{n}", v, allow_none=True)
        if self.kind == "force":
            _require(self.force is not None and len(self.force) == 3, f"{where}.force must be [fx, fy, torque]")
            for n, v in zip(DOFS, self.force):
                _finite_number(f"{where}.force.{n}", v)
        if self.kind == "spring":
            _require(self.dof in DOFS, f"{where}.dof must be one of {DOFS}, got {self.dof!r}")
            _finite_number(f"{where}.stiffness", self.stiffness, lo=0.0, lo_open=True)
            _finite_number(f"{where}.driver_velocity", self.driver_velocity)


@dataclass
class Wall:
    """A rigid half-plane. ``mass`` (kg/m) is needed unless the wall is fixed or fully velocity-driven."""

    point: tuple
    normal: tuple
    friction: float = 0.0
    control: Control = field(default_factory=lambda: Control("fixed"))
    mass: float | None = None


POINT_LAWS = ("point", "point-plastic", "lmgc90")  # a side is two one-point bond units


@dataclass
class SolverSettings:
    """Time stepping and NLGS settings (see :mod:`bcm.solver` for the norm).

    Each field's meaning and range: :data:`bcm.params.SOLVER`. The defaults of the settings a
    crush also sets are :data:`bcm.params.SCENE_SOLVER`; a crush's differ in three of them
    (:data:`bcm.params.CRUSH_SOLVER`). ``alert``, ``break_velocity`` and ``vscale`` default to
    None, filled in at compile from the median polygon size and ``dt``. Over-relaxation
    (``relax``) above ~1.3 can fail to converge where contacts slide (on a sliding block the
    largest ω that converges is ~1.62 at μ = 0.5 and ~1.33 at μ = 0.8; tests/test_options.py),
    and a non-converged step is only counted unless ``strict``.
    """

    dt: float = 1e-4
    theta: float = 0.5
    tol: float = SCENE_SOLVER.tol
    max_sweeps: int = SCENE_SOLVER.max_sweeps
    check_every: int = SCENE_SOLVER.check_every
    norm: str = SCENE_SOLVER.norm
    strict: bool = SCENE_SOLVER.strict
    alert: float | None = None
    break_velocity: float | None = None
    vscale: float | None = None
    extrapolate: float = 1.0
    relax: float = SCENE_SOLVER.relax
    order: str = SCENE_SOLVER.order
    accel: str = SCENE_SOLVER.accel

    def validate(self):
        check(self, SOLVER, "solver.")


@dataclass
class Scene:
    """Convex polygons (world coordinates, CCW), walls, bonds, controls.

    bonds: ``"shared"`` (every pair of polygons with a common side — collinear,
    opposite, overlapping edges — is bonded along the overlap), ``"none"``,
    or a list of polygon index pairs (each must share a side).
    controls / velocities: dicts polygon index → :class:`Control` / initial
    (vx, vy, ω). gravity (m/s²); density (kg/m³, scalar or per polygon).
    """

    polygons: list
    material: Material = field(default_factory=Material)
    solver: SolverSettings = field(default_factory=SolverSettings)
    walls: list = field(default_factory=list)
    density: Any = 2500.0
    bonds: Any = "shared"
    controls: dict = field(default_factory=dict)
    velocities: dict = field(default_factory=dict)
    gravity: tuple = (0.0, 0.0)
    steps: int = 100
    bond_sides: Any = None  # (a, b, p0, p1) arrays supplied by a builder (e.g. a tessellation)

    # -- validation -----------------------------------------------------
    def validate(self):
        _require(len(self.polygons) >= 1, "polygons must hold at least one polygon")
        for i, p in enumerate(self.polygons):
            v = np.asarray(p, dtype=np.float64)
            _require(v.ndim == 2 and v.shape[1] == 2 and v.shape[0] >= 3, f"polygons[{i}] must be a list of >= 3 [x, y] vertices")
            _require(bool(np.all(np.isfinite(v))), f"polygons[{i}] has non-finite coordinates")
            _require(is_convex_ccw(v), f"polygons[{i}] must be convex with counter-clockwise vertices (it is not)")
        self.material.validate()
        self.solver.validate()
        dens = np.broadcast_to(np.asarray(self.density, dtype=np.float64), (len(self.polygons),)) if np.ndim(self.density) == 0 else np.asarray(self.density, dtype=np.float64)
        _require(dens.shape == (len(self.polygons),), f"density must be a number or one value per polygon ({len(self.polygons)})")
        _require(bool(np.all(np.isfinite(dens) & (dens > 0))), "density must be > 0")
        g = self.gravity
        _require(len(g) == 2, "gravity must be [gx, gy]")
        for n, v in zip(("x", "y"), g):
            _finite_number(f"gravity.{n}", v)
        _require(isinstance(self.steps, (int, np.integer)) and self.steps >= 0, f"steps must be an integer >= 0, got {self.steps!r}")
        for i, c in self.controls.items():
            _require(0 <= int(i) < len(self.polygons), f"controls: polygon index {i} out of range 0..{len(self.polygons) - 1}")
            c.validate(f"controls[{i}]")
        for i, v in self.velocities.items():
            _require(0 <= int(i) < len(self.polygons), f"velocities: polygon index {i} out of range 0..{len(self.polygons) - 1}")
            _require(len(v) == 3, f"velocities[{i}] must be [vx, vy, omega]")
            for n, x in zip(DOFS, v):
                _finite_number(f"velocities[{i}].{n}", x)
        for k, w in enumerate(self.walls):
            for n, x in zip(("x", "y"), w.point):
                _finite_number(f"walls[{k}].point.{n}", x)
            nrm = np.asarray(w.normal, dtype=np.float64)
            _require(nrm.shape == (2,) and np.all(np.isfinite(nrm)) and np.linalg.norm(nrm) > 0, f"walls[{k}].normal must be a non-zero [nx, ny]")
            _finite_number(f"walls[{k}].friction", w.friction, lo=0.0)
            w.control.validate(f"walls[{k}].control")
            needs_mass = w.control.kind in ("free", "force", "spring") or (
                w.control.kind == "velocity" and any(x is None for x in w.control.velocity[:2])
            )
            if needs_mass:
                _finite_number(f"walls[{k}].mass", w.mass, lo=0.0, lo_open=True)
        _require(
            (isinstance(self.bonds, str) and self.bonds in ("shared", "none")) or isinstance(self.bonds, (list, tuple)),
            f"bonds must be 'shared', 'none' or a list of [i, j] pairs, got {self.bonds!r}",
        )
        return dens

    # -- file format ----------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict) -> "Scene":
        """Build from a plain dict (the YAML/JSON scene format: README, "Scenes")."""
        _require(isinstance(data, dict), "a scene must be a mapping")
        top = {"polygons", "material", "solver", "walls", "density", "bonds", "controls", "velocities", "gravity", "steps"}
        unknown = sorted(set(data) - top)
        _require(not unknown, f"unknown scene key(s) {unknown}; valid keys: {sorted(top)}")
        _require("polygons" in data, "scene key 'polygons' is missing")

        def sub(obj, klass, where):
            obj = obj or {}
            _require(isinstance(obj, dict), f"{where} must be a mapping")
            names = set(klass.__dataclass_fields__)
            bad = sorted(set(obj) - names)
            _require(not bad, f"unknown key(s) {bad} in {where}; valid keys: {sorted(names)}")
            return klass(**obj)

        def control(obj, where):
            c = sub(obj, Control, where)
            return c

        walls = []
        for k, w in enumerate(data.get("walls", []) or []):
            w = dict(w)
            if "control" in w:
                w["control"] = control(w["control"], f"walls[{k}].control")
            _require("point" in w and "normal" in w, f"walls[{k}] needs 'point' and 'normal'")
            walls.append(sub(w, Wall, f"walls[{k}]"))
        controls = {int(i): control(c, f"controls[{i}]") for i, c in (data.get("controls") or {}).items()}
        velocities = {int(i): tuple(v) for i, v in (data.get("velocities") or {}).items()}
        kw = {k: data[k] for k in ("density", "bonds", "gravity", "steps") if k in data}
        if "gravity" in kw:
            kw["gravity"] = tuple(kw["gravity"])
        return cls(
            polygons=[np.asarray(p, dtype=np.float64) for p in data["polygons"]],
            material=sub(data.get("material"), Material, "material"),
            solver=sub(data.get("solver"), SolverSettings, "solver"),
            walls=walls,
            controls=controls,
            velocities=velocities,
            **kw,
        )

    # -- compilation ----------------------------------------------------
    def compile(self) -> Simulation:
        """Validate, find bonds, check for initial overlaps, and build the arrays."""
        dens = self.validate()
        npoly = len(self.polygons)
        nw = len(self.walls)
        nb = npoly + nw
        s = self.solver
        pos = np.zeros((nb, 2))
        lv, vstart = [], [0]
        inv_m0 = np.zeros((nb, 3))
        mass = np.zeros(nb)
        sizes = np.zeros(npoly)
        for i, p in enumerate(self.polygons):
            v = np.asarray(p, dtype=np.float64)
            m, c, inertia = mass_properties(v, dens[i])
            pos[i] = c
            lv.append(v - c)
            vstart.append(vstart[-1] + len(v))
            inv_m0[i] = (1.0 / m, 1.0 / m, 1.0 / inertia)
            mass[i] = m
            sizes[i] = math.sqrt(m / dens[i])
        for k in range(nw):
            vstart.append(vstart[-1])
        lverts = np.concatenate(lv) if lv else np.zeros((0, 2))
        vstart = np.asarray(vstart, dtype=np.int64)
        imposed = np.zeros((nb, 3), dtype=np.bool_)
        v_imposed = np.zeros((nb, 3))
        f_ext = np.zeros((nb, 3))
        vel = np.zeros((nb, 3))
        sp = []
        g = np.asarray(self.gravity, dtype=np.float64)
        f_ext[:npoly, :2] = mass[:npoly, None] * g
        wall_normal = np.zeros((nb, 2))
        wall_mu = np.zeros(nb)
        is_wall = np.zeros(nb, dtype=np.bool_)
        for k, w in enumerate(self.walls):
            b = npoly + k
            pos[b] = w.point
            nrm = np.asarray(w.normal, dtype=np.float64)
            wall_normal[b] = nrm / np.linalg.norm(nrm)
            wall_mu[b] = w.friction
            is_wall[b] = True
            if w.mass is not None:
                inv_m0[b, :2] = 1.0 / w.mass
                mass[b] = w.mass
                f_ext[b, :2] = w.mass * g
            imposed[b, 2] = True  # walls never rotate
        controls = dict(self.controls)
        for k, w in enumerate(self.walls):
            controls[npoly + k] = w.control
        for b, c in controls.items():
            if c.kind == "fixed":
                imposed[b] = True
            elif c.kind == "velocity":
                for d, x in enumerate(c.velocity):
                    if x is not None:
                        imposed[b, d] = True
                        v_imposed[b, d] = x
            elif c.kind == "force":
                f_ext[b] += np.asarray(c.force, dtype=np.float64)
            elif c.kind == "spring":
                d = DOFS.index(c.dof)
                imposed[b] = True
                imposed[b, d] = False
                x0 = pos[b, d] if d < 2 else 0.0
                sp.append((b, d, float(c.stiffness), x0, float(c.driver_velocity)))
        for i, v in self.velocities.items():
            vel[i] = v
        vel[imposed] = v_imposed[imposed]
        inv_m0[imposed] = 0.0
        for b in range(nb):
            if is_wall[b] and not np.all(imposed[b]) and mass[b] == 0:
                raise InputError(f"walls[{b - npoly}].mass is required for a wall that is not fixed")

        size = float(np.median(sizes))
        alert = s.alert if s.alert is not None else 0.05 * size
        vbreak = s.break_velocity if s.break_velocity is not None else 1e-4 * size / s.dt
        vscale = s.vscale if s.vscale is not None else 1e-3 * vbreak
        settings = _Resolved(s, alert=alert, break_velocity=vbreak, vscale=vscale)

        bond_a, bond_b, p0, p1 = self._bond_sides(size)
        nbond = len(bond_a)
        n_world = np.zeros((nbond, 2))
        if nbond:
            tvec = p1 - p0
            L = np.linalg.norm(tvec, axis=1)
            _require(bool(np.all(L > 0)), "bonded sides must have positive length")
            n_world = np.stack([tvec[:, 1], -tvec[:, 0]], axis=1) / L[:, None]
        else:
            L = np.zeros(0)
        la = np.stack([p0 - pos[bond_a], p1 - pos[bond_a]], axis=1) if nbond else np.zeros((0, 2, 2))
        lb = np.stack([p0 - pos[bond_b], p1 - pos[bond_b]], axis=1) if nbond else np.zeros((0, 2, 2))
        n_sides = nbond
        side_a, side_b = bond_a, bond_b
        if self.material.bond_law in POINT_LAWS:
            # one bond unit per end point of a side (unit 2 i + p is point p of side i), each
            # with the side's normal and f_c = σc L / 2; both of a unit's slots hold its point
            bond_a, bond_b = np.repeat(bond_a, 2), np.repeat(bond_b, 2)
            la = np.repeat(la, 2, axis=0)
            lb = np.repeat(lb, 2, axis=0)
            la[1::2, 0], lb[1::2, 0] = la[1::2, 1], lb[1::2, 1]
            la[0::2, 1], lb[0::2, 1] = la[0::2, 0], lb[0::2, 0]
            n_world = np.repeat(n_world, 2, axis=0)
            L = np.repeat(L, 2)
            bond_npts = np.ones(2 * n_sides, dtype=np.int64)
            bond_side = np.repeat(np.arange(n_sides, dtype=np.int64), 2)
            nbond = 2 * n_sides
        else:
            bond_npts = np.full(nbond, 2, dtype=np.int64)
            bond_side = np.arange(nbond, dtype=np.int64)
        # CSR adjacency of bonded pairs, to skip them in detection
        pairs = np.concatenate([np.stack([side_a, side_b, np.arange(n_sides)], 1), np.stack([side_b, side_a, np.arange(n_sides)], 1)])
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))] if len(pairs) else np.zeros((0, 3), dtype=np.int64)
        adj_start = np.searchsorted(pairs[:, 0], np.arange(nb + 1)).astype(np.int64)
        arrays = dict(
            pos=pos, ang=np.zeros(nb), vel=vel, inv_m0=inv_m0, mass=mass, imposed=imposed, v_imposed=v_imposed,
            f_ext=f_ext, lverts=np.ascontiguousarray(lverts), vstart=vstart, radius=body_radius(lverts, vstart),
            polys=np.arange(npoly, dtype=np.int64), walls=np.arange(npoly, nb, dtype=np.int64), is_wall=is_wall,
            wall_normal=wall_normal, wall_mu=wall_mu, mu_s=float(self.material.mu_s), sigma_c=float(self.material.sigma_c),
            n_bonds=nbond, n_sides=n_sides, bond_law=self.material.bond_law, bond_npts=bond_npts, bond_side=bond_side,
            bond_a=bond_a.astype(np.int64), bond_b=bond_b.astype(np.int64),
            bond_la=np.ascontiguousarray(la), bond_lb=np.ascontiguousarray(lb),
            bond_ln=np.ascontiguousarray(n_world), bond_length=L, bond_fc=0.5 * self.material.sigma_c * L,
            adj_start=adj_start, adj_body=np.ascontiguousarray(pairs[:, 1]).astype(np.int64),
            adj_bond=np.ascontiguousarray(pairs[:, 2]).astype(np.int64),
            sp_body=np.array([x[0] for x in sp], dtype=np.int64), sp_dof=np.array([x[1] for x in sp], dtype=np.int64),
            sp_k=np.array([x[2] for x in sp]), sp_x0=np.array([x[3] for x in sp]), sp_v=np.array([x[4] for x in sp]),
            always_detect=False, size=size,
        )
        sim = Simulation(arrays, settings)
        self._check_overlaps(sim, size)
        return sim

    def _bond_sides(self, size):
        if self.bond_sides is not None:
            a, b, p0, p1 = (np.asarray(x) for x in self.bond_sides)
            return a.astype(np.int64), b.astype(np.int64), np.asarray(p0, float), np.asarray(p1, float)
        if isinstance(self.bonds, str) and self.bonds == "none":
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros((0, 2))
        found = shared_sides(self.polygons, tol=1e-9 * size)
        if isinstance(self.bonds, str):
            sel = found
        else:
            want = set()
            for k, pr in enumerate(self.bonds):
                _require(len(pr) == 2, f"bonds[{k}] must be a pair [i, j]")
                i, j = int(pr[0]), int(pr[1])
                _require(0 <= i < len(self.polygons) and 0 <= j < len(self.polygons) and i != j, f"bonds[{k}] = {list(pr)}: indices must be distinct polygons 0..{len(self.polygons) - 1}")
                want.add((min(i, j), max(i, j)))
            have = {(a, b) for a, b, _, _ in found}
            missing = sorted(want - have)
            _require(not missing, f"bonds {missing} do not share a side; only polygons with a common side can be bonded")
            sel = [f for f in found if (f[0], f[1]) in want]
        if not sel:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros((0, 2))
        return (
            np.array([f[0] for f in sel], dtype=np.int64),
            np.array([f[1] for f in sel], dtype=np.int64),
            np.array([f[2] for f in sel]),
            np.array([f[3] for f in sel]),
        )

    @staticmethod
    def _check_overlaps(sim: Simulation, size: float):
        tol = 1e-9 * size
        ne, _ = sim.contact_elements(sim.pos, sim.ang, tol, bonds=False)
        for e in range(ne):
            if sim.gap[e, 0] < -tol:
                a, b = int(sim.ea[e]), int(sim.eb[e])
                what = f"wall {a - len(sim.polys)}" if sim.is_wall[a] else f"polygon {a}"
                raise InputError(f"bodies overlap at start: {what} and polygon {b} interpenetrate by {-sim.gap[e, 0]:.3g} m")


class _Resolved:
    """Solver settings with the automatic defaults filled in; read-only, so a run changes a
    setting only by replacing the whole object (:meth:`replace`), which a checkpoint copy keeps."""

    def __init__(self, s: SolverSettings, **kw):
        values = {k: getattr(s, k) for k in SolverSettings.__dataclass_fields__}
        values.update(kw)
        object.__setattr__(self, "_values", values)

    def __getattr__(self, name):
        if name == "_values":  # not set yet (unpickling)
            raise AttributeError(name)
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(name) from None

    def __setattr__(self, name, value):
        raise AttributeError(f"solver settings are read-only: use .replace({name}=...)")

    def __deepcopy__(self, memo):
        return self  # immutable

    def replace(self, **kw) -> "_Resolved":
        """A copy with the given settings changed."""
        new = object.__new__(_Resolved)
        object.__setattr__(new, "_values", {**self._values, **kw})
        return new

    def as_dict(self):
        return dict(self._values)


def shared_sides(polygons, tol: float):
    """Pairs of polygons with a common side: (i, j, p0, p1) with i < j.

    Two edges are common when they are collinear within ``tol``, opposite in
    direction and overlap over more than ``tol``; the bonded side is the
    overlap, oriented along polygon i's CCW edge, so i's outward normal
    points into j.
    """
    polys = [np.asarray(p, dtype=np.float64) for p in polygons]
    cen = np.array([p.mean(axis=0) for p in polys])
    rad = np.array([np.max(np.linalg.norm(p - c, axis=1)) for p, c in zip(polys, cen)])
    from scipy.spatial import cKDTree

    tree = cKDTree(cen)
    out = []
    for i, j in sorted(tree.query_pairs(2.0 * rad.max() + tol)):
        if np.linalg.norm(cen[i] - cen[j]) > rad[i] + rad[j] + tol:
            continue
        A, B = polys[i], polys[j]
        for ka in range(len(A)):
            a0, a1 = A[ka], A[(ka + 1) % len(A)]
            t = a1 - a0
            la = np.linalg.norm(t)
            t = t / la
            nrm = np.array([t[1], -t[0]])
            for kb in range(len(B)):
                b0, b1 = B[kb], B[(kb + 1) % len(B)]
                if abs(np.dot(b0 - a0, nrm)) > tol or abs(np.dot(b1 - a0, nrm)) > tol:
                    continue
                if np.dot(b1 - b0, t) >= 0:
                    continue
                lo = max(0.0, np.dot(b1 - a0, t))
                hi = min(la, np.dot(b0 - a0, t))
                if hi - lo > tol:
                    p0 = a0 if lo == 0.0 else a0 + lo * t
                    p1 = a1 if hi == la else a0 + hi * t
                    out.append((i, j, p0, p1))
    return out


def load_scene(path) -> Scene:
    """Read a scene from a YAML (.yaml/.yml) or JSON (.json) file."""
    p = Path(path)
    _require(p.exists(), f"scene file {str(p)!r} does not exist")
    text = p.read_text()
    data = json.loads(text) if p.suffix == ".json" else yaml.safe_load(text)
    return Scene.from_dict(data)

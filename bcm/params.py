"""The parameters' ranges, choices and help, and the solver defaults: one table for every user.

Each field of :class:`CrushParams`, :class:`bcm.scenes.SolverSettings` and :class:`Material`
(the two defined here, with no engine import, and re-exported by :mod:`bcm.brazilian` and
:mod:`bcm.scenes`) has one :class:`Spec` here (:data:`CRUSH`, :data:`SOLVER`,
:data:`MATERIAL`): its range or its allowed values and its help text. The field's type and
default are the dataclass's. Built from these specs:

* ``validate`` of the three dataclasses (:func:`check`), whose messages name the field and
  its range (:class:`InputError`);
* the flags of ``bcm crush`` and ``bcm limit`` (:mod:`bcm.cli_common`): type, choices, help
  with the range and the default;
* the ``crush`` block of ``workflow/schemas/config.schema.yaml``, which the workflow
  validates its config with: it equals :func:`crush_schema` (a test compares them).

The solver settings a crush and a bare scene share are defaulted from :data:`SCENE_SOLVER`
and :data:`CRUSH_SOLVER`, which differ in three settings only, for the reasons given there.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass

import numpy as np


class InputError(ValueError):
    """Bad user input: the message names the field and the valid range."""


def require(cond: bool, msg: str):
    if not cond:
        raise InputError(msg)


def bounds_text(lo=None, hi=None, lo_open=False) -> str:
    """The range as the messages and the help state it: ``> 0 and <= 0.5``, ``>= 2``, ``<= 1``."""
    parts = []
    if lo is not None:
        parts.append(f"> {lo:g}" if lo_open else f">= {lo:g}")
    if hi is not None:
        parts.append(f"<= {hi:g}")
    return " and ".join(parts)


def check_number(name: str, value, *, lo=None, hi=None, lo_open=False, allow_none=False):
    """``value`` as a float if it is a finite number in the range, else :class:`InputError`."""
    if value is None and allow_none:
        return None
    require(
        isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool) and math.isfinite(value),
        f"{name} must be a finite number, got {value!r}",
    )
    v = float(value)
    ok = (lo is None or (v > lo if lo_open else v >= lo)) and (hi is None or v <= hi)
    require(ok, f"{name} must be {bounds_text(lo, hi, lo_open)}, got {v!r}")
    return v


def field_kind(annotation):
    """(base type, optional) of a dataclass field annotation such as ``float | None``."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return annotation, False


def field_kinds(cls) -> dict:
    """Field name -> (base type, optional) of a dataclass."""
    hints = typing.get_type_hints(cls)
    return {f.name: field_kind(hints[f.name]) for f in dataclasses.fields(cls)}


@dataclass(frozen=True)
class Spec:
    """What values a parameter takes: numbers in [lo, hi] (``lo_open``: lo excluded), or one
    of ``choices``; ``help`` says what it is, with its unit. The type is the field's."""

    help: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    choices: tuple | None = None

    def bounds(self) -> str:
        return bounds_text(self.lo, self.hi, self.lo_open)

    def choices_text(self) -> str:
        names = [repr(c) for c in self.choices]
        return " or ".join(names) if len(names) == 2 else "one of " + ", ".join(names)

    def check(self, name: str, value, base, optional: bool = False):
        """Raise :class:`InputError` naming ``name`` unless ``value`` is a ``base`` in range."""
        if value is None and optional:
            return
        if base is bool:
            require(isinstance(value, (bool, np.bool_)), f"{name} must be true or false, got {value!r}")
        elif base is int:
            ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
            ok = ok and (self.lo is None or (value > self.lo if self.lo_open else value >= self.lo))
            ok = ok and (self.hi is None or value <= self.hi)
            null = "null or " if optional else ""
            require(ok, f"{name} must be {null}an integer {self.bounds()}, got {value!r}")
        elif self.choices is not None:
            require(value in self.choices, f"{name} must be {self.choices_text()}, got {value!r}")
        else:
            check_number(name, value, lo=self.lo, hi=self.hi, lo_open=self.lo_open, allow_none=optional)

    def json_schema(self, base, optional: bool = False) -> dict:
        """The JSON-schema form of the spec for a field of type ``base``."""
        if base is bool:
            out = {"type": "boolean"}
        elif self.choices is not None:
            out = {"enum": list(self.choices)}
        else:
            out = {"type": "integer" if base is int else "number"}
            if self.lo is not None:
                out["exclusiveMinimum" if self.lo_open else "minimum"] = self.lo
            if self.hi is not None:
                out["maximum"] = self.hi
        return {"oneOf": [{"type": "null"}, out]} if optional else out


def check(obj, specs: dict, prefix: str = ""):
    """Check each field of dataclass ``obj`` named in ``specs``; messages name ``prefix + name``."""
    kinds = field_kinds(type(obj))
    for name, spec in specs.items():
        spec.check(prefix + name, getattr(obj, name), *kinds[name])


# ---------------------------------------------------------------- solver defaults

@dataclass(frozen=True)
class SolverDefaults:
    """Defaults of the solver settings that a crush hands to the solver."""

    tol: float
    max_sweeps: int
    accel: str
    norm: str = "quad"
    check_every: int = 10
    relax: float = 1.0
    order: str = "interleaved"
    strict: bool = False


# A bare scene (SolverSettings: the scene files of `bcm run`, the tests' few-body scenes) solves
# with plain NLGS, the paper's method, to tol 1e-6 with at most 1e4 sweeps per step.
SCENE_SOLVER = SolverDefaults(tol=1e-6, max_sweeps=10_000, accel="none")
# A crush (CrushParams) differs in three settings, each measured on the Brazilian disks:
# * tol 1e-7: 1e-6 is within 0.9 % on the reduced work-precision set's n_v = 100 disks but 7.5 %
#   low at n_v = 200; 1e-7 is within 0.25 % on every disk of it (docs/accuracy.md#work-precision);
# * 4e5 sweeps: the few steps in which the disk breaks up need 1e5-2.5e5
#   (docs/performance.md#what-a-crush-costs);
# * NNCG: 2.0-3.5x less wall time than plain NLGS at the same tolerance, n_v = 100-1000
#   (docs/performance.md#what-pays).
CRUSH_SOLVER = dataclasses.replace(SCENE_SOLVER, tol=1e-7, max_sweeps=400_000, accel="nncg")


# ---------------------------------------------------------------- the tables

BOND_LAWS = ("side-plastic", "side-brittle", "point", "point-plastic", "lmgc90")

MATERIAL = {
    "sigma_c": Spec("tensile strength sigma_c of a bonded side, Pa", lo=0.0, lo_open=True),
    "mu_s": Spec("friction coefficient mu_s of bonded and broken sides (dimensionless)", lo=0.0),
    "bond_law": Spec("how a bonded side resists and breaks: 'side-plastic' (a critical side holds until it "
                     "opens or slides), 'side-brittle' (a side breaks in the step a point reaches the tensile "
                     "threshold or the side the shear threshold), 'point' (LMGC90's IQS_MOHR_DS_CLB: each end "
                     "point its own cohesive Coulomb contact), 'point-plastic' (as 'point', a critical point "
                     "holding until it opens or slides), 'lmgc90' (as 'point', with LMGC90's status rule: a point "
                     "loses its cohesion when its end-of-step status is not stick); see bcm.simulation",
                     choices=BOND_LAWS),
}

SOLVER = {
    "dt": Spec("time step, s", lo=0.0, lo_open=True),
    "theta": Spec("theta of the Moreau-Jean theta-method (dimensionless)", lo=0.0, hi=1.0, lo_open=True),
    # a relative change: a tolerance >= 1 stops at once
    "tol": Spec("relative tolerance of the NLGS convergence norm (dimensionless)", lo=0.0, hi=0.5, lo_open=True),
    "max_sweeps": Spec("cap on NLGS sweeps per time step", lo=1),
    "check_every": Spec("NLGS sweeps between convergence checks (also the rate-estimation window of the "
                        "'bound' norm)", lo=1),
    "norm": Spec("convergence norm of the NLGS solver: 'quad' (LMGC90's Quad norm) or 'bound' (an estimate "
                 "of the distance to the fixed point); see bcm.solver", choices=("bound", "quad")),
    "strict": Spec("a non-converged step is an error (exit code 1) instead of being counted"),
    "alert": Spec("contacts with a gap below this distance enter the solve, m "
                  "(automatic: 5 % of the median polygon size)", lo=0.0, lo_open=True),
    "break_velocity": Spec("opening/sliding speed that breaks a critical bonded side, m/s "
                           "(automatic: 1e-4 x the median polygon size / dt)", lo=0.0, lo_open=True),
    "vscale": Spec("velocity floor of the convergence norm, m/s (automatic: 1e-3 x break_velocity)",
                   lo=0.0, lo_open=True),
    "extrapolate": Spec("warm start r_prev + extrapolate * (last increment) (dimensionless)", lo=0.0, hi=1.0),
    "relax": Spec("NLGS over-relaxation omega (dimensionless; 1 = plain NLGS)", lo=0.0, hi=1.99, lo_open=True),
    "order": Spec("NLGS contact order: 'interleaved' (colour classes: consecutive updates share no body) "
                  "or 'storage' (the order the elements are built in: the bonded sides by cell pair, then the "
                  "wall contacts, then the contacts between polygons)", choices=("interleaved", "storage")),
    "accel": Spec("'nncg': conjugate-gradient acceleration of the NLGS sweeps (same laws, fewer sweeps); "
                  "'none': plain NLGS (the paper's method)", choices=("none", "nncg")),
}

# The CrushParams fields that bcm.brazilian.build hands to SolverSettings unchanged: their specs are
# the solver's, and their messages name them solver.<field> as a scene's do.
CRUSH_SOLVER_FIELDS = ("tol", "norm", "relax", "order", "accel", "max_sweeps", "check_every", "strict")

CRUSH = {
    **MATERIAL,
    "platen_friction": Spec("platen-cell friction coefficient (dimensionless)", lo=0.0),
    "density": Spec("density of the cells, kg/m^3", lo=0.0, lo_open=True),
    "loading": Spec("'spring': platen driven through a spring (determinate peak); "
                    "'velocity': platen moved at constant speed (the paper's mode)", choices=("spring", "velocity")),
    "load_step": Spec("spring loading: increase of F/d per step while the disk is rigid, in units of "
                      "sigma_c (dimensionless)", lo=0.0, hi=0.5, lo_open=True),
    "strain_step": Spec("velocity loading: platen displacement per step over d (dimensionless)",
                        lo=0.0, hi=0.01, lo_open=True),
    "spring_period": Spec("period of a body of the disk's mass on the loading spring, in time steps", lo=2.0),
    "platen_mass_ratio": Spec("mass of the top platen over the disk mass (dimensionless)", lo=0.0, lo_open=True),
    "dt": Spec("time step, s; 'auto' = dt_factor * d0 * sqrt(density / sigma_c)", lo=0.0, lo_open=True),
    "dt_factor": Spec("automatic time step in units of d0 * sqrt(density / sigma_c) "
                      "(dimensionless; used when dt is auto)", lo=0.0, lo_open=True),
    # Measured on an n_v = 40 disk (sigma_p/sigma_c): 0.3 -> 2.637, 1 -> 2.640, 10 -> 4.487 (a critical
    # side outlasts the mechanism's motion), 100 -> no bond ever breaks (docs/model.md); so (0, 1].
    "break_velocity_factor": Spec("opening/sliding speed that breaks a critical side, over the driver speed "
                                  "(dimensionless; at 10 a critical side outlasts the mechanism and sigma_p "
                                  "is 70 % high)", lo=0.0, hi=1.0, lo_open=True),
    "alert_factor": Spec("contact alert distance over d0 (dimensionless)", lo=0.0, lo_open=True),
    "stop_fraction": Spec("stop once sigma_F < stop_fraction * peak and the bond graph has split "
                          "(dimensionless)", lo=0.0, hi=1.0, lo_open=True),
    "fracture_fraction": Spec("the disk has fractured when two bonded fragments hold at least this fraction "
                              "of the cells each; sigma_p is the largest stress up to that step "
                              "(dimensionless)", lo=0.0, hi=0.5, lo_open=True),
    "post_peak_sweeps": Spec("right after a step that broke a bond (or once sigma_F is post_peak_drop below "
                             "the peak after a break), cap NLGS at this many sweeps per step; a capped step "
                             "within post_peak_drop of the peak rewinds and redoes the capped steps uncapped, "
                             "so the peak is never computed capped; 'auto' = never cap", lo=1),
    "post_peak_drop": Spec("margin below the peak: a capped step above (1 - margin) * peak rewinds, and a drop "
                           "below it after a break also starts the cap (dimensionless)", lo=0.0, hi=0.5),
    "post_peak_start": Spec("'break': the post-peak cap starts right after a step that broke a bond; "
                            "'below_peak': only once sigma_F is post_peak_drop below the peak after a break",
                            choices=("below_peak", "break")),
    "full_curve": Spec("run on to max_strain instead of stopping after failure"),
    "max_strain": Spec("end of a full curve and of any velocity-mode run (strain, dimensionless)",
                       lo=0.0, lo_open=True),
    "max_stress_ratio": Spec("spring mode: give up when the spring force exceeds this times sigma_c * d "
                             "(dimensionless)", lo=0.0, lo_open=True),
    "max_steps": Spec("cap on the number of time steps", lo=1),
    "snapshots": Spec("record the contact network at the peak and just before rupture (writes network.parquet)"),
    **{name: SOLVER[name] for name in CRUSH_SOLVER_FIELDS},
}


@dataclass
class Material:
    """σc (Pa): tensile strength of a bonded side; μs: friction of bonded and broken sides;
    bond_law: how a bonded side resists and loses its cohesion, one of :data:`BOND_LAWS`
    (see :mod:`bcm.simulation` for each law)."""

    sigma_c: float = 1e7
    mu_s: float = 0.3
    bond_law: str = "side-plastic"

    def validate(self):
        check(self, MATERIAL, "material.")


@dataclass
class CrushParams:
    """Parameters of a Brazilian crush (SI units); what they do: :mod:`bcm.brazilian`.

    Each field's meaning and range: :data:`CRUSH`; :meth:`validate`, the flags of
    ``bcm crush`` and the workflow's config schema are built from it. The solver defaults are
    :data:`CRUSH_SOLVER` (why they differ from a bare scene's: there).
    """

    sigma_c: float = Material.sigma_c  # Pa, tensile strength of a side
    mu_s: float = Material.mu_s  # friction of bonded and broken sides
    bond_law: str = Material.bond_law  # one of scenes.BOND_LAWS (bcm.simulation, "Bond laws")
    platen_friction: float = 0.3  # platen–cell friction (not given by the paper)
    density: float = 2500.0  # kg/m³ of the cells
    loading: str = "spring"  # "spring" | "velocity"
    load_step: float = 2e-3  # spring: Δ(F/d)/σc per step while the disk is rigid
    strain_step: float = 2e-5  # velocity: platen displacement per step / d
    spring_period: float = 40.0  # steps per oscillation period of a disk-mass body on the loading spring
    platen_mass_ratio: float = 1.0  # platen mass / disk mass
    dt: float | None = None  # s; default dt_factor · d0 · sqrt(density/σc)
    dt_factor: float = 0.01
    break_velocity_factor: float = 0.3  # break speed / driver speed
    tol: float = CRUSH_SOLVER.tol  # Quad norm
    norm: str = CRUSH_SOLVER.norm
    relax: float = CRUSH_SOLVER.relax  # NLGS over-relaxation (1 = plain NLGS)
    order: str = CRUSH_SOLVER.order  # NLGS contact order: "interleaved" | "storage"
    accel: str = CRUSH_SOLVER.accel  # "nncg": NNCG on top of the sweeps; "none": plain NLGS, the paper's
    max_sweeps: int = CRUSH_SOLVER.max_sweeps
    check_every: int = CRUSH_SOLVER.check_every
    strict: bool = CRUSH_SOLVER.strict
    alert_factor: float = 0.05  # alert distance / d0
    stop_fraction: float = 0.5  # stop once σ_F < stop_fraction · peak and the bond graph split
    # The disk has fractured when its bond graph holds two fragments of at least this fraction of
    # the cells each; σp is the largest σ_F up to that step (bcm.brazilian, "Failure").
    fracture_fraction: float = 0.1
    # Past the peak: right after a step that broke a bond, or once a bond has broken
    # and σ_F is post_peak_drop below the running peak, cap NLGS at post_peak_sweeps
    # per step (None: never). The capped steps only carry the run to the failure
    # test: should a capped step's σ_F come within post_peak_drop of the peak, the
    # run rewinds to where the cap began and goes on uncapped (a break re-arms the
    # cap only past a new peak, a drop at once), so no capped step is ever the peak.
    # post_peak_start="below_peak" waits for the drop instead of the break.
    # benchmarks/bench_post_peak.py measures that σp is unchanged
    # (docs/performance.md#the-post-peak-cap): with "break", a margin of 0.01 let one
    # capped step hide a later peak on 1 of 16 disks (-0.06 %); 0.02 changed none of 36.
    post_peak_sweeps: int | None = None
    post_peak_drop: float = 0.02
    post_peak_start: str = "break"
    full_curve: bool = False  # run to max_strain instead of stopping after failure
    max_strain: float = 0.05  # end of a full curve (and of any velocity-mode run)
    max_stress_ratio: float = 30.0  # spring mode: give up when the spring force exceeds this × σc d
    max_steps: int = 200000
    snapshots: bool = False  # record the contact network at the peak and just before rupture

    def validate(self):
        """Check every field against :data:`CRUSH` (:class:`InputError`
        naming it); the fields the solver takes are named ``solver.<field>``, as in a scene."""
        check(self, {k: v for k, v in CRUSH.items() if k not in CRUSH_SOLVER_FIELDS})
        check(self, {k: CRUSH[k] for k in CRUSH_SOLVER_FIELDS}, "solver.")

    @classmethod
    def names(cls):
        return [f.name for f in dataclasses.fields(cls)]


# Set by the workflow for the figures that draw the network (workflow/rules/common.smk), not by the config.
NOT_IN_CONFIG = ("snapshots",)


def crush_schema() -> dict:
    """The ``crush`` block of workflow/schemas/config.schema.yaml: every CrushParams field but
    :data:`NOT_IN_CONFIG`, with its type and its range from :data:`CRUSH`."""
    kinds = field_kinds(CrushParams)
    return {
        "description": "fields of bcm.brazilian.CrushParams (snapshots is set by the workflow)",
        "type": "object",
        "additionalProperties": False,
        "properties": {name: CRUSH[name].json_schema(*kind) for name, kind in kinds.items()
                       if name not in NOT_IN_CONFIG},
    }

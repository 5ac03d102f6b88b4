"""Command-line interface: ``bcm tessellate | crush | run``.

Units are SI throughout (m, Pa, kg/m^3, s).  Exit codes: 0 success; 2 bad
input (argparse errors and every validation error, reported as
``bcm: error: <message>`` before any computation); 1 a
:class:`~bcm.simulation.SimulationError` (``bcm: simulation failed: <msg>``);
130 interrupted.  Output directories are written atomically
(:func:`bcm.io.atomic_output_dir`): after a failure ``--out`` is untouched.

``bcm crush`` exposes every field of :class:`~bcm.brazilian.CrushParams` as
a flag generated from ``dataclasses.fields`` (underscores become dashes), so
a field added to the dataclass appears here without editing this module.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time
import types
import typing
from pathlib import Path

from .scenes import BOND_LAWS

from . import __version__

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class CLIError(Exception):
    """A command-line level input error (reported with exit code 2)."""


# ---------------------------------------------------------------- argument types

def number(text: str) -> float:
    """A float (argparse type; the name shows up in "invalid number value")."""
    return float(text)


def integer(text: str) -> int:
    """An integer, also written as an integral float such as ``2e4``."""
    try:
        return int(text)
    except ValueError:
        x = float(text)
        if not (math.isfinite(x) and x == int(x)):
            raise
        return int(x)


def optional_number(text: str):
    """A float, or ``auto``/``none`` for the automatic default (None)."""
    if text.strip().lower() in ("auto", "none"):
        return None
    return float(text)


optional_number.__name__ = "number"  # argparse: "invalid number value: 'x'"


# ---------------------------------------------------------------- help of the crush flags

# Help of each CrushParams field, with its unit (fields missing here get a generic help).
_CRUSH_HELP = {
    "sigma_c": "tensile strength sigma_c of a bonded side, Pa",
    "mu_s": "friction coefficient mu_s of bonded and broken sides (dimensionless)",
    "bond_law": "how a bonded side resists and breaks: 'side-plastic' (a critical side holds until it opens "
                "or slides), 'side-brittle' (a side breaks in the step a point reaches the tensile threshold or "
                "the side the shear threshold), 'point' (LMGC90's IQS_MOHR_DS_CLB: each end point its own "
                "cohesive Coulomb contact); see bcm.simulation",
    "platen_friction": "platen-cell friction coefficient (dimensionless)",
    "density": "density of the cells, kg/m^3",
    "loading": "'spring': platen driven through a spring (determinate peak); "
               "'velocity': platen moved at constant speed (the paper's mode)",
    "load_step": "spring loading: increase of F/d per step while the disk is rigid, "
                 "in units of sigma_c (dimensionless, in (0, 0.5])",
    "strain_step": "velocity loading: platen displacement per step over d "
                   "(dimensionless, in (0, 0.01])",
    "spring_period": "period of a body of the disk's mass on the loading spring, in time steps (>= 2)",
    "platen_mass_ratio": "mass of the top platen over the disk mass (dimensionless)",
    "dt": "time step, s; 'auto' = dt_factor * d0 * sqrt(density / sigma_c)",
    "dt_factor": "automatic time step in units of d0 * sqrt(density / sigma_c) "
                 "(dimensionless; used when --dt is auto)",
    "break_velocity_factor": "opening/sliding speed that breaks a critical side, "
                             "over the driver speed (dimensionless, in (0, 1]; at 10 a critical side "
                             "outlasts the mechanism and sigma_p is 70 %% high)",
    "tol": "relative tolerance of the NLGS convergence norm (dimensionless)",
    "norm": "convergence norm of the NLGS solver",
    "relax": "NLGS over-relaxation omega (dimensionless, in (0, 1.99]; 1 = plain NLGS)",
    "max_sweeps": "cap on NLGS sweeps per time step",
    "accel": "'nncg': conjugate-gradient acceleration of the NLGS sweeps (same laws, fewer sweeps); "
             "'none': plain NLGS (the paper's method)",
    "order": "NLGS contact order: 'interleaved' (consecutive updates share no body) or 'sorted'",
    "post_peak_sweeps": "right after a step that broke a bond (or once sigma_F is --post-peak-drop below the "
                        "peak after a break), cap NLGS at this many sweeps per step; a capped step within "
                        "--post-peak-drop of the peak rewinds and redoes the capped steps uncapped, so the peak "
                        "is never computed capped; 'auto' = never cap",
    "post_peak_drop": "margin below the peak: a capped step above (1 - margin) * peak rewinds, and a drop "
                      "below it after a break also starts the cap (dimensionless, in [0, 0.5])",
    "post_peak_start": "'break': the post-peak cap starts right after a step that broke a bond; "
                       "'below_peak': only once sigma_F is --post-peak-drop below the peak after a break",
    "check_every": "NLGS sweeps between convergence checks",
    "strict": "a non-converged step is an error (exit code 1) instead of being counted",
    "alert_factor": "contact alert distance over d0 (dimensionless)",
    "stop_fraction": "stop once sigma_F < stop_fraction * peak and the bond graph has split "
                     "(dimensionless, in (0, 1])",
    "fracture_fraction": "the disk has fractured when two bonded fragments hold at least this fraction of "
                         "the cells each; sigma_p is the largest stress up to that step (dimensionless, in (0, 0.5])",
    "full_curve": "run on to --max-strain instead of stopping after failure",
    "max_strain": "end of a full curve and of any velocity-mode run (strain, dimensionless)",
    "max_stress_ratio": "spring mode: give up when the spring force exceeds this times "
                        "sigma_c * d (dimensionless)",
    "max_steps": "cap on the number of time steps",
    "snapshots": "record the contact network at the peak and just before rupture "
                 "(writes network.parquet)",
}
_CRUSH_CHOICES = {"bond_law": BOND_LAWS, "loading": ("spring", "velocity"), "norm": ("bound", "quad"), "post_peak_start": ("below_peak", "break")}
_CRUSH_ALIASES = {"mu_s": ["--mu"]}
# Flags of the tessellation group of `bcm crush` (dest -> flag), to detect name clashes.
_TESS_FLAGS = {"d": "--d", "n_v": "--nv", "d0": "--d0", "lam": "--lam", "seed": "--seed",
               "boundary_sides": "--boundary-sides", "pole": "--pole"}


def _field_kind(tp):
    """(base type, optional) of a dataclass field annotation."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def _crush_param_fields():
    from .brazilian import CrushParams

    hints = typing.get_type_hints(CrushParams)
    return CrushParams, [(f, *_field_kind(hints[f.name])) for f in dataclasses.fields(CrushParams)]


def flag_of(name: str) -> str:
    return "--" + name.replace("_", "-")


def _add_crush_param_flags(parser: argparse.ArgumentParser):
    _, flds = _crush_param_fields()
    group = parser.add_argument_group(
        "crush parameters (every field of bcm.brazilian.CrushParams; SI units)")
    for f, base, optional in flds:
        if f.name in _TESS_FLAGS:
            raise RuntimeError(f"CrushParams field {f.name!r} clashes with a tessellation flag")
        default = f.default if f.default is not dataclasses.MISSING else None
        text = _CRUSH_HELP.get(f.name, f"CrushParams.{f.name} (see bcm.brazilian)")
        names = [flag_of(f.name)] + _CRUSH_ALIASES.get(f.name, [])
        kw = dict(dest=f.name, default=argparse.SUPPRESS)
        if base is bool:
            group.add_argument(*names, action=argparse.BooleanOptionalAction,
                               help=f"{text} (default: {'on' if default else 'off'})", **kw)
            continue
        if base is int:
            kw.update(type=integer, metavar="N")
        elif base is float:
            kw.update(type=optional_number if optional else number, metavar="X")
        elif base is str:
            kw.update(type=str, metavar="NAME")
            if f.name in _CRUSH_CHOICES:
                kw.update(choices=_CRUSH_CHOICES[f.name], metavar=None)
        else:  # an unforeseen annotation: pass the text through, validate() decides
            kw.update(type=str, metavar="VALUE")
        shown = "auto" if default is None else f"{default:g}" if isinstance(default, float) else default
        group.add_argument(*names, help=f"{text} (default: {shown})", **kw)


def _hint(message: str) -> str:
    """Append the flag to a validation message that starts with a parameter name."""
    head = message.split(" ", 1)[0]
    name = head.removeprefix("solver.")
    try:
        _, flds = _crush_param_fields()
        known = {f.name for f, _, _ in flds}
    except Exception:  # pragma: no cover - only a hint
        known = set()
    if name in known:
        return f"{message} ({flag_of(name)})"
    if name in _TESS_FLAGS:
        return f"{message} ({_TESS_FLAGS[name]})"
    return message


# ---------------------------------------------------------------- parser

class _NoAbbrevParser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)


def _add_tessellation_input(parser):
    """``--tessellation FILE`` or the tessellation flags (no defaults: mixing them is an error)."""
    parser.add_argument("--tessellation", type=Path, default=None, metavar="FILE",
                        help="tessellation.parquet written by 'bcm tessellate' or 'bcm crush' "
                             "(instead of the tessellation flags)")
    _add_tessellation_flags(parser, defaults=False)


def _add_tessellation_flags(parser, *, defaults: bool):
    """Tessellation flags; with ``defaults=False`` they default to None (to detect use)."""
    g = parser.add_argument_group("tessellation (SI units)")
    dflt = (lambda v: v) if defaults else (lambda v: None)
    g.add_argument("--d", type=number, default=dflt(0.01), metavar="M",
                   help="disk diameter d, m (default: 0.01)")
    g.add_argument("--nv", dest="n_v", type=integer, default=None, metavar="N",
                   help="number of Voronoi cells n_v (>= 2); give exactly one of --nv and --d0")
    g.add_argument("--d0", type=number, default=None, metavar="M",
                   help="mean cell size d0 = sqrt(S / n_v), m; give exactly one of --nv and --d0")
    g.add_argument("--lam", type=number, default=dflt(0.8), metavar="X",
                   help="RSA minimum seed spacing over d0, in [0, 1) (dimensionless, default: 0.8)")
    g.add_argument("--seed", type=integer, default=dflt(0), metavar="N",
                   help="random seed (non-negative integer, default: 0)")
    g.add_argument("--boundary-sides", type=integer, default=None, metavar="N",
                   help="sides of the disk polygon, even >= 8 "
                        "(default: max(32, 4 ceil(pi d / (8 d0))), i.e. side ~ d0/2)")
    g.add_argument("--pole", choices=("flat", "vertex"), default=dflt("flat"),
                   help="'flat': a flat side against each platen (apothem d/2); "
                        "'vertex': a vertex against each platen (circumradius d/2) (default: flat)")


def _add_out(parser, what: str):
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help=f"output directory ({what}); written atomically, "
                             f"an existing directory is replaced")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bcm", allow_abbrev=False,
        description="Bonded-cell model of particle fracture (Voronoi cells, contact dynamics). "
                    "All quantities in SI units: m, Pa, kg/m^3, s.",
    )
    parser.add_argument("--version", action="version", version=f"bcm {__version__}")
    # No abbreviations: flags are generated from CrushParams, so a prefix that is unique
    # today (--dens) could become ambiguous when a field is added.
    sub = parser.add_subparsers(dest="command", metavar="COMMAND",
                                parser_class=_NoAbbrevParser)

    p = sub.add_parser("tessellate", help="cut a disk into Voronoi cells",
                       description="Cut a polygonal disk of diameter d (m) into Voronoi cells "
                                   "seeded by random sequential addition.")
    _add_tessellation_flags(p, defaults=True)
    _add_out(p, "tessellation.parquet, summary.json")
    p.set_defaults(func=cmd_tessellate)

    p = sub.add_parser("crush", help="Brazilian test: crush a bonded-cell disk between platens",
                       description="Crush a bonded-cell disk between two rigid platens. Give a "
                                   "tessellation by its flags or by --tessellation FILE. SI units "
                                   "(m, Pa, kg/m^3, s).")
    _add_tessellation_input(p)
    _add_crush_param_flags(p)
    _add_out(p, "series.parquet, summary.json, bonds.parquet, tessellation.parquet, "
                "network.parquet with --snapshots, stress_strain.png with --plot")
    p.add_argument("--plot", action="store_true",
                   help="also write stress_strain.png (sigma_F / sigma_c against strain)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=cmd_crush)

    p = sub.add_parser("run", help="run a general scene from a YAML/JSON file",
                       description="Run a scene file (YAML or JSON, SI units: m, Pa, kg/m^3, s, "
                                   "m/s^2; see bcm.scenes.Scene.from_dict).")
    p.add_argument("scene", type=Path, metavar="SCENE", help="scene file (.yaml, .yml or .json)")
    p.add_argument("--steps", type=integer, default=None, metavar="N",
                   help="number of time steps (default: the scene's 'steps')")
    _add_out(p, "series.parquet, bodies.parquet, bonds.parquet, summary.json")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=cmd_run)

    from .cli_limit import add_limit_parser

    add_limit_parser(sub)
    return parser


# ---------------------------------------------------------------- helpers

def _check_out(out: Path):
    if out.exists() and not out.is_dir():
        raise CLIError(f"--out {str(out)!r} exists and is not a directory")


class _StatusLine:
    """A status line on stderr, refreshed at most every ``every`` seconds."""

    def __init__(self, enabled: bool, every: float = 0.5):
        self.enabled = enabled and sys.stderr is not None
        self.every, self.last, self.text, self.pending = every, -math.inf, None, False

    def __call__(self, text: str):
        if not self.enabled:
            return
        self.text, self.pending = text, True
        now = time.perf_counter()
        if now - self.last >= self.every:
            self._write()
            self.last = now

    def _write(self):
        sys.stderr.write("\r" + self.text[:120].ljust(120))
        sys.stderr.flush()
        self.pending = False

    def close(self):
        if self.enabled and self.text is not None:
            if self.pending:  # show the last state
                self._write()
            sys.stderr.write("\n")
            sys.stderr.flush()


def _generate(args):
    from .tessellation import generate

    kw = dict(n_v=args.n_v, d0=args.d0, lam=args.lam, seed=args.seed, pole=args.pole)
    if args.boundary_sides is not None:
        kw["boundary_sides"] = args.boundary_sides
    try:  # generate() validates its inputs first; it also fails (ValueError) past RSA jamming
        return generate(args.d, **kw)
    except ValueError as exc:
        raise CLIError(str(exc)) from exc


def _check_nv_d0(args):
    if (args.n_v is None) == (args.d0 is None):
        raise CLIError("give exactly one of --nv and --d0"
                       + (" (or --tessellation FILE)" if args.command == "crush" else ""))


def _meta(kind: str) -> dict:
    return {"kind": kind, "version": __version__}


# ---------------------------------------------------------------- commands

def cmd_tessellate(args) -> int:
    from .io import atomic_output_dir, save_tessellation, write_json

    _check_out(args.out)
    _check_nv_d0(args)
    tess = _generate(args)
    p = tess.params
    summary = dict(params=p, n_cells=tess.n_cells, n_sides=len(tess.sides),
                   n_short_sides=p["n_short_sides"], min_side_over_d0=p["min_side_over_d0"],
                   n_rim_cells=int(tess.is_rim.sum()), version=__version__, command=args.argv)
    with atomic_output_dir(args.out) as tmp:
        save_tessellation(tess, tmp / "tessellation.parquet")
        write_json(summary, tmp / "summary.json")
    print(f"tessellation: {tess.n_cells} cells, {len(tess.sides)} sides, shortest side "
          f"{p['min_side_over_d0']:.1e} d0 -> {args.out}")
    return EXIT_OK


def _crush_params(args):
    CrushParams, flds = _crush_param_fields()
    given = {f.name: getattr(args, f.name) for f, _, _ in flds if hasattr(args, f.name)}
    params = CrushParams(**given)
    params.validate()
    return params


def cmd_crush(args) -> int:
    from .brazilian import crush
    from .io import atomic_output_dir, load_tessellation, save_tessellation, write_json, write_parquet

    _check_out(args.out)
    if args.tessellation is not None:
        used = [_TESS_FLAGS[k] for k in _TESS_FLAGS if getattr(args, k) is not None]
        if used:
            raise CLIError(f"--tessellation cannot be combined with {', '.join(used)}")
        if not args.tessellation.is_file():
            raise CLIError(f"--tessellation {str(args.tessellation)!r}: no such file")
    else:
        for name, value in (("d", 0.01), ("lam", 0.8), ("seed", 0), ("pole", "flat")):
            if getattr(args, name) is None:
                setattr(args, name, value)
        _check_nv_d0(args)
    params = _crush_params(args)  # validated before any computation
    if args.tessellation is not None:
        try:
            tess = load_tessellation(args.tessellation)
        except ValueError as exc:
            raise CLIError(f"--tessellation: {exc}") from exc
    else:
        tess = _generate(args)

    res = crush(tess, params, progress=not args.quiet)
    s = res.summary
    s["command"] = args.argv
    if args.tessellation is not None:
        s["tessellation_file"] = os.fspath(args.tessellation)
    with atomic_output_dir(args.out) as tmp:
        write_parquet(res.series, tmp / "series.parquet", _meta("bcm.crush.series"))
        write_parquet(res.bonds, tmp / "bonds.parquet", _meta("bcm.crush.bonds"))
        save_tessellation(tess, tmp / "tessellation.parquet")
        if params.snapshots:
            if res.network is not None:
                write_parquet(res.network, tmp / "network.parquet", _meta("bcm.crush.network"))
            else:
                print("bcm: warning: no contact-network snapshot was recorded", file=sys.stderr)
        if args.plot:
            plot_stress_strain(res.series, s, tmp / "stress_strain.png")
        write_json(s, tmp / "summary.json")
    line = (f"sigma_p = {s['sigma_p']:.2e} Pa (sigma_p/sigma_c = {s['sigma_p_over_sigma_c']:.3f}) "
            f"at strain {s['strain_at_peak']:.1e}; {s['broken_bonds']} of {s['bonds']} bonds broken, "
            f"{s['fragments']} fragments; {s['nonconverged_steps']} non-converged steps; ")
    if s.get("status") != "failed":
        line += f"status {s.get('status')}; "
    print(line + f"{s['wall_time']:.1f} s -> {args.out}")
    return EXIT_OK


def plot_stress_strain(series, summary, path):
    """sigma_F / sigma_c against strain, peak marked (Agg, no global pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    sc = summary["params"]["sigma_c"]
    fig = Figure(figsize=(5.0, 3.6), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.plot(series["strain"], series["sigma_F"] / sc, lw=1.2, color="C0", label=r"$\sigma_F/\sigma_c$")
    if summary.get("peak_step", -1) >= 0:
        ax.plot([summary["strain_at_peak"]], [summary["sigma_p_over_sigma_c"]], "o", color="C3",
                label=rf"peak $\sigma_p/\sigma_c$ = {summary['sigma_p_over_sigma_c']:.3f}")
    ax.set_xlabel(r"strain $\varepsilon$")
    ax.set_ylabel(r"$\sigma_F/\sigma_c$")
    t = summary.get("tessellation", {})
    ax.set_title(f"n_v = {t.get('n_v')}, lam = {t.get('lam')}, seed = {t.get('seed')}", fontsize=9)
    ax.legend(fontsize=8, frameon=False)
    fig.savefig(path, dpi=150)


def cmd_run(args) -> int:
    import yaml

    from .io import atomic_output_dir, write_json, write_parquet
    from .scenes import InputError, load_scene
    from .simulation import run_scene

    _check_out(args.out)
    if args.steps is not None and args.steps < 0:
        raise CLIError(f"--steps must be an integer >= 0, got {args.steps}")
    try:
        scene = load_scene(args.scene)
    except InputError:
        raise
    except yaml.YAMLError as exc:
        raise CLIError(f"cannot parse scene file {str(args.scene)!r}: {exc}") from exc
    except (ValueError, TypeError, KeyError, AttributeError) as exc:  # malformed data in from_dict
        raise CLIError(f"invalid scene file {str(args.scene)!r}: {exc}") from exc
    steps = scene.steps if args.steps is None else args.steps
    try:
        sim = scene.compile()  # validates, then builds the arrays
    except ValueError as exc:  # InputError included
        raise CLIError(str(exc)) from exc
    status = _StatusLine(not args.quiet)
    try:
        series, bodies, bonds, summary = run_scene(sim, steps, progress=status)
    finally:
        status.close()
    summary.update(scene_file=os.fspath(args.scene), version=__version__, command=args.argv)
    with atomic_output_dir(args.out) as tmp:
        write_parquet(series, tmp / "series.parquet", _meta("bcm.run.series"))
        write_parquet(bodies, tmp / "bodies.parquet", _meta("bcm.run.bodies"))
        write_parquet(bonds, tmp / "bonds.parquet", _meta("bcm.run.bonds"))
        write_json(summary, tmp / "summary.json")
    print(f"run: {steps} steps, {summary['bodies']} bodies, {summary['broken_bonds']} of "
          f"{summary['bonds']} bonds broken, {summary['fragments']} fragments; "
          f"{summary['nonconverged_steps']} non-converged steps; final kinetic energy "
          f"{summary['final_kinetic_energy']:.2e} J/m; {summary['wall_time']:.1f} s -> {args.out}")
    return EXIT_OK


# ---------------------------------------------------------------- entry point

def main(argv=None) -> int:
    """Run the CLI; return the exit code (0 ok, 1 simulation failed, 2 bad input)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, argparse errors
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else EXIT_USAGE)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    args.argv = ["bcm", *argv]

    from .scenes import InputError
    from .simulation import SimulationError

    try:
        return args.func(args)
    except (CLIError, InputError) as exc:
        print(f"bcm: error: {_hint(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except SimulationError as exc:
        print(f"bcm: simulation failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("bcm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    raise SystemExit(main())

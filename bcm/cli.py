"""Command-line interface: ``bcm tessellate | crush | run | limit`` (``limit``: :mod:`bcm.cli_limit`).

Units are SI throughout (m, Pa, kg/m^3, s).  Exit codes: 0 success; 2 bad
input (argparse errors and every validation error, reported as
``bcm: error: <message>`` before any computation); 1 a
:class:`~bcm.simulation.SimulationError` (``bcm: simulation failed: <msg>``);
130 interrupted.  Output directories are written atomically
(:func:`bcm.io.atomic_output_dir`): after a failure ``--out`` is untouched.

``bcm crush`` exposes every field of :class:`~bcm.brazilian.CrushParams` as
a flag generated from ``dataclasses.fields`` (underscores become dashes), its
type, choices, range and help from :data:`bcm.params.CRUSH`, so a field added
to the dataclass and the table appears here without editing this module.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

from . import __version__
from .cli_common import (EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, TESS_FLAGS, CLIError,
                         add_param_flag, add_tessellation_flags, add_tessellation_input, check_nv_d0,
                         check_out, check_tessellation_input, flag_of, generate_from_args, integer,
                         tessellation_from_args)
from .params import CRUSH, field_kinds
from .progress import ProgressLine

# ---------------------------------------------------------------- the crush flags

def _add_crush_param_flags(parser: argparse.ArgumentParser):
    from .brazilian import CrushParams

    group = parser.add_argument_group(
        "crush parameters (every field of bcm.brazilian.CrushParams; SI units)")
    kinds = field_kinds(CrushParams)
    for f in dataclasses.fields(CrushParams):
        if f.name in TESS_FLAGS:
            raise RuntimeError(f"CrushParams field {f.name!r} clashes with a tessellation flag")
        add_param_flag(group, f.name, CRUSH[f.name], *kinds[f.name], f.default)


def _hint(message: str) -> str:
    """Append the flag to a validation message that starts with a parameter name."""
    name = message.split(" ", 1)[0].removeprefix("solver.")
    if name in CRUSH:
        return f"{message} ({flag_of(name)})"
    if name in TESS_FLAGS:
        return f"{message} ({TESS_FLAGS[name]})"
    return message


# ---------------------------------------------------------------- parser

class _NoAbbrevParser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)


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
    add_tessellation_flags(p, defaults=True)
    _add_out(p, "tessellation.parquet, summary.json")
    p.set_defaults(func=cmd_tessellate)

    p = sub.add_parser("crush", help="Brazilian test: crush a bonded-cell disk between platens",
                       description="Crush a bonded-cell disk between two rigid platens. Give a "
                                   "tessellation by its flags or by --tessellation FILE. SI units "
                                   "(m, Pa, kg/m^3, s).")
    add_tessellation_input(p)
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

def _meta(kind: str) -> dict:
    return {"kind": kind, "version": __version__}


# ---------------------------------------------------------------- commands

def cmd_tessellate(args) -> int:
    from .io import atomic_output_dir, save_tessellation, write_json

    check_out(args.out)
    check_nv_d0(args)
    tess = generate_from_args(args)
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
    from .brazilian import CrushParams

    params = CrushParams(**{name: getattr(args, name) for name in CrushParams.names() if hasattr(args, name)})
    params.validate()
    return params


def cmd_crush(args) -> int:
    from .brazilian import crush
    from .io import atomic_output_dir, save_tessellation, write_json, write_parquet

    check_out(args.out)
    check_tessellation_input(args)
    params = _crush_params(args)  # validated before any computation
    tess = tessellation_from_args(args)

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

    check_out(args.out)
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
    status = ProgressLine(not args.quiet)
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

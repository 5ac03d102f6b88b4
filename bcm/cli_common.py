"""What the commands of the CLI share (:mod:`bcm.cli`, :mod:`bcm.cli_limit`).

Exit codes, argument types, the flags of parameters built from their :class:`~bcm.params.Spec`
(type, choices, help with range and default), and the tessellation input: the tessellation flags
or ``--tessellation FILE``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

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


def optional_integer(text: str):
    """An integer (as :func:`integer`), or ``auto``/``none`` for the automatic default (None)."""
    if text.strip().lower() in ("auto", "none"):
        return None
    return integer(text)


optional_integer.__name__ = "integer"


def flag_of(name: str) -> str:
    return "--" + name.replace("_", "-")


# ---------------------------------------------------------------- parameter flags

# Second names of parameter flags.
ALIASES = {"mu_s": ("--mu",)}


def add_param_flag(group, name: str, spec, base, optional: bool, default):
    """The flag of parameter ``name`` (a field of type ``base``, ``optional`` if it may be None):
    type, choices and help from ``spec``, the default shown in the help. Not given, the flag
    leaves ``name`` out of the namespace, so the dataclass's default applies."""
    text = spec.help.replace("%", "%%")
    names = [flag_of(name), *ALIASES.get(name, ())]
    kw = dict(dest=name, default=argparse.SUPPRESS)
    if base is bool:
        group.add_argument(*names, action=argparse.BooleanOptionalAction,
                           help=f"{text} (default: {'on' if default else 'off'})", **kw)
        return
    if spec.choices is not None:
        kw.update(choices=spec.choices)
    elif base is int:
        kw.update(type=optional_integer if optional else integer, metavar="N")
    elif base is float:
        kw.update(type=optional_number if optional else number, metavar="X")
    else:  # an unforeseen annotation: pass the text through, validate() decides
        kw.update(type=str, metavar="VALUE")
    shown = "auto" if default is None else f"{default:g}" if isinstance(default, float) else default
    parts = [spec.bounds()] if spec.choices is None and spec.bounds() else []
    parts.append(f"default: {shown}")
    group.add_argument(*names, help=f"{text} ({'; '.join(parts)})", **kw)


# ---------------------------------------------------------------- tessellation input

# Flags of the tessellation (dest -> flag) and the defaults of those the flags default.
TESS_FLAGS = {"d": "--d", "n_v": "--nv", "d0": "--d0", "lam": "--lam", "seed": "--seed",
              "boundary_sides": "--boundary-sides", "pole": "--pole"}
TESS_DEFAULTS = {"d": 0.01, "lam": 0.8, "seed": 0, "pole": "flat"}


def add_tessellation_flags(parser, *, defaults: bool):
    """Tessellation flags; with ``defaults=False`` they default to None (to detect use)."""
    g = parser.add_argument_group("tessellation (SI units)")
    dflt = TESS_DEFAULTS.get if defaults else (lambda name: None)
    g.add_argument("--d", type=number, default=dflt("d"), metavar="M",
                   help=f"disk diameter d, m (default: {TESS_DEFAULTS['d']:g})")
    g.add_argument("--nv", dest="n_v", type=integer, default=None, metavar="N",
                   help="number of Voronoi cells n_v (>= 2); give exactly one of --nv and --d0")
    g.add_argument("--d0", type=number, default=None, metavar="M",
                   help="mean cell size d0 = sqrt(S / n_v), m; give exactly one of --nv and --d0")
    g.add_argument("--lam", type=number, default=dflt("lam"), metavar="X",
                   help=f"RSA minimum seed spacing over d0, in [0, 1) (dimensionless, "
                        f"default: {TESS_DEFAULTS['lam']:g})")
    g.add_argument("--seed", type=integer, default=dflt("seed"), metavar="N",
                   help=f"random seed (non-negative integer, default: {TESS_DEFAULTS['seed']})")
    g.add_argument("--boundary-sides", type=integer, default=None, metavar="N",
                   help="sides of the disk polygon, even >= 8 "
                        "(default: max(32, 4 ceil(pi d / (8 d0))), i.e. side ~ d0/2)")
    g.add_argument("--pole", choices=("flat", "vertex"), default=dflt("pole"),
                   help="'flat': a flat side against each platen (apothem d/2); "
                        f"'vertex': a vertex against each platen (circumradius d/2) "
                        f"(default: {TESS_DEFAULTS['pole']})")


def add_tessellation_input(parser):
    """``--tessellation FILE`` or the tessellation flags (no defaults: mixing them is an error)."""
    parser.add_argument("--tessellation", type=Path, default=None, metavar="FILE",
                        help="tessellation.parquet written by 'bcm tessellate' or 'bcm crush' "
                             "(instead of the tessellation flags)")
    add_tessellation_flags(parser, defaults=False)


def check_nv_d0(args):
    if (args.n_v is None) == (args.d0 is None):
        raise CLIError("give exactly one of --nv and --d0"
                       + (" (or --tessellation FILE)" if hasattr(args, "tessellation") else ""))


def check_tessellation_input(args):
    """Check the tessellation input of a command with :func:`add_tessellation_input` before any
    computation: the file exists and no flag comes with it, or the flags (defaults filled in)."""
    if args.tessellation is not None:
        used = [TESS_FLAGS[k] for k in TESS_FLAGS if getattr(args, k) is not None]
        if used:
            raise CLIError(f"--tessellation cannot be combined with {', '.join(used)}")
        if not args.tessellation.is_file():
            raise CLIError(f"--tessellation {str(args.tessellation)!r}: no such file")
        return
    for name, value in TESS_DEFAULTS.items():
        if getattr(args, name) is None:
            setattr(args, name, value)
    check_nv_d0(args)


def generate_from_args(args):
    """The tessellation the flags describe."""
    from .tessellation import generate

    kw = dict(n_v=args.n_v, d0=args.d0, lam=args.lam, seed=args.seed, pole=args.pole)
    if args.boundary_sides is not None:
        kw["boundary_sides"] = args.boundary_sides
    try:  # generate() validates its inputs first; it also fails (ValueError) past RSA jamming
        return generate(args.d, **kw)
    except ValueError as exc:
        raise CLIError(str(exc)) from exc


def tessellation_from_args(args):
    """The tessellation of a checked input (:func:`check_tessellation_input`): loaded or generated."""
    if args.tessellation is None:
        return generate_from_args(args)
    from .io import load_tessellation

    try:
        return load_tessellation(args.tessellation)
    except ValueError as exc:
        raise CLIError(f"--tessellation: {exc}") from exc


def check_out(out: Path):
    if out.exists() and not out.is_dir():
        raise CLIError(f"--out {str(out)!r} exists and is not a directory")

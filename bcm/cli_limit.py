"""``bcm limit``: the rigid-block limit-analysis bound of a disk (instant strength estimate).

Wiring (in :func:`bcm.cli.build_parser`)::

    from .cli_limit import add_limit_parser
    add_limit_parser(sub)

Prints ``sigma_LP = ... Pa (sigma_LP/sigma_c = ...)`` or ``unbounded`` and,
with ``--out DIR``, writes ``DIR/summary.json`` (atomically). Any
quasi-static crush of the same disk has σp ≤ σ_LP (see :mod:`bcm.limit`).
Exit codes as in :mod:`bcm.cli`: 0 for a bounded *or* unbounded LP (both are
answers), 1 when HiGHS reports infeasible/error, 2 for bad input.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

from .cli_common import (EXIT_FAILED, EXIT_OK, add_param_flag, add_tessellation_input, check_out,
                         check_tessellation_input, tessellation_from_args)
from .params import CRUSH, field_kinds


# The crush parameters the LP takes: their flags, defaults, ranges and help are a crush's.
LIMIT_PARAMS = ("sigma_c", "mu_s", "platen_friction")


def add_limit_parser(subparsers):
    from .brazilian import CrushParams

    p = subparsers.add_parser(
        "limit", help="limit-analysis upper bound of the platen force (LP, HiGHS)",
        description="Rigid-block limit analysis of a bonded-cell disk between two platens: "
                    "maximise the platen force over all statically admissible force states "
                    "(cell equilibrium, side yield conditions of the crush engine, Coulomb "
                    "platen contacts). Every quasi-static crush of the same disk has "
                    "sigma_p <= sigma_LP. Prints the bound or 'unbounded'. SI units.")
    add_tessellation_input(p)
    g = p.add_argument_group("material (SI units)")
    kinds = field_kinds(CrushParams)
    for name in LIMIT_PARAMS:
        add_param_flag(g, name, CRUSH[name], *kinds[name], getattr(CrushParams, name))
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="also write DIR/summary.json (directory written atomically, replaced if it exists)")
    p.set_defaults(func=cmd_limit)
    return p


def cmd_limit(args) -> int:
    from . import __version__
    from .brazilian import CrushParams
    from .io import atomic_output_dir, write_json
    from .limit import limit_load

    if args.out is not None:
        check_out(args.out)
    params = CrushParams(**{name: getattr(args, name) for name in LIMIT_PARAMS if hasattr(args, name)})
    params.validate()
    check_tessellation_input(args)
    tess = tessellation_from_args(args)
    sigma_c, mu_s, platen_friction = params.sigma_c, params.mu_s, params.platen_friction
    t0 = time.perf_counter()
    res = limit_load(tess, sigma_c, mu_s, platen_friction)
    wall = time.perf_counter() - t0
    summary = dict(
        status=res.status, force=res.force, sigma_lp=res.sigma, sigma_lp_over_sigma_c=res.sigma_over_sigma_c,
        sigma_c=sigma_c, mu_s=mu_s, platen_friction=platen_friction,
        n_variables=res.n_variables, n_constraints=res.n_constraints, message=res.message, wall_time=wall,
        n_cells=int(tess.n_cells), n_bonds=int(len(tess.sides)), tessellation=dict(tess.params),
        version=__version__, command=getattr(args, "argv", None),
    )
    if args.tessellation is not None:
        summary["tessellation_file"] = os.fspath(args.tessellation)
    if args.out is not None:
        with atomic_output_dir(args.out) as tmp:
            write_json(summary, tmp / "summary.json")
    dest = f" -> {args.out}" if args.out is not None else ""
    if res.status == "bounded" and math.isfinite(res.force):
        print(f"sigma_LP = {res.sigma:.4e} Pa (sigma_LP/sigma_c = {res.sigma_over_sigma_c:.4f}); "
              f"limit force {res.force:.4e} N/m; {tess.n_cells} cells, {res.n_variables} unknowns; "
              f"{wall:.2f} s{dest}")
        return EXIT_OK
    if res.status == "unbounded":
        print(f"unbounded (no finite limit load at mu_s = {mu_s:g}, platen friction "
              f"{platen_friction:g}: frictional struts carry any load); {tess.n_cells} cells; "
              f"{wall:.2f} s{dest}")
        return EXIT_OK
    print(f"bcm: limit analysis failed: {res.status}: {res.message}", file=sys.stderr)
    return EXIT_FAILED

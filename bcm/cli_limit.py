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
import time
from pathlib import Path


def add_limit_parser(subparsers):
    from .cli import _add_tessellation_input, number

    p = subparsers.add_parser(
        "limit", help="limit-analysis upper bound of the platen force (LP, HiGHS)",
        description="Rigid-block limit analysis of a bonded-cell disk between two platens: "
                    "maximise the platen force over all statically admissible force states "
                    "(cell equilibrium, side yield conditions of the crush engine, Coulomb "
                    "platen contacts). Every quasi-static crush of the same disk has "
                    "sigma_p <= sigma_LP. Prints the bound or 'unbounded'. SI units.")
    _add_tessellation_input(p)
    g = p.add_argument_group("material (SI units)")
    g.add_argument("--sigma-c", dest="sigma_c", type=number, default=1e7, metavar="X",
                   help="tensile strength sigma_c of a bonded side, Pa (default: 1e+07)")
    g.add_argument("--mu-s", "--mu", dest="mu_s", type=number, default=0.3, metavar="X",
                   help="friction coefficient mu_s of the sides (default: 0.3)")
    g.add_argument("--platen-friction", dest="platen_friction", type=number, default=0.3, metavar="X",
                   help="platen-cell friction coefficient (default: 0.3)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="also write DIR/summary.json (directory written atomically, replaced if it exists)")
    p.set_defaults(func=cmd_limit)
    return p


def cmd_limit(args) -> int:
    from . import __version__
    from .cli import EXIT_FAILED, EXIT_OK, CLIError, _check_nv_d0, _check_out, _generate, _TESS_FLAGS
    from .io import atomic_output_dir, load_tessellation, write_json
    from .limit import limit_load
    from .scenes import _finite_number

    if args.out is not None:
        _check_out(args.out)
    _finite_number("sigma_c", args.sigma_c, lo=0.0, lo_open=True)
    _finite_number("mu_s", args.mu_s, lo=0.0)
    _finite_number("platen_friction", args.platen_friction, lo=0.0)
    if args.tessellation is not None:
        used = [_TESS_FLAGS[k] for k in _TESS_FLAGS if getattr(args, k, None) is not None]
        if used:
            raise CLIError(f"--tessellation cannot be combined with {', '.join(used)}")
        if not args.tessellation.is_file():
            raise CLIError(f"--tessellation {str(args.tessellation)!r}: no such file")
        try:
            tess = load_tessellation(args.tessellation)
        except ValueError as exc:
            raise CLIError(f"--tessellation: {exc}") from exc
    else:
        for name, value in (("d", 0.01), ("lam", 0.8), ("seed", 0), ("pole", "flat")):
            if getattr(args, name) is None:
                setattr(args, name, value)
        if not hasattr(args, "command"):
            args.command = "limit"
        _check_nv_d0(args)
        tess = _generate(args)
    t0 = time.perf_counter()
    res = limit_load(tess, args.sigma_c, args.mu_s, args.platen_friction)
    wall = time.perf_counter() - t0
    summary = dict(
        status=res.status, force=res.force, sigma_lp=res.sigma, sigma_lp_over_sigma_c=res.sigma_over_sigma_c,
        sigma_c=args.sigma_c, mu_s=args.mu_s, platen_friction=args.platen_friction,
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
        print(f"unbounded (no finite limit load at mu_s = {args.mu_s:g}, platen friction "
              f"{args.platen_friction:g}: frictional struts carry any load); {tess.n_cells} cells; "
              f"{wall:.2f} s{dest}")
        return EXIT_OK
    print(f"bcm: limit analysis failed: {res.status}: {res.message}", file=__import__("sys").stderr)
    return EXIT_FAILED

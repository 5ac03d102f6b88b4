"""The NLGS kernel of this tree against the kernel of another git revision, in one process.

Loads ``bcm/solver.py`` as it is at ``--base`` (default HEAD) next to the working tree's,
runs both ``nlgs`` on the same packed state of a loaded disk (the production layout, as in
``bench_sweep.py``), checks that both give bit-identical impulses and velocities, and
prints ns per contact point for each and their ratio; where they differ, the largest impulse
difference relative to the largest impulse. The two kernels alternate run by run,
so a busy machine slows both alike; best and median of ``--repeats`` runs are shown.

    python benchmarks/bench_kernel_ab.py [--base REV] [--nv 1000] [--sweeps 2000] [--repeats 40] [--accel]
        [--bond-law side-plastic]
"""

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)
from bench_sweep import loaded_sim, packed_arrays  # noqa: E402

from bcm.scenes import BOND_LAWS  # noqa: E402
from bcm.solver import interleaved_order  # noqa: E402
from bcm.solver import nlgs as nlgs_tree  # noqa: E402


def solver_at(rev):
    """``bcm/solver.py`` at git revision ``rev``, imported as a module of its own."""
    sha = subprocess.run(["git", "-C", ROOT, "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}"],
                         capture_output=True, text=True)
    if sha.returncode != 0:
        sys.exit(f"--base: {rev!r} is not a commit of this repository")
    src = subprocess.run(["git", "-C", ROOT, "show", f"{sha.stdout.strip()}:bcm/solver.py"], capture_output=True, text=True)
    if src.returncode != 0:
        sys.exit(f"--base: git cannot show bcm/solver.py at {rev!r}: {src.stderr.strip()}")
    # one file per revision, so Numba's cache of its kernels is reused from run to run
    folder = os.path.join(tempfile.gettempdir(), "bcm_kernel_ab")
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"solver_{sha.stdout.strip()[:12]}.py")
    if not os.path.exists(path):
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w") as f:
            f.write(src.stdout)
        os.replace(tmp, path)
    name = os.path.splitext(os.path.basename(path))[0]
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # Numba's cached kernels find their module by name
    spec.loader.exec_module(mod)
    return mod


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default="HEAD", help="git revision of the kernel to compare against (default HEAD)")
    ap.add_argument("--nv", type=int, default=1000)
    ap.add_argument("--sweeps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=40)
    ap.add_argument("--accel", action="store_true", help="with the NNCG extrapolation (the default solver)")
    ap.add_argument("--bond-law", default="side-plastic", choices=BOND_LAWS,
                    help="the disk's bond law (point laws: every bond element is a one-point unit)")
    args = ap.parse_args(argv)
    for name, low in (("nv", 20), ("sweeps", 1), ("repeats", 1)):
        if getattr(args, name) < low:
            ap.error(f"--{name} must be >= {low}, got {getattr(args, name)}")
    base = solver_at(args.base)
    sim = loaded_sim(args.nv, bond_law=args.bond_law)
    ne, s = sim.ne, sim.s
    order = np.empty(ne, dtype=np.int64)
    interleaved_order(ne, sim.ea, sim.eb, sim.nb, order)
    arrays, r_start = packed_arrays(sim, order)
    seq = np.arange(ne, dtype=np.int64)
    npoints = int(sim.npts[:ne].sum())
    accel = 1 if args.accel else 0

    def runner(f):
        # a kernel that takes None for "storage order" gets None (its production call), else arange
        def run(n, order_arg):
            r = r_start.copy()
            vel = sim.vel.copy()
            t = time.perf_counter()
            out = f(ne, order_arg, *arrays, r, vel, sim.inv_m, 0.0, n, 10, False, s.vscale, 1.0, accel)
            return time.perf_counter() - t, r, vel, out
        try:
            run(1, None)
            arg = None
        except Exception:  # an older kernel without the storage-order specialisation
            arg = seq
        return lambda n: run(n, arg), ("None" if arg is None else "an index array")

    run_base, how_base = runner(base.nlgs)
    run_tree, how_tree = runner(nlgs_tree)
    _, rb, vb, ob = run_base(60)
    _, rt, vt, ot = run_tree(60)
    same = np.array_equal(rb, rt) and np.array_equal(vb, vt) and ob == ot
    rel = float(np.max(np.abs(rb - rt)) / max(np.max(np.abs(rb)), 1e-300))
    tb, tt = [], []
    for _ in range(args.repeats):
        tb.append(run_base(args.sweeps)[0])
        tt.append(run_tree(args.sweeps)[0])
    per = lambda t: t * 1e9 / (args.sweeps * npoints)  # noqa: E731
    print(f"n_v = {args.nv}, {args.bond_law}: {ne} elements, {npoints} contact points; {args.sweeps} sweeps "
          f"({'NNCG' if accel else 'plain NLGS'}), {args.repeats} runs each, alternating")
    print(f"  bit-identical impulses and velocities after 60 sweeps: {same}"
          + ("" if same else f" (largest impulse difference {rel:.1e} of the largest impulse)"))
    print(f"  {args.base:>12} (order {how_base}): best {per(min(tb)):.2f}, median {per(np.median(tb)):.2f} ns per contact point")
    print(f"  {'this tree':>12} (order {how_tree}): best {per(min(tt)):.2f}, median {per(np.median(tt)):.2f} ns per contact point")
    print(f"  speed-up of this tree: {min(tb) / min(tt):.3f} (best), {np.median(tb) / np.median(tt):.3f} (median)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())

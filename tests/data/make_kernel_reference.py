"""Write tests/data/kernel_reference.json: an NLGS kernel of the git history on a stored state.

The state: a point-law disk (n_v = 40, every bond element a one-point unit) after 150 load
steps, packed in the production layout (benchmarks/bench_sweep.py). On it, 60 plain-NLGS sweeps
of ``bcm/solver.py`` at commit ``REV``, the last commit whose one-point units always ran the
full local solve (before the closed-sticking fast path). The file holds the state (the kernel's
inputs) and the kernel's impulses after the sweeps, so that
tests/test_benchmarks.py compares this tree's kernel with that one without the git history.
Run once, from a clone that has ``REV``:

    python tests/data/make_kernel_reference.py
"""

import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
from bench_kernel_ab import solver_at  # noqa: E402
from bench_sweep import loaded_sim, packed_arrays  # noqa: E402

from bcm.solver import interleaved_order  # noqa: E402

REV = "e4645c2"
NV, BOND_LAW, SWEEPS = 40, "point", 60
NAMES = ("ea", "eb", "npts", "J", "W", "Wi", "gv", "coh", "mu")
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "kernel_reference.json")


def state():
    """The kernel's inputs on the loaded disk: {name: array} and vscale."""
    sim = loaded_sim(NV, bond_law=BOND_LAW)
    order = np.empty(sim.ne, dtype=np.int64)
    interleaved_order(sim.ne, sim.ea, sim.eb, sim.nb, order)
    arrays, r = packed_arrays(sim, order)
    return {**dict(zip(NAMES, arrays)), "r": r, "vel": sim.vel.copy(), "inv_m": sim.inv_m.copy()}, float(sim.s.vscale)


def sweep(nlgs, inputs, vscale, order):
    """``SWEEPS`` plain-NLGS sweeps of ``nlgs`` on a copy of ``inputs``: (r, vel, returned)."""
    r, vel = inputs["r"].copy(), inputs["vel"].copy()
    ne = len(inputs["ea"])
    out = nlgs(ne, order, *(inputs[k] for k in NAMES), r, vel, inputs["inv_m"], 0.0, SWEEPS, 10, False, vscale, 1.0, 0)
    return r, vel, out


def main():
    inputs, vscale = state()
    r, _, out = sweep(solver_at(REV).nlgs, inputs, vscale, None)  # None: the arrays' own order
    doc = {
        "produced_by": "python tests/data/make_kernel_reference.py (its docstring says what it holds)",
        "kernel_commit": REV,
        "nv": NV,
        "bond_law": BOND_LAW,
        "sweeps": SWEEPS,
        "vscale": vscale,
        "inputs": {k: {"dtype": str(v.dtype), "shape": list(v.shape), "values": v.ravel().tolist()} for k, v in inputs.items()},
        "r": r.ravel().tolist(),
        "sweeps_done": int(out[0]),
    }
    with open(OUT, "w") as f:
        json.dump(doc, f, separators=(",", ":"))
        f.write("\n")
    print(f"{OUT}: {len(inputs['ea'])} elements, {os.path.getsize(OUT)} bytes")


if __name__ == "__main__":
    main()

"""Write tests/data/run_engine_reference.json: the paper config's crushes of the work-precision
disks with the engine that made the committed figures (results/PROVENANCE.md).

The committed figures stay valid under a later engine change only if the change leaves the
config's ``side-plastic`` crushes bit for bit as they were. The file holds, for the reduced
work-precision disks (config key accuracy.workprecision.disk_sets.reduced) at μs = 0 and 0.3,
the CrushParams of the config's ``crush`` block and what the crush returned (σp as a float's
hex, status, steps, sweeps); tests/test_run_engine.py crushes them again with this tree's engine
and compares. Run once, from a tree whose engine is the run's, naming the run's commit:

    python tests/data/make_run_engine_reference.py COMMIT
"""

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)
from bcm.plan import crush_defaults, load_config  # noqa: E402

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "run_engine_reference.json")
MU_S = (0.0, 0.3)


def cases():
    """[(disk keywords of bcm.tessellation.generate, CrushParams keywords)] from the config."""
    config = load_config(os.path.join(ROOT, "config", "config.yaml"))
    base = {**crush_defaults(), **config["crush"]}
    out = []
    for disk in config["accuracy"]["workprecision"]["disk_sets"]["reduced"]:
        tess = dict(d=config["d"], n_v=disk["n_v"], lam=disk["lam"], seed=disk["seed"],
                    boundary_sides=config["boundary_sides"], pole=config["pole"])
        for mu in MU_S:
            out.append((tess, {**base, "mu_s": mu}))
    return out


def outcome(tess_kw, params_kw):
    """What one crush returns that the figures read, exactly."""
    from bcm.brazilian import CrushParams, crush
    from bcm.tessellation import generate

    s = crush(generate(**tess_kw), CrushParams(**params_kw)).summary
    return {"sigma_p_hex": float(s["sigma_p"]).hex(), "sigma_p_over_sigma_c": s["sigma_p_over_sigma_c"],
            "status": s["status"], "n_steps": s["n_steps"], "total_sweeps": s["total_sweeps"]}


if __name__ == "__main__":
    rev = sys.argv[1] if len(sys.argv) > 1 else subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    rows = []
    for tess_kw, params_kw in cases():
        rows.append({"tessellation": tess_kw, "params": params_kw, **outcome(tess_kw, params_kw)})
        print(rows[-1]["tessellation"], params_kw["mu_s"], rows[-1]["sigma_p_over_sigma_c"], rows[-1]["status"], flush=True)
    tmp = OUT + ".tmp"
    with open(tmp, "w") as fh:
        json.dump({"made_at_commit": rev, "cases": rows}, fh, indent=1)
        fh.write("\n")
    os.replace(tmp, OUT)

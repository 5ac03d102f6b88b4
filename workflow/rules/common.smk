# Planning: turn the validated config into the tessellations and crushes every figure needs.
# Every simulation determinant ends up in a rule's params: (README, "Caching, and forcing a recompute").
import ast
import hashlib
import math
import os
import json
import sys
from glob import glob

import numba
import numpy

from bcm.brazilian import CrushParams
from bcm.tessellation import disk_size


def engine_sources(*roots):
    """bcm/ modules imported (transitively, statically) by the given modules, plus bcm/__init__.py.

    Only the code a simulation runs is in its cache key: editing e.g. bcm/cli.py or a module of
    the accuracy study does not invalidate the simulations, editing the solver does.
    """
    todo, seen = [f"bcm/{r}.py" for r in roots] + ["bcm/__init__.py"], set()
    while todo:
        f = todo.pop()
        if f in seen or not os.path.exists(f):
            continue
        seen.add(f)
        for node in ast.walk(ast.parse(open(f).read())):
            if isinstance(node, ast.ImportFrom):
                if node.level == 1 or (node.module or "").split(".")[0] == "bcm":
                    mod = (node.module or "").removeprefix("bcm").lstrip(".")
                    if mod:
                        todo.append(f"bcm/{mod.split('.')[0]}.py")
                    todo += [f"bcm/{a.name}.py" for a in node.names]
            elif isinstance(node, ast.Import):
                todo += [
                    f"bcm/{a.name.split('.')[1]}.py"
                    for a in node.names
                    if a.name.startswith("bcm.")
                ]
    return sorted(seen)


ENGINE_TESS = engine_sources("tessellation", "io")
ENGINE = engine_sources("brazilian", "tessellation", "io")
ENGINE_LIMIT = engine_sources("limit", "tessellation", "io")
VERSIONS = {
    "python": ".".join(map(str, sys.version_info[:3])),
    "numpy": numpy.__version__,
    "numba": numba.__version__,
}
CRUSH_DEFAULTS = {
    k: v for k, v in vars(CrushParams()).items()
}  # every CrushParams field, engine defaults
FIGURES = ["fig1", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9"]


def _fmt(x):
    return format(x, "g")


def _digest(obj, n=10):
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:n]


TESS = {}  # tessellation id -> generate() arguments
RUNS = {}  # run id "tess/cp" -> {"tess": id, "crush": full CrushParams dict}
FIG_RUNS = {f: [] for f in FIGURES}  # figure -> [{"run": id, labels...}]
FIG_TESS = {f: [] for f in FIGURES}  # figure -> [{"tess": id, labels...}]
LIMITS = {}  # limit id "tess/lim" -> {"tess": id, "sigma_c", "mu_s", "platen_friction"}
# The figures whose tables report the limit-analysis bound next to sigma_p; the LP is its own
# job, requested only by these figures' aggregates, never by a crush.
LIMIT_FIGURES = ("fig5", "fig6")


def tess_id(lam, seed, n_v=None, d0=None, d=None, pole=None):
    d = config["d"] if d is None else d
    pole = config["pole"] if pole is None else pole
    spec = {
        "d": float(d),
        "n_v": None if n_v is None else int(n_v),
        "d0": None if d0 is None else float(d0),
        "lam": float(lam),
        "seed": int(seed),
        "boundary_sides": config.get("boundary_sides"),
        "pole": pole,
    }
    size = f"nv{n_v}" if n_v is not None else f"d0{_fmt(d0)}"
    # the config's pole keeps the plain id; another pole (the readings study) is named in it
    tid = f"d{_fmt(d)}_{size}_lam{_fmt(lam)}_s{seed}" + (
        "" if pole == config["pole"] else f"_{pole}"
    )
    TESS[tid] = spec
    return tid


def run_id(tid, fig, snapshots=False, **over):
    swept = set(over) & set(config[fig].get("crush", {}))
    if swept:
        k = sorted(swept)[0]
        raise ValueError(
            f"config key {fig}.crush.{k}: {fig} sweeps {k} ({fig}.{k}); "
            f"remove it from {fig}.crush, where it would be ignored"
        )
    crush = dict(CRUSH_DEFAULTS)
    crush.update(config["crush"])
    crush.update(config[fig].get("crush", {}))
    crush.update(over)
    crush["snapshots"] = bool(snapshots)
    crush = {k: crush[k] for k in CrushParams.names()}
    cp = f"mu{_fmt(crush['mu_s'])}_sc{_fmt(crush['sigma_c'])}_{_digest(crush)}"
    rid = f"{tid}/{cp}"
    RUNS[rid] = {"tess": tid, "crush": crush}
    return rid


def _plan():
    c = config["fig1"]
    for lam in c["lam"]:
        FIG_TESS["fig1"].append(
            {"tess": tess_id(lam, c["seed"], n_v=c["n_v"]), "lam": lam}
        )
    c = config["fig4"]
    for lam in c["lam"]:
        t = tess_id(lam, c["seed"], n_v=c["n_v"])
        FIG_RUNS["fig4"].append({"run": run_id(t, "fig4", snapshots=True), "lam": lam})
    c = config["fig5"]
    for k in range(c["samples"]):
        t = tess_id(c["lam"], c["seed"] + k, n_v=c["n_v"])
        for sc in c["sigma_c"]:
            FIG_RUNS["fig5"].append(
                {"run": run_id(t, "fig5", sigma_c=sc), "sigma_c_set": sc, "sample": k}
            )
    c = config["fig6"]
    for k in range(c["samples"]):
        t = tess_id(c["lam"], c["seed"] + k, n_v=c["n_v"])
        for mu in c["mu_s"]:
            FIG_RUNS["fig6"].append(
                {"run": run_id(t, "fig6", mu_s=mu), "mu_s_set": mu, "sample": k}
            )
    c = config["fig7"]
    for lam in c["lam"]:
        for k in range(c["samples"]):
            t = tess_id(lam, c["seed"] + k, n_v=c["n_v"])
            FIG_RUNS["fig7"].append({"run": run_id(t, "fig7"), "lam": lam, "sample": k})
    c = config["fig8"]
    t = tess_id(c["lam"], c["seed"], n_v=c["n_v"])
    FIG_RUNS["fig8"].append({"run": run_id(t, "fig8", snapshots=True), "lam": c["lam"]})
    c = config["fig9"]
    cd, cd0 = c["const_d"], c["const_d0"]
    combos = [("const_d", cd["d"], d0, lam) for lam in cd["lam"] for d0 in cd["d0"]]
    combos += [("const_d0", d, cd0["d0"], lam) for lam in cd0["lam"] for d in cd0["d"]]
    for series, d, d0, lam in combos:
        try:  # a d0 too large for its d fails here, before any job, not in a tessellate job
            disk_size(
                d,
                d0=d0,
                boundary_sides=config.get("boundary_sides"),
                pole=config["pole"],
            )
        except ValueError as exc:
            raise ValueError(f"config key fig9.{series}: {exc}") from None
        for k in range(c["samples"]):
            t = tess_id(lam, c["seed"] + k, d0=d0, d=d)
            FIG_RUNS["fig9"].append(
                {
                    "run": run_id(t, "fig9"),
                    "series": series,
                    "d": d,
                    "d0": d0,
                    "lam": lam,
                    "sample": k,
                }
            )


def tess_params(wildcards):
    return {**TESS[wildcards.tess], "versions": VERSIONS}


def crush_params(wildcards):
    rid = f"{wildcards.tess}/{wildcards.cp}"
    return {
        "crush": RUNS[rid]["crush"],
        "tessellation": TESS[wildcards.tess],
        "versions": VERSIONS,
    }


def limit_id(rid):
    """The limit-analysis job of run ``rid``: the same disk, sigma_c, mu_s and platen friction."""
    crush = RUNS[rid]["crush"]
    spec = {k: float(crush[k]) for k in ("sigma_c", "mu_s", "platen_friction")}
    lid = f"{RUNS[rid]['tess']}/mu{_fmt(spec['mu_s'])}_pf{_fmt(spec['platen_friction'])}_sc{_fmt(spec['sigma_c'])}"
    LIMITS[lid] = {"tess": RUNS[rid]["tess"], **spec}
    return lid


def limit_params(wildcards):
    lid = f"{wildcards.tess}/{wildcards.lim}"
    return {**LIMITS[lid], "tessellation": TESS[wildcards.tess], "versions": VERSIONS}


def fig_limit_files(fig):
    return [f"results/limit/{limit_id(r['run'])}.json" for r in FIG_RUNS[fig]]


def crush_prefix(rid):
    return f"results/crush/{rid}/run"


def fig_run_files(fig, ext):
    return [f"{crush_prefix(r['run'])}.{ext}" for r in FIG_RUNS[fig]]


def strict_integers(cfg, schema_path):
    """JSON Schema counts 1.0e+5 as an integer, but the engine does not: reject a float where the
    schema asks for an integer, naming the key, before any job runs."""
    import jsonschema
    import yaml

    with open(schema_path) as f:
        schema = yaml.safe_load(f)
    base = jsonschema.Draft202012Validator
    checker = base.TYPE_CHECKER.redefine(
        "integer", lambda _, x: isinstance(x, int) and not isinstance(x, bool)
    )
    strict = jsonschema.validators.extend(base, type_checker=checker)
    for err in strict(schema).iter_errors(cfg):
        key = ".".join(str(p) for p in err.absolute_path) or "(top level)"
        raise ValueError(
            f"config key {key}: {err.message} (write integers without a decimal point)"
        )


def check_accuracy_settings(wp_disks, wp_cfg, st_cases):
    """Build every work-precision setting and stability case's CrushParams now: a misspelt field
    or a bad value is one error naming it before any job, not an error row hours into a run.
    """
    from accuracy_plan import cfg_for_disk, workprecision_settings
    from bcm.brazilian import CrushParams

    checks = []
    for label, disk in wp_disks.items():
        cfg = cfg_for_disk(wp_cfg, disk)
        for st in workprecision_settings(cfg):
            where = f"accuracy.workprecision ({st.knob}: {st.value}, disk {label})"
            checks.append((where, cfg.get("base"), st.overrides))
    for case in st_cases.values():
        params = {k: v for k, v in case["params"].items() if k != "dt_ref_sigma_c"}
        checks.append((f"accuracy.stability.cases ({case['name']})", params, None))
    for where, base, over in checks:
        try:
            CrushParams(**{**(base or {}), **(over or {})}).validate()
        except (TypeError, ValueError) as exc:
            raise ValueError(f"config key {where}: {exc}") from None


READING_FACTORS = ("bond_law", "pole", "platen_friction", "regime")
READINGS = {}  # reading name -> {factor: level}
# one row per crush of the readings study (labels: reading, stage, set, ...)
FIG_RUNS["readings"] = []


def reading_name(r):
    return f"{r['bond_law']}|{r['pole']}|pf{_fmt(r['platen_friction'])}|{r['regime']}"


def _reading_runs(r, stage, cfg, sets):
    """Plan the crushes of reading ``r`` on the sets ``sets`` of the config block ``cfg``."""
    name = reading_name(r)
    READINGS[name] = dict(r)
    over = dict(config["readings"]["regimes"][r["regime"]])
    over.update(bond_law=r["bond_law"], platen_friction=r["platen_friction"])
    for set_name in sets:
        c = cfg[set_name]
        lams = c["lam"] if isinstance(c["lam"], list) else [c["lam"]]
        nvs = c["n_v"] if isinstance(c["n_v"], list) else [c["n_v"]]
        mus = c["mu_s"] if isinstance(c["mu_s"], list) else [c["mu_s"]]
        for lam in lams:
            for n_v in nvs:
                for k in range(c["samples"]):
                    t = tess_id(lam, c["seed"] + k, n_v=n_v, pole=r["pole"])
                    for mu in mus:
                        FIG_RUNS["readings"].append(
                            {
                                "run": run_id(t, "readings", mu_s=mu, **over),
                                "reading": name,
                                "stage": stage,
                                "set": set_name,
                                "lam": lam,
                                "n_v_set": n_v,
                                "mu_s_set": mu,
                                "sample": k,
                                **{f"r_{f}": r[f] for f in READING_FACTORS},
                            }
                        )


def _plan_readings():
    """The readings study: the screen varies one factor at a time from the base reading of each
    bond law (Fig 6's set); the headline readings are measured on Fig 6, 7 and 9's sets.
    """
    rc = config["readings"]
    named = [rc["base"]["regime"], *rc["levels"]["regime"]]
    named += [c["regime"] for c in rc["headline"]["readings"] if "regime" in c]
    for reg in named:
        if reg not in rc["regimes"]:
            raise ValueError(
                f"config key readings: regime {reg!r} is not defined in readings.regimes "
                f"(defined: {', '.join(rc['regimes'])})"
            )
    for law in rc["levels"]["bond_law"]:
        base = {**rc["base"], "bond_law": law}
        variants = [base] + [
            {**base, f: lev}
            for f in READING_FACTORS
            if f != "bond_law"
            for lev in rc["levels"][f]
            if lev != base[f]
        ]
        for r in variants:
            _reading_runs(r, "screen", rc, ["screen"])
    for combo in rc["headline"]["readings"]:
        _reading_runs(
            {**rc["base"], **combo},
            "headline",
            rc["headline"],
            ["fig6", "fig7", "fig9"],
        )


strict_integers(
    config, os.path.join(workflow.basedir, "workflow/schemas/config.schema.yaml")
)
_plan()
_plan_readings()
for _fig in LIMIT_FIGURES:
    fig_limit_files(_fig)  # fills LIMITS


# Scheduling: longest crushes first. Snakemake starts the ready jobs of highest priority first, so
# a crush's priority is its estimated wall time and the run approaches a longest-first schedule:
# on many cores the long crushes no longer start last and keep one core busy after the others
# have finished (results/run_cost.md, "On more cores", measures the difference). The estimate is
# a least-squares fit of log(wall time) over the first 208 crushes of the full config.yaml run
# (commit b0a66c0), Spearman rank correlation 0.87 with their measured times; only its order
# matters, so a machine twice as fast needs no new fit. Tessellations go before every crush:
# they take seconds, and a long crush must not wait for its disk behind shorter crushes.
def estimated_crush_s(rid):
    """Estimated wall time (s, one core) of crush ``rid``: 0.0362 s · n_v^1.30 · exp(−0.66 λ)
    · exp(4.29 max(μs − 0.4, 0)). Cost grows with the cells and steeply with μs above 0.4 (Fig 6:
    progressive damage before the peak, runs that do not fail); random packings (λ = 0) take
    longer than regular ones at the same n_v."""
    spec, crush = TESS[RUNS[rid]["tess"]], RUNS[rid]["crush"]
    n_v = spec["n_v"]
    if n_v is None:
        n_v = disk_size(
            spec["d"],
            d0=spec["d0"],
            boundary_sides=spec["boundary_sides"],
            pole=spec["pole"],
        )[2]
    return math.exp(
        -3.318
        + 1.302 * math.log(n_v)
        - 0.663 * spec["lam"]
        + 4.286 * max(crush["mu_s"] - 0.4, 0.0)
    )


CRUSH_PRIORITY = {rid: round(estimated_crush_s(rid), 1) for rid in RUNS}
TESS_PRIORITY = 1.0 + max(CRUSH_PRIORITY.values(), default=0.0)


def crush_priority(wildcards):
    return CRUSH_PRIORITY[f"{wildcards.tess}/{wildcards.cp}"]

# Planning: turn the validated config into the tessellations and crushes every figure needs
# (bcm/plan.py, shared with benchmarks/bench_crush.py). Every simulation determinant ends up in a
# rule's params: (docs/workflow.md, "Cache, and forcing a recompute"). Parsing imports no engine
# module: bcm.plan runs none of the numerics, and the scripts import the engine in their jobs.
import ast
import importlib.metadata
import os
import sys

import numpy

from snakemake.exceptions import WorkflowError

from bcm.plan import (
    FIGURES,
    LIMIT_FIGURES,
    PRIORITY_COST,
    READING_FACTORS,
    Plan,
)
from bcm.params import CrushParams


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
    "numba": importlib.metadata.version("numba"),  # without importing it
}


def tess_params(wildcards):
    return {**TESS[wildcards.tess], "versions": VERSIONS}


def crush_params(wildcards):
    rid = f"{wildcards.tess}/{wildcards.cp}"
    return {
        "crush": RUNS[rid]["crush"],
        "tessellation": TESS[wildcards.tess],
        "versions": VERSIONS,
    }


def limit_params(wildcards):
    lid = f"{wildcards.tess}/{wildcards.lim}"
    return {**LIMITS[lid], "tessellation": TESS[wildcards.tess], "versions": VERSIONS}


def fig_limit_files(fig):
    return [f"results/limit/{PLAN.limit_id(r['run'])}.json" for r in FIG_RUNS[fig]]


def crush_prefix(rid):
    return f"results/crush/{rid}/run"


def fig_run_files(fig, ext):
    return [f"{crush_prefix(r['run'])}.{ext}" for r in AGG_RUNS[fig]]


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


strict_integers(
    config, os.path.join(workflow.basedir, "workflow/schemas/config.schema.yaml")
)
PLAN = Plan(config)  # its attributes: bcm.plan.Plan
TESS, RUNS, LIMITS = PLAN.tess, PLAN.runs, PLAN.limits
FIG_RUNS, FIG_TESS, READINGS = PLAN.fig_runs, PLAN.fig_tess, PLAN.readings
# The run lists that can be aggregated: each figure's, and the two runs of each validation disk of
# a figure's speed lever ("<fig>_lever_reference", "<fig>_lever_lever"; workflow/rules/levers.smk).
AGG_RUNS = {
    **FIG_RUNS,
    **{
        f"{fig}_lever_{kind}": rows
        for fig, sets in PLAN.lever_sets.items()
        for kind, rows in sets.items()
    },
}


# Scheduling: longest crushes first. Snakemake starts the ready jobs of highest priority first, so
# a crush's priority is its estimated wall time (bcm.plan.PRIORITY_COST) and the run approaches a
# longest-first schedule: on many cores the long crushes no longer start last and keep one core
# busy after the others have finished (results/run_cost.md, "On more cores", measures the
# difference). Tessellations go before every crush: they take seconds, and a long crush must not
# wait for its disk behind shorter crushes.
def estimated_crush_s(rid):
    """Estimated wall time (s, one core) of crush ``rid`` (bcm.plan.PRIORITY_COST)."""
    tid = RUNS[rid]["tess"]
    return PRIORITY_COST.seconds(
        PLAN.n_v(tid), TESS[tid]["lam"], RUNS[rid]["crush"]["mu_s"]
    )


CRUSH_PRIORITY = {rid: round(estimated_crush_s(rid), 1) for rid in RUNS}
TESS_PRIORITY = 1.0 + max(CRUSH_PRIORITY.values(), default=0.0)


def crush_priority(wildcards):
    return CRUSH_PRIORITY[f"{wildcards.tess}/{wildcards.cp}"]


def bench_threads():
    """Every core of a local run (-c N). A cluster executor (profiles/slurm) has no total number of
    cores, and `workflow.cores` raises there while the Snakefile is parsed: 2 CPUs, the local CI's.
    """
    try:
        return workflow.cores
    except WorkflowError:
        return 2

# Reproduce the figures of Nguyen et al., PRE 91, 022203 (2015) with the bcm engine.
#   snakemake -c2                                  # every figure, table and results/summary.md
#   snakemake -c2 readings                         # the readings study (results/readings.md)
#   snakemake -c2 fig7                             # one figure
#   snakemake -c2 --configfile config/smoke.yaml   # reduced run of the whole chain
# See README.md ("Reproducing the paper's figures"). The between-workflow cache is on by default (profiles/default).
import os
import sys

from snakemake.utils import min_version, validate

min_version("9.0")

# The engine that runs is the engine whose sources are hashed into the cache keys: this project's
# bcm/ (not whatever bcm an environment might have installed elsewhere).
sys.path.insert(0, workflow.basedir)

# Cache default inside the project (git-ignored). Must exist before the DAG runs: 9.27.1 fails a
# job with "Cache backend unavailable" when the variable is unset, and a missing directory fails
# the store and deletes the outputs.
os.environ.setdefault(
    "SNAKEMAKE_OUTPUT_CACHE", os.path.join(workflow.basedir, ".cache", "snakemake")
)
os.makedirs(os.environ["SNAKEMAKE_OUTPUT_CACHE"], exist_ok=True)


envvars:
    "SNAKEMAKE_OUTPUT_CACHE",


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/scheduler.smk"
include: "workflow/rules/common.smk"
include: "workflow/rules/tessellation.smk"
include: "workflow/rules/simulation.smk"
include: "workflow/rules/aggregation.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/benchmarks.smk"
include: "workflow/rules/readings.smk"
include: "workflow/rules/cache_check.smk"
include: "workflow/rules/accuracy.smk"
include: "workflow/rules/levers.smk"
include: "workflow/rules/peers.smk"
include: "workflow/rules/provenance.smk"


localrules:
    all,
    figures,
    aggregate,
    aggregate_fig1,
    figure,
    summary,
    run_cost,
    readings,
    readings_report,
    fig_readings,
    lever_check,
    levers_report,
    levers,
    provenance,


rule all:
    default_target: True
    input:
        rules.figures.input,
        rules.run_cost.output,

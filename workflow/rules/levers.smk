# The validation of each figure's speed lever (config key <fig>.lever; docs/accuracy.md, "Speed
# levers"): the figure's validation disks crushed with and without the lever (bcm.plan.Plan,
# lever_sets) and every statistic the figure reports compared against the contract below.
#   snakemake -c2 levers   -> results/tables/lever_<fig>.csv, results/levers.md
# Not in the default target: the reference crushes are the figure's tight settings on the same
# disks, a run of their own.
LEVER_CONTRACT = {"max_shift_in_half": 0.2, "max_mean_shift": 0.01}


rule lever_check:
    input:
        reference="results/aggregate/{fig}_lever_reference.parquet",
        lever="results/aggregate/{fig}_lever_lever.parquet",
        lib="workflow/scripts/figlib.py",
        script="workflow/scripts/lever_check.py",
    output:
        table="results/tables/lever_{fig}.csv",
        report="results/levers/{fig}.md",
    log:
        "results/logs/levers/{fig}.log",
    wildcard_constraints:
        fig="|".join(PLAN.lever_sets) or "none",
    conda:
        "../envs/bcm.yaml"
    params:
        fig=lambda w: w.fig,
        stats=config["stats"],
        contract=LEVER_CONTRACT,
        lever=lambda w: config[w.fig]["lever"],
    script:
        "../scripts/lever_check.py"


rule levers_report:
    input:
        sections=expand("results/levers/{fig}.md", fig=list(PLAN.lever_sets)),
        script="workflow/scripts/levers_report.py",
    output:
        "results/levers.md",
    log:
        "results/logs/levers/report.log",
    conda:
        "../envs/bcm.yaml"
    params:
        contract=LEVER_CONTRACT,
    script:
        "../scripts/levers_report.py"


rule levers:
    input:
        expand("results/tables/lever_{fig}.csv", fig=list(PLAN.lever_sets)),
        "results/levers.md",

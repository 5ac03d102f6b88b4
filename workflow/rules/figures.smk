# One rule per figure: results/figures/figN.{png,pdf} and the numbers behind it in
# results/tables/figN.csv; then results/summary.md from the tables.


rule figure:
    input:
        data="results/aggregate/{fig}.parquet",
        lib="workflow/scripts/figlib.py",
        script="workflow/scripts/{fig}.py",
    output:
        png="results/figures/{fig}.png",
        pdf="results/figures/{fig}.pdf",
        table="results/tables/{fig}.csv",
    log:
        "results/logs/figures/{fig}.log",
    wildcard_constraints:
        fig="fig[0-9]+",
    conda:
        "../envs/bcm.yaml"
    params:
        stats=config["stats"],
        crush=config["crush"],
    script:
        "../scripts/{wildcards.fig}.py"


rule summary:
    input:
        tables=expand("results/tables/{fig}.csv", fig=["fig6", "fig7", "fig9"]),
        fig6="results/aggregate/fig6.parquet",
        readings="results/tables/readings.csv",
        lib="workflow/scripts/figlib.py",
        script="workflow/scripts/summary.py",
    output:
        "results/summary.md",
    log:
        "results/logs/summary.log",
    conda:
        "../envs/bcm.yaml"
    params:
        stats=config["stats"],
        # Read when present (made by `snakemake -c2 workprecision`): the summary then states where
        # the paper's solver regime puts sigma_p. A param, not an input, so that an outdated table
        # never pulls the hour-long work-precision study into the default target; after
        # rerunning that study, `snakemake -c2 --forcerun summary` updates the summary.
        work_precision="results/tables/work_precision.csv",
    script:
        "../scripts/summary.py"


for _fig in FIGURES:

    rule:
        name:
            _fig
        input:
            f"results/figures/{_fig}.png",
            f"results/figures/{_fig}.pdf",
            f"results/tables/{_fig}.csv",


rule figures:
    input:
        expand("results/figures/{fig}.{ext}", fig=FIGURES, ext=["png", "pdf"]),
        expand("results/tables/{fig}.csv", fig=FIGURES),
        "results/summary.md",

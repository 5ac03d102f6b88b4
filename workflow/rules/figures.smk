# One rule per figure: results/figures/figN.{png,pdf} and the numbers behind it in
# results/tables/figN.csv; then results/summary.md from the tables.


rule figure:
    input:
        data="results/aggregate/{fig}.parquet",
        lib="workflow/scripts/figlib.py",
        script="workflow/scripts/{fig}.py",
    output:
        # in `snakemake --report`: one caption file for the seven figures, its text chosen by
        # the {fig} wildcard (Jinja in the caption; report() takes no wildcards in caption=)
        png=report(
            "results/figures/{fig}.png",
            caption="../report/figure.rst",
            category="Figures",
            subcategory="{fig}",
            labels={"figure": "{fig}", "file": "figure (PNG)"},
        ),
        pdf=report(
            "results/figures/{fig}.pdf",
            caption="../report/figure.rst",
            category="Figures",
            subcategory="{fig}",
            labels={"figure": "{fig}", "file": "figure (PDF)"},
        ),
        table=report(
            "results/tables/{fig}.csv",
            caption="../report/figure.rst",
            category="Figures",
            subcategory="{fig}",
            labels={"figure": "{fig}", "file": "numbers (CSV)"},
        ),
    log:
        "results/logs/figures/{fig}.log",
    wildcard_constraints:
        fig="fig[0-9]+",
    conda:
        "../envs/bcm.yaml"
    params:
        stats=config["stats"],
    script:
        "../scripts/{wildcards.fig}.py"


WORK_PRECISION = "results/tables/work_precision.csv"


rule summary:
    input:
        tables=expand("results/tables/{fig}.csv", fig=["fig6", "fig7", "fig9"]),
        fig6="results/aggregate/fig6.parquet",
        lib="workflow/scripts/figlib.py",
        script="workflow/scripts/summary.py",
        # An input when present (made by `snakemake -c2 workprecision`): the summary then states
        # where the paper's solver regime puts sigma_p, and is rerun when the table changes. Only
        # when present, so that the default target never runs the hour-long study for it; a table
        # that exists is brought up to date first (delete it to leave the study out).
        work_precision=lambda w: (
            [WORK_PRECISION] if os.path.exists(WORK_PRECISION) else []
        ),
    output:
        report(
            "results/summary.md",
            caption="../report/summary.rst",
            category="Summary",
            labels={"file": "summary (Markdown)"},
        ),
    log:
        "results/logs/summary.log",
    conda:
        "../envs/bcm.yaml"
    params:
        stats=config["stats"],
        # Read when present: the readings study's table (`snakemake -c2 readings`, committed in
        # results/), with which the summary compares this config's reading. A param, not an input,
        # so that the default target never runs the study's 602 crushes; after rerunning the
        # study, `snakemake -c2 --forcerun summary` updates the summary.
        readings="results/tables/readings.csv",
        caveats=config["readings"].get("caveats", {}),
        levers={fig: config[fig].get("lever") for fig in ("fig6", "fig7", "fig9")},
        fig7_nv=config["fig7"]["n_v"],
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

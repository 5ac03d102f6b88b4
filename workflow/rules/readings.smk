# The readings study (config key readings): every crush of the screen and of the headline
# readings (planned in common.smk, _plan_readings) aggregated into one table, then the report
# and its figure.


rule readings_report:
    input:
        data="results/aggregate/readings.parquet",
        lib="workflow/scripts/figlib.py",
        script="workflow/scripts/readings_report.py",
    output:
        report=report(
            "results/readings.md",
            caption="../report/readings.rst",
            category="Readings study",
            labels={"file": "report (Markdown)"},
        ),
        table=report(
            "results/tables/readings.csv",
            caption="../report/readings.rst",
            category="Readings study",
            labels={"file": "table (CSV)"},
        ),
    log:
        "results/logs/readings_report.log",
    conda:
        "../envs/bcm.yaml"
    params:
        stats=config["stats"],
        base=config["readings"]["base"],
    script:
        "../scripts/readings_report.py"


rule fig_readings:
    input:
        table="results/tables/readings.csv",
        lib="workflow/scripts/figlib.py",
        script="workflow/scripts/fig_readings.py",
    output:
        png=report(
            "results/figures/readings.png",
            caption="../report/fig_readings.rst",
            category="Readings study",
            labels={"file": "figure (PNG)"},
        ),
        pdf=report(
            "results/figures/readings.pdf",
            caption="../report/fig_readings.rst",
            category="Readings study",
            labels={"file": "figure (PDF)"},
        ),
    log:
        "results/logs/figures/readings.log",
    conda:
        "../envs/bcm.yaml"
    script:
        "../scripts/fig_readings.py"


rule readings:
    input:
        rules.readings_report.output,
        rules.fig_readings.output,

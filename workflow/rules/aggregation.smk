# One Parquet per figure: every run's summary (one row per run, flattened) plus, as list
# columns, the series / contact network / cell outlines that figure needs.

AGG_NEEDS = {
    "fig4": {"series": [], "network": True, "tess": True},
    "fig5": {"series": ["strain", "sigma_F"], "network": False, "tess": False},
    "fig6": {"series": [], "network": False, "tess": False},
    "fig7": {"series": [], "network": False, "tess": False},
    "fig8": {"series": [], "network": True, "tess": True},
    "fig9": {"series": [], "network": False, "tess": False},
    # the step number and convergence flag of every step: whether the peak step hit the sweep cap
    "readings": {"series": ["step", "converged"], "network": False, "tess": False},
}
for _name in AGG_RUNS:
    AGG_NEEDS.setdefault(_name, {"series": [], "network": False, "tess": False})


rule aggregate_fig1:
    input:
        tess=lambda w: [f"results/tess/{t['tess']}.parquet" for t in FIG_TESS["fig1"]],
        script="workflow/scripts/aggregate_tess.py",
    output:
        "results/aggregate/fig1.parquet",
    log:
        "results/logs/aggregate/fig1.log",
    conda:
        "../envs/bcm.yaml"
    params:
        runs=lambda w: FIG_TESS["fig1"],
    script:
        "../scripts/aggregate_tess.py"


rule aggregate:
    input:
        summary=lambda w: fig_run_files(w.fig, "summary.json"),
        series=lambda w: (
            fig_run_files(w.fig, "series.parquet")
            if AGG_NEEDS[w.fig]["series"]
            else []
        ),
        network=lambda w: (
            fig_run_files(w.fig, "network.parquet")
            if AGG_NEEDS[w.fig]["network"]
            else []
        ),
        tess=lambda w: (
            [f"results/tess/{RUNS[r['run']]['tess']}.parquet" for r in AGG_RUNS[w.fig]]
            if AGG_NEEDS[w.fig]["tess"]
            else []
        ),
        limit=lambda w: fig_limit_files(w.fig) if w.fig in LIMIT_FIGURES else [],
        script="workflow/scripts/aggregate.py",
    output:
        "results/aggregate/{fig}.parquet",
    log:
        "results/logs/aggregate/{fig}.log",
    wildcard_constraints:
        fig="|".join(n for n in AGG_RUNS if n != "fig1"),
    conda:
        "../envs/bcm.yaml"
    params:
        runs=lambda w: AGG_RUNS[w.fig],
        needs=lambda w: AGG_NEEDS[w.fig],
    script:
        "../scripts/aggregate.py"


# What the crushes cost, per figure: CPU time, longest crush, sweeps per step, cost exponent.
rule run_cost:
    input:
        data=expand(
            "results/aggregate/{fig}.parquet", fig=[f for f in FIGURES if f != "fig1"]
        ),
        # every run's series, once, for the profile of where the time goes
        series=sorted(
            {
                f
                for fig in FIGURES
                if fig != "fig1"
                for f in fig_run_files(fig, "series.parquet")
            }
        ),
        script="workflow/scripts/run_cost.py",
        plan="bcm/plan.py",  # the cost model
    output:
        table=report(
            "results/tables/run_cost.csv",
            caption="../report/run_cost.rst",
            category="Run cost",
            labels={"file": "per figure (CSV)"},
        ),
        report=report(
            "results/run_cost.md",
            caption="../report/run_cost.rst",
            category="Run cost",
            labels={"file": "report (Markdown)"},
        ),
    log:
        "results/logs/run_cost.log",
    conda:
        "../envs/bcm.yaml"
    params:
        # each crush's scheduling priority (its estimated cost), to price the workflow's order
        priority=CRUSH_PRIORITY,
    script:
        "../scripts/run_cost.py"

# The provenance of the paper's figures (results/run_provenance.md): the tree that built them, the
# machine, every segment of the run (workflow/segment.sh's log, beside the cache) and the CPU hours
# per figure. Not in the default target: run it after the last segment,
#   snakemake -c2 all levers provenance
SEGMENTS = os.environ.get("BCM_SEGMENTS") or (
    os.path.join(
        os.path.dirname(os.path.normpath(os.environ["SNAKEMAKE_OUTPUT_CACHE"])),
        "segments.tsv",
    )
    if os.environ.get("SNAKEMAKE_OUTPUT_CACHE")
    else ""
)


rule provenance:
    input:
        run_cost="results/tables/run_cost.csv",
        summary="results/summary.md",
        levers=expand(
            "results/aggregate/{fig}_lever_{kind}.parquet",
            fig=list(PLAN.lever_sets),
            kind=["reference", "lever"],
        ),
        figures=expand(
            "results/aggregate/{fig}.parquet", fig=[f for f in FIGURES if f != "fig1"]
        ),
        script="workflow/scripts/provenance.py",
    output:
        "results/run_provenance.md",
    log:
        "results/logs/provenance.log",
    conda:
        "../envs/bcm.yaml"
    params:
        segments=SEGMENTS,
        # the files every cached crush, tessellation and bound depends on: a segment's commit must
        # hold the same ones, or its results are not this tree's
        engine=sorted(
            set(ENGINE + ENGINE_TESS + ENGINE_LIMIT)
            | {
                "workflow/scripts/crush.py",
                "workflow/scripts/tessellate.py",
                "workflow/scripts/limit_bound.py",
            }
        ),
        versions=VERSIONS,
        cache=os.environ.get("SNAKEMAKE_OUTPUT_CACHE", ""),
    script:
        "../scripts/provenance.py"

# One job per tessellation x material and loading parameters. Cached between workflows: every
# determinant is in params: (all CrushParams fields, the tessellation's generate() arguments with
# its seed, python/numpy/numba versions); the engine sources and the script are named inputs so
# their content is in the key. No benchmark: (incompatible with cache:); timings are in
# run.summary.json (wall_time) instead.


rule crush:
    input:
        tess="results/tess/{tess}.parquet",
        engine=ENGINE,
        script="workflow/scripts/crush.py",
    output:
        multiext(
            "results/crush/{tess}/{cp}/run",
            ".summary.json",
            ".series.parquet",
            ".network.parquet",
            ".bonds.parquet",
        ),
    log:
        "results/logs/crush/{tess}/{cp}.log",
    cache: "omit-software"
    priority: crush_priority
    conda:
        "../envs/bcm.yaml"
    resources:
        runtime=240,
        mem_mb=2000,
    params:
        run=crush_params,
    script:
        "../scripts/crush.py"


# The rigid-plastic (limit-analysis) upper bound on sigma_p of one disk: an LP, cached like a
# crush and keyed on the tessellation, sigma_c, mu_s, platen friction and the LP code only (the
# bound does not depend on the bond law or the solver). Requested by the figures whose tables
# report it (LIMIT_FIGURES), never on a crush's path.
rule limit:
    input:
        tess="results/tess/{tess}.parquet",
        engine=ENGINE_LIMIT,
        script="workflow/scripts/limit_bound.py",
    output:
        "results/limit/{tess}/{lim}.json",
    log:
        "results/logs/limit/{tess}/{lim}.log",
    cache: "omit-software"
    conda:
        "../envs/bcm.yaml"
    resources:
        runtime=60,
        mem_mb=2000,
    params:
        limit=limit_params,
    script:
        "../scripts/limit_bound.py"

# One job per tessellation. Cached between workflows: the key is the script text, the params
# (generate() arguments incl. the seed, library versions) and the content of the engine sources.


rule tessellate:
    input:
        engine=ENGINE_TESS,
        script="workflow/scripts/tessellate.py",
    output:
        "results/tess/{tess}.parquet",
    log:
        "results/logs/tess/{tess}.log",
    cache: "omit-software"
    priority: TESS_PRIORITY
    conda:
        "../envs/bcm.yaml"
    params:
        tess=tess_params,
    script:
        "../scripts/tessellate.py"

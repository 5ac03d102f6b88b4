# Picked up automatically by `snakemake` run from the project root.
cores: 2
# Between-workflow cache for the cached rules (tessellate, crush). Location:
# $SNAKEMAKE_OUTPUT_CACHE, default <project>/.cache/snakemake (set in the Snakefile).
cache: true
# Engine sources and scripts are declared as inputs of the cached rules, so `code` (script mtime)
# adds nothing but spurious reruns on `touch`; inputs are compared by checksum up to 100 MB, so a
# touched-but-unchanged file reruns nothing.
rerun-triggers: [mtime, params, input, software-env]
max-checksum-file-size: 100000000
printshellcmds: true
keep-going: false
# A job that dies on its own (kill -9 of the crush) is cleaned up by Snakemake: outputs and marks
# deleted. When Snakemake itself is killed (or the machine goes down), its running jobs stay
# marked in .snakemake/incomplete/, and if one had written an output the next plain run would
# stop with IncompleteFilesException; with this it deletes those outputs and reruns the job
# (tests/test_faults.py).
rerun-incomplete: true
# Snakemake's rate limiter wakes its scheduler once per timespan (default 100/1s); each wake-up
# re-evaluates every ready job. One wake-up every 10 s costs no throughput here, as a finished job
# wakes the scheduler anyway; workflow/rules/scheduler.smk keeps those wake-ups to one timer.
max-jobs-per-timespan: 50/10s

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
# Snakemake's rate limiter (default 100/1s) is off in effect here: after every scheduling pass
# it starts a timer that wakes the scheduler again one timespan later, and each finished job
# starts one more such chain, so with hundreds of finished jobs the scheduler woke tens of times
# a second and re-read the sizes of every ready job's inputs (py-spy:
# JobScheduler.update_input_sizes), 58 % of a core beside two crushes in the full run with
# 50/10s. A day's timespan keeps the chains asleep; a finished job still wakes the scheduler.
max-jobs-per-timespan: 100000/1d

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
rerun-incomplete: true

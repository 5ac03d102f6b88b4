# SLURM: pip install snakemake-executor-plugin-slurm
#   export SNAKEMAKE_OUTPUT_CACHE=/shared/fs/bcm-cache   # visible from every node (README, "SLURM")
#   snakemake --workflow-profile profiles/slurm
executor: slurm
jobs: 100
cache: true
rerun-triggers: [mtime, params, input, software-env]
max-checksum-file-size: 100000000
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
default-resources:
  # slurm_account: myaccount     # set yours here: --default-resources on the command line replaces this whole block
  # slurm_partition: compute
  runtime: 60          # minutes
  mem_mb: 2000
  cpus_per_task: 1
set-resources:
  crush:
    runtime: 240       # n_v = 1000 crushes take minutes to tens of minutes
    mem_mb: 2000

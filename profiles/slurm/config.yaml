# SLURM (docs/workflow.md, "SLURM"). pip install -e ".[workflow]" brings the executor plugin
# (snakemake-executor-plugin-slurm 2.8.0; run with Slurm 22.05 in tests/test_slurm_cluster.py). From the
# project directory on the submit host, on a filesystem every node sees:
#   export SNAKEMAKE_OUTPUT_CACHE=/shared/fs/bcm-cache   # the cache too must be visible from every node
#   snakemake --workflow-profile profiles/slurm
# Jobs get the submit shell's environment (sbatch --export=ALL): the venv and SNAKEMAKE_OUTPUT_CACHE.
executor: slurm
# Job status from squeue, not the plugin's default sacct: sacct reports a job cancelled with scancel
# as "CANCELLED by <uid>", which plugin 2.8.0 does not take for a failure, so the run waits for that
# job forever; squeue reports "CANCELLED". squeue also needs no accounting (slurmdbd), where sacct
# answers nothing. It needs MinJobAge (scontrol show config; Slurm's default 300 s) of at least 3x
# the first status check's delay (40 s), else the plugin falls back to sacct and says so.
slurm-status-command: squeue
jobs: 100              # SLURM jobs queued at once; every ready crush is queued, so no core waits on a poll
cache: true
rerun-triggers: [mtime, params, input, software-env]
max-checksum-file-size: 100000000
latency-wait: 60       # seconds for a job's outputs to appear on the submit host (NFS)
rerun-incomplete: true
printshellcmds: true
# Account and partition: set yours here, or give the whole block on the command line (with
# --default-resources, the command line replaces this block, it does not add to it), e.g.
#   --default-resources slurm_account=myaccount slurm_partition=compute runtime=60 mem_mb=2000 cpus_per_task=1
# Without them the plugin tries to guess the account (from sacct) and the partition.
default-resources:
  # slurm_account: myaccount
  # slurm_partition: compute
  runtime: 60          # minutes (sbatch -t): a tessellation or a limit bound takes seconds
  mem_mb: 2000         # sbatch --mem
  cpus_per_task: 1     # every job is one single-threaded process
set-resources:
  crush:
    runtime: 240       # n_v = 1000 crushes take minutes to tens of minutes
    mem_mb: 2000

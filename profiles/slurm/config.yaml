# A Snakemake workflow profile for a SLURM cluster: `make cluster` (on the login node) runs
#   .venv-cluster/bin/snakemake --workflow-profile profiles/slurm --configfile config/large.yaml
# Every job is submitted with sbatch by snakemake-executor-plugin-slurm (environment-cluster.txt).
# Not profiles/default/, which Snakemake would pick up on every run, local ones included.
# Site settings (account, partition) belong on the command line or in ~/.config/snakemake:
#   make cluster SLURM="--default-resources slurm_account=ACCOUNT slurm_partition=PARTITION"
# The software deployment method is left to the command line as well (e.g. `--sdm conda` with
# envs/aptrack.yaml); by default the jobs run on the shared .venv, as locally.
executor: slurm
jobs: 200  # jobs queued or running at once
latency-wait: 60  # s to wait for an output to appear on the shared file system
retries: 1  # a job killed by a node failure is submitted once more
max-status-checks-per-second: 1
# Every job runs one single-threaded process (numba's kernel is one thread a run).
default-resources:
  runtime: 30  # min
  mem_mb: 2000
  cpus_per_task: 1
# Per rule, sized for config/large.yaml (2000 runs a variant, 500 a sweep point, T = 6000 steps):
# a variant's measurements are about 0.2 GB, its tracks 0.7 GB, and the rules that read every
# track hold them all.
# The cost job asks for every core locally, to time alone; a cluster node is its own.
set-threads:
  cost: 1
set-resources:
  compile:
    runtime: 15
  track:
    runtime: 240
    mem_mb: 6000
  tune:
    runtime: 120
    mem_mb: 4000
  sweep_track:
    runtime: 180
    mem_mb: 4000
  metrics:
    runtime: 60
    mem_mb: 16000
  sweep:
    mem_mb: 4000
  fault:
    mem_mb: 4000
  collect:
    mem_mb: 4000
  report:
    runtime: 90
    mem_mb: 16000

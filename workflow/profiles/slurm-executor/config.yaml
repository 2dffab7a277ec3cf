# Snakemake 7's own Slurm executor (--slurm) instead of workflow/profiles/slurm: the same jobs
# (one per point) and resources (mem_mb, runtime, slurm_partition, slurm_account), but Snakemake
# follows the jobs with `sacct`, so the cluster needs accounting (slurmdbd), and it reads $USER.
# Where that holds (most production clusters) it is the simpler choice; the local test cluster
# of scripts/slurm_local.sh has no slurmdbd, so CI tests workflow/profiles/slurm instead.
#
#   snakemake --profile workflow/profiles/slurm-executor --configfile my_grid.yaml \
#             --default-resources slurm_account=myproject slurm_partition=compute mem_mb=2000 runtime=60
slurm: true
cores: 1                           # cores of one point's job: give --cores T with `threads: T`
jobs: 100
max-jobs-per-second: 5
max-status-checks-per-second: 0.5
local-cores: 1
latency-wait: 60
keep-going: true
rerun-incomplete: true
default-resources:
  - mem_mb=1000
  - runtime=60

# Snakemake 7 profile: every point of the sweep (its rules, group "point") is one Slurm job,
# submitted with sbatch by submit.py and followed with `scontrol show job` by status.py (sacct
# when scontrol has forgotten the job). It needs no slurmdbd and no $USER; see workflow/README.md
# for a real cluster (partition, account, time limits) and for the `--slurm` executor instead.
#
#   snakemake --profile workflow/profiles/slurm --configfile my_grid.yaml
cluster: "submit.py"
cluster-status: "status.py"
cluster-cancel: "scancel"
cores: 1                           # cores of one point's job (its stages share them): give --cores T
                                   # with `threads: T` in the workflow's config
jobs: 100                          # Slurm jobs queued or running at once
max-jobs-per-second: 5
max-status-checks-per-second: 2
local-cores: 1                     # sweep.tsv, the figures and the diagram run on the submitting host
latency-wait: 60                   # a shared file system may show a job's files late
keep-going: true                   # a failed point does not stop the others (its status.json says why)
rerun-incomplete: true             # a job killed half-way is run again (the producer resumes)
default-resources:
  - mem_mb=1000
  - runtime=60

# The documented example grid of workflow/Snakefile: a tiny two-point demonstration (N = 200,
# the protocol 100 times faster than the paper's), a minute or so on one core.
# Every key may also be given on the command line: --config n=2000 'deltas=[0.15,0.41]'.

out: sweep                 # the sweep directory: OUT/delta<d>_xs<x>_seed<s>/, OUT/sweep.tsv, OUT/figures/
deltas: [0.41]             # size ratios r_S/r_L, in (0, 1]  (also a string "0.15,0.41")
xs: [0.1, 0.3]             # volume concentrations X_S of small particles, in [0, 1]
seeds: "1"                 # "1", "1,2,5", "1-3" or a list
n: 200                     # particles per run (the paper: 6000)
time_scale: 0.01           # factor on every protocol duration (1 = the paper's T ~ 12000)
produce_args: []           # any other jamlines-produce option, e.g. ["--dt-factor=50", "--period=6000"]
threads: 1                 # OpenMP threads of `jamlines series` per point (the producer runs one)
bin: build/bin             # directory of jamlines and jamlines-produce (relative to where snakemake starts)
drop_h5: false             # delete run.h5 once the point is analysed (trace.tsv and series.tsv stay)
figures: true              # the whole-sweep figures (scripts/figures.py --sweep OUT --out OUT/figures)
rerun_triggers: mtime      # a job runs again only when an output is missing or older than an input;
                           # "all": Snakemake's default (also edits of the Snakefile's code, params)
diagram: true              # OUT/diagram.tsv and OUT/diagram_summary.tsv by scripts/diagram.py OUT

# What a cluster scheduler is told per job (memory in MB, runtime in minutes). Left out, the
# Snakefile asks 3 times the producer's expected time (N x time_scale) and 1000 MB + N/4 MB.
# On a cluster the rules of one point run as one job: its request adds up the stages'.
resources:
  produce: {}              # e.g. {mem_mb: 4000, runtime: 240}
  analysis: {}             # trace and series
  fits: {}                 # transitions, fit_<Q>, modulus

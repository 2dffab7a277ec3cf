"""jamlines_py: helpers shared by scripts/sweep.py, workflow/Snakefile and scripts/figures.py (run under /usr/bin/python3).

tables   - series.tsv reader and the commented TSV writer of sweep and figure tables
tools    - locating and calling the jamlines executables, JSON output, one-line errors
pipeline - run.h5 -> trace.tsv, series.tsv, transitions/fit/modulus JSON (resumable stages)
sweeprow - one sweep.tsv row from a point's JSON files
diagram  - points of sweep directories averaged over seeds (diagram.tsv) and its summary (scripts/diagram.py)
grid     - the (delta, X_S, seed) grid, point names and parameters, the refusal of other parameters
stages   - one stage of one sweep point (workflow/stage.py, the rules of workflow/Snakefile)
collect  - OUT/sweep.tsv from the point directories
"""

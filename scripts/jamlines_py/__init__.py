"""jamlines_py: helpers shared by scripts/sweep.py and scripts/figures.py (run under /usr/bin/python3).

tables   - series.tsv reader and the commented TSV writer of sweep and figure tables
tools    - locating and calling the jamlines executables, JSON output, one-line errors
pipeline - run.h5 -> trace.tsv, series.tsv, transitions/fit/modulus JSON (resumable stages)
sweeprow - one sweep.tsv row from a point's JSON files
diagram  - points of sweep directories averaged over seeds (diagram.tsv) and its summary (scripts/diagram.py)
"""

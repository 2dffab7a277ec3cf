#!/usr/bin/env bash
# analysis_bench: builds the analysis benchmark and `jamlines`, then runs it: contact search,
# k-core and partials per frame, `jamlines series` frames/s (H5MD and LAMMPS dump), and the
# Python baseline (bench/python/series_baseline.py under /usr/bin/python3) with the ratio.
# Usage: bench/analysis_bench.sh [BUILD_DIR] [analysis_bench options, e.g. --frames 700 --threads 2]
# Writes its final table, with the command, commit, date, CPU and load in a header, to
# bench/results/analysis_vs_python.md (the docs quote that file).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${1:-build}
[ $# -gt 0 ] && shift
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD_DIR" -j2 --target analysis_bench jamlines
CPU="$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "machine: $CPU"
LOG=$(mktemp)
trap 'rm -f "$LOG"' EXIT
"$BUILD_DIR/bin/analysis_bench" --script bench/python/series_baseline.py --python /usr/bin/python3 "$@" | tee "$LOG"
OUT=bench/results/analysis_vs_python.md
{
  echo "# The analysis against the Python baseline (bench/analysis_bench.sh)"
  echo
  echo "- made by: bench/analysis_bench.sh $BUILD_DIR $* (commit $(git rev-parse --short HEAD 2>/dev/null || echo NA))"
  echo "- date: $(date -u +%Y-%m-%dT%H:%MZ); cpu: $CPU; load average at the end: $(cut -d' ' -f1 /proc/loadavg)"
  echo "- kernel times and series CPU ms/frame: 1 thread; py/jl CPU: the baseline's CPU time per frame over jamlines series' (1 thread each)"
  echo
  sed -n '/^| delta/,$p' "$LOG" | grep '^|' | sed '1a|---|---|---|---|---|---|---|---|---|---|---|---|---|---|'
} >"$OUT"
echo "wrote $OUT" >&2

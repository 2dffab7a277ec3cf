#!/usr/bin/env bash
# analysis_bench: builds the analysis benchmark and `jamlines`, then runs it: contact search,
# k-core and partials per frame, `jamlines series` frames/s (H5MD and LAMMPS dump), and the
# Python baseline (bench/python/series_baseline.py under /usr/bin/python3) with the ratio.
# Usage: bench/analysis_bench.sh [BUILD_DIR] [analysis_bench options, e.g. --frames 700 --threads 2]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${1:-build}
[ $# -gt 0 ] && shift
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD_DIR" -j2 --target analysis_bench jamlines
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
"$BUILD_DIR/bin/analysis_bench" --script bench/python/series_baseline.py --python /usr/bin/python3 "$@"

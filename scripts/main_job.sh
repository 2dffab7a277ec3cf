#!/usr/bin/env bash
# main_job: the default scene through the whole chain: produce -> series -> transitions ->
# fits -> modulus, then a summary. Usage: bash scripts/main_job.sh [OUTDIR] [extra producer flags]
# Defaults: N = 2000, delta = 0.41, X_S = 0.3, seed 1, the paper's rate (--time-scale 1: a
# faster cycle biases phi~_J and Z~ low) with the two shortcuts that change none of the
# numbers beyond the seed spread (--dt-factor 10, --loading-fraction 0.1: the cheapest setting
# within the tolerances of data/accuracy/speed_vs_error_cheapest.tsv), all cores. About a
# minute on 2 cores. The summary gives each number with the seed-to-seed spread measured at
# these settings (data/accuracy/main_job_spread.tsv). The producer runs one thread; the
# analysis takes every core.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/default}
shift || true
BIN=${JAMLINES_BIN:-build/bin}
THREADS=${JAMLINES_THREADS:-$(nproc)}
mkdir -p "$OUT"

echo "== 1/5 produce: N=2000 delta=0.41 X_S=0.3 (the paper's rate, dt = t_c/10, a fast loading half) -> $OUT/run.h5" >&2
"$BIN/jamlines-produce" --n 2000 --delta 0.41 --xs 0.3 --seed 1 --time-scale 1 --dt-factor 10 --loading-fraction 0.1 \
  -o "$OUT/run.h5" --force "$@"
echo "== 2/5 series -> $OUT/series.tsv" >&2
"$BIN/jamlines" series "$OUT/run.h5" -o "$OUT/series.tsv" --threads "$THREADS"
echo "== 3/5 transitions -> $OUT/transitions.{txt,json}" >&2
"$BIN/jamlines" transitions "$OUT/series.tsv" | tee "$OUT/transitions.txt"
"$BIN/jamlines" transitions "$OUT/series.tsv" --json >"$OUT/transitions.json"
echo "== 4/5 fits of P, P_L, P_S -> $OUT/fit_*.{txt,json}" >&2
for q in P P_L P_S; do
  "$BIN/jamlines" fit "$OUT/series.tsv" --quantity "$q" >"$OUT/fit_$q.txt" || true
  "$BIN/jamlines" fit "$OUT/series.tsv" --quantity "$q" --json >"$OUT/fit_$q.json" || true
done
sed -n "/^fit-range scan/q;p" "$OUT/fit_P.txt"
echo "== 5/5 modulus -> $OUT/modulus.{txt,json}" >&2
"$BIN/jamlines" modulus "$OUT/series.tsv" >"$OUT/modulus.txt"
"$BIN/jamlines" modulus "$OUT/series.tsv" --json >"$OUT/modulus.json"
echo
python3 scripts/summarize_run.py "$OUT" --spread
echo "files: $OUT/{run.h5, series.tsv, transitions.*, fit_*.*, modulus.*}"
echo "figures: /usr/bin/python3 scripts/figures.py --run $OUT --out $OUT/figures"

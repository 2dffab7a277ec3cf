#!/bin/bash
# paper_campaign.sh: the runs behind data/paper/ (the jamming diagram at the paper's
# settings), as resumable chunks of scripts/sweep.py. Run a chunk again to finish it: a
# finished point is skipped, an interrupted producer resumes from its checkpoint.
#
#   scripts/paper_campaign.sh list                 # the chunks and the command of each
#   scripts/paper_campaign.sh d0.41 d0.73          # run those chunks (in order)
#   scripts/paper_campaign.sh all                  # every chunk, cheapest first
#
# Environment: OUT (default runs; points go to $OUT/paper, N = 6000 to $OUT/paper_n6000),
# BIN (default build/bin), JOBS (points at a time, default the number of cores).
# Settings: the paper's protocol (--time-scale 1, --dt-factor 50, dphi = 1e-3), N = 2000,
# seeds 1-3, one thread a point. Below delta = 0.25 the producer's default range is the
# paper's (0.70, 0.95); where the first transition can fall below 0.70 (few or many small
# particles, and every point of delta = 0.22) the range starts at 0.62 instead, with the
# period stretched by ln(0.95/0.62)/ln(0.95/0.70) so that the mean compression rate
# d ln L/dt stays the paper's.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs}
BIN=${BIN:-build/bin}
JOBS=${JOBS:-$(nproc)}
LOW_START=(--produce-arg=--phi0=0.62 --produce-arg=--period=16770)

sweep() {  # sweep DIR N SEEDS DELTAS XS [producer args...]
  local dir=$1 n=$2 seeds=$3 deltas=$4 xs=$5
  shift 5
  local cmd=(/usr/bin/python3 scripts/sweep.py --bin "$BIN" --n "$n" --time-scale 1 --seeds "$seeds"
    --jobs "$JOBS" --threads 1 --out "$OUT/$dir" --deltas "$deltas" --xs "$xs" --drop-h5 -q "$@")
  if [[ ${DRY:-0} == 1 ]]; then echo "${cmd[*]}"; return 0; fi
  nice -n 19 "${cmd[@]}"
}

chunk() {  # chunk NAME: runs it (or, with DRY=1, prints it)
  case $1 in
    mono) sweep paper 2000 1-3 1 0 ;;  # X_S = 0 and 1 are the same monodisperse packing
    d0.41) sweep paper 2000 1-3 0.41 0.05,0.1,0.15,0.2,0.25,0.3,0.4,0.5,0.6,0.8 ;;
    d0.73) sweep paper 2000 1-3 0.73 0.05,0.1,0.15,0.2,0.25,0.3,0.4,0.5,0.6,0.8 ;;
    d0.15) sweep paper 2000 1-3 0.15 0.1,0.15,0.2,0.25,0.3,0.4,0.5 ;;
    d0.15-edges) sweep paper 2000 1-3 0.15 0.05,0.6,0.8 "${LOW_START[@]}" ;;
    d0.22) sweep paper 2000 1-3 0.22 0.05,0.1,0.15,0.2,0.25,0.3,0.4,0.5,0.6,0.8 "${LOW_START[@]}" ;;
    n6000-d0.41) sweep paper_n6000 6000 1-3 0.41 0.3 ;;
    n6000-d0.15) sweep paper_n6000 6000 1-3 0.15 0.1,0.2,0.3 ;;
    *) echo "paper_campaign.sh: no chunk '$1' (see: paper_campaign.sh list)" >&2; return 2 ;;
  esac
}

CHUNKS=(mono d0.41 d0.73 d0.15 d0.15-edges d0.22 n6000-d0.41 n6000-d0.15)
if [[ $# -eq 0 || $1 == list ]]; then
  for c in "${CHUNKS[@]}"; do
    printf '%-12s ' "$c"; DRY=1 chunk "$c"
  done
  exit 0
fi
[[ $1 == all ]] && set -- "${CHUNKS[@]}"
for c in "$@"; do
  echo "== chunk $c" >&2
  chunk "$c" || rc=$?
  [[ ${rc:-0} -eq 130 ]] && exit 130
done
exit "${rc:-0}"

#!/usr/bin/env bash
# balance_ab.sh: jamlines-produce on 2 threads with the balanced split (default) and with
# --no-balance, alternated, on the benchmark's scenes and schedule (run_bench.sh: N = 6000,
# the cycle of 10000 steps at each point's dt); prints each run's particle-steps/s of the
# whole run (the "done:" line) and the domains' final shares, then the mean of each kind
# per point. The two kinds write the same file (domain_balance.hpp); only the speed differs.
#
# Usage: bench/producer/balance_ab.sh [--build DIR] [--rounds R] [--points "0.73:0.3 ..."]
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
SRC="$(cd "$HERE/../.." && pwd)"
BUILD="$SRC/build-bench"
ROUNDS=3
POINTS="0.73:0.3 0.41:0.3 0.15:0.2 0.15:0.1"
while [ $# -gt 0 ]; do
  case "$1" in
    --build) BUILD="$2"; shift 2 ;;
    --rounds) ROUNDS="$2"; shift 2 ;;
    --points) POINTS="$2"; shift 2 ;;
    *) echo "balance_ab.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
PRODUCE="$BUILD/bin/jamlines-produce"
[ -x "$PRODUCE" ] || { echo "balance_ab.sh: $PRODUCE not found (build the target jamlines-produce or pass --build)" >&2; exit 1; }
PY=/usr/bin/python3
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
for point in $POINTS; do
  delta=${point%%:*}; xs=${point#*:}
  # The benchmark's schedule: the cycle takes 10000 steps at the point's dt (run_bench.sh).
  read -r ts trace < <("$PY" - "$delta" "$xs" <<'PYEOF'
import math, sys
delta, xs = float(sys.argv[1]), float(sys.argv[2])
# dt = t_c / 50 of the fastest contact present (docs/conventions.md §2): SS for these scenes
m = math.pi / 6 * delta ** 3
mred = m / 2
g = 0.0136
w0 = math.sqrt(1.0 / mred)
eta = g / (2 * mred)
tc = math.pi / math.sqrt(w0 * w0 - eta * eta)
dt = tc / 50
ts = 10000 * dt / 12000
print(repr(ts), repr(2.0 / ts))
PYEOF
)
  sums_b=0; sums_e=0
  for ((r = 1; r <= ROUNDS; r++)); do
    for kind in balanced equal; do
      extra=(); [ "$kind" = equal ] && extra=(--no-balance)
      "$PRODUCE" --n 6000 --delta "$delta" --xs "$xs" --seed 1 --time-scale "$ts" --trace-interval "$trace" \
        --dphi 0.02 --threads 2 --force -o "$TMP/run.h5" "${extra[@]}" 2> "$TMP/err" > /dev/null
      line=$(grep "^done:" "$TMP/err")
      ps=$(printf '%s' "$line" | sed 's/.*, \([0-9.e+]*\) particle-steps\/s.*/\1/')
      shares=$(printf '%s' "$line" | sed 's/.*domain shares \([0-9./]*\).*/\1/')
      echo "($delta, $xs) round $r $kind: $ps particle-steps/s, shares $shares"
      if [ "$kind" = balanced ]; then sums_b=$("$PY" -c "print($sums_b + $ps)"); else sums_e=$("$PY" -c "print($sums_e + $ps)"); fi
    done
  done
  "$PY" -c "b = $sums_b / $ROUNDS; e = $sums_e / $ROUNDS; print(f'($delta, $xs) mean: balanced {b / 1e6:.2f}, equal {e / 1e6:.2f} million particle-steps/s, ratio {b / e:.3f}')"
done

#!/usr/bin/env bash
# step_profile.sh: where the time of jamlines-produce's steps goes, on 1 and 2 threads, on
# the benchmark's scene and schedule (run_bench.sh: N = 6000, the cycle of 10000 steps at
# the point's dt, --dphi 0.02, the trace every 2 t_u). It builds jamlines-produce from a
# copy of the checked-out commit with step_profile.patch applied (timers around the parts
# of Dynamics::advance; the patch is not part of the build, so the timers cost nothing
# elsewhere), runs each thread count REPEAT times alternately, and prints, for the fastest
# run of each, the seconds spent in each part and the 1-thread time over the 2-thread time
# part by part, how the 2-thread run's waits are spread over its steps, and a cap
# (step_profile.py). Speed only: the patch changes no result.
#
# Usage: bench/producer/step_profile.sh [--points "D:X ..."] [--repeat R] [--work DIR] [--keep]
#   --points  (delta, X_S) as D:X, one table each (default "0.15:0.2"; the benchmark's:
#             "0.73:0.3 0.41:0.3 0.15:0.2 0.15:0.1")
#   --repeat  runs per thread count (default 3)
#   --work    scratch directory, kept (default: a new one under /tmp, removed at the end)
#   --keep    keep the default scratch directory (the copy, its build, the raw profiles)
# If the patch no longer applies to the commit, refresh it: apply it by hand where it
# fails, then `git diff producer/integrator.cpp > bench/producer/step_profile.patch`.
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
SRC="$(cd "$HERE/../.." && pwd)"
PY=/usr/bin/python3
POINTS="0.15:0.2"
REPEAT=3
WORK=""
KEEP=0
while [ $# -gt 0 ]; do
  case "$1" in
    --points) POINTS="$2"; shift 2 ;;
    --repeat) REPEAT="$2"; shift 2 ;;
    --work) WORK="$2"; shift 2 ;;
    --keep) KEEP=1; shift ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "step_profile.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$REPEAT" in ''|*[!0-9]*|0) echo "step_profile.sh: --repeat must be a positive integer, got '$REPEAT'" >&2; exit 2 ;; esac
for point in $POINTS; do
  [[ "$point" =~ ^[0-9.]+:[0-9.]+$ ]] || { echo "step_profile.sh: --points: '$point' is not D:X (e.g. 0.15:0.2)" >&2; exit 2; }
done
[ -x "$PY" ] || { echo "step_profile.sh: $PY not found (scripts/setup.sh installs python3-numpy)" >&2; exit 1; }
# A directory given with --work is never removed (it may hold other files): only its copy
# of the source (WORK/src, a git worktree) is removed at the end.
if [ -n "$WORK" ]; then KEEP=1; else WORK="$(mktemp -d /tmp/jamlines-step-profile.XXXXXX)"; fi
mkdir -p "$WORK"
cleanup() {
  git -C "$SRC" worktree remove --force "$WORK/src" >/dev/null 2>&1 || true
  git -C "$SRC" worktree prune >/dev/null 2>&1 || true
  [ "$KEEP" = 1 ] || rm -rf "$WORK"
}
trap cleanup EXIT

commit=$(git -C "$SRC" rev-parse --short HEAD)
echo "step_profile.sh: commit $commit (the working tree's uncommitted changes are not included), scratch $WORK" >&2
rm -rf "$WORK/src"
git -C "$SRC" worktree prune
git -C "$SRC" worktree add --detach "$WORK/src" HEAD >/dev/null 2>&1 ||
  { echo "step_profile.sh: git worktree add $WORK/src failed" >&2; exit 1; }
git -C "$WORK/src" apply "$HERE/step_profile.patch" ||
  { echo "step_profile.sh: step_profile.patch does not apply to $commit: refresh it (see --help)" >&2; exit 1; }
cmake -S "$WORK/src" -B "$WORK/build" -DCMAKE_BUILD_TYPE=Release -DJAMLINES_BUILD_TESTS=OFF -DJAMLINES_BUILD_BENCH=OFF \
  > "$WORK/configure.log" 2>&1 || { echo "step_profile.sh: cmake failed (see $WORK/configure.log; --work or --keep keeps it)" >&2; exit 1; }
cmake --build "$WORK/build" --target jamlines-produce -j "$(nproc)" > "$WORK/build.log" 2>&1 ||
  { echo "step_profile.sh: build failed (see $WORK/build.log; --work or --keep keeps it)" >&2; exit 1; }
PRODUCE="$WORK/build/bin/jamlines-produce"

for point in $POINTS; do
  delta=${point%%:*}; xs=${point#*:}
  # The benchmark's schedule (run_bench.sh): time scale = 10000 dt / T with T = 12000 t_u.
  dt=$("$PY" "$HERE/bench_util.py" scene 6000 "$delta" "$xs" 2>/dev/null | tr '\t' '\n' | sed -n 's/^dt=//p' || true)
  [ -n "$dt" ] || { echo "step_profile.sh: no dt for the point '$point' (D:X, e.g. 0.15:0.2)" >&2; exit 2; }
  ts=$("$PY" -c "print(repr(10000 * $dt / 12000.0))")
  trace=$("$PY" -c "print(repr(2.0 / $ts))")
  dir="$WORK/d${delta}_x$xs"
  mkdir -p "$dir"
  for ((r = 1; r <= REPEAT; r++)); do
    for t in 1 2; do
      JAMLINES_STEP_PROFILE="$dir/profile_t${t}_r$r.txt" /usr/bin/time -f "%e" -o "$dir/wall_t${t}_r$r.txt" \
        "$PRODUCE" --n 6000 --delta "$delta" --xs "$xs" --seed 1 --time-scale "$ts" --trace-interval "$trace" \
        --dphi 0.02 --threads "$t" --force -o "$WORK/run.h5" 2> "$dir/err_t${t}_r$r.txt" > /dev/null ||
        { echo "step_profile.sh: jamlines-produce failed (see $dir/err_t${t}_r$r.txt; --work or --keep keeps it)" >&2; exit 1; }
      echo "step_profile.sh: ($delta, $xs) round $r, $t thread(s): $(grep '^done:' "$dir/err_t${t}_r$r.txt")" >&2
    done
  done
  echo "### (delta, X_S) = ($delta, $xs), commit $commit"
  echo
  "$PY" "$HERE/step_profile.py" "$dir" "$REPEAT"
  echo
done
rm -f "$WORK/run.h5"

#!/usr/bin/env bash
# fuzz: builds the libFuzzer targets of fuzz/ (clang, with AddressSanitizer and
# UndefinedBehaviorSanitizer, in build-fuzz/) and runs each for SECONDS on a corpus seeded
# from data/ and tests/fuzz/<target>/. Prints the executions per target. A crash stops the
# target with its input saved in build-fuzz/crashes/<target>/; once fixed, copy that input
# into tests/fuzz/<target>/, where the test fuzz_replay_<target> runs it in every build.
# Usage: bash scripts/fuzz.sh SECONDS [TARGET ...]   (targets: lammps_dump mercury_data h5md series_tsv)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ] || ! [[ $1 =~ ^[0-9]+$ ]]; then
  echo "usage: bash scripts/fuzz.sh SECONDS [TARGET ...]" >&2
  exit 2
fi
SECS=$1
shift
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=(lammps_dump mercury_data h5md series_tsv)
BUILD=${JAMLINES_FUZZ_DIR:-build-fuzz}

bash scripts/setup.sh --no-build  # clang and libFuzzer are in its package list
mkdir -p "$BUILD"
if ! cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DJAMLINES_FUZZ=ON -DJAMLINES_BUILD_TESTS=OFF -DJAMLINES_BUILD_BENCH=OFF >"$BUILD/configure.log" 2>&1; then
  cat "$BUILD/configure.log" >&2
  exit 1
fi
build_targets=()
for t in "${TARGETS[@]}"; do build_targets+=(--target "fuzz_$t"); done
if ! cmake --build "$BUILD" -j "$(nproc)" "${build_targets[@]}" >"$BUILD/build.log" 2>&1; then
  grep -E "error" "$BUILD/build.log" | head -20 >&2 || tail -20 "$BUILD/build.log" >&2
  echo "fuzz: build failed; full log in $BUILD/build.log" >&2
  exit 1
fi

# Leaks inside libhdf5 on corrupt files are not jamlines' (fuzz/lsan.supp says which).
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
status=0
for t in "${TARGETS[@]}"; do
  corpus="$BUILD/corpus/$t" crashes="$BUILD/crashes/$t"
  mkdir -p "$corpus" "$crashes"
  # libFuzzer runs (and does not fuzz) files given as arguments: the seeds go into the corpus.
  while read -r name seeds; do
    [ "$name" = "$t" ] && for s in $seeds; do cp -n "$s" "$corpus/"; done
  done <"$BUILD/fuzz_seeds.txt"
  find "tests/fuzz/$t" -maxdepth 1 -type f ! -name README.md -exec cp -n {} "$corpus/" \;
  log="$BUILD/fuzz_$t.log"
  # Mutants no longer than a small file (the big samples in data/ are cut): more executions.
  max_len=8192 leaks=1
  # H5MD: libhdf5 itself leaks on many corrupt files (docs/hardening.md), which would stop
  # every run within seconds; the replay tests under ASan still check jamlines' own leaks.
  [ "$t" = h5md ] && max_len=32768 leaks=0
  if ASAN_OPTIONS="detect_leaks=$leaks${ASAN_OPTIONS:+:$ASAN_OPTIONS}" "$BUILD/bin/fuzz_$t" -max_total_time="$SECS" -max_len=$max_len -detect_leaks=$leaks -print_final_stats=1 \
      -timeout=20 -rss_limit_mb=2048 \
      -artifact_prefix="$crashes/" "$corpus" >"$log" 2>&1; then
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    echo "fuzz: $t: ${execs:-?} executions in $SECS s, $(find "$corpus" -type f | wc -l) corpus inputs, no crash"
  else
    status=1
    echo "fuzz: $t: CRASH, input in $crashes/ (log: $log):" >&2
    grep -E "ERROR|SUMMARY|escaped" "$log" | head -5 >&2 || tail -5 "$log" >&2
  fi
done
exit $status

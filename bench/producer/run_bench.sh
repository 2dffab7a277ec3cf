#!/usr/bin/env bash
# run_bench.sh: the producer's speed benchmark of issue 3 ("Speed: model only what the
# scene needs"). For each (delta, X_S) it runs, in one go, on the same scene and schedule
# (docs/conventions.md §1-§3, producer/protocol.cpp):
#   - jamlines-produce (one thread: the producer has no other mode; a sweep uses more
#     cores by running its points in parallel), unpinned, pinned to each CPU in turn, and
#     one run pinned to every CPU at once (a sweep's case: one point per core),
#   - bench/producer_floor: the producer's force loop over a fixed contact list plus the
#     integration (the floor), and the library's Dynamics::step without protocol/output,
#   - LAMMPS (bench/producer/lammps/in.scene: pair granular hooke with absolute damping,
#     fix viscous, fix deform) on 1 process with neighbor bin and multi at several skins,
#     and on 2 MPI ranks with its best 1-process setting (this Debian build has no OPENMP
#     package: MPI is LAMMPS's only way to use 2 cores here),
# and times the loading/unloading cycle phi0 -> phimax -> phi0 of each code; prints a
# Markdown table of particle-steps per second, ratios and peak memory.
#
# Schedule: the producer's protocol with every duration multiplied by one time scale, chosen
# so that the cycle takes --cycle-steps steps at the point's dt; the trace interval is set
# so that the trace is sampled as often per step as in a production run (every 2 t_u).
# jamlines-produce has no flag to time one phase, so its cycle time is the difference of
# two runs that are bit-identical up to the end of relaxation: the full protocol, and the
# same protocol with a 2-step cycle of amplitude 2e-4 in phi.
#
# Usage: bench/producer/run_bench.sh [--quick] [--build DIR] [--out DIR] [--n N]
#          [--cycle-steps S] [--points "0.73:0.3 0.41:0.3 ..."] [--skins "F1 F2 ..."]
#          [--dphi D] [--repeat R] [--wait-quiet S]
#          [--no-lammps] [--no-mpi] [--no-jamlines] [--no-per-cpu]
#   --quick        N = 2000, 600 cycle steps, two points, one LAMMPS skin: checks the
#                  script (under a minute on an idle machine); its numbers mean little
#   --build DIR    build directory with bin/jamlines-produce and bin/producer_floor
#                  (default: build-bench next to the source tree if it has them, else build)
#   --out DIR      logs, data files and results.tsv (default BUILD/bench-producer);
#                  a run without --quick also writes the final table, with a header
#                  (command, commit, date, CPU, columns), to bench/results/producer_vs_lammps.tsv
#   --skins        LAMMPS skins as multiples of the small diameter (default "0.07 0.14 0.28")
#   --dphi         snapshot spacing of jamlines-produce (default 0.02)
#   --repeat R     run every timed measurement R times and keep the fastest (default 1;
#                  more makes a busy machine matter less)
#   --wait-quiet S before every measurement wait up to S seconds for the machine to be
#                  quiet (other processes below 0.3 cores over 3 s; default 0: no wait).
#                  Every measurement records the cores other processes used meanwhile
#                  (/proc/stat minus its own CPU time): the table's "others" column.
#   --no-per-cpu   skip the runs pinned to CPUs (taskset -c C; default on with taskset
#                  and 2 or more CPUs): one CPU at a time (the table's "1T per CPU":
#                  a virtual or shared machine may run its CPUs at unequal speeds), and
#                  one run on every CPU at once, as a sweep runs its points ("1T on each
#                  CPU at once": the slower of those runs; "sum at once": their summed
#                  speed, the machine's throughput in a sweep). The fastest of a point's
#                  runs alone, pinned or not, is the table's "fastest 1T".
set -euo pipefail

HERE="$(cd "$(dirname "$0")" && pwd)"
SRC="$(cd "$HERE/../.." && pwd)"
PY=/usr/bin/python3
UTIL="$HERE/bench_util.py"
INPUT="$HERE/lammps/in.scene"

N=6000
CYCLE_STEPS=10000
POINTS="0.73:0.3 0.41:0.3 0.15:0.2 0.15:0.1"
SKINS="0.07 0.14 0.28"
DPHI=0.02
SEED=1
PERIOD=12000
TRACE_TU=2.0
QUICK=0
USE_LAMMPS=1
USE_MPI=1
USE_JAMLINES=1
PER_CPU=1
BUILD=""
OUT=""
FLOOR_SAMPLES=5
FLOOR_SAMPLE_STEPS=1000
REPEAT=1
WAIT_QUIET=0

CMDLINE=$(printf '%q ' "$0" "$@")
# --quick sets small defaults first; options given explicitly still win.
for a in "$@"; do [ "$a" = --quick ] && QUICK=1; done
if [ "$QUICK" = 1 ]; then
  N=2000; CYCLE_STEPS=600; SKINS="0.14"; FLOOR_SAMPLES=2; FLOOR_SAMPLE_STEPS=100
  POINTS="0.73:0.3 0.15:0.2"
fi
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) ;;
    --build) BUILD="$2"; shift ;;
    --out) OUT="$2"; shift ;;
    --n) N="$2"; shift ;;
    --cycle-steps) CYCLE_STEPS="$2"; shift ;;
    --points) POINTS="$2"; shift ;;
    --skins) SKINS="$2"; shift ;;
    --dphi) DPHI="$2"; shift ;;
    --repeat) REPEAT="$2"; shift ;;
    --wait-quiet) WAIT_QUIET="$2"; shift ;;
    --no-lammps) USE_LAMMPS=0 ;;
    --no-mpi) USE_MPI=0 ;;
    --no-jamlines) USE_JAMLINES=0 ;;
    --no-per-cpu) PER_CPU=0 ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "run_bench.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done

if [ -z "$BUILD" ]; then
  if [ -x "$SRC/build-bench/bin/jamlines-produce" ]; then BUILD="$SRC/build-bench"; else BUILD="$SRC/build"; fi
fi
PRODUCE="$BUILD/bin/jamlines-produce"
FLOOR="$BUILD/bin/producer_floor"
if [ "$USE_JAMLINES" = 1 ]; then
  [ -x "$PRODUCE" ] || { echo "run_bench.sh: $PRODUCE not found: build the target jamlines-produce (or pass --build)" >&2; exit 1; }
  [ -x "$FLOOR" ] || { echo "run_bench.sh: $FLOOR not found: build the target producer_floor (or pass --build)" >&2; exit 1; }
fi
[ -x /usr/bin/time ] || { echo "run_bench.sh: /usr/bin/time missing: apt-get install time (scripts/setup.sh)" >&2; exit 1; }
if [ "$USE_LAMMPS" = 1 ] && ! command -v lmp >/dev/null 2>&1; then
  echo "run_bench.sh: note: 'lmp' is not installed: LAMMPS columns skipped (NA)" >&2
  USE_LAMMPS=0
fi
if [ "$PER_CPU" = 1 ] && { ! command -v taskset >/dev/null 2>&1 || [ "$(nproc)" -lt 2 ]; }; then
  echo "run_bench.sh: note: no taskset or one CPU: the runs pinned to CPUs are skipped" >&2
  PER_CPU=0
fi
if [ "$USE_MPI" = 1 ] && ! command -v mpirun >/dev/null 2>&1; then USE_MPI=0; fi
MPIRUN=(mpirun -np 2)
[ "$(id -u)" = 0 ] && MPIRUN=(mpirun --allow-run-as-root -np 2)

[ -n "$OUT" ] || OUT="$BUILD/bench-producer"
mkdir -p "$OUT"
RESULTS="$OUT/results.tsv"
printf '# point\tcode\tthreads\tparticle_steps_per_s\tpeak_rss_mb\tnote\n' > "$RESULTS"

kv() {  # kv "k1=v1<TAB>k2=v2..." key -> value
  printf '%s\n' "$1" | tr '\t' '\n' | sed -n "s/^$2=//p" | head -1
}
now() { date +%s.%N; }
# core_probe: seconds of one fixed loop pinned to each CPU (taskset), e.g. "cpu0 0.14 cpu1
# 0.21": a virtual or shared machine can run its CPUs at different speeds for minutes, which
# decides an unpinned run's figure (the CPU it lands on) and the slower of the runs at once.
core_probe() {
  command -v taskset >/dev/null 2>&1 || { echo "no taskset"; return; }
  local c out=""
  for ((c = 0; c < $(nproc); c++)); do
    out="$out cpu$c $(taskset -c "$c" "$PY" -c 'import time
t = time.perf_counter(); s = 0
for i in range(3000000): s += i
print(round(time.perf_counter() - t, 3))')"
  done
  echo "${out# }"
}
CORE_LOG=""
py() { $PY -c "$1"; }

# measure LOG CMD...: runs CMD under /usr/bin/time -v (LOG.time), stdout to LOG.out,
# stderr to LOG.err, after waiting for quiet if asked; sets M_WALL (s, date-based) and
# M_FOREIGN (cores used by other processes meanwhile) and raises POINT_FOREIGN to it.
POINT_FOREIGN=0
measure() {
  local log=$1; shift
  local t0 t1 s0 s1
  if [ "$WAIT_QUIET" != 0 ]; then $PY "$UTIL" quiet 0.3 "$WAIT_QUIET" >/dev/null; fi
  s0=$($PY "$UTIL" cpustat); t0=$(now)
  /usr/bin/time -v -o "$log.time" "$@" >"$log.out" 2>"$log.err" ||
    { echo "run_bench.sh: failed: $* (see $log.err)" >&2; tail -3 "$log.err" >&2; exit 1; }
  t1=$(now); s1=$($PY "$UTIL" cpustat)
  M_WALL=$(py "print($t1 - $t0)")
  M_FOREIGN=$(kv "$($PY "$UTIL" foreign "$s0" "$s1" "$log.time")" foreign_cores)
  POINT_FOREIGN=$(py "print(max($POINT_FOREIGN, $M_FOREIGN))")
}

# jamlines-produce REPEAT times; sets RUN_WALL (s, the shortest), RUN_STEPS, RUN_BUILDS,
# RUN_FRAMES, RUN_RSS (MB), RUN_FOREIGN (others' cores during the kept run). With PIN set
# (e.g. "taskset -c 1"), the command runs under it.
PIN=()
run_produce() {
  local log=$1; shift
  local res r
  RUN_WALL=""
  for ((r = 0; r < REPEAT; r++)); do
    measure "$log" "${PIN[@]}" "$PRODUCE" "$@" -o "$log.h5"
    if [ -z "$RUN_WALL" ] || py "import sys; sys.exit(0 if $M_WALL < $RUN_WALL else 1)"; then
      RUN_WALL=$M_WALL; RUN_FOREIGN=$M_FOREIGN
    fi
  done
  res=$($PY "$UTIL" produce "$log.err")
  RUN_STEPS=$(kv "$res" steps); RUN_BUILDS=$(kv "$res" builds); RUN_FRAMES=$(kv "$res" frames)
  RUN_RSS=$(kv "$($PY "$UTIL" rss "$log.time")" rss_mb)
  rm -f "$log.h5"
}

echo "run_bench.sh: $(date -u '+%Y-%m-%d %H:%M UTC'), N = $N, cycle = $CYCLE_STEPS steps, out = $OUT" >&2
echo "run_bench.sh: load average before: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
CORE_LOG="before: $(core_probe)"
echo "run_bench.sh: core probe (s per fixed loop on each CPU) $CORE_LOG" >&2

# jamlines_runs PASS: the full and the preparation-only run, unpinned (results row code
# "jamlines"), then (PER_CPU) pinned to each CPU in turn (code "jamlines-cpuC"), then on
# every CPU at once (concurrent_runs) (uses the point's variables). Results rows keep a
# threads column, always 1 for jamlines: the producer runs one thread.
jamlines_runs() {
  local pass=$1 t=1 code name cpu c
  local cpus=("")
  if [ "$PER_CPU" = 1 ]; then
    for ((c = 0; c < $(nproc); c++)); do cpus+=("$c"); done
  fi
  for cpu in "${cpus[@]}"; do
    if [ -n "$cpu" ]; then PIN=(taskset -c "$cpu"); code="jamlines-cpu$cpu"; name="cpu$cpu"
    else PIN=(); code="jamlines"; name="free"; fi
    common=(--n "$N" --delta "$delta" --xs "$xs" --seed "$SEED" --time-scale "$ts" --force
            --trace-interval "$(kv "$sched" trace)")
    run_produce "$OUT/${tag}_jamlines_${name}_$pass"_full "${common[@]}" --dphi "$DPHI"
    w_full=$RUN_WALL; s_full=$RUN_STEPS; b_full=$RUN_BUILDS; f_full=$RUN_FRAMES; rss=$RUN_RSS; o_full=$RUN_FOREIGN
    run_produce "$OUT/${tag}_jamlines_${name}_$pass"_prep "${common[@]}" --phimax "$(py "print($phi0 + 2e-4)")" \
      --dphi 1e-4 --period "$(kv "$sched" short_period)"
    w_prep=$RUN_WALL; s_prep=$RUN_STEPS; b_prep=$RUN_BUILDS; o_prep=$RUN_FOREIGN
    ps=$(py "print($N * ($s_full - $s_prep) / ($w_full - $w_prep))")
    note="cycle $((s_full - s_prep)) steps in $(py "print(round($w_full - $w_prep, 2))") s (runs of $(py "print(round($w_full, 2))") s and $(py "print(round($w_prep, 2))") s; others used $(py "print(round($o_full, 2))") and $(py "print(round($o_prep, 2))") cores), $((b_full - b_prep)) list builds, $f_full frames"
    printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$point" "$code" "$t" "$ps" "$rss" "$note" >> "$RESULTS"
    echo "run_bench.sh:   jamlines${cpu:+ on CPU $cpu}: $ps particle-steps/s, $rss MB ($note)" >&2
  done
  PIN=()
  [ "$PER_CPU" = 1 ] && concurrent_runs "$pass"
  return 0
}

# concurrent_runs PASS: jamlines-produce on every CPU at once (taskset), as a sweep runs
# one point per core: the full and then the preparation-only run, REPEAT times; one
# results row (code "jamlines-at-once", threads 1) with the slower job's cycle speed of
# the best repeat, each job's speed in its note.
concurrent_runs() {
  local pass=$1 r c kind ps best=0 note="" cpus wf wp extra pid
  cpus=$(nproc)
  common=(--n "$N" --delta "$delta" --xs "$xs" --seed "$SEED" --time-scale "$ts" --force
          --trace-interval "$(kv "$sched" trace)")
  for ((r = 0; r < REPEAT; r++)); do
    for kind in full prep; do
      local pids=()
      for ((c = 0; c < cpus; c++)); do
        local log="$OUT/${tag}_jamlines_once_cpu${c}_${pass}_$kind"
        if [ "$kind" = full ]; then extra=(--dphi "$DPHI")
        else extra=(--phimax "$(py "print($phi0 + 2e-4)")" --dphi 1e-4 --period "$(kv "$sched" short_period)"); fi
        /usr/bin/time -f "%e" -o "$log.wall" taskset -c "$c" "$PRODUCE" "${common[@]}" "${extra[@]}" -o "$log.h5" \
          >"$log.out" 2>"$log.err" &
        pids+=($!)
      done
      for pid in "${pids[@]}"; do
        wait "$pid" || { echo "run_bench.sh: failed: concurrent jamlines-produce (see $OUT/${tag}_jamlines_once_*_${pass}_$kind.err)" >&2; exit 1; }
      done
    done
    local slowest="" speeds=""
    for ((c = 0; c < cpus; c++)); do
      local base="$OUT/${tag}_jamlines_once_cpu${c}_${pass}"
      wf=$(tail -1 "${base}_full.wall"); wp=$(tail -1 "${base}_prep.wall")
      local sf sp
      sf=$(kv "$($PY "$UTIL" produce "${base}_full.err")" steps); sp=$(kv "$($PY "$UTIL" produce "${base}_prep.err")" steps)
      ps=$(py "print($N * ($sf - $sp) / ($wf - $wp))")
      speeds="$speeds cpu$c $(py "print(round($ps / 1e6, 2))")"
      if [ -z "$slowest" ] || py "import sys; sys.exit(0 if $ps < $slowest else 1)"; then slowest=$ps; fi
      rm -f "${base}_full.h5" "${base}_prep.h5"
    done
    if py "import sys; sys.exit(0 if $slowest > $best else 1)"; then
      best=$slowest; note="one run on each CPU at once, million particle-steps/s:$speeds (the best of $REPEAT by the slower)"
    fi
  done
  printf '%s\tjamlines-at-once\t1\t%s\tNA\t%s\n' "$point" "$best" "$note" >> "$RESULTS"
  echo "run_bench.sh:   jamlines on every CPU at once: slower $best particle-steps/s ($note)" >&2
}

for point in $POINTS; do
  delta=${point%%:*}; xs=${point##*:}
  sc=$($PY "$UTIL" scene "$N" "$delta" "$xs")
  nl=$(kv "$sc" n_large); ns=$(kv "$sc" n_small); dt=$(kv "$sc" dt)
  phi0=$(kv "$sc" phi0); phimax=$(kv "$sc" phimax)
  # The producer's schedule in steps (producer/protocol.cpp: round(ts * duration / dt)).
  sched=$($PY - "$dt" "$CYCLE_STEPS" "$PERIOD" "$TRACE_TU" <<'EOF'
import math, sys
dt, s, period, trace_tu = float(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
ts = s * dt / period
r = lambda x: int(math.floor(x + 0.5))
n_ini, n_comp, n_rel = r(ts * 100.0 / dt), max(1, r(ts * 1000.0 / dt)), r(ts * 1000.0 / dt)
n_per = max(2, 2 * r(0.5 * ts * period / dt))
# --trace-interval is scaled by --time-scale: trace_tu / ts gives trace_tu in real time.
print(f"ts={ts!r}\tn_ini={n_ini}\tn_comp={n_comp}\tn_rel={n_rel}\tn_per={n_per}\t"
      f"trace={trace_tu / ts!r}\tshort_period={2.0 * dt / ts!r}")
EOF
)
  ts=$(kv "$sched" ts); n_per=$(kv "$sched" n_per)
  echo "run_bench.sh: point delta=$delta X_S=$xs: N_L=$nl N_S=$ns dt=$dt phi0=$phi0 phimax=$phimax $(printf '%s' "$sched" | tr '\t' ' ')" >&2
  tag="d${delta}_x${xs}"
  POINT_FOREIGN=0

  # ---- jamlines-produce: full protocol minus the same protocol with a 2-step cycle,
  # measured before and after LAMMPS (the table keeps the fastest of all runs: the machine's
  # speed drifts over minutes, and LAMMPS's many settings are spread over the whole
  # window, so one early set of jamlines runs alone would be the less lucky sample).
  if [ "$USE_JAMLINES" = 1 ]; then
    jamlines_runs "a"
    # ---- floor and Dynamics::step (same schedule, same start)
    log="$OUT/${tag}_floor"
    : > "$log.kv"
    for ((r = 0; r < REPEAT; r++)); do
      measure "$log" "$FLOOR" --n "$N" --delta "$delta" --xs "$xs" --seed "$SEED" --time-scale "$ts" \
        --samples "$FLOOR_SAMPLES" --sample-steps "$FLOOR_SAMPLE_STEPS"
      printf '%s\tforeign=%s\n' "$(cat "$log.out")" "$M_FOREIGN" >> "$log.kv"
    done
    res=$($PY "$UTIL" best "$log.kv" floor_psps)
    note="contacts/particle $(kv "$res" contacts_per_particle), list pairs/particle $(kv "$res" list_pairs_per_particle) (skin $(kv "$res" skin)), floor over the skin list $(kv "$res" floor_skin_psps); others used $(py "print(round($(kv "$res" foreign), 2))") cores"
    printf '%s\tfloor\t1\t%s\tNA\t%s\n' "$point" "$(kv "$res" floor_psps)" "$note" >> "$RESULTS"
    printf '%s\tdynamics\t1\t%s\tNA\t%s list builds\n' "$point" "$(kv "$res" dynamics_psps)" \
      "$(kv "$res" dynamics_rebuilds)" >> "$RESULTS"
    echo "run_bench.sh:   floor: $(kv "$res" floor_psps), Dynamics::step $(kv "$res" dynamics_psps) particle-steps/s ($note)" >&2
  fi

  # ---- LAMMPS: one preparation, then the timed cycle per neighbour setting.
  if [ "$USE_LAMMPS" = 1 ]; then
    common=(-var nl "$nl" -var ns "$ns" -var delta "$delta" -var seed "$SEED" -var dt "$dt"
            -var phi0 "$phi0" -var phimax "$phimax"
            -var n_ini "$(kv "$sched" n_ini)" -var n_comp "$(kv "$sched" n_comp)" -var n_rel "$(kv "$sched" n_rel)"
            -var n_per "$n_per" -var n_timed "$n_per" -var data "$OUT/${tag}.data")
    lmp -in "$INPUT" -screen none -log "$OUT/${tag}_lammps_prep.log" -var stage prep \
      -var skin "$(py "print(0.14 * $delta)")" -var nstyle multi "${common[@]}" >/dev/null ||
      { echo "run_bench.sh: LAMMPS preparation failed, see $OUT/${tag}_lammps_prep.log" >&2; exit 1; }
    $PY "$UTIL" lammps "$OUT/${tag}_lammps_prep.log" | grep -q . ||
      { echo "run_bench.sh: LAMMPS preparation log unreadable" >&2; exit 1; }
    best=""; best_ps=0
    for style in bin multi; do
      for f in $SKINS; do
        skin=$(py "print(round($f * $delta, 6))")
        log="$OUT/${tag}_lammps_${style}_s$skin"
        : > "$log.kv"
        for ((r = 0; r < REPEAT; r++)); do
          measure "$log" lmp -in "$INPUT" -screen none -log "$log.$r.log" -var stage timed \
            -var skin "$skin" -var nstyle "$style" "${common[@]}"
          printf '%s\tforeign=%s\n' "$($PY "$UTIL" lammps "$log.$r.log")" "$M_FOREIGN" >> "$log.kv"
        done
        res=$($PY "$UTIL" best "$log.kv" psps)
        ps=$(kv "$res" psps); rss=$(kv "$($PY "$UTIL" rss "$log.time")" rss_mb)
        note="skin $skin: $(kv "$res" builds) list builds, pair $(kv "$res" pct_pair)%, neigh $(kv "$res" pct_neigh)%, comm $(kv "$res" pct_comm)%, modify $(kv "$res" pct_modify)%; others used $(py "print(round($(kv "$res" foreign), 2))") cores"
        # One row per setting; the table keeps the fastest of each neighbour style.
        printf '%s\tlammps-%s\t1\t%s\t%s\t%s\n' "$point" "$style" "$ps" "$rss" "$note" >> "$RESULTS"
        echo "run_bench.sh:   LAMMPS $style: $ps particle-steps/s ($note)" >&2
        if py "import sys; sys.exit(0 if $ps > $best_ps else 1)"; then best_ps=$ps; best="$style $skin"; fi
      done
    done
    if [ "$USE_MPI" = 1 ]; then
      read -r bstyle bskin <<< "$best"
      log="$OUT/${tag}_lammps_mpi2"
      measure "$log" "${MPIRUN[@]}" lmp -in "$INPUT" -screen none -log "$log.log" -var stage timed \
        -var nstyle "$bstyle" -var skin "$bskin" "${common[@]}"
      res=$($PY "$UTIL" lammps "$log.log")
      printf '%s\tlammps-mpi\t2\t%s\tNA\t%s\n' "$point" "$(kv "$res" psps)" \
        "2 MPI ranks, $best; others used $(py "print(round($M_FOREIGN, 2))") cores" >> "$RESULTS"
      echo "run_bench.sh:   LAMMPS 2 MPI ranks ($best): $(kv "$res" psps) particle-steps/s" >&2
    fi
  fi
  [ "$USE_JAMLINES" = 1 ] && [ "$USE_LAMMPS" = 1 ] && jamlines_runs "b"
  printf '%s\tothers\t0\t%s\tNA\tlargest load of other processes during a measurement, cores\n' \
    "$point" "$POINT_FOREIGN" >> "$RESULTS"
  CORE_LOG="$CORE_LOG; after $point: $(core_probe)"
  echo "run_bench.sh: core probe after $point: ${CORE_LOG##*: }" >&2
done

echo "run_bench.sh: load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
echo
echo "N = $N; timed: the loading/unloading cycle, $CYCLE_STEPS steps per point (time scale = S dt / T, T = $PERIOD); jamlines dphi = $DPHI, trace every $TRACE_TU t_u; $(date -u '+%Y-%m-%d')"
echo
TABLE=$($PY "$UTIL" table "$RESULTS")
printf '%s\n' "$TABLE"
echo
echo "Core probe, seconds of one fixed loop pinned to each CPU (lower is faster; unequal CPUs make the pinned and the simultaneous runs differ): $CORE_LOG"

# The final table as bench/results/producer_vs_lammps.tsv (not for --quick, whose numbers
# mean little): the docs quote this file, so it carries where and how it was measured.
if [ "$QUICK" = 0 ]; then
  TSV="$SRC/bench/results/producer_vs_lammps.tsv"
  {
    echo "# the producer's speed against LAMMPS (bench/README_bench_producer.md), written by bench/producer/run_bench.sh"
    echo "# made by: ${CMDLINE% }"
    echo "# commit: $(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$SRC" diff --quiet HEAD -- 2>/dev/null || echo ' (with uncommitted changes)')"
    echo "# date: $(date -u '+%Y-%m-%d %H:%M UTC')"
    echo "# cpu: $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1) ($(nproc) CPUs)"
    echo "# N = $N; timed: the loading/unloading cycle, $CYCLE_STEPS steps per point; jamlines dphi = $DPHI, trace every $TRACE_TU t_u; repeat = $REPEAT"
    cat <<'EOF'
# columns (name: meaning [unit]); speeds are over the timed cycle, 1T = 1 thread (jamlines has no other):
#   delta, X_S: the point's size ratio and small-particle volume concentration [-]
#   jamlines 1T: jamlines-produce, unpinned [million particle-steps/s]
#   1T per CPU: pinned to each CPU alone, cpu0 / cpu1 / ... [million particle-steps/s]
#   1T on each CPU at once: the slower of runs started on every CPU together, as a sweep runs its points [million particle-steps/s]
#   sum at once: the summed speed of those runs, the machine's throughput in a sweep [million particle-steps/s]
#   fastest 1T: the fastest run alone of the point, pinned or not [million particle-steps/s]
#   LAMMPS 1p (best): the fastest LAMMPS neighbour setting on 1 process, its style in brackets [million particle-steps/s]
#   ratio 1T: jamlines 1T / LAMMPS 1p (best) [-]
#   LAMMPS 2 ranks: LAMMPS on 2 MPI ranks with that setting [million particle-steps/s]
#   floor 1T: force loop over a fixed list of touching pairs plus integration [million particle-steps/s]
#   Dynamics::step 1T: the library step with list builds, no protocol or output [million particle-steps/s]
#   full/floor 1T: floor 1T / jamlines 1T [-]
#   cost vs 0.73: time per particle-step relative to delta = 0.73 [-]
#   RSS jamlines MB, RSS LAMMPS MB: peak resident set size (/usr/bin/time -v) [MB]
#   others (cores): largest load of other processes during one of the point's measurements [cores]
# NA: not measured (no lmp, no taskset, or the option that skips it)
EOF
    printf '%s\n' "$TABLE" | grep '^| ' | sed 's/^| //; s/ |$//; s/ | /\t/g'
  } > "$TSV.tmp" && mv "$TSV.tmp" "$TSV"
  echo "run_bench.sh: table written to $TSV" >&2
fi

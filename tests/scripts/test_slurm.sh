#!/usr/bin/env bash
# test_slurm: the workflow's Slurm profile against a real (one-node, local) Slurm. Starts it with
# scripts/slurm_local.sh (installing slurm-wlm and munge when missing), runs a two-point micro sweep
# (N = 200, a protocol 100 times faster than the paper's) with
#   snakemake --profile workflow/profiles/slurm
# checks that both points were Slurm jobs that Slurm reports COMPLETED (scontrol show job, and the
# job-completion log: no slurmdbd here) and that sweep.tsv holds both points, then stops the
# daemons it started. Run by .ci/run after the Release suite; about a minute.
#
#   bash tests/scripts/test_slurm.sh [BIN_DIR]      (default build/bin)
#
# Skips (exit 0, "0 passed, 0 failed, 1 skipped") where Slurm cannot run: not root, or the
# packages cannot be installed.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIN=$(cd "${1:-$ROOT/build/bin}" && pwd)
export JAMLINES_SLURM_DIR=${JAMLINES_SLURM_DIR:-/var/tmp/jamlines-slurm-test}
export SLURM_CONF=$JAMLINES_SLURM_DIR/slurm.conf
# Ports of its own, so that a developer's local Slurm (6817/6818) may run beside it.
export JAMLINES_SLURMCTLD_PORT=${JAMLINES_SLURMCTLD_PORT:-6827} JAMLINES_SLURMD_PORT=${JAMLINES_SLURMD_PORT:-6828}
PASSED=0
FAILED=0
T0=$(date +%s)

check() {  # check "what" command...
  local what=$1
  shift
  if "$@"; then
    echo "ok   $what"
    PASSED=$((PASSED + 1))
  else
    echo "FAIL $what"
    FAILED=$((FAILED + 1))
  fi
}

has_log() { compgen -G "$OUT/slurm/jamlines-$1-point-*.log" >/dev/null; }

for exe in jamlines jamlines-produce; do
  [[ -x $BIN/$exe ]] || { echo "test_slurm: $BIN/$exe is not built"; echo "test_slurm: 0 passed, 1 failed"; exit 1; }
done

# A Slurm that this test did not start (another run's, or a real one) is left alone.
ctld=$(awk '$1 == "slurmctld" {print $2}' "$JAMLINES_SLURM_DIR/started" 2>/dev/null | tail -1)
if [[ -n $ctld && $(cat "/proc/$ctld/comm" 2>/dev/null) == slurmctld* ]]; then
  echo "test_slurm: $JAMLINES_SLURM_DIR is in use (a local Slurm started by someone else): skipped"
  echo "test_slurm: 0 passed, 0 failed, 1 skipped"
  exit 0
fi
bash "$ROOT/scripts/slurm_local.sh" start
rc=$?
if [[ $rc -eq 3 ]]; then
  echo "test_slurm: no local Slurm here (slurm_local.sh start: exit 3): skipped"
  echo "test_slurm: 0 passed, 0 failed, 1 skipped"
  exit 0
fi
TMP=$(mktemp -d /tmp/jamlines-test-slurm-XXXXXX)
cleanup() {
  bash "$ROOT/scripts/slurm_local.sh" stop
  rm -rf "$TMP"
}
trap cleanup EXIT
check "slurm_local.sh start brings the node to idle" test "$rc" -eq 0
if [[ $rc -ne 0 ]]; then
  tail -20 "$JAMLINES_SLURM_DIR/slurmctld.log" "$JAMLINES_SLURM_DIR/slurmd.log" 2>/dev/null
  echo "test_slurm: $PASSED passed, $FAILED failed"
  exit 1
fi

OUT=$TMP/sweep
cat >"$TMP/grid.yaml" <<EOF
out: $OUT
bin: $BIN
deltas: [0.41]
xs: [0.1, 0.3]
seeds: "1"
n: 200
time_scale: 0.01
figures: false
EOF
cd "$TMP" || exit 1
timeout 300 snakemake --snakefile "$ROOT/workflow/Snakefile" --profile "$ROOT/workflow/profiles/slurm" \
  --configfile "$TMP/grid.yaml" --nocolor >"$TMP/snakemake.log" 2>&1
rc=$?
check "snakemake --profile workflow/profiles/slurm exits 0" test "$rc" -eq 0
if [[ $rc -ne 0 ]]; then
  tail -40 "$TMP/snakemake.log"
  squeue 2>&1 | head
  tail -10 "$JAMLINES_SLURM_DIR/slurmctld.log" 2>/dev/null
fi

mapfile -t IDS < <(sed -n "s/^Submitted .*external jobid '\([0-9]*\).*/\1/p" "$TMP/snakemake.log")
check "two Slurm jobs were submitted, one per point (${IDS[*]:-none})" test "${#IDS[@]}" -eq 2
for id in "${IDS[@]}"; do
  state=$(scontrol show job -o "$id" 2>/dev/null | tr ' ' '\n' | sed -n 's/^JobState=//p')
  name=$(scontrol show job -o "$id" 2>/dev/null | tr ' ' '\n' | sed -n 's/^JobName=//p')
  check "scontrol: job $id ($name) is COMPLETED (${state:-unknown})" test "$state" = COMPLETED
  check "job-completion log: job $id COMPLETED" \
    grep -q "^JobId=$id .*JobState=COMPLETED" "$JAMLINES_SLURM_DIR/jobcomp.log"
done

rows=$(grep -v '^#' "$OUT/sweep.tsv" 2>/dev/null | tail -n +2)
check "sweep.tsv holds both points" test "$(printf '%s\n' "$rows" | grep -c '^delta0.41_xs0.[13]_seed1	ok	')" -eq 2
for p in delta0.41_xs0.1_seed1 delta0.41_xs0.3_seed1; do
  check "$p: status.json ok" grep -q '"status": "ok"' "$OUT/$p/status.json"
  check "$p: its Slurm log is in OUT/slurm/" has_log "$p"
done

echo "test_slurm: $(($(date +%s) - T0)) s"
echo "test_slurm: $PASSED passed, $FAILED failed"
[[ $FAILED -eq 0 ]]

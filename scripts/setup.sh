#!/usr/bin/env bash
# setup: install what is missing from Debian's packages (idempotent, quiet when all is
# there), then configure and build a Release build in ./build with warnings on.
# Usage: bash scripts/setup.sh [--no-build] [--slurm]
#   --slurm  also install Debian's slurm-wlm and munge (a one-node Slurm for testing the workflow's
#            Slurm profile: scripts/slurm_local.sh start calls this)
# Environment: JAMLINES_BUILD_DIR (default build), JAMLINES_BUILD_TYPE (default Release),
# JAMLINES_CMAKE_ARGS (more -D options, e.g. -DJAMLINES_SANITIZE=ON for .ci/run's second suite).
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake pkg-config
  libhdf5-dev hdf5-tools libeigen3-dev libgsl-dev libboost-graph-dev libfmt-dev
  libgtest-dev libcli11-dev libomp-dev nlohmann-json3-dev
  python3-numpy python3-scipy python3-h5py python3-matplotlib python3-mdanalysis
  lammps time
  snakemake  # workflow/Snakefile (Debian's 7.21, under /usr/bin/python3); scripts/sweep.py runs it
  clang libclang-rt-dev  # libFuzzer and the sanitizers of scripts/fuzz.sh
)
BUILD=1
for arg in "$@"; do
  case $arg in
    --no-build) BUILD=0 ;;
    --slurm) PACKAGES+=(slurm-wlm munge) ;;
    *) echo "setup: unknown option $arg (usage: setup.sh [--no-build] [--slurm])" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

[ "$BUILD" = 0 ] && exit 0
BUILD_DIR=${JAMLINES_BUILD_DIR:-build}
mkdir -p "$BUILD_DIR"
# shellcheck disable=SC2086  # JAMLINES_CMAKE_ARGS is a list of options
if ! cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="${JAMLINES_BUILD_TYPE:-Release}" ${JAMLINES_CMAKE_ARGS:-} \
    >"$BUILD_DIR/configure.log" 2>&1; then
  cat "$BUILD_DIR/configure.log" >&2
  echo "setup: configure failed" >&2
  exit 1
fi
LOG="$BUILD_DIR/build.log"
if ! cmake --build "$BUILD_DIR" -j "$(nproc)" >"$LOG" 2>&1; then
  grep -E "error|Error" "$LOG" | head -40 >&2 || tail -40 "$LOG" >&2
  echo "setup: build failed; full log in $LOG" >&2
  exit 1
fi
grep -E "warning:" "$LOG" >&2 || true

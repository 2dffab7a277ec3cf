#!/usr/bin/env bash
# test: install, build and run the whole test suite (ctest prints its summary).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR=${JAMLINES_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" -j "$(nproc)" --output-on-failure --timeout 600 "$@"

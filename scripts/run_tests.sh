#!/usr/bin/env bash
# From a fresh clone: install dependencies, build, and run every unit and validation test.
# Extra arguments go to ctest (e.g. -L unit, -L validation, -R hertz).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build
ctest --output-on-failure -j "$(nproc)" "$@"

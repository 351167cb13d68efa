#!/usr/bin/env bash
# From a fresh clone: install dependencies, build, and run every unit and validation test; then
# build the unit tests in Debug (build-debug/, PFEM_ASSERT preconditions on) and run them.
# Extra arguments go to the Release ctest (e.g. -L unit, -L validation, -R hertz); with them the
# Debug step is skipped unless PFEM_DEBUG_TESTS=1. PFEM_DEBUG_TESTS=0 always skips it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
(cd build && ctest --output-on-failure -j "$(nproc)" "$@")

debug_tests=${PFEM_DEBUG_TESTS:-$([ $# -eq 0 ] && echo 1 || echo 0)}
if [ "$debug_tests" = 1 ]; then
  # Unit tests only: unoptimised, the validation runs would take far too long for CI.
  start=$(date +%s)
  cmake -S . -B build-debug -G Ninja -DCMAKE_BUILD_TYPE=Debug -DPFEM_TESTS_UNIT_ONLY=ON \
    -DPFEM_BUILD_BENCH=OFF -DCGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE=TRUE >/dev/null
  cmake --build build-debug -j "$(nproc)"
  (cd build-debug && ctest --output-on-failure -j "$(nproc)" -L unit)
  echo "Debug unit tests (build-debug/): $(($(date +%s) - start)) s"
fi

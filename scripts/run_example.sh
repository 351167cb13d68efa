#!/usr/bin/env bash
# From a fresh clone: install dependencies, build, and run the bundled example case.
# Usage: scripts/run_example.sh [examples/<case>/case.json] [output folder]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
CASE=${1:-examples/elastic_block/case.json}
OUT=${2:-out/$(basename "$(dirname "$CASE")")}
./build/app/pfem run "$CASE" --out "$OUT"

#!/usr/bin/env bash
# Quick start 2: install dependencies, build with warnings as errors, run every test.
# TVAC_PRESET selects another preset (for example: asan).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
preset="${TVAC_PRESET:-ci}"
scripts/setup.sh
scripts/check-format.sh
scripts/build.sh "$preset"
if [ "$preset" = asan ]; then
  # Leaks that live in system libraries for the process's life (scripts/lsan.supp says which).
  export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
fi
ctest --preset "$preset"

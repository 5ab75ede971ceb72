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
# The fuzzers: built with clang and run a few seconds each, so that the fuzz build cannot rot
# (scripts/fuzz.sh 600 for a real run). TVAC_FUZZ_SECONDS=0 skips them.
fuzz_seconds="${TVAC_FUZZ_SECONDS:-3}"
if [ "$fuzz_seconds" != 0 ] && [ "$preset" != asan ]; then
  scripts/fuzz.sh "$fuzz_seconds"
fi

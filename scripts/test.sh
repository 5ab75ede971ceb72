#!/usr/bin/env bash
# Quick start 2: install dependencies, build with warnings as errors, run every test.
# TVAC_PRESET selects another preset (for example: asan).
#   --busy   run the tests beside two CPU hogs (stress-ng), as on a loaded machine: none may
#            depend on how busy the machine is (DESIGN.md, "Time")
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
preset="${TVAC_PRESET:-ci}"
busy=0
for arg in "$@"; do
  case "$arg" in
    --busy) busy=1 ;;
    -h | --help)
      sed -n '2,5s/^# \{0,1\}//p' "$0"
      exit 0
      ;;
    *)
      echo "test.sh: unknown option '$arg' (--busy, --help)" >&2
      exit 2
      ;;
  esac
done
scripts/setup.sh
scripts/check-format.sh
scripts/build.sh "$preset"
if [ "$preset" = asan ]; then
  # Leaks that live in system libraries for the process's life (scripts/lsan.supp says which).
  export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
fi
if [ "$busy" = 1 ]; then
  stress-ng --cpu 2 --timeout 3600s --quiet &
  hogs=$!
  trap 'kill $hogs 2>/dev/null || true' EXIT
  echo "test.sh: two CPU hogs running beside the tests (stress-ng, pid $hogs)"
fi
ctest --preset "$preset"
# The fuzzers: built with clang and run a few seconds each, so that the fuzz build cannot rot
# (scripts/fuzz.sh 600 for a real run). TVAC_FUZZ_SECONDS=0 skips them.
fuzz_seconds="${TVAC_FUZZ_SECONDS:-3}"
if [ "$fuzz_seconds" != 0 ] && [ "$preset" != asan ]; then
  scripts/fuzz.sh "$fuzz_seconds"
fi

#!/usr/bin/env bash
# Quick start 2: install dependencies, build with warnings as errors, run every test.
# TVAC_PRESET selects another preset (for example: asan).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
preset="${TVAC_PRESET:-ci}"
scripts/setup.sh
scripts/check-format.sh
scripts/build.sh "$preset"
ctest --preset "$preset"

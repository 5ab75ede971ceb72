#!/usr/bin/env bash
# Quick start 1: install dependencies, build, and run the main job on the embedded defaults:
# Test I, II and III simulated on the offline payload twin, scored against the reference.
# Extra arguments go to 'tvac-bench offline' (try --help).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
scripts/build.sh release
exec build/release/bench/tvac-bench offline --out out/offline "$@"

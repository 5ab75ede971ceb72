#!/usr/bin/env bash
# Quick start 1: install dependencies, build, and run the main job on the embedded defaults:
# the Test I-III campaign on the simulated instruments (tvac-sim's engine on pseudo-terminals) in
# lockstep with the bench (seed 1: the same figures on every machine, a few seconds), recorded to
# SQLite, with the Table 5 metrics printed at the end.
# Extra arguments go to 'tvac-bench run' (try --help; e.g. --pace 100 to watch it, --realtime).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
scripts/build.sh release
exec build/release/bin/tvac-bench run --simulate campaigns/simulated.toml --db out/campaign.db "$@"

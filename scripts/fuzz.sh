#!/usr/bin/env bash
# Builds the libFuzzer targets (Debian's clang, the "fuzz" preset: the parsers' libraries
# instrumented too) and runs each for SECONDS (default 10) from a corpus seeded with the shipped
# files and golden frames. Prints one line per fuzzer: executions, coverage counters, findings.
# Exit 1 if any fuzzer found a crash, leak, timeout or memory blow-up (its input is kept under
# build/fuzz/findings/). Usage: scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
seconds="${1:-10}"
scripts/setup.sh --fuzz >/dev/null
log=build/fuzz-build.log
mkdir -p build
if ! { cmake --preset fuzz && cmake --build --preset fuzz --target fuzzers -j "${TVAC_JOBS:-2}"; } >"$log" 2>&1; then
  tail -40 "$log" >&2
  echo "fuzz: the build failed (the whole log: $log)" >&2
  exit 1
fi
bin=build/fuzz/tests/fuzz
findings=build/fuzz/findings
mkdir -p "$findings"
declare -A seeds=(
  [payload]="tests/fuzz/seeds/payload"
  [f4t]="tests/fuzz/seeds/f4t"
  [ascii]="tests/fuzz/seeds/ascii"
  [campaign]="campaigns"
  [profile]="profiles/data"
  [model]="estimator/models"
  [log]="tests/fuzz/seeds/log"
  [payload_formats]="tests/fuzz/seeds/payload-formats"
  [payload_format_file]="payload_formats/data"
)
printf '%-26s %12s %10s %9s\n' fuzzer execs coverage findings
status=0
for name in payload f4t ascii campaign profile model log payload_formats payload_format_file; do
  corpus="build/fuzz/corpus/$name"
  mkdir -p "$corpus"
  out="build/fuzz/$name.log"
  # -timeout: an input taking 10 s is a hang (1 s flags a busy machine); -rss_limit_mb: 1 GiB
  # is a blow-up.
  "$bin/fuzz_$name" "$corpus" "${seeds[$name]}" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=1024 -print_final_stats=1 -artifact_prefix="$findings/$name-" >"$out" 2>&1 || true
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$out" | tail -1 | cut -d' ' -f2)
  found=$(find "$findings" -name "$name-*" | wc -l)
  printf '%-26s %12s %10s %9s\n' "fuzz_$name" "${execs:-?}" "${cov:-?}" "$found"
  if [ "$found" -gt 0 ] || [ -z "$execs" ]; then
    status=1
    echo "  fuzz_$name: see $out and $findings/$name-*" >&2
  fi
done
exit "$status"

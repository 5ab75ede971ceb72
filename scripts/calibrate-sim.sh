#!/usr/bin/env bash
# Calibrates the Kalman filter on the simulated payload and runs the acceptance campaign with it
# (docs/estimator.md, section 7.3): the issue #7 measurement, reproducible from a clean clone.
#
#   1. Test I-III on the simulators with the Kalman filter on the uncalibrated Table 3 model,
#      Test III without its unknown heat (a calibration run is one in which every watt is known:
#      identify has no place for heat it is not told of, and the profile's test load acts live)
#   2. tvac-bench calibrate on Test I and III (the reference probe's 8 s lag removed), Test II
#      held out: identify (a maximum a posteriori fit, Table 3 the prior), tune the filter's
#      noises on the scenario suite and the two runs, and the calibration report
#      (OUT_DIR/calibration/calibration.pdf, .html, .json)
#   3. the acceptance campaign: Test I-III with the identified model and the tuned filter,
#      reports written beside its record
#
# Usage: scripts/calibrate-sim.sh [OUT_DIR]   (default out/calibration; about half a minute after
# the release build: the runs in lockstep with the simulators, a few seconds each, calibrate 25 s;
# the same figures on every machine)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$(mkdir -p "${1:-$root/out/calibration}" && cd "${1:-$root/out/calibration}" && pwd)"
cd "$root"
scripts/setup.sh
scripts/build.sh release
bench="$root/build/release/bin/tvac-bench"

# A copy of the shipped campaign with its [estimator] table replaced by the lines on stdin.
campaign_with() {
  local estimator
  estimator="$(cat)"
  awk -v est="$estimator" '
    /^\[estimator\]/ { print est; skip = 1; next }
    /^\[/ { skip = 0 }
    !skip { print }
  ' campaigns/simulated.toml
}

echo "== 1. Test I-III, Kalman filter on the uncalibrated Table 3 model (Test III without its test load)"
# Test III's profile without its heat_load disturbance (its heater pulse, a known input, stays).
awk '
  function flush() { if (block != "" && block !~ /type = "heat_load"/) printf "%s", block; block = "" }
  /^\[\[/ { flush() }
  /^\[\[disturbance\]\]/ { inblock = 1 }
  /^\[\[/ && !/^\[\[disturbance\]\]/ { inblock = 0 }
  inblock { block = block $0 "\n"; next }
  { print }
  END { flush() }
' profiles/data/test3.toml >"$out/test3-calibration.toml"
printf '[estimator]\nmodel = "builtin:table3"\nname = "kalman"\n\n' |
  campaign_with | sed "s#builtin:test3#$out/test3-calibration.toml#" >"$out/uncalibrated.toml"
rm -f "$out"/uncalibrated.db*
"$bench" run --simulate --no-report --db "$out/uncalibrated.db" \
  "$out/uncalibrated.toml"

echo "== 2. calibrate on Test I and III, Test II held out: identify, tune on the suite, report"
"$bench" calibrate "$out/uncalibrated.db:1" --also "$out/uncalibrated.db:3" \
  --holdout "$out/uncalibrated.db:2" --reference-lag 8 --out "$out/calibration"

echo "== 3. acceptance: Test I-III with the identified model and the tuned filter"
sed -n '/^\[estimator\]/,$p' "$out/calibration/estimator.toml" | campaign_with >"$out/calibrated.toml"
rm -f "$out"/calibrated.db*
"$bench" run --simulate --db "$out/calibrated.db" \
  --report-dir "$out/calibrated-reports" "$out/calibrated.toml"
echo "reports: $out/calibrated-reports (each test's 'Estimators on this record' table has the"
echo "smoother's figures; 'after settling' is the live estimate after the first 300 s)"

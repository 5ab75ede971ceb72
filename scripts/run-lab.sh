#!/usr/bin/env bash
# The lab demo (docs/lab.md): a local Mosquitto broker and PostgreSQL 15 database
# (scripts/lab-servers.sh, in out/lab, on free ports), then three simulated benches running the
# Test I-III campaign at once into them, a subscriber printing what the lab sees live, and the
# lab database's run list at the end. The servers stay up for a look around; the script says how
# to reach them and how to stop them.
# The benches run in lockstep with their simulators (never behind, the same records however busy
# the machine), at most TVAC_LAB_PACE simulated seconds per real second (default 200, so that the
# lab can be watched; 0: as fast as the machine allows).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
scripts/build.sh release
bin=build/release/bin/tvac-bench
lab="$PWD/out/lab"
pace="${TVAC_LAB_PACE:-200}"
scripts/lab-servers.sh fresh "$lab"
# shellcheck disable=SC1091
. "$lab/env"
"$bin" lab init "$TVAC_LAB_ADMIN_DATABASE" --grant tvac_bench --secrets "$lab/admin-secrets.toml"
export TVAC_LAB_SECRETS="$lab/secrets.toml"

# What a desk in the lab sees: each bench's status and verdicts (samples left out: 1 Hz is
# plenty to read).
mosquitto_sub -h 127.0.0.1 -p "$MQTT_PORT" -u bench -P "$(cat "$lab/mqtt.password")" -v \
  -t 'tvac/v1/+/status' -t 'tvac/v1/+/run/+/verdict' > >(sed 's/^/  lab sees: /') &
watcher=$!  # mosquitto_sub's own pid (the sed ends with it)
trap 'kill $watcher 2>/dev/null || true' EXIT

pids=()
for bench in chamber-1 chamber-2 chamber-3; do
  mkdir -p "out/$bench"
  pace_args=()
  [ "$pace" != 0 ] && pace_args=(--pace "$pace")
  "$bin" run --simulate "${pace_args[@]}" --seed "${bench#chamber-}" --no-report \
    --db "out/$bench/campaign.db" --lab-bench "$bench" --lab-broker "$TVAC_LAB_BROKER" \
    --lab-database "$TVAC_LAB_DATABASE" campaigns/simulated.toml >"out/$bench/run.log" 2>&1 &
  pids+=($!)
  echo "$bench: running (log out/$bench/run.log, record out/$bench/campaign.db)"
done
status=0
for pid in "${pids[@]}"; do wait "$pid" || status=$?; done
sleep 1
echo
"$bin" lab runs "$TVAC_LAB_DATABASE"
cat <<INFO

The lab is still up:
  broker    $TVAC_LAB_BROKER  (password in $lab/mqtt.password)
  database  $TVAC_LAB_DATABASE  (password in $lab/secrets.toml)
  watch     mosquitto_sub -h 127.0.0.1 -p $MQTT_PORT -u bench -P \$(cat $lab/mqtt.password) -v -t 'tvac/v1/#'
  list      TVAC_LAB_SECRETS=$lab/secrets.toml $bin lab runs $TVAC_LAB_DATABASE
  stop      scripts/lab-servers.sh stop $lab
INFO
exit "$status"

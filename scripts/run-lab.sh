#!/usr/bin/env bash
# The lab demo (docs/lab.md): a local Mosquitto broker and PostgreSQL 15 database
# (scripts/lab-servers.sh, in out/lab, on free ports), then three simulated benches running the
# Test I-III campaign at once into them, each with an MQTT user and a database role of its own, a
# subscriber printing what the lab sees live, the lab database's run list at the end, and a check,
# from the data, that the lab holds every record exactly.
# The benches run in lockstep with their simulators (never behind, the same records however busy
# the machine), at most TVAC_LAB_PACE simulated seconds per real second (default 200, so that the
# lab can be watched; 0: as fast as the machine allows).
# The release build's tvac-bench is used as it is when it is current, built (that target only)
# when it is missing or older than the sources; TVAC_BENCH_BIN names another binary to use.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup.sh
bin="${TVAC_BENCH_BIN:-build/release/bin/tvac-bench}"
if [ -z "${TVAC_BENCH_BIN:-}" ]; then
  [ -f build/release/build.ninja ] || cmake --preset release >/dev/null
  # ninja -n: what it would do; "no work to do" means the binary is current.
  if ! ninja -C build/release -n tvac-bench 2>/dev/null | grep -q "no work to do"; then
    echo "building tvac-bench (release)..."
    cmake --build build/release --target tvac-bench -j "${TVAC_JOBS:-2}" >/dev/null
  fi
fi
[ -x "$bin" ] || { echo "run-lab: no tvac-bench at $bin" >&2; exit 1; }
lab="$PWD/out/lab"
pace="${TVAC_LAB_PACE:-200}"
benches=(chamber-1 chamber-2 chamber-3)
scripts/lab-servers.sh fresh "$lab"
# shellcheck disable=SC1091
. "$lab/env"
# Each bench: an MQTT user named as the bench (it may write only under tvac/v1/<bench>/), and a
# database role tvac_bench_<bench> (it may insert only that bench's rows), both passwords in
# out/lab/benches/<bench>.toml.
scripts/lab-servers.sh bench "$lab" "${benches[@]}"
init_args=()
for bench in "${benches[@]}"; do init_args+=(--bench "$bench"); done
"$bin" lab init "$TVAC_LAB_ADMIN_DATABASE" "${init_args[@]}" --reader tvac_reader \
  --new-secrets "$lab/benches" --secrets "$lab/admin-secrets.toml"

# What a desk in the lab sees: each bench's status and verdicts (samples left out: 1 Hz is
# plenty to read).
mosquitto_sub -h 127.0.0.1 -p "$MQTT_PORT" -u desk -P "$(cat "$lab/mqtt.password")" -v \
  -t 'tvac/v1/+/status' -t 'tvac/v1/+/run/+/verdict' > >(sed 's/^/  lab sees: /') &
watcher=$!  # mosquitto_sub's own pid (the sed ends with it)
trap 'kill $watcher 2>/dev/null || true' EXIT

pids=()
for bench in "${benches[@]}"; do
  mkdir -p "out/$bench"
  rm -f "out/$bench/campaign.db" "out/$bench/campaign.db-wal" "out/$bench/campaign.db-shm"
  pace_args=()
  [ "$pace" != 0 ] && pace_args=(--pace "$pace")
  TVAC_LAB_SECRETS="$lab/benches/$bench.toml" \
    "$bin" run --simulate "${pace_args[@]}" --seed "${bench#chamber-}" --no-report \
    --db "out/$bench/campaign.db" --lab-bench "$bench" \
    --lab-broker "mqtt://$bench@127.0.0.1:$MQTT_PORT" \
    --lab-database "postgresql://tvac_bench_${bench//-/_}@127.0.0.1:$PG_PORT/lab" \
    campaigns/simulated.toml >"out/$bench/run.log" 2>&1 &
  pids+=($!)
  echo "$bench: running (log out/$bench/run.log, record out/$bench/campaign.db)"
done
status=0
for pid in "${pids[@]}"; do wait "$pid" || status=$?; done
export TVAC_LAB_SECRETS="$lab/secrets.toml"
echo
"$bin" lab runs "$TVAC_LAB_DATABASE"
echo
# From the data: every run of every record, row for row, in the lab database.
for bench in "${benches[@]}"; do
  "$bin" lab check "out/$bench/campaign.db" "$TVAC_LAB_DATABASE" | tail -1 || status=1
done
cat <<INFO

The lab is still up:
  broker    $TVAC_LAB_BROKER  (the desk's password in $lab/mqtt.password; each bench's in
            $lab/benches/<bench>.toml)
  database  $TVAC_LAB_DATABASE  (the reader's password in $lab/secrets.toml)
  watch     mosquitto_sub -h 127.0.0.1 -p $MQTT_PORT -u desk -P \$(cat $lab/mqtt.password) -v -t 'tvac/v1/#'
  list      TVAC_LAB_SECRETS=$lab/secrets.toml $bin lab runs $TVAC_LAB_DATABASE
  stop      scripts/lab-servers.sh stop $lab
INFO
exit "$status"

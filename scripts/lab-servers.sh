#!/usr/bin/env bash
# A local lab for tests and the lab demo (docs/lab.md): a Mosquitto broker and a PostgreSQL 15
# cluster in DIR, on loopback, with passwords of their own:
#   scripts/lab-servers.sh start DIR MQTT_PORT PG_PORT MQTTS_PORT   set up (first time), start both
#   scripts/lab-servers.sh fresh DIR                     stop, remove DIR, set up on free ports
#   scripts/lab-servers.sh bench DIR ID...               an MQTT user per bench id (below)
#   scripts/lab-servers.sh stop DIR                      stop both, keep DIR
#   scripts/lab-servers.sh remove DIR                    stop both, remove DIR and the cluster
#   scripts/lab-servers.sh mqtt-start|mqtt-kill|pg-start|pg-stop DIR   one server only
# DIR/env then holds TVAC_LAB_BROKER, TVAC_LAB_DATABASE (the lab desk's identities: it reads
# everything, writes nothing), TVAC_LAB_ADMIN_DATABASE and the secrets files: DIR/secrets.toml
# (the desk's MQTT user and the database role tvac_reader) and DIR/admin-secrets.toml (the
# database owner, for tvac-bench lab init).
# Each bench has identities of its own: `bench DIR ID` gives it the MQTT user ID (the broker's
# ACL lets a user write only under tvac/v1/<its name>/ and read the rest), its password in
# DIR/benches/ID.toml; `tvac-bench lab init ADMIN_URL --bench ID --new-secrets DIR/benches`
# then gives it the database role tvac_bench_<id>, its password added to the same file.
# PostgreSQL refuses to run as root: as root, the cluster runs as the user tvac-lab (created here
# if needed).
set -euo pipefail
# mosquitto and useradd live in /usr/sbin, which a non-login shell's PATH may lack.
export PATH="$PATH:/usr/sbin:/sbin"
cmd="${1:?usage: lab-servers.sh fresh DIR, start DIR MQTT_PORT PG_PORT MQTTS_PORT, bench DIR ID..., or stop DIR}"
dir="${2:?the folder of the lab}"
pgbin=/usr/lib/postgresql/15/bin
pg_user=tvac-lab

# A TCP port nothing listens on, from a range of its own (not the ephemeral one).
free_port() {
  local p
  for _ in $(seq 200); do
    p=$((20000 + RANDOM % 20000))
    if ! (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then
      echo "$p"
      return 0
    fi
  done
  echo "lab-servers: no free port found" >&2
  return 1
}

as_pg() {
  if [ "$(id -u)" -eq 0 ]; then runuser -u "$pg_user" -- "$@"; else "$@"; fi
}

mqtt_start() {
  # shellcheck disable=SC1091
  . "$dir/env"
  mosquitto -c "$dir/mosquitto.conf" -d 2>>"$dir/mosquitto.log"
  for _ in $(seq 100); do
    [ -s "$dir/mosquitto.pid" ] && mosquitto_sub -h 127.0.0.1 -p "$MQTT_PORT" -u desk \
      -P "$(cat "$dir/mqtt.password")" -t tvac/v1/probe -W 1 -C 1 -E 2>/dev/null && return 0
    sleep 0.1
  done
  echo "lab-servers: mosquitto did not start; its log: $dir/mosquitto.log" >&2
  return 1
}

mqtt_kill() {
  [ -s "$dir/mosquitto.pid" ] || return 0
  kill -9 "$(cat "$dir/mosquitto.pid")" 2>/dev/null || true
  rm -f "$dir/mosquitto.pid"
}

pg_start() {
  # shellcheck disable=SC1091
  . "$dir/env"
  as_pg "$pgbin/pg_ctl" -D "$PG_DIR/data" -l "$PG_DIR/log" -w -t 30 \
    -o "-p $PG_PORT -k $PG_DIR -c listen_addresses=127.0.0.1" start >/dev/null
}

pg_stop() {
  # shellcheck disable=SC1091
  . "$dir/env"
  PG_DIR="${PG_DIR:-$dir/pg}"
  [ -f "$PG_DIR/data/postmaster.pid" ] || return 0
  as_pg "$pgbin/pg_ctl" -D "$PG_DIR/data" -m fast -w stop >/dev/null || true
}

setup() {
  local mqtt_port="$1" pg_port="$2" mqtts_port="$3"
  mkdir -p "$dir"
  chmod 755 "$dir"
  if [ "$(id -u)" -eq 0 ] && ! id "$pg_user" >/dev/null 2>&1; then
    useradd --system --no-create-home --shell /usr/sbin/nologin "$pg_user"
  fi
  local mqtt_pw pg_pw admin_pw
  mqtt_pw="$(head -c 12 /dev/urandom | od -An -tx1 | tr -d ' \n')"
  pg_pw="$(head -c 12 /dev/urandom | od -An -tx1 | tr -d ' \n')"
  admin_pw="$(head -c 12 /dev/urandom | od -An -tx1 | tr -d ' \n')"
  (umask 077
   mkdir -p "$dir/benches"
   printf '%s' "$mqtt_pw" >"$dir/mqtt.password"
   printf 'mqtt_password = "%s"\ndatabase_password = "%s"\n' "$mqtt_pw" "$pg_pw" >"$dir/secrets.toml"
   printf 'database_password = "%s"\n' "$admin_pw" >"$dir/admin-secrets.toml")
  # The broker: loopback, passwords required, nothing kept across restarts (a killed broker
  # forgets, as a real one that lost its disk would).
  mosquitto_passwd -b -c "$dir/mosquitto.passwd" desk "$mqtt_pw" 2>/dev/null
  chmod 644 "$dir/mosquitto.passwd"
  # Who may write where: every user reads the lab's topics; each writes only under its own name
  # (a bench's MQTT user is its bench id). Patterns apply to every user; plain topic lines here
  # would apply to anonymous clients only.
  cat >"$dir/mosquitto.acl" <<ACL
pattern read tvac/v1/#
pattern readwrite tvac/v1/%u/#
ACL
  chmod 644 "$dir/mosquitto.acl"
  # TLS beside it (mqtts://, docs/lab.md): a CA of the lab's own and the broker's certificate for
  # 127.0.0.1 and localhost, signed by it.
  mkdir -p "$dir/tls"
  openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj "/CN=tvac lab test CA" \
    -keyout "$dir/tls/ca.key" -out "$dir/tls/ca.pem" 2>/dev/null
  openssl req -newkey rsa:2048 -nodes -subj "/CN=localhost" -keyout "$dir/tls/broker.key" \
    -out "$dir/tls/broker.csr" 2>/dev/null
  printf 'subjectAltName = IP:127.0.0.1, DNS:localhost\n' >"$dir/tls/san.ext"
  openssl x509 -req -in "$dir/tls/broker.csr" -CA "$dir/tls/ca.pem" -CAkey "$dir/tls/ca.key" \
    -CAcreateserial -days 2 -extfile "$dir/tls/san.ext" -out "$dir/tls/broker.pem" 2>/dev/null
  chmod 644 "$dir/tls/broker.key"
  # A CA that vouches for nothing here: what a client checking against the wrong file meets.
  openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj "/CN=some other CA" \
    -keyout "$dir/tls/other-ca.key" -out "$dir/tls/other-ca.pem" 2>/dev/null
  cat >"$dir/mosquitto.conf" <<CONF
per_listener_settings false
allow_anonymous false
password_file $dir/mosquitto.passwd
acl_file $dir/mosquitto.acl
persistence false
pid_file $dir/mosquitto.pid
log_dest file $dir/mosquitto.log
$( [ "$(id -u)" -eq 0 ] && echo "user root" )
listener $mqtt_port 127.0.0.1
listener $mqtts_port 127.0.0.1
cafile $dir/tls/ca.pem
certfile $dir/tls/broker.pem
keyfile $dir/tls/broker.key
CONF
  # The database: a cluster of its own; TCP logins by password (SCRAM), the socket for the owner.
  # In a temporary folder of its own: the cluster's user must reach it, and DIR may lie below a
  # home it cannot enter.
  local pg_dir
  pg_dir="$(mktemp -d /tmp/tvac-lab-pg.XXXXXX)"
  chmod 755 "$pg_dir"
  [ "$(id -u)" -eq 0 ] && chown "$pg_user" "$pg_dir"
  (umask 077; printf '%s\n' "$admin_pw" >"$pg_dir/pw")
  [ "$(id -u)" -eq 0 ] && chown "$pg_user" "$pg_dir/pw"
  as_pg "$pgbin/initdb" -D "$pg_dir/data" -U tvac_admin --pwfile="$pg_dir/pw" \
    --auth-local=trust --auth-host=scram-sha-256 -E UTF8 --locale=C.UTF-8 >"$dir/initdb.log"
  rm -f "$pg_dir/pw"
  cat >"$dir/env" <<ENV
MQTT_PORT=$mqtt_port
MQTTS_PORT=$mqtts_port
PG_PORT=$pg_port
PG_DIR=$pg_dir
TVAC_LAB_BROKER=mqtt://desk@127.0.0.1:$mqtt_port
TVAC_LAB_BROKER_TLS=mqtts://desk@127.0.0.1:$mqtts_port
TVAC_LAB_CA_FILE=$dir/tls/ca.pem
TVAC_LAB_OTHER_CA_FILE=$dir/tls/other-ca.pem
TVAC_LAB_DATABASE=postgresql://tvac_reader@127.0.0.1:$pg_port/lab
TVAC_LAB_ADMIN_DATABASE=postgresql://tvac_admin@127.0.0.1:$pg_port/lab
ENV
  pg_start
  as_pg "$pgbin/psql" -q -h "$pg_dir" -p "$pg_port" -U tvac_admin -d postgres \
    -c "CREATE DATABASE lab" \
    -c "CREATE ROLE tvac_reader LOGIN PASSWORD '$pg_pw'" >/dev/null
  pg_stop
}

# An MQTT user per bench id, with a new password in DIR/benches/ID.toml (mqtt_password; any
# other line kept); a running broker rereads its users (SIGHUP) and is asked until it knows them.
add_benches() {
  # shellcheck disable=SC1091
  . "$dir/env"
  local id pw file
  for id in "$@"; do
    case "$id" in
      *[!A-Za-z0-9._-]* | "") echo "lab-servers: '$id' is not a bench id" >&2; return 2 ;;
    esac
    file="$dir/benches/$id.toml"
    if [ -f "$file" ] && grep -q '^mqtt_password' "$file"; then continue; fi
    pw="$(head -c 12 /dev/urandom | od -An -tx1 | tr -d ' \n')"
    mosquitto_passwd -b "$dir/mosquitto.passwd" "$id" "$pw" 2>/dev/null
    (umask 077
     mkdir -p "$dir/benches"
     { [ -f "$file" ] && grep -v '^mqtt_password' "$file"; printf 'mqtt_password = "%s"\n' "$pw"; } \
       >"$file.new" || true
     mv "$file.new" "$file")
  done
  chmod 644 "$dir/mosquitto.passwd"
  [ -s "$dir/mosquitto.pid" ] || return 0
  kill -HUP "$(cat "$dir/mosquitto.pid")"
  for id in "$@"; do
    pw="$(sed -n 's/^mqtt_password = "\(.*\)"$/\1/p' "$dir/benches/$id.toml")"
    for _ in $(seq 100); do
      mosquitto_sub -h 127.0.0.1 -p "$MQTT_PORT" -u "$id" -P "$pw" -t tvac/v1/probe -W 1 -C 1 -E \
        2>/dev/null && continue 2
      sleep 0.05
    done
    echo "lab-servers: the broker did not take the user '$id'; its log: $dir/mosquitto.log" >&2
    return 1
  done
}

case "$cmd" in
  start)
    [ -f "$dir/env" ] || setup "${3:?MQTT_PORT}" "${4:?PG_PORT}" "${5:?MQTTS_PORT}"
    mqtt_start
    pg_start
    ;;
  fresh)
    if [ -f "$dir/env" ]; then
      mqtt_kill
      pg_stop
      old_pg="$(sed -n 's/^PG_DIR=//p' "$dir/env")"
      case "$old_pg" in /tmp/tvac-lab-pg.*) rm -rf "$old_pg" ;; esac
    fi
    rm -rf "$dir"
    mqtt_port="$(free_port)"
    pg_port="$(free_port)"
    while [ "$pg_port" = "$mqtt_port" ]; do pg_port="$(free_port)"; done
    mqtts_port="$(free_port)"
    while [ "$mqtts_port" = "$mqtt_port" ] || [ "$mqtts_port" = "$pg_port" ]; do
      mqtts_port="$(free_port)"
    done
    setup "$mqtt_port" "$pg_port" "$mqtts_port"
    mqtt_start
    pg_start
    ;;
  stop) mqtt_kill; pg_stop ;;
  remove)
    [ -f "$dir/env" ] || exit 0
    mqtt_kill
    pg_stop
    old_pg="$(sed -n 's/^PG_DIR=//p' "$dir/env")"
    case "$old_pg" in /tmp/tvac-lab-pg.*) rm -rf "$old_pg" ;; esac
    rm -rf "$dir"
    ;;
  bench) shift 2; add_benches "$@" ;;
  mqtt-start) mqtt_start ;;
  mqtt-kill) mqtt_kill ;;
  pg-start) pg_start ;;
  pg-stop) pg_stop ;;
  *) echo "lab-servers: unknown command '$cmd'" >&2; exit 2 ;;
esac

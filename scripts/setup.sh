#!/usr/bin/env bash
# Installs the Debian 12 packages listed in scripts/debian-packages.txt, idempotently.
# Run as root (it calls apt-get); as another user it only reports what is missing.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
lists=("$here/debian-packages.txt")
# --fuzz adds what the libFuzzer preset needs (clang and its runtime).
[ "${1:-}" = "--fuzz" ] && lists+=("$here/debian-packages-fuzz.txt")
mapfile -t wanted < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "${lists[@]}" | grep -v '^$')

missing=()
for pkg in "${wanted[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$pkg")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#wanted[@]} Debian packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "setup: missing Debian packages: ${missing[*]}" >&2
  echo "setup: run 'sudo scripts/setup.sh' (or: sudo apt-get install ${missing[*]})" >&2
  exit 1
fi

# apt's output goes to a log; one line here, and the log's tail if it fails.
log="${TVAC_SETUP_LOG:-$here/../build/setup.log}"
mkdir -p "$(dirname "$log")"
echo "setup: installing ${missing[*]} (log: $log)"
export DEBIAN_FRONTEND=noninteractive
if ! { apt-get update -qq && apt-get install -y -qq --no-install-recommends "${missing[@]}"; } \
    >"$log" 2>&1; then
  tail -30 "$log" >&2
  echo "setup: apt-get failed; the whole log: $log" >&2
  exit 1
fi

#!/usr/bin/env bash
# The live map in a real browser: replay a simulated recording (geodetic, 24 tracks, 3
# classes) through `jmpp live --http`, load the page in headless Chromium (Debian's package,
# installed when missing) with playwright-core (npm, pinned in scripts/browser), and check
# what a person would see (scripts/browser/check.mjs); then the same for the static page of
# `jmpp map`. Writes target/browser-check/map.png (SCREENSHOT overrides: docs/map.png is made
# so). Skips, saying why, only where Chromium or Node cannot be had.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
jmpp="${JMPP:-${CARGO_TARGET_DIR:-$root/target}/debug/jmpp}"
[ -x "$jmpp" ] || { echo "browser-check: no $jmpp (cargo build -p jmpp-cli)"; exit 1; }
jmpp="$(cd "$(dirname "$jmpp")" && pwd)/$(basename "$jmpp")"  # the script changes directory
if ! [ -x /usr/bin/chromium ]; then
  if command -v apt-get >/dev/null 2>&1; then
    echo "browser-check: installing Debian's chromium"
    (apt-get install -y chromium >/dev/null 2>&1 || { apt-get update >/dev/null 2>&1 && apt-get install -y chromium >/dev/null 2>&1; }) || true
  fi
fi
if ! [ -x /usr/bin/chromium ]; then
  echo "browser-check: SKIPPED: Chromium is not installed and could not be installed here"
  exit 0
fi
if ! command -v npm >/dev/null 2>&1; then
  echo "browser-check: SKIPPED: Node.js and npm are not installed"
  exit 0
fi
(cd "$root/scripts/browser" && [ -d node_modules/playwright-core ] || npm ci --no-audit --no-fund --silent)
out="$root/target/browser-check"
mkdir -p "$out"
screenshot="${SCREENSHOT:-$out/map.png}"
work="$(mktemp -d)"
server=""
cleanup() { [ -n "$server" ] && kill "$server" 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
cd "$work"
"$jmpp" simulate --scenario "$root/scripts/browser/map-scenario.toml" --origin 52.3,4.76 \
  -o recording.csv --truth truth.csv --profiles truth.json > /dev/null
"$jmpp" live recording.csv --http 127.0.0.1:0 --horizon 10 --classes paper 2> live.err &
server=$!
for _ in $(seq 1 1200); do
  grep -q "input ended" live.err 2>/dev/null && break
  kill -0 "$server" 2>/dev/null || { echo "browser-check: jmpp live ended early:"; cat live.err; exit 1; }
  sleep 0.1
done
grep -q "input ended" live.err || { echo "browser-check: jmpp live did not finish its replay in 120 s"; exit 1; }
url="$(grep -o 'http://[0-9.:]*/' live.err | head -1)"
node "$root/scripts/browser/check.mjs" "$url" "$screenshot"
kill -TERM "$server"; wait "$server"; server=""
"$jmpp" map recording.csv --horizon 10 --classes paper --out map.html > /dev/null
node "$root/scripts/browser/check.mjs" "file://$work/map.html" "$out/map-static.png"

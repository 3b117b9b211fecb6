#!/bin/sh
# Hostile input on a loopback feed to `jmpp live` for SECONDS (default 60): reports the
# resident memory every 10 s and at its peak, what was sent and what jmpp counted.
# Usage: bench/live/flood.sh [SECONDS] (from the repository root, after a release build).
set -e
seconds=${1:-60}
port=${PORT:-30999}
jmpp=${JMPP:-target/release/jmpp}
out=$(mktemp -d)
python3 bench/live/flood.py "$port" "$seconds" > "$out/sent.txt" &
sender=$!
sleep 0.5
/usr/bin/time -v "$jmpp" live "tcp://127.0.0.1:$port" --listen "$((seconds + 3))" \
    > "$out/events.jsonl" 2> "$out/stderr.txt" &
timer=$!
sleep 0.2
pid=$(pgrep -P "$timer" | head -n 1)
elapsed=0
while kill -0 "$pid" 2>/dev/null; do
    sleep 10
    elapsed=$((elapsed + 10))
    rss=$(ps -o rss= -p "$pid" 2>/dev/null || true)
    [ -n "$rss" ] && echo "after ${elapsed} s: RSS ${rss} KB"
done
wait "$timer"
wait "$sender"
echo "sent: $(cat "$out/sent.txt")"
grep -E "Maximum resident set size|Elapsed|Exit status" "$out/stderr.txt"
grep -E "reconnected|connected" "$out/stderr.txt" | head -3
tail -n 1 "$out/events.jsonl" | python3 -c 'import json,sys; s=json.load(sys.stdin); print("exit ok; skipped input:", s["skipped_input"], "feeds:", s["feeds"])'
rm -rf "$out"

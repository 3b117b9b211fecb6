#!/bin/sh
# 60 s of hostile input on a loopback feed to `jmpp live`; reports peak RSS and the counts.
# Usage: bench/live/flood.sh [SECONDS] (from the repository root, after a release build).
set -e
seconds=${1:-60}
port=${PORT:-30999}
jmpp=${JMPP:-target/release/jmpp}
out=$(mktemp -d)
python3 bench/live/flood.py "$port" "$seconds" > "$out/sent.txt" &
sleep 0.5
/usr/bin/time -v "$jmpp" live "tcp://127.0.0.1:$port" --listen "$((seconds + 3))" \
    > "$out/events.jsonl" 2> "$out/stderr.txt"
wait
echo "sent: $(cat "$out/sent.txt")"
grep -E "Maximum resident set size|Elapsed" "$out/stderr.txt"
grep -E "reconnected|connected" "$out/stderr.txt" | head -3
tail -n 1 "$out/events.jsonl" | python3 -c 'import json,sys; s=json.load(sys.stdin); print("exit ok; skipped input:", s["skipped_input"], "feeds:", s["feeds"])'
rm -rf "$out"

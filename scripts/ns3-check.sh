#!/usr/bin/env bash
# Export a simulated swarm as an ns-2 movement file, replay it in ns-3 (Ns2MobilityHelper),
# and compare every node's position at every sample time with jmpp's to 1e-3 m.
# Installs Debian's libns3-dev when it is missing (as root). JMPP: the jmpp binary.
set -euo pipefail
JMPP=${JMPP:-target/release/jmpp}
if ! pkg-config --exists ns3-mobility 2>/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        apt-get install -y libns3-dev >/dev/null
    else
        echo "ns3-check: skipped: ns-3 (libns3-dev) is not installed and cannot be installed here"
        exit 0
    fi
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
[ -n "${NS3_CHECK_KEEP:-}" ] && trap - EXIT && echo "ns3-check: files in $work"
cat > "$work/swarm.toml" <<'TOML'
name = "ns3-check"
steps = 120
dt = 1.0
process_noise_position = 1.0
process_noise_velocity = 1.0
measurement_noise = 1.0
initial_speed = 10.0
start_half_width = 300.0
bound = 300.0
observation_rate = 0.8
dimensions = "3d"

[[classes]]
name = "class 2"
objects = 10

[classes.prior.speed]
beta = [4.0, 4.0]
gamma = [2.0, 0.5]
mean = 0.0
shrinkage = 2.0

[classes.prior.heading]
beta = [4.0, 4.0]
gamma = [2.0, 0.5]
mean = 0.0
shrinkage = 2.0

[classes.prior.vertical]
beta = [4.0, 4.0]
gamma = [2.0, 0.5]
mean = 0.0
shrinkage = 2.0
TOML
"$JMPP" simulate --scenario "$work/swarm.toml" --seed 4 -o "$work/obs.csv" --truth "$work/truth.csv" \
    --profiles "$work/profiles.json" >/dev/null
"$JMPP" mobility "$work/obs.csv" --positions estimated --predict 10 -o "$work/trace.ns2" \
    --positions-csv "$work/jmpp.csv"
g++ -std=c++17 -O1 -o "$work/replay" scripts/ns3/replay_trace.cc \
    -lns3-mobility -lns3-network -lns3-core
nodes=$(($(grep -c '^\$node_(.*) set X_' "$work/trace.ns2")))
"$work/replay" "$work/trace.ns2" "$work/jmpp.csv" "$nodes" > "$work/ns3.csv"
python3 - "$work/jmpp.csv" "$work/ns3.csv" <<'PY'
import csv, sys
def load(p):
    return {(r["node"], float(r["t"])): [float(r[k]) for k in "xyz"] for r in csv.DictReader(open(p))}
ours, theirs = load(sys.argv[1]), load(sys.argv[2])
assert len(ours) == len(theirs), f"{len(ours)} positions from jmpp, {len(theirs)} from ns-3"
worst = max(max(abs(a - b) for a, b in zip(ours[k], theirs[k])) for k in ours)
print(f"ns3-check: {len(ours)} positions of {len({k[0] for k in ours})} nodes; largest difference {worst:.2e} m")
sys.exit(0 if worst <= 1e-3 else 1)
PY

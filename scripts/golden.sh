#!/usr/bin/env bash
# Golden outputs: runs every reproduce command, demo, track, profile, profile --online and
# profile --discover with fixed seeds on data it simulates, and compares the SHA-256 of every
# file and standard output they write with scripts/golden.sha256.
#
#   scripts/golden.sh            run and compare (exit 1 and the differing files on a mismatch)
#   scripts/golden.sh --update   run and rewrite scripts/golden.sha256
#   KEEP=DIR scripts/golden.sh   keep the outputs in DIR (to diff two builds by hand)
#   JMPP=BIN scripts/golden.sh   use that binary instead of building one
#
# Builds the release binary first. Takes about three minutes on two cores.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
manifest="$here/golden.sha256"
if [ -z "${JMPP:-}" ]; then
  cargo build --release --quiet --manifest-path "$root/Cargo.toml" -p jmpp-cli
fi
jmpp="${JMPP:-$root/target/release/jmpp}"
work="${KEEP:-$(mktemp -d)}"
mkdir -p "$work"
cd "$work"

run() { # run NAME ARGS...: standard output into NAME.stdout, files into the working directory
  local name="$1"; shift
  "$jmpp" "$@" > "$name.stdout"
}

run simulate simulate --seed 7 --rate 0.8 --steps 200 --out obs.csv --truth truth.csv --profiles truth.json --format json
run simulate-full simulate --seed 3 --out obs-full.csv --truth truth-full.csv --profiles truth-full.json
run print-scenario simulate --print-scenario
run track track obs.csv --horizon 10 --out states.csv --predictions predictions.csv --format json
run track-smooth track obs.csv --smooth --out smoothed.csv
run track-inputs track obs.csv --unknown-input estimated --inputs inputs.csv --out states-ui.csv
run track-gate track obs.csv --gate 0.001 --out states-gated.csv --format json
run profile profile obs-full.csv --classes paper --out profiles.csv --format json
run profile-paper profile obs-full.csv --classes paper --method jmpp --out profiles-jmpp.csv
run print-classes profile --print-classes
run profile-online profile obs-full.csv --online 80 --out online.csv --format json
python3 - <<'PY'
# Two kinds of mover on a geodetic grid (the shape of crates/jmpp-cli/tests/discover.rs).
import math
class Noise:
    def __init__(self, s): self.s = s
    def uniform(self):
        self.s = (self.s * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        return ((self.s >> 11) + 0.5) / float(1 << 53)
    def normal(self):
        u, v = self.uniform(), self.uniform()
        return math.sqrt(-2.0 * math.log(u)) * math.cos(2 * math.pi * v)
noise = Noise(11)
ml = 1.0 / 111320.0
mo = ml / math.cos(math.radians(47.0))
with open("movers.csv", "w") as f:
    f.write("track_id,t,lat,lon,alt_m,label\n")
    for k in range(24):
        label, speed, turn = ("ship", 5.0, 0.0) if k % 2 == 0 else ("plane", 60.0, 0.05)
        x, y, h = k * 500.0, 0.0, noise.uniform() * 6.0
        for i in range(400):
            if turn > 0 and i % 60 < 20:
                h += turn
            x += speed * math.cos(h); y += speed * math.sin(h)
            e, n = x + 3 * noise.normal(), y + 3 * noise.normal()
            f.write(f"{label}{k},{i},{47.0 + n * ml:.7f},{8.0 + e * mo:.7f},{500.0 + 3 * noise.normal():.1f},{label}\n")
PY
run discover profile movers.csv --discover --truth-column label --save-classes lib.json --out discovered.csv --format json
run classify-with-library profile movers.csv --classes lib.json --out classified.csv --format json
run demo demo --out demo
run fig7 reproduce fig7 --seed 2 --out fig7 --format json
run fig8 reproduce fig8 --seed 1 --out fig8 --format json
run table2 reproduce table2 --seed 1 --out table2 --format json
run table3 reproduce table3 --seed 1 --out table3 --format json
run fig9 reproduce fig9 --seed 1 --out fig9 --format json
run fig10 reproduce fig10 --seed 1 --segment-lengths 20,40 --segments 4 --out fig10 --format json
run fig11 reproduce fig11 --seed 1 --repetitions 3 --out fig11 --format json
run fig11-oracle reproduce fig11 --seed 1 --repetitions 3 --oracle --out fig11-oracle --format json

find . -type f ! -name '*.sha256' -print0 | LC_ALL=C sort -z | xargs -0 sha256sum > outputs.sha256
if [ "${1:-}" = "--update" ]; then
  cp outputs.sha256 "$manifest"
  echo "golden: wrote $(wc -l < "$manifest") checksums to $manifest"
elif diff <(cat "$manifest") outputs.sha256 > diff.txt; then
  echo "golden: all $(wc -l < outputs.sha256) outputs identical"
else
  echo "golden: outputs differ from $manifest (outputs in $work):"
  cat diff.txt
  exit 1
fi

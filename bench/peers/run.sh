#!/usr/bin/env bash
# Side-by-side: jmpp against FilterPy and simdkalman on one CV-3D workload file.
#
#   bench/peers/run.sh [TRACKS] [STEPS]        (default 2000 × 100)
#
# Makes a Python venv in bench/peers/.venv, installs filterpy, simdkalman and numpy from
# PyPI, writes the workload with `jmpp bench workload`, filters it with each library, checks
# that every filtered state, from the first step on, agrees with jmpp's to 1e-9 (relative,
# floor 1 m or 1 m/s), measures
# updates/s and peak memory (max RSS of each process), and rewrites the side-by-side section of
# docs/BENCHMARKS.md.
set -euo pipefail
shopt -s inherit_errexit
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
tracks="${1:-2000}"
steps="${2:-100}"
work="$here/work"
mkdir -p "$work"

cargo build --release --manifest-path "$root/Cargo.toml" -p jmpp-cli
jmpp="$root/target/release/jmpp"

if [ ! -x "$here/.venv/bin/python" ]; then
  python3 -m venv "$here/.venv"
fi
"$here/.venv/bin/pip" install --quiet --disable-pip-version-check filterpy simdkalman numpy
py="$here/.venv/bin/python"
# One thread everywhere: jmpp runs with --threads 1, so the BLAS under numpy does too.
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1

"$jmpp" bench workload --tracks "$tracks" --steps "$steps" --out "$work/workload.csv"
# Same model as the peers: Q = I6, R = I3, no folded input, the prior x = 0,
# P = diag(1, 1, 1, 100, 100, 100) at step 0.
"$jmpp" track "$work/workload.csv" --input-variance 0 --prior-mean 0,0,0,0,0,0 \
  --prior-variance 1,1,1,100,100,100 --out "$work/jmpp_states.csv" > /dev/null

peak() { # peak RSS (KiB) of a command, its stdout to $1
  local out="$1"; shift
  /usr/bin/time -f '%M' -o "$work/rss.txt" "$@" > "$out" || return 1
  cat "$work/rss.txt"
}
jmpp_rss=$(peak "$work/jmpp.json" "$jmpp" bench filter --input "$work/workload.csv" --threads 1 --format json)
filterpy_rss=$(peak "$work/filterpy.json" "$py" "$here/peers.py" run filterpy "$work/workload.csv" "$work/filterpy.npy")
simd_rss=$(peak "$work/simdkalman.json" "$py" "$here/peers.py" run simdkalman "$work/workload.csv" "$work/simdkalman.npy")
numpy_rss=$(peak "$work/numpy.json" "$py" "$here/peers.py" run numpy "$work/workload.csv" "$work/numpy.npy")

"$py" "$here/peers.py" report "$work" "$root/docs/BENCHMARKS.md" \
  "jmpp=$jmpp_rss" "filterpy=$filterpy_rss" "simdkalman=$simd_rss" "numpy=$numpy_rss" \
  "bench/peers/run.sh $tracks $steps"

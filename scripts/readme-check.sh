#!/usr/bin/env bash
# Run the README's "Getting started" block as written, in a scratch copy of its working
# directory: every command must succeed. `jmpp` is the debug build (`cargo build -p jmpp-cli`;
# JMPP_BIN_DIR overrides where it is). The block's last command reads ../shared/data/real and
# is left out, with a printed reason, where that folder is absent.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin_dir="${JMPP_BIN_DIR:-${CARGO_TARGET_DIR:-$root/target}/debug}"
[ -x "$bin_dir/jmpp" ] || { echo "readme-check: no $bin_dir/jmpp (cargo build -p jmpp-cli)"; exit 1; }
block="$(awk '/^## Getting started/{on=1} on && /^```sh/{inside=1; next} inside && /^```/{exit} inside' "$root/README.md")"
[ -n "$block" ] || { echo "readme-check: no sh block under 'Getting started'"; exit 1; }
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
# The block runs from the repository's root; a copy of what it reads keeps the tree clean.
mkdir -p "$scratch/repo/crates/jmpp-cli/tests/data" "$scratch/shared/data"
cp -r "$root/crates/jmpp-cli/tests/data/." "$scratch/repo/crates/jmpp-cli/tests/data/"
if [ -d "$root/../shared/data/real" ]; then
  ln -s "$(cd "$root/../shared/data/real" && pwd)" "$scratch/shared/data/real"
else
  echo "readme-check: ../shared/data/real is absent; its command is not run"
  block="$(printf '%s\n' "$block" | awk '/shared\/data\/real/{skip=1} skip && !/\\$/{skip=0; next} !skip')"
fi
cd "$scratch/repo"
export PATH="$bin_dir:$PATH"
script="$(printf '%s\n' "$block" | grep -v '^export PATH=')"
n="$(printf '%s\n' "$script" | grep -c .)"
echo "readme-check: running $n lines of the README's Getting started"
bash -euxo pipefail -c "$script" > "$scratch/out.log" 2>&1 || {
  echo "readme-check: FAILED; its output:"; cat "$scratch/out.log"; exit 1; }
grep "^+ jmpp" "$scratch/out.log" | cut -c1-100
echo "readme-check: every command ran"

#!/usr/bin/env bash
# The first-build figures of the README: a fresh clone of this repository's HEAD with an empty
# target directory (the cargo registry as it is), then `cargo run --example circle`, then
# `cargo test`, each timed, with the load average and the number of crates compiled.
#
#     scripts/first_build.sh [DIR]        # DIR: where to clone (default: a new temporary one)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
dir="${1:-$(mktemp -d)}/mm-first-build"
rm -rf "$dir"
git clone -q "$repo" "$dir"
cd "$dir"
step() {
    local log="$1"; shift
    echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
    local start=$(date +%s)
    "$@" > "$log" 2>&1
    echo "$* : $(( $(date +%s) - start )) s, $(grep -c '^ *Compiling' "$log") crates compiled (log: $dir/$log)"
}
step example.log cargo run --example circle
step test.log cargo test
echo "tests run: $(grep -E '^test result' test.log | awk '{p += $4; f += $6; i += $8} END {print p " passed, " f " failed, " i " ignored"}')"

#!/usr/bin/env bash
# Wall time per simulated second of the adaptive law (`mm simulate`), best of 5 runs, for
# rtr_2_0 (compiled into mm) and TIAGo (evaluated from its description). The time is the one
# the simulation reports (summary.json's wall_seconds: the runs, without writing figures).
#
#   benches/sim/run.sh [MM_BINARY]        (default target/release/mm, built if missing)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$HERE/../.." && pwd)"
MM="${1:-$REPO/target/release/mm}"
[ -x "$MM" ] || (cd "$REPO" && cargo build --release --bin mm)
for robot in rtr tiago; do
    best=""
    for _ in 1 2 3 4 5; do
        out=$("$MM" simulate "$HERE/${robot}_rk4.toml" --quiet | head -1)
        # "..., 1 runs in 0.05 s" (or "... simulated per algorithm in 0.09 s")
        s=$(echo "$out" | sed -E 's/.* in ([0-9.]+) s$/\1/')
        best=$(python3 -c "print(min(float('$s'), float('${best:-1e9}')))")
    done
    t_end=$(grep '^t_end' "$HERE/${robot}_rk4.toml" | sed -E 's/t_end = //')
    python3 -c "print('%-6s %.4f s wall for %s s simulated: %.4f s per simulated second' % ('$robot', $best, $t_end, $best / $t_end))"
done

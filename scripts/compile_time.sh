#!/usr/bin/env bash
# Measures what `robot_model!` adds to a user crate's clean dev build (issue: compile time).
#
#   scripts/compile_time.sh            # rtr_2_0 and tiago_no_hand
#
# Creates a throw-away user crate outside the repository (in $WORK, default a mktemp folder)
# that depends on mm-macros and mm-runtime by path and sets, as the README recommends,
# [profile.dev.build-override] opt-level = 3. It builds the dependencies once, then for each
# variant removes the user crate's own artifacts (`cargo clean -p user`) and times a dev build
# (debuginfo on, incremental on: cargo's defaults) of the crate with no macro call, with
# robot_model! on rtr_2_0 (8 coordinates) and on tiago_no_hand (15 coordinates, 7-DoF arm).
# The difference to the no-macro variant is what the macro call adds.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WORK="${WORK:-$(mktemp -d)}"
mkdir -p "$WORK/user/src" "$WORK/user/robots"
cp "$REPO/robots/rtr_2_0.urdf" "$REPO/robots/tiago_no_hand.urdf" "$WORK/user/robots/"
cat > "$WORK/user/Cargo.toml" <<TOML
[package]
name = "user"
version = "0.1.0"
edition = "2021"

[dependencies]
mm-macros = { path = "$REPO/mm-macros" }
mm-runtime = { path = "$REPO/mm-runtime" }

[features]
rtr = []
tiago = []

[profile.dev.build-override]
opt-level = 3
TOML
cat > "$WORK/user/src/main.rs" <<'RS'
#[cfg(feature = "rtr")]
mm_macros::robot_model!("robots/rtr_2_0.urdf");
#[cfg(feature = "tiago")]
mm_macros::robot_model!("robots/tiago_no_hand.urdf", name = Tiago);

fn main() {
    #[allow(unused_imports)]
    use mm_runtime::RobotModel;
    #[cfg(feature = "rtr")]
    println!("{} {:?}", Rtr20.name(), Rtr20.dims());
    #[cfg(feature = "tiago")]
    println!("{} {:?}", Tiago.name(), Tiago.dims());
}
RS
cd "$WORK/user"
export CARGO_TARGET_DIR="$WORK/target"
echo "building the dependencies once ($WORK)"
/usr/bin/time -f "clean dev build of the dependencies: %e s" cargo build -q
for variant in none rtr tiago; do
    cargo clean -q -p user
    flags=()
    [ "$variant" != none ] && flags=(--features "$variant")
    start=$(date +%s.%N)
    cargo build -q "${flags[@]}"
    end=$(date +%s.%N)
    printf '%-6s user crate dev build: %6.2f s\n' "$variant" "$(echo "$end - $start" | bc)"
done
"$CARGO_TARGET_DIR/debug/user"

#!/usr/bin/env bash
# Measures what `robot_model!` adds to a user crate's clean build, in the dev and the release
# profile.
#
#   scripts/compile_time.sh            # rtr_2_0, tiago_no_hand and tiago_dual; dev and release
#   PROFILES=dev ROBOTS="tiago" scripts/compile_time.sh
#
# Creates a throw-away user crate outside the repository (in $WORK, default a mktemp folder)
# that depends on mm-macros and mm-runtime by path and sets, as the README recommends,
# `opt-level = 3` for the build dependencies (the generator runs inside the macro) in both
# profiles. The crate calls robot_model! (default strategy) and uses `control_terms`, as a
# controller would. For each profile it builds the dependencies once, then for each variant
# removes the user crate's own artifacts (`cargo clean -p user`) and times the build of the
# crate: with no macro call, and with robot_model! on each robot. The difference to the no-macro
# variant is what the macro call adds. Release builds use RUSTFLAGS="-C target-cpu=native"
# (opt-level 3 is the release default); dev builds cargo's defaults (debuginfo and incremental
# on, opt-level 0).
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WORK="${WORK:-$(mktemp -d)}"
PROFILES="${PROFILES:-dev release}"
ROBOTS="${ROBOTS:-rtr tiago tiago_dual}"
mkdir -p "$WORK/user/src" "$WORK/user/robots"
cp "$REPO/robots/rtr_2_0.urdf" "$REPO/robots/tiago_no_hand.urdf" "$REPO/robots/tiago_dual.urdf" \
   "$REPO/robots/tiago_dual.json" "$WORK/user/robots/"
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
tiago_dual = []

[profile.dev.build-override]
opt-level = 3

[profile.release.build-override]
opt-level = 3
TOML
cat > "$WORK/user/src/main.rs" <<'RS'
#[cfg(feature = "rtr")]
mm_macros::robot_model!("robots/rtr_2_0.urdf", name = Robot);
#[cfg(feature = "tiago")]
mm_macros::robot_model!("robots/tiago_no_hand.urdf", name = Robot);
#[cfg(feature = "tiago_dual")]
mm_macros::robot_model!("robots/tiago_dual.json", name = Robot);

fn main() {
    #[cfg(any(feature = "rtr", feature = "tiago", feature = "tiago_dual"))]
    {
        use mm_runtime::nalgebra::SVector;
        let q = SVector::<f64, { Robot::N }>::from_element(0.1);
        let z = SVector::<f64, { Robot::NZ }>::from_element(0.2);
        let a = SVector::<f64, { Robot::P }>::from_column_slice(&Robot::PARAM_VALUES);
        let t = Robot::control_terms(&q, &z, &z, &z, &(z - z), &a);
        println!("{} y_a[0] = {}", Robot::NAME, t.y_a[0]);
    }
}
RS
cd "$WORK/user"
export CARGO_TARGET_DIR="$WORK/target"
for profile in $PROFILES; do
    pflag=()
    if [ "$profile" = release ]; then
        pflag=(--release)
        export RUSTFLAGS="-C target-cpu=native"
    else
        unset RUSTFLAGS
    fi
    echo "== $profile: building the dependencies once ($WORK)"
    /usr/bin/time -f "clean $profile build of the dependencies: %e s" cargo build -q "${pflag[@]}"
    for variant in none $ROBOTS; do
        cargo clean -q -p user "${pflag[@]}"
        flags=()
        [ "$variant" != none ] && flags=(--features "$variant")
        start=$(date +%s.%N)
        cargo build -q "${pflag[@]}" "${flags[@]}"
        end=$(date +%s.%N)
        printf '%-8s %-10s user crate build: %6.2f s\n' "$profile" "$variant" "$(echo "$end - $start" | bc)"
    done
done

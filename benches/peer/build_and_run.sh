#!/usr/bin/env bash
# Build and run the Pinocchio peer of the benchmarks (see README.md beside this file).
#
#   benches/peer/build_and_run.sh [--build-only] [--rebuild] [--codegen] [ROBOT ...] [-- ARGS]
#
# --codegen builds and runs pinocchio_codegen instead: Pinocchio's own code generation
# (CppADCodeGen) of the same step, generated as C, compiled by gcc and timed (the wheels
# cmeel-cppad and cmeel-cppadcodegen are installed into the venv if missing; default robot
# TIAGo).
#
# Each ROBOT (a description path; default: rtr_2_0, TIAGo, TIAGo++ and the 30-coordinate chain)
# is turned into the peer's robot file by robot_info.py (which runs `mm inspect --json`, built
# with `cargo build --release --bin mm` if missing), then both binaries run on it; ARGS after
# `--` go to pinocchio_step (such as --json FILE).
#
# The binaries are rebuilt when pinocchio_step.cpp or this script is newer than them (or with
# --rebuild).
#
# Environment:
#   PIN_VENV   virtual environment with the `pin` and `cmeel-eigen` wheels (default
#              /work/venv-pin; created with python3 -m venv and filled with pip if missing).
#              It lives outside the repository.
#   PEER_OUT   where the binaries go (default /tmp/mm-peer-build; outside the repository).
#   CXX        the C++ compiler (default g++).
#   MARCH      the -march value (default native).
#
# Two binaries are built from pinocchio_step.cpp, both with -O3 -march=native -DNDEBUG:
#   pinocchio_step_lib  with -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION (what the wheel's CMake
#                       config sets): the algorithms come precompiled from libpinocchio_default.
#   pinocchio_step_hdr  without it: the algorithms are instantiated from the headers here, so
#                       they are compiled with -march=native too.
# Both pass -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1, to stay ABI-compatible
# with the wheel's libraries, which are built for baseline x86-64 (SSE, 16-byte alignment). With
# -march=native (AVX) Eigen would otherwise align fixed-size members of pinocchio::Model/Data to
# 32 bytes and allocate dynamic vectors with its own over-aligned malloc, which the library then
# realloc()s with the system allocator ("realloc(): invalid old size" inside urdf::buildModel).
# The arithmetic still uses AVX2/FMA instructions (unaligned loads). MARCH=x86-64 builds for the
# wheel's own baseline instead (then the two defines change nothing).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$HERE/../.." && pwd)"
PIN_VENV="${PIN_VENV:-/work/venv-pin}"
PEER_OUT="${PEER_OUT:-/tmp/mm-peer-build}"
CXX="${CXX:-g++}"

build_only=0
rebuild=0
codegen=0
robots=()
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --build-only) build_only=1 ;;
    --rebuild) rebuild=1 ;;
    --codegen) codegen=1 ;;
    --) shift; args+=("$@"); break ;;
    *) robots+=("$1") ;;
  esac
  shift
done
if [ ${#robots[@]} -eq 0 ]; then
  if [ "$codegen" = 1 ]; then
    robots=(robots/tiago_no_hand.urdf)
  else
    robots=(robots/rtr_2_0.urdf robots/tiago_no_hand.urdf robots/tiago_dual.json robots/chain_30.urdf)
  fi
fi

# 1. The venv with the wheels (outside the repository).
if [ ! -x "$PIN_VENV/bin/python" ]; then
  python3 -m venv "$PIN_VENV"
fi
if ! "$PIN_VENV/bin/python" -c "import pinocchio" 2>/dev/null; then
  "$PIN_VENV/bin/pip" install pin cmeel-eigen
fi
# pinocchio/parsers/urdf.hpp includes <urdf_model/model.h>, which only the urdfdom headers wheel
# ships (pin needs it at build time only, so it is not installed with pin).
SITE="$("$PIN_VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
PREFIX="$SITE/cmeel.prefix"
if [ ! -d "$PREFIX/include/pinocchio" ]; then
  echo "no pinocchio headers under $PREFIX/include" >&2
  exit 1
fi
if [ ! -f "$PREFIX/include/eigen3/Eigen/Core" ]; then
  "$PIN_VENV/bin/pip" install cmeel-eigen
fi
if ! find "$PREFIX/include" -path '*urdf_model/model.h' -print -quit | grep -q .; then
  "$PIN_VENV/bin/pip" install cmeel-urdfdom-headers
fi
URDF_MODEL_H="$(find "$PREFIX/include" -path '*urdf_model/model.h' -print -quit)"
URDFDOM_HEADERS_INC="$(dirname "$(dirname "$URDF_MODEL_H")")"

# 2. Include and library directories inside the wheels.
INC=(
  -I"$PREFIX/include"
  -I"$PREFIX/include/eigen3"
  -I"$URDFDOM_HEADERS_INC"
  -I"$PREFIX/include/urdfdom"
)
LIBDIR="$PREFIX/lib"
# Definitions from the wheel's lib/cmake/pinocchio/pinocchioTargets.cmake (pinocchio_headers and
# pinocchio_parsers).
DEFS=(
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -DPINOCCHIO_WITH_URDFDOM
  -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0
  -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0
  -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1
)
FLAGS=(-std=c++17 -O3 -march="${MARCH:-native}" -DNDEBUG)
LIBS=(-L"$LIBDIR" -Wl,-rpath,"$LIBDIR" -lpinocchio_parsers -lpinocchio_default
      -lurdfdom_model -lboost_filesystem -lboost_serialization)

mkdir -p "$PEER_OUT"
if [ "$codegen" = 1 ]; then
  if [ ! -d "$PREFIX/include/cppad/cg" ]; then
    "$PIN_VENV/bin/pip" install cmeel-cppad cmeel-cppadcodegen
  fi
  bin="$PEER_OUT/pinocchio_codegen"
  if [ "$rebuild" = 1 ] || [ ! "$bin" -nt "$HERE/pinocchio_codegen.cpp" ]; then
    set -x
    "$CXX" "${FLAGS[@]}" "${DEFS[@]}" "${INC[@]}" "$HERE/pinocchio_codegen.cpp" -o "$bin" \
      "${LIBS[@]}" -lcppad_lib -ldl
    set +x
  fi
  [ "$build_only" = 1 ] && exit 0
  cd "$REPO"
  [ -x target/release/mm ] || cargo build --release --bin mm
  for robot in "${robots[@]}"; do
    info="$PEER_OUT/info_$(basename "${robot%.*}").txt"
    python3 "$HERE/robot_info.py" "$robot" --mm target/release/mm > "$info"
    mkdir -p "$PEER_OUT/codegen_$(basename "${robot%.*}")"
    echo
    echo "=== pinocchio_codegen $robot ==="
    # The generated library is compiled and loaded from the work directory; the robot file's
    # URDF path is relative to the repository, so pass it absolute.
    sed "s|^urdf |urdf $REPO/|" "$info" > "$info.abs"
    "$bin" "$info.abs" --dir "$PEER_OUT/codegen_$(basename "${robot%.*}")"
  done
  exit 0
fi
stale=$rebuild
for b in lib hdr; do
  for src in "$HERE/pinocchio_step.cpp" "${BASH_SOURCE[0]}"; do
    [ "$PEER_OUT/pinocchio_step_$b" -nt "$src" ] || stale=1
  done
done
echo "compiler: $("$CXX" --version | head -1)"
echo "prefix:   $PREFIX"
if [ "$stale" = 1 ]; then
  set -x
  "$CXX" "${FLAGS[@]}" "${DEFS[@]}" -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION "${INC[@]}" \
    "$HERE/pinocchio_step.cpp" -o "$PEER_OUT/pinocchio_step_lib" "${LIBS[@]}" &
  lib_pid=$!
  "$CXX" "${FLAGS[@]}" "${DEFS[@]}" "${INC[@]}" \
    "$HERE/pinocchio_step.cpp" -o "$PEER_OUT/pinocchio_step_hdr" "${LIBS[@]}"
  wait "$lib_pid"
  set +x
else
  echo "up to date: $PEER_OUT/pinocchio_step_{lib,hdr}"
fi
[ "$build_only" = 1 ] && exit 0

# 3. Run both on every robot, from the repository root (the paths are relative to it).
cd "$REPO"
[ -x target/release/mm ] || cargo build --release --bin mm
for robot in "${robots[@]}"; do
  info="$PEER_OUT/info_$(basename "${robot%.*}").txt"
  python3 "$HERE/robot_info.py" "$robot" --mm target/release/mm > "$info"
  for b in lib hdr; do
    echo
    echo "=== pinocchio_step_$b $robot ==="
    "$PEER_OUT/pinocchio_step_$b" "$info" "${args[@]+"${args[@]}"}"
  done
done

#!/usr/bin/env bash
# Configure, build and run the step benchmark and the keep-out benchmark (bench/README.md).
#
#   bench/run.sh [bench_step arguments...]      e.g. bench/run.sh --quick
#
# Environment:
#   BUILD_DIR        build tree                              (default: <repo>/build/bench)
#   DAQP_SOURCE_DIR  DAQP checkout outside the repo          (default: /tmp/daqp-src)
#   DAQP_MIRROR      bare git mirror of github.com/darnstrom/daqp to check out from
#                    (default: /work/.mirror/darnstrom+daqp/repo)
#   DAQP_REF         commit or ref to check out               (default: HEAD of the mirror)
#   NO_DAQP=1        run without the peer
#   MPC3_BENCH_NATIVE=ON  compile with -march=native
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build/bench}"
DAQP_SOURCE_DIR="${DAQP_SOURCE_DIR:-/tmp/daqp-src}"
DAQP_MIRROR="${DAQP_MIRROR:-/work/.mirror/darnstrom+daqp/repo}"
DAQP_REF="${DAQP_REF:-HEAD}"
NATIVE="${MPC3_BENCH_NATIVE:-OFF}"

daqp_dir=""
if [[ "${NO_DAQP:-0}" == 1 ]]; then
  echo "run.sh: NO_DAQP=1: running without the DAQP peer"
elif [[ -f "$DAQP_SOURCE_DIR/src/daqp.c" && -f "$DAQP_SOURCE_DIR/include/api.h" ]]; then
  daqp_dir="$DAQP_SOURCE_DIR"
elif git --git-dir="$DAQP_MIRROR" rev-parse --verify --quiet "$DAQP_REF^{commit}" >/dev/null 2>&1; then
  case "$DAQP_SOURCE_DIR" in
    "$ROOT"|"$ROOT"/*) echo "run.sh: DAQP_SOURCE_DIR must be outside the repository" >&2; exit 2 ;;
  esac
  commit="$(git --git-dir="$DAQP_MIRROR" rev-parse "$DAQP_REF^{commit}")"
  echo "run.sh: checking out DAQP $commit from $DAQP_MIRROR into $DAQP_SOURCE_DIR"
  tmp="$(mktemp -d "${DAQP_SOURCE_DIR%/}.tmp.XXXXXX")"
  git --git-dir="$DAQP_MIRROR" archive "$commit" src include LICENSE | tar -x -C "$tmp"
  echo "$commit" > "$tmp/DAQP_COMMIT"
  rm -rf "$DAQP_SOURCE_DIR"
  mv "$tmp" "$DAQP_SOURCE_DIR"
  daqp_dir="$DAQP_SOURCE_DIR"
else
  echo "run.sh: no DAQP checkout at $DAQP_SOURCE_DIR and no mirror at $DAQP_MIRROR:"
  echo "run.sh: running WITHOUT the DAQP peer (fetch github:darnstrom/daqp, or set DAQP_SOURCE_DIR)"
fi

generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
# A cache from another generator cannot be reused.
if [[ -f "$BUILD_DIR/CMakeCache.txt" ]] && ! grep -q "CMAKE_GENERATOR:INTERNAL=${generator[1]:-Unix Makefiles}\$" \
     "$BUILD_DIR/CMakeCache.txt"; then
  rm -rf "$BUILD_DIR"
fi

cmake -S "$ROOT" -B "$BUILD_DIR" "${generator[@]}" \
  -DCMAKE_BUILD_TYPE=Release \
  -DMPC3_BUILD_TESTS=OFF -DMPC3_BUILD_C_API=OFF -DMPC3_BUILD_BENCHMARKS=ON \
  -DMPC3_BENCH_NATIVE="$NATIVE" \
  -DDAQP_SOURCE_DIR="$daqp_dir" >/dev/null
cmake --build "$BUILD_DIR" --target bench_step bench_keepout
if [[ -z "$daqp_dir" ]]; then echo "run.sh: NOTE: DAQP peer disabled for this run"; fi
"$BUILD_DIR/bench/bench_step" "$@"
echo
# The keep-out figures (scale factor against libccd, a step with keep-out rows): --quick only.
quick=()
for a in "$@"; do [[ "$a" == --quick ]] && quick=(--quick); done
"$BUILD_DIR/bench/bench_keepout" "${quick[@]}"

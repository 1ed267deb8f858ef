#!/usr/bin/env bash
# Configure, build and run the Cortex-M7 tests in QEMU (mps2-an500). Usage:
#   firmware/qemu/run-m7-tests.sh            (BUILD_DIR=build/m7, JOBS=2 by default)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${BUILD_DIR:-$root/build/m7}"
jobs="${JOBS:-2}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_TOOLCHAIN_FILE="$root/toolchains/cortex-m7.cmake"
cmake --build "$build" -j"$jobs"
ctest --test-dir "$build" -j"$jobs" --output-on-failure

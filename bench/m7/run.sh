#!/usr/bin/env bash
# The Cortex-M7 instruction-count benchmark (bench/m7/README.md): configures build/m7-bench with
# toolchains/cortex-m7.cmake and -DMPC3_BUILD_M7_BENCH=ON, builds every image, runs each in QEMU
# mps2-an500 under -icount shift=0, and writes build/m7-bench/results.json (one object per image)
# and a table of the figures beside DESIGN.md's targets. Instruction counts are guest
# instructions, not cycles.
#
#   BUILD_DIR   build tree (default build/m7-bench)       JOBS  build jobs (default 1)
#   PEERS_M7, TINY_M7  the P of OSQP's and TinyMPC's images   NO_PEERS=1  mpc3 alone
#   QEMU        qemu-system-arm                           TIMEOUT  per image [s] (default 600)
#   PLOTS=1     also write PNG plots next to results.json (matplotlib)
#   extra arguments go to the CMake configure step, e.g.
#   -DMPC3_M7_BENCH_CONTROLLERS="3:3:double" -DMPC3_M7_BENCH_DISCRETE="5:3:double;40:3:double"
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build/m7-bench}"
JOBS="${JOBS:-1}"
QEMU="${QEMU:-qemu-system-arm}"
TIMEOUT="${TIMEOUT:-600}"
# report.py needs only the standard library; --plots needs matplotlib. The peers' code generators
# (osqp, tinympc) run in the host benchmark's venv (bench/run.sh makes it; made here if missing).
BENCH_VENV="${BENCH_VENV:-$ROOT/build/bench/venv}"
PEERS_M7="${PEERS_M7:-10 20 40 50 60 80}"        # OSQP: samples P of the discrete MPC
TINY_M7="${TINY_M7:-10 20 40 80 160 320 640}"      # TinyMPC: P (P + 1 knot points; 320, 640: RAM only)
mkdir -p "$BUILD_DIR"
if [[ "${NO_PEERS:-0}" != 1 ]]; then
  if [[ ! -x "$BENCH_VENV/bin/python" ]]; then
    echo "bench-m7: creating $BENCH_VENV for the peers' code generators"
    python3 -m venv "$BENCH_VENV"
  fi
  "$BENCH_VENV/bin/python" -c "import osqp, tinympc, scipy" 2>/dev/null || \
    "$BENCH_VENV/bin/python" -m pip install --disable-pip-version-check -q numpy scipy cffi matplotlib osqp daqp quadprog tinympc || \
    echo "bench-m7: WARNING: could not install osqp/tinympc: their images are reported missing" >&2
  host=(); for p in $PEERS_M7; do host+=("3:$p"); done
  tiny=(); for p in $TINY_M7; do tiny+=("3:$p"); done
  "$BENCH_VENV/bin/python" "$ROOT/bench/setup_peers.py" "$BUILD_DIR/peers" --host "${host[@]}" --tiny "${tiny[@]}" || \
    echo "bench-m7: WARNING: bench/setup_peers.py failed: peer images missing" >&2
fi
peers_dir=""
[[ -f "$BUILD_DIR/peers/peers.cmake" ]] && peers_dir="$BUILD_DIR/peers"
if [[ -z "${PYTHON:-}" ]]; then
  PYTHON=python3
  for p in "$BENCH_VENV/bin/python" "$ROOT/.venv/bin/python"; do
    if [[ -x "$p" ]] && "$p" -c "import matplotlib" 2>/dev/null; then PYTHON="$p"; break; fi
  done
fi

generator=()
if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S "$ROOT" -B "$BUILD_DIR" "${generator[@]}" -DCMAKE_TOOLCHAIN_FILE="$ROOT/toolchains/cortex-m7.cmake" \
  -DCMAKE_BUILD_TYPE=Release -DMPC3_BUILD_TESTS=OFF -DMPC3_BUILD_TEENSY41=OFF -DMPC3_BUILD_M7_BENCH=ON \
  -DMPC3_QEMU="$QEMU" -DMPC3_M7_BENCH_PEERS_DIR="$peers_dir" "$@" >/dev/null
# Keep going past an image that does not build (e.g. a size past Eigen's fixed-size limit): it is
# reported as failed and the others still run.
keep_going=()
if grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja' "$BUILD_DIR/CMakeCache.txt"; then keep_going=(-- -k 0); else keep_going=(-- -k); fi
build_ok=1
cmake --build "$BUILD_DIR" -j"$JOBS" "${keep_going[@]}" >"$BUILD_DIR/build.log" 2>&1 || {
  build_ok=0; grep -E 'error|FAILED' "$BUILD_DIR/build.log" | head -20 >&2
  echo "bench-m7: some images did not build (log: $BUILD_DIR/build.log)" >&2; }

images_dir="$BUILD_DIR/bench/m7"
raw="$BUILD_DIR/raw"
rm -rf "$raw" && mkdir -p "$raw"
failed=0
while read -r image; do
  [[ -n "$image" ]] || continue
  elf="$images_dir/$image.elf"
  if [[ ! -f "$elf" ]]; then
    echo "build failed" >"$raw/$image.out"; echo 127 >"$raw/$image.rc"; : >"$raw/$image.size"; failed=1; continue
  fi
  # Section sizes (bytes) of .data and .bss.
  arm-none-eabi-size -A "$elf" | awk '$1==".data"||$1==".bss"{print $1, $2}' >"$raw/$image.size"
  set +e
  timeout "$TIMEOUT" "$QEMU" -machine mps2-an500 -cpu cortex-m7 -nographic -serial null -monitor none \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" \
    >"$raw/$image.out" 2>&1
  rc=$?
  set -e
  echo "$rc" >"$raw/$image.rc"
  if [[ $rc -ne 0 ]] || ! grep -q '^BENCH ' "$raw/$image.out"; then
    echo "bench-m7: $image exited $rc" >&2; tail -5 "$raw/$image.out" >&2; failed=1
  fi
done <"$images_dir/images.txt"

plots=()
if [[ "${PLOTS:-0}" == 1 ]]; then plots=(--plots); fi
manifest=()
[[ -n "$peers_dir" ]] && manifest=(--peers "$peers_dir/manifest.json")
"$PYTHON" "$ROOT/bench/m7/report.py" "$images_dir/images.txt" "$raw" "$BUILD_DIR/results.json" "${plots[@]}" "${manifest[@]}"
[[ $build_ok == 1 ]] || failed=1
exit $failed

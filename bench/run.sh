#!/usr/bin/env bash
# make bench: mpc3 against its peers on the host, native and through Python (bench/README.md).
#
#   bench/run.sh [--quick]
#
# 1. a venv for the benchmark's Python side in $BUILD_DIR/venv with the peers from PyPI (osqp,
#    daqp, quadprog, tinympc: tinympc pins scipy < 1.12 and so numpy < 2, which is why it is not
#    the project's .venv); mpc3's own Python package is the project's (python/ and the libmpc3_c.so
#    that `make install` put into .venv: run `make test` or `make install` first)
# 2. bench/setup_peers.py: DAQP's C sources from its PyPI sdist, OSQP's and TinyMPC's generated
#    code, into $BUILD_DIR/peers (never into the repository)
# 3. bench_host (native) and host_py.py (Python), then report.py: tables, JSON, plots in
#    $BUILD_DIR/results
#
# Environment: BUILD_DIR (default <repo>/build/bench), JOBS (default 2), PYTHON (python3 for the
# venv), MPC3_BENCH_NATIVE=ON (-march=native), MPC3_LIBRARY (libmpc3_c.so; default: the one in
# <repo>/.venv).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build/bench}"
JOBS="${JOBS:-2}"
PYTHON="${PYTHON:-python3}"
NATIVE="${MPC3_BENCH_NATIVE:-OFF}"
QUICK=()
for a in "$@"; do
  case "$a" in
    --quick) QUICK=(--quick) ;;
    *) echo "usage: bench/run.sh [--quick]" >&2; exit 2 ;;
  esac
done
RESULTS="$BUILD_DIR/results"
mkdir -p "$BUILD_DIR" "$RESULTS"

# ---- 1. the benchmark's venv ---------------------------------------------------------------
VENV="$BUILD_DIR/venv"
BPY="$VENV/bin/python"
PEER_PACKAGES=(numpy scipy cffi matplotlib osqp daqp quadprog tinympc)
if [[ ! -x "$BPY" ]]; then
  echo "bench: creating $VENV"
  "$PYTHON" -m venv "$VENV"
fi
missing=()
for p in "${PEER_PACKAGES[@]}"; do
  "$BPY" -c "import importlib.metadata as m, sys; m.version(sys.argv[1])" "$p" 2>/dev/null || missing+=("$p")
done
if (( ${#missing[@]} )); then
  echo "bench: installing into $VENV: ${missing[*]}"
  "$BPY" -m pip install --disable-pip-version-check -q "${PEER_PACKAGES[@]}" || \
    echo "bench: WARNING: pip could not install all of ${PEER_PACKAGES[*]}: the missing peers are reported"
fi

# mpc3's Python package: this checkout's python/ with the library `make install` built.
if [[ -z "${MPC3_LIBRARY:-}" ]]; then
  MPC3_LIBRARY="$(ls "$ROOT"/.venv/lib/python3*/site-packages/mpc3_c/libmpc3_c.so 2>/dev/null | head -1 || true)"
fi
if [[ -z "$MPC3_LIBRARY" || ! -f "$MPC3_LIBRARY" ]]; then
  echo "bench: no libmpc3_c.so (run 'make install' or 'make test' first, or set MPC3_LIBRARY)" >&2
  exit 1
fi
export MPC3_LIBRARY PYTHONPATH="$ROOT/python${PYTHONPATH:+:$PYTHONPATH}"
echo "bench: mpc3_c from $ROOT/python with $MPC3_LIBRARY"

# ---- 2. the peers from PyPI --------------------------------------------------------------
POINTS="1:5 2:5 3:5 4:5 5:5 6:5 3:10 3:20 3:40 3:100 3:200 6:10 6:20 6:40 6:100 6:200"
[[ ${#QUICK[@]} -gt 0 ]] && POINTS="1:5 3:5 6:5 3:20 3:200 6:20 6:200"
ICC=()
for pt in $POINTS; do ICC+=("3:$pt" "8:$pt"); done
# shellcheck disable=SC2086
"$BPY" "$ROOT/bench/setup_peers.py" "$BUILD_DIR/peers" --host $POINTS --icc "${ICC[@]}" --tiny 3:20

# ---- 3. build and run ------------------------------------------------------------------------
HOST_BUILD="$BUILD_DIR/host"
generator=()
if [[ ! -f "$HOST_BUILD/CMakeCache.txt" ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
points_cmake="${POINTS// /;}"
cmake -S "$ROOT" -B "$HOST_BUILD" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DMPC3_BUILD_TESTS=OFF -DMPC3_BUILD_C_API=OFF -DMPC3_BUILD_BENCHMARKS=ON \
  -DMPC3_BENCH_NATIVE="$NATIVE" -DBENCH_PEERS_DIR="$BUILD_DIR/peers" \
  -DBENCH_HOST_POINTS="$points_cmake" >/dev/null
echo "bench: building bench_host and bench_keepout (-j$JOBS)"
cmake --build "$HOST_BUILD" --target bench_host bench_keepout -j"$JOBS"
# OSQP's RAM: the static data of each generated workspace (.data + .bss of its object).
: >"$RESULTS/osqp_sizes.txt"
for lib in "$HOST_BUILD"/bench/libbench_osqp_ws_*.a; do
  [[ -f "$lib" ]] || continue
  name="$(basename "$lib" .a)"; name="${name#libbench_osqp_ws_}"
  size -A "$lib" | awk -v n="$name" '$1==".data"||$1==".bss"||$1==".rodata"{s[$1]+=$2} END{print n, s[".data"]+0, s[".bss"]+0, s[".rodata"]+0}' >>"$RESULTS/osqp_sizes.txt"
done

echo "bench: native (bench_host)"
"$HOST_BUILD/bench/bench_host" "${QUICK[@]}" --out "$RESULTS/results_native.json" | tee "$RESULTS/native.txt"
echo "bench: Python (host_py.py)"
"$BPY" "$ROOT/bench/host_py.py" "${QUICK[@]}" --out "$RESULTS/results_py.json" | tee "$RESULTS/python.txt"
echo "bench: keep-out (bench_keepout --quick)"
if [[ -x "$HOST_BUILD/bench/bench_keepout" ]]; then
  "$HOST_BUILD/bench/bench_keepout" --quick | tee "$RESULTS/keepout.txt"
else
  echo "bench: bench_keepout not built (libccd missing)"
fi
"$BPY" "$ROOT/bench/report.py" host "$RESULTS" --peers "$BUILD_DIR/peers/manifest.json"

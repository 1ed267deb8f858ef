#!/usr/bin/env bash
# Static analysis of include/mpc3 and src/ (make lint; docs/robustness.md, "Static analysis"):
# clang-tidy with the repository's .clang-tidy, then cppcheck with tools/cppcheck-suppressions.txt.
# Any finding of either fails the run.
#
#   tools/lint.sh [BUILD_DIR]    (default build/lint; JOBS=2 analyses at a time)
#
# Both read compile_commands.json from a CMake configure (no build) of the C API with clang's
# flags, plus tools/lint/all_headers.cpp: every public header and the float class templates of
# the firmware, which the C API (double) does not instantiate. The C API's size grid is cut to a
# few sizes (MPC3_CONTROLLER_ORDERS and the like): each size is the same code again, and the full
# grid (44 sizes) would take clang-tidy over ten minutes. The sizes kept cover both kinds of
# controller (q < 3: no keep-out rows; q = 3: keep-out rows) and the discrete baseline.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build/lint}
jobs=${JOBS:-2}
start=$SECONDS

for tool in clang-tidy cppcheck clang++ cmake ninja python3; do
  command -v "$tool" >/dev/null || { echo "lint: $tool not found (make system installs it)" >&2; exit 1; }
done
mkdir -p "$build"

echo "== lint: configure (clang++, reduced size grid) in $build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_COMPILER_LAUNCHER= -DCMAKE_EXPORT_COMPILE_COMMANDS=ON \
  -DMPC3_BUILD_C_API=ON -DMPC3_BUILD_TESTS=OFF -DMPC3_BUILD_BENCHMARKS=OFF \
  -DMPC3_BUILD_FUZZERS=OFF -DMPC3_LINT_HEADERS=ON \
  -DMPC3_CONTROLLER_ORDERS=3 "-DMPC3_CONTROLLER_AXES=1;3" -DMPC3_EXTRA_CONTROLLER_SIZES= \
  -DMPC3_DISCRETE_SAMPLES=5 -DMPC3_DISCRETE_AXES=3 >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log" >&2; exit 1; }

# One directory per compile command: size_instances.cpp is compiled once per unit of sizes, and
# clang-tidy given a file runs all of that file's commands in one process; split, they run in
# parallel. Slowest first (the C API's dispatch and the header unit), so that the jobs end
# together.
tidy="$build/tidy"
rm -rf "$tidy"
python3 - "$build/compile_commands.json" "$tidy" <<'PY'
import json, os, sys
commands = json.load(open(sys.argv[1]))
commands.sort(key=lambda c: not c["file"].endswith(("mpc3_c.cpp", "all_headers.cpp")))
for i, c in enumerate(commands):
    d = os.path.join(sys.argv[2], f"{i:02d}")
    os.makedirs(d)
    json.dump([c], open(os.path.join(d, "compile_commands.json"), "w"))
    open(os.path.join(d, "file"), "w").write(c["file"])
PY

# clang-tidy on one compile command: its output in the directory's log, one line of summary.
tidy_one() {
  local d=$1 f t0 result=ok sizes
  f=$(cat "$d/file")
  t0=$SECONDS
  clang-tidy --quiet -p "$d" "$f" >"$d/log" 2>&1 || { result=FAIL; touch "$d/failed"; }
  sizes=$(grep -o -- 'generated/mpc3_[a-z]*_[0-9]*' "$d/compile_commands.json" | sed 's,generated/,,' || true)
  printf '   %-4s %4d s  %s %s\n' "$result" $((SECONDS - t0)) "${f#"$root"/}" "$sizes"
  [ "$result" = ok ]
}
export -f tidy_one
export root

echo "== lint: clang-tidy, $(ls "$tidy" | wc -l) translation units, $jobs at a time"
status=0
printf '%s\n' "$tidy"/*/ | xargs -P "$jobs" -I{} bash -c 'tidy_one "$1"' _ {} || status=1
if [ $status -ne 0 ]; then
  # Each finding once: a header's finding comes from every unit that includes it.
  cat "$tidy"/*/log | grep -v -E '^[0-9]+ (warning|error)s? generated|^Error while processing' |
    awk '/: (warning|error): /{ show = !seen[$0]++ } show' >&2
  for d in "$tidy"/*/; do  # a failure without a finding (a crash, a bad command): its log's end
    if [ -e "$d/failed" ] && ! grep -q -E ': (warning|error): ' "$d/log"; then tail -20 "$d/log" >&2; fi
  done
  echo "lint: $(cat "$tidy"/*/log | grep -E ': (warning|error): ' | sort -u | wc -l) clang-tidy finding(s)" >&2
fi

echo "== lint: cppcheck"
mkdir -p "$build/cppcheck"
cppcheck --project="$build/compile_commands.json" --std=c++17 \
  --enable=warning,performance,portability --inline-suppr \
  --suppressions-list="$root/tools/cppcheck-suppressions.txt" --error-exitcode=1 \
  -j "$jobs" --cppcheck-build-dir="$build/cppcheck" --quiet \
  --template='{file}:{line}:{column}: {severity}: {message} [{id}]' || status=1

# CPU time of everything run (the children's user + system), next to the wall time: the wall time
# depends on what else the machine is doing.
times >"$build/times"
cpu=$(tail -1 "$build/times" | awk '{ t = 0; for (i = 1; i <= 2; ++i) { split($i, a, /[ms]/); t += 60 * a[1] + a[2] } printf "%d", t }')
echo "== lint: $([ $status -eq 0 ] && echo clean || echo FAILED) in $((SECONDS - start)) s ($cpu s CPU)"
exit $status

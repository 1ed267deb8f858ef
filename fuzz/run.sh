#!/usr/bin/env bash
# Run one libFuzzer target from its committed seed corpus (make fuzz-smoke, make fuzz;
# fuzz/README.md). New inputs go to a scratch corpus in WORK_DIR (kept between runs there), never
# into fuzz/corpus/; a property failure or sanitizer report leaves its input in WORK_DIR as
# crash-* (or leak-*, timeout-*, oom-*) and fails. Prints executions and seconds.
#   fuzz/run.sh FUZZ_BUILD_DIR TARGET BUDGET WORK_DIR [SEED]
# BUDGET is a number of executions (60000) or of seconds (600s). SEED (default 0: libFuzzer picks
# one) fixes the mutation sequence. With a number of executions and a seed the run repeats
# exactly (make test's): no corpus reload during the run, and no address randomisation (libFuzzer's
# comparison tracing sees pointer values) where setarch can turn it off. FUZZ_JOBS=N (long runs)
# fuzzes in N processes at once (libFuzzer's -fork=N, one corpus; the count is all of theirs).
set -euo pipefail
build=$1 target=$2 budget=$3 work=$4 seed=${5:-0} jobs=${FUZZ_JOBS:-1}
here=$(cd "$(dirname "$0")" && pwd)
case $budget in
  *s) limit=(-max_total_time="${budget%s}") ;;
  *) limit=(-runs="$budget" -reload=0) ;;
esac
fork=()
if [ "$jobs" -gt 1 ]; then fork=(-fork="$jobs"); fi
norand=()
if setarch "$(uname -m)" -R true 2>/dev/null; then norand=(setarch "$(uname -m)" -R); fi
mkdir -p "$work/corpus"
log="$work/log.txt"
# -timeout: one input may take at most 10 s and -rss_limit_mb 2 GB (a hang or runaway memory is a
# finding; leaks are reported by ASan at exit)
if ! (cd "$work" && "${norand[@]}" "$build/fuzz/$target" "${limit[@]}" "${fork[@]}" -seed="$seed" -timeout=10 \
        -rss_limit_mb=2048 -print_final_stats=1 corpus "$here/corpus/$target") >"$log" 2>&1; then
  grep -v -E '^#[0-9]+' "$log" | tail -n 40 >&2
  echo "$target: FAILED (input and log in $work)" >&2
  exit 1
fi
runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
time=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log")
if [ ${#fork[@]} -gt 0 ]; then  # the fork mode's own lines: "#N: cov: ..." and "exiting: 0 time: Ts"
  runs=$(sed -n 's/^#\([0-9]*\): cov: .*/\1/p' "$log" | tail -n 1)
  time=$(sed -n 's/^INFO: exiting: 0 time: \([0-9]*\)s.*/\1/p' "$log")
fi
echo "$target: $runs executions in ${time:-?} s, no property failures or sanitizer findings"

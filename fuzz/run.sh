#!/usr/bin/env bash
# Run one libFuzzer target for a bounded time from its committed seed corpus (make fuzz-smoke,
# make fuzz; fuzz/README.md). New inputs go to a scratch corpus in WORK_DIR (kept between runs
# there), never into fuzz/corpus/; a property failure or sanitizer report leaves its input in
# WORK_DIR as crash-* (or leak-*, timeout-*, oom-*) and fails. Prints executions and seconds.
#   fuzz/run.sh FUZZ_BUILD_DIR TARGET SECONDS WORK_DIR [SEED]
# SEED (default 0: libFuzzer picks one) fixes the mutation sequence, so that make test's runs
# repeat (up to how far each gets in its time).
set -euo pipefail
build=$1 target=$2 seconds=$3 work=$4 seed=${5:-0}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work/corpus"
log="$work/log.txt"
# -timeout: one input may take at most 10 s and -rss_limit_mb 2 GB (a hang or runaway memory is a
# finding; leaks are reported by ASan at exit)
if ! (cd "$work" && "$build/fuzz/$target" -max_total_time="$seconds" -seed="$seed" -timeout=10 \
        -rss_limit_mb=2048 -print_final_stats=1 corpus "$here/corpus/$target") >"$log" 2>&1; then
  grep -v -E '^#[0-9]+' "$log" | tail -n 40 >&2
  echo "$target: FAILED (input and log in $work)" >&2
  exit 1
fi
runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
time=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log")
echo "$target: $runs executions in ${time:-$seconds} s, no property failures or sanitizer findings"

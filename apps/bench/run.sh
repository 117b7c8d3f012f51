#!/usr/bin/env bash
# Runs every benchmark program in the build tree (argument: build folder), medians over
# repetitions. Extra arguments go to each program (e.g. --benchmark_filter=...).
set -euo pipefail
build_dir="$1"; shift || true
status=0
for b in "$build_dir"/apps/bench/bench_*; do
  [ -x "$b" ] || continue
  echo "== $(basename "$b") =="
  "$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true "$@" || status=1
done
# Whole-program timings (end-to-end commands), when the script exists.
if [ -x "$(dirname "$0")/end_to_end.sh" ]; then
  "$(dirname "$0")/end_to_end.sh" "$build_dir" || status=1
fi
exit $status

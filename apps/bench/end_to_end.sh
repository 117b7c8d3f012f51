#!/usr/bin/env bash
# Whole-program timing: `proprio run --estimator filter` on a 300 s simulated trot (rigid), CSV
# parsing and writing included. Target: <= 1.5 s wall. Argument: the build folder. The log is
# simulated once and kept in <build>/bench_data/. Prints the median of 3 runs, wall and CPU (user
# + system; the wall time depends on what else the 2 cores are doing, so the load average is
# printed too), the ratio to real time, and the per-stage timings of the median run
# (`proprio run --timings`), and the per-sample filter benchmark before and after the runs, which
# tells the host's speed window. PROPRIO_E2E_RUNS changes the number of runs.
set -euo pipefail
build_dir="$(cd "$1" && pwd)"
proprio="$build_dir/apps/proprio"
[ -x "$proprio" ] || { echo "end_to_end: $proprio not built" >&2; exit 1; }
data="$build_dir/bench_data/trot_rigid_300s"
if [ ! -f "$data/meta.yaml" ]; then
  mkdir -p "$build_dir/bench_data"
  "$proprio" simulate --terrain rigid --duration 300 --seed 1 --out "$data" > /dev/null
fi
out="$(mktemp -d "${TMPDIR:-/tmp}/proprio_e2e.XXXXXX")"
trap 'rm -rf "$out"' EXIT
runs="${PROPRIO_E2E_RUNS:-3}"
# The host's speed varies by up to 2x between windows (a shared VM): the per-sample filter
# benchmark, measured just before, says which window the runs below are in.
speed() {
  [ -x "$build_dir/apps/bench/bench_filter" ] || return 0
  "$build_dir/apps/bench/bench_filter" --benchmark_filter='BM_FilterUpdate$' --benchmark_repetitions=3 \
    --benchmark_report_aggregates_only=true 2>/dev/null | awk '/_median/ {print $4 " ns"}'
}
window_before="$(speed)"
load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
walls=()
cpus=()
TIMEFORMAT='%R %U %S'
for i in $(seq 1 "$runs"); do
  rm -rf "$out/run"
  { time "$proprio" run --dataset "$data" --estimator filter --out "$out/run" --timings > "$out/timings.$i"; } 2> "$out/time.$i"
  read -r wall user sys < "$out/time.$i"
  walls+=("$wall")
  cpus+=("$(echo "$user + $sys" | bc -l)")
done
mid=$(( (runs + 1) / 2 ))
median=$(printf '%s\n' "${walls[@]}" | sort -g | sed -n "${mid}p")
cpu_median=$(printf '%s\n' "${cpus[@]}" | sort -g | sed -n "${mid}p")
median_run=1
for i in $(seq 1 "$runs"); do [ "${walls[$((i - 1))]}" = "$median" ] && median_run=$i; done
printf '== end_to_end ==\nproprio run --estimator filter, 300 s log (300001 samples): median %.3f s wall of %d (%s), %.0fx real time, target <= 1.5 s: %s\n' \
  "$median" "$runs" "$(printf '%.3f ' "${walls[@]}")" "$(echo "300 / $median" | bc -l)" \
  "$( (( $(echo "$median <= 1.5" | bc -l) )) && echo met || echo NOT MET)"
printf 'CPU (user + system): median %.3f s (%s); load average before: %s, after: %s\n' \
  "$cpu_median" "$(printf '%.3f ' "${cpus[@]}")" "$load_before" "$(cut -d' ' -f1-3 /proc/loadavg)"
window_after="$(speed)"
[ -n "$window_before" ] && printf 'host speed window: filter per-sample update %s CPU before the runs, %s after (bench_filter BM_FilterUpdate median of 3; 1.65-1.75 us in fast windows)\n' "$window_before" "$window_after"
sed -n '/timings \[s\]/,$p' "$out/timings.$median_run"

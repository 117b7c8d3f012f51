#!/usr/bin/env bash
# Whole-program timing: `proprio run --estimator filter` on a 300 s simulated trot (rigid), CSV
# parsing and writing included. Target: <= 1.5 s. Argument: the build folder. The log is simulated
# once and kept in <build>/bench_data/. Prints the median of 3 runs and the ratio to real time.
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
times=()
for i in 1 2 3; do
  rm -rf "$out/run"
  start=$(date +%s.%N)
  "$proprio" run --dataset "$data" --estimator filter --out "$out/run" > /dev/null
  end=$(date +%s.%N)
  times+=("$(echo "$end - $start" | bc -l)")
done
median=$(printf '%s\n' "${times[@]}" | sort -g | sed -n 2p)
printf '== end_to_end ==\nproprio run --estimator filter, 300 s log (300001 samples): median %.3f s of 3 (%s), %.0fx real time, target <= 1.5 s: %s\n' \
  "$median" "$(printf '%.3f ' "${times[@]}")" "$(echo "300 / $median" | bc -l)" \
  "$( (( $(echo "$median <= 1.5" | bc -l) )) && echo met || echo NOT MET)"

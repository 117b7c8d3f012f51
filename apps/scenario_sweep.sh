#!/usr/bin/env bash
# One table over everything, behind `./proprio.sh sweep` (argument: the build folder): simulates
# every scenario (`proprio simulate --list-scenarios`) with both engines, runs every estimator on
# each log with its default options (`proprio run --estimator all`; one comparison table per log
# with `proprio compare`), and writes one table estimator x scenario x engine (z drift, xy drift,
# drift % of distance, ATE, roll/pitch RMSE, NEES) as Markdown and CSV plus a figure
# (apps/sweep_table.py; datasets/SIMULATION.md §12).
#   PROPRIO_SWEEP_DURATION   seconds per log (default 300)
#   PROPRIO_SWEEP_SEED       seed of every log (default 1)
#   PROPRIO_SWEEP_ENGINES    engines (default "home mujoco")
#   PROPRIO_SWEEP_SCENARIOS  scenarios (default: every scenario)
#   PROPRIO_SWEEP_OUT        output folder (default out/sweep): data/<engine>_<scenario>/,
#                            runs/<engine>_<scenario>/, table.md, table.csv, table.png
#   PROPRIO_PYTHON           interpreter with numpy and matplotlib (default /usr/bin/python3)
# Logs already simulated with the same duration and seed are reused. Exit code 1 on the first
# failing command (its output is shown).
set -euo pipefail
build_dir="$1"; shift || true
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
proprio="$build_dir/apps/proprio"
duration="${PROPRIO_SWEEP_DURATION:-300}"
seed="${PROPRIO_SWEEP_SEED:-1}"
engines="${PROPRIO_SWEEP_ENGINES:-home mujoco}"
scenarios="${PROPRIO_SWEEP_SCENARIOS:-$("$proprio" simulate --list-scenarios | awk '{print $1}' | tr '\n' ' ')}"
out="${PROPRIO_SWEEP_OUT:-$here/out/sweep}"
python="${PROPRIO_PYTHON:-/usr/bin/python3}"
mkdir -p "$out/data" "$out/runs" "$out/logs"

quiet() {  # run a command, show its output only when it fails
  local log="$1"; shift
  if ! "$@" > "$log" 2>&1; then
    echo "scenario_sweep: failed: $*" >&2
    cat "$log" >&2
    exit 1
  fi
}

runs=()
for engine in $engines; do
  for scenario in $scenarios; do
    case_name="${engine}_${scenario}"
    data="$out/data/$case_name"
    run="$out/runs/$case_name"
    # Reuse a log only if it was simulated with this duration and seed.
    if ! grep -qE "\"?duration_s\"?: \"$duration\"" "$data/meta.yaml" 2>/dev/null || ! grep -qE "\"?seed\"?: \"$seed\"" "$data/meta.yaml" 2>/dev/null; then
      echo "simulating $case_name (${duration} s)" >&2
      quiet "$out/logs/$case_name.simulate.txt" "$proprio" simulate --engine "$engine" --scenario "$scenario" \
        --duration "$duration" --seed "$seed" --out "$data"
    fi
    echo "running every estimator on $case_name" >&2
    rm -rf "$run"
    quiet "$out/logs/$case_name.run.txt" "$proprio" run --dataset "$data" --estimator all --out "$run"
    quiet "$out/logs/$case_name.compare.txt" "$proprio" compare "$run" --out "$run/comparison"
    runs+=("$case_name")
  done
done

"$python" "$here/apps/sweep_table.py" --out "$out" "${runs[@]}"

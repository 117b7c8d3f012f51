#!/usr/bin/env bash
# The demo behind `./proprio.sh demo` (argument: the build folder). Simulates HyQ trotting in place
# on rigid ground and on foam, runs every estimator on both logs, prints the comparison table and
# renders the figures into out/demo/figures/.
#   PROPRIO_DEMO_DURATION  seconds per simulated log (default 120)
#   PROPRIO_DEMO_OUT       output folder (default out/demo)
set -euo pipefail
build_dir="$1"; shift || true
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
proprio="$build_dir/apps/proprio"
out="${PROPRIO_DEMO_OUT:-$here/out/demo}"
duration="${PROPRIO_DEMO_DURATION:-120}"
mkdir -p "$out"

has_cmd() { "$proprio" "$1" --help >/dev/null 2>&1; }
section() { printf '\n== %s ==\n' "$*"; }

section "HyQ model (proprio robot-info)"
"$proprio" robot-info --robot hyq

if ! has_cmd simulate; then
  echo "(simulator not built yet: demo stops here)"
  exit 0
fi

for terrain in rigid soft; do
  section "Simulating ${duration} s of trot in place on ${terrain} terrain"
  "$proprio" simulate --terrain "$terrain" --motion trot_in_place --duration "$duration" --seed 1 \
    --out "$out/data/$terrain"
  "$proprio" validate "$out/data/$terrain" | sed 's/^/  /'
done

if ! has_cmd run; then
  echo "(estimators not built yet: demo stops here)"
  exit 0
fi

for terrain in rigid soft; do
  section "Running every estimator on the ${terrain} log"
  "$proprio" run --dataset "$out/data/$terrain" --estimator all --out "$out/runs/$terrain"
done

if has_cmd compare; then
  section "Comparison (estimator x terrain x metric)"
  "$proprio" compare "$out/runs/rigid" "$out/runs/soft" --out "$out/comparison"
fi

if has_cmd plot; then
  section "Figures"
  "$proprio" plot "$out/runs/rigid" "$out/runs/soft" --out "$out/figures"
  echo "figures written to $out/figures/"
fi

#!/usr/bin/env bash
# Accuracy over seeds, behind `./proprio.sh sweep` (argument: the build folder). For each seed,
# simulates trot in place on rigid ground and on foam, runs every estimator (filter, fixed-lag,
# batch) and prints z drift and ATE per estimator, and the ratio |fixed-lag z drift| / |filter z
# drift| on foam that issue 6 bounds by 1/3. One seed is what the tests check; this shows how much
# the result moves with the sensor noise (the seed draws every noise source; the gait is the same).
#   PROPRIO_SWEEP_SEEDS     seeds (default "1 2 3")
#   PROPRIO_SWEEP_DURATION  seconds per log (default 300)
#   PROPRIO_SWEEP_OUT       output folder (default out/sweep)
set -euo pipefail
build_dir="$1"; shift || true
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
proprio="$build_dir/apps/proprio"
seeds="${PROPRIO_SWEEP_SEEDS:-1 2 3}"
duration="${PROPRIO_SWEEP_DURATION:-300}"
out="${PROPRIO_SWEEP_OUT:-$here/out/sweep}"
mkdir -p "$out"

for seed in $seeds; do
  for terrain in rigid soft; do
    data="$out/data/${terrain}_s$seed"
    run="$out/runs/${terrain}_s$seed"
    [ -f "$data/meta.yaml" ] || "$proprio" simulate --terrain "$terrain" --duration "$duration" --seed "$seed" \
      --out "$data" > /dev/null
    rm -rf "$run"
    "$proprio" run --dataset "$data" --estimator all --out "$run" > /dev/null
  done
done

python3 - "$out" $seeds <<'EOF'
import json, os, sys
out, seeds = sys.argv[1], sys.argv[2:]
ests = ["filter", "smoother", "batch"]
def metrics(terrain, seed, est):
    with open(os.path.join(out, "runs", f"{terrain}_s{seed}", est, "metrics.json")) as f:
        o = json.load(f)["overall"]
    return o["final_drift_m"][2], o["ate_m"]
print("| seed | terrain | " + " | ".join(f"{e} z drift [m] | {e} ATE [m]" for e in ests) + " | soft ratio fixed-lag/filter |")
print("|---" * (3 + 2 * len(ests)) + "|")
ratios = []
for s in seeds:
    for terrain in ("rigid", "soft"):
        m = {e: metrics(terrain, s, e) for e in ests}
        cells = " | ".join(f"{m[e][0]:+.3f} | {m[e][1]:.3f}" for e in ests)
        ratio = ""
        if terrain == "soft":
            r = abs(m["smoother"][0]) / abs(m["filter"][0])
            ratios.append(r)
            ratio = f"{r:.3f}"
        print(f"| {s} | {terrain} | {cells} | {ratio} |")
print(f"\nsoft ratio over {len(ratios)} seeds: min {min(ratios):.3f}, max {max(ratios):.3f} (target <= 0.333)")
EOF

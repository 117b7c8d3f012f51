#!/usr/bin/env bash
# Peak memory and wall time of `proprio run` against the length of the log (`./proprio.sh memory`).
# Argument: the build folder; then the estimators (default: filter smoother batch) and, with
# PROPRIO_MEMORY_LOGS, the logs (default: "60 300 600 3600" seconds). The 60, 300 and 600 s logs are
# simulated (rigid trot in place, seed 1); the 3600 s log is 12 time-shifted copies of the 300 s
# one (apps/bench/long_log.py: the simulator holds a whole log in memory). Logs are kept in
# <build>/bench_data/ (the hour is about 4 GB of CSV). Each run is measured with getrusage
# (RUSAGE_CHILDREN: the peak resident set of the proprio process) and its wall time. Targets (issue
# 11): a 1 h log runs the filter in <= 256 MiB and the fixed-lag smoother in <= 512 MiB; the batch
# smoother's memory grows with the log.
set -euo pipefail
build_dir="$(cd "$1" && pwd)"
shift
estimators=("$@")
[ ${#estimators[@]} -eq 0 ] && estimators=(filter smoother batch)
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
proprio="$build_dir/apps/proprio"
[ -x "$proprio" ] || { echo "memory: $proprio not built" >&2; exit 1; }
data="$build_dir/bench_data"
mkdir -p "$data"
logs=(${PROPRIO_MEMORY_LOGS:-60 300 600 3600})

log_dir() {  # the dataset folder of a log length, made when missing
  local s="$1" d="$data/trot_rigid_${1}s"
  if [ ! -f "$d/meta.yaml" ]; then
    if [ "$s" -gt 600 ]; then
      local base="$data/trot_rigid_300s"
      [ -f "$base/meta.yaml" ] || "$proprio" simulate --terrain rigid --duration 300 --seed 1 --out "$base" > /dev/null
      python3 "$here/long_log.py" "$base" "$d" $((s / 300)) >&2
    else
      "$proprio" simulate --terrain rigid --duration "$s" --seed 1 --out "$d" > /dev/null
    fi
  fi
  echo "$d"
}

# Runs a command; prints "<wall s> <peak RSS MiB>".
measure() {
  python3 - "$@" <<'EOF'
import resource, subprocess, sys, time
t = time.monotonic()
r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL)
wall = time.monotonic() - t
if r.returncode != 0:
    sys.exit("memory: %s failed (exit %d)" % (" ".join(sys.argv[1:]), r.returncode))
print("%.2f %.0f" % (wall, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0))
EOF
}

out="$(mktemp -d "${TMPDIR:-/tmp}/proprio_memory.XXXXXX")"
trap 'rm -rf "$out"' EXIT
echo "== memory =="
echo "proprio run: peak resident set [MiB] and wall time [s] against the log length ($(nproc) cores, $(uname -r))"
printf '%-10s' "log [s]"
for e in "${estimators[@]}"; do printf ' %20s' "$e"; done
echo
for s in "${logs[@]}"; do
  d="$(log_dir "$s")"
  printf '%-10s' "$s"
  for e in "${estimators[@]}"; do
    rm -rf "$out/run"
    read -r wall rss < <(measure "$proprio" run --dataset "$d" --estimator "$e" --out "$out/run")
    printf ' %10s MiB %6.1f s' "$rss" "$wall"
  done
  echo
done

#!/usr/bin/env bash
# proprio's one entry point.
#   ./proprio.sh test     install missing Debian packages, build Release into build/, run the suite
#   ./proprio.sh demo     the same build, then simulate rigid and soft logs, run every estimator,
#                         print the comparison table and write figures to out/demo/
#   ./proprio.sh bench    build and run the benchmarks (speed targets)
#   ./proprio.sh sweep    every scenario of both engines x every estimator: one table (300 s logs;
#                         about an hour; PROPRIO_SWEEP_DURATION shortens them; apps/scenario_sweep.sh)
#   ./proprio.sh seed-sweep  accuracy of every estimator over seeds, trot in place (300 s logs; minutes)
#   ./proprio.sh memory   peak memory and time of `proprio run` on 60 s .. 1 h logs (minutes; ~4 GB of data)
#   ./proprio.sh tsan     ThreadSanitizer build in build-tsan/, then the tests of the threaded parts
#   ./proprio.sh build    only install and build
#   ./proprio.sh deps     only install missing packages
#   ./proprio.sh <cmd> …  anything else is forwarded to the CLI (build/apps/proprio <cmd> …)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
BUILD_DIR="${PROPRIO_BUILD_DIR:-$here/build}"
JOBS="${PROPRIO_JOBS:-$(nproc 2>/dev/null || echo 2)}"

# Debian 12 packages proprio builds and runs with.
PACKAGES=(g++ cmake ninja-build pkg-config
  libeigen3-dev libceres-dev libsuitesparse-dev liburdfdom-dev liburdfdom-headers-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libmujoco-dev liblz4-dev libbz2-dev
  python3 python3-numpy python3-matplotlib python3-nbformat python3-nbconvert
  python3-rosbag python3-genpy python3-std-msgs python3-sensor-msgs python3-geometry-msgs python3-nav-msgs)

log() { printf '[proprio] %s\n' "$*" >&2; }

install_deps() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  log "installing missing Debian packages: ${missing[*]}"
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null 2>&1 || { log "need root or sudo to install: ${missing[*]}"; exit 1; }
    sudo=(sudo)
  fi
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

build() {
  install_deps
  local werror=OFF
  [ "${CI:-}" = "true" ] && werror=ON
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
    cmake -S "$here" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPROPRIO_WERROR="$werror" >/dev/null
  else
    cmake "$BUILD_DIR" -DPROPRIO_WERROR="$werror" >/dev/null
  fi
  log "building ($JOBS jobs) into $BUILD_DIR"
  cmake --build "$BUILD_DIR" -j "$JOBS"
}

cli() { "$BUILD_DIR/apps/proprio" "$@"; }

# The threaded parts under ThreadSanitizer: the streaming readers, the output writer and the CLI
# (which runs them all), built with PROPRIO_SANITIZE=thread into build-tsan/ (only the targets
# those tests need). A race fails the test (TSan's exit code 66).
TSAN_DIR="${PROPRIO_TSAN_DIR:-$here/build-tsan}"
TSAN_TESTS='^(OutputWriter|Stream|CliTest)\.'
tsan() {
  install_deps
  local werror=OFF
  [ "${CI:-}" = "true" ] && werror=ON
  if [ ! -f "$TSAN_DIR/CMakeCache.txt" ]; then
    cmake -S "$here" -B "$TSAN_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPROPRIO_SANITIZE=thread \
      -DPROPRIO_BUILD_BENCH=OFF -DPROPRIO_WERROR="$werror" >/dev/null
  else
    cmake "$TSAN_DIR" -DPROPRIO_WERROR="$werror" >/dev/null
  fi
  log "building the ThreadSanitizer targets ($JOBS jobs) into $TSAN_DIR"
  cmake --build "$TSAN_DIR" -j "$JOBS" --target proprio test_datasets test_cli
  cd "$TSAN_DIR"
  # tests/tsan.supp: OpenMP's libgomp (inside SuiteSparse) is not instrumented, see there.
  TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1 second_deadlock_stack=1 suppressions=$here/tests/tsan.supp}" \
    ctest --output-on-failure -j "$JOBS" -R "$TSAN_TESTS"
}

cmd="${1:-help}"
case "$cmd" in
  deps) install_deps ;;
  build) build ;;
  test)
    build
    cd "$BUILD_DIR"
    ctest --output-on-failure -j "$JOBS" ;;
  bench)
    build
    shift
    exec "$here/apps/bench/run.sh" "$BUILD_DIR" "$@" ;;
  memory)
    build
    shift
    exec "$here/apps/bench/memory.sh" "$BUILD_DIR" "$@" ;;
  demo)
    build
    shift
    exec "$here/apps/demo.sh" "$BUILD_DIR" "$@" ;;
  tsan) tsan ;;
  sweep)
    build
    shift
    exec "$here/apps/scenario_sweep.sh" "$BUILD_DIR" "$@" ;;
  seed-sweep)
    build
    shift
    exec "$here/apps/seed_sweep.sh" "$BUILD_DIR" "$@" ;;
  help|-h|--help)
    sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//' ;;
  *)
    [ -x "$BUILD_DIR/apps/proprio" ] || build
    cli "$@" ;;
esac

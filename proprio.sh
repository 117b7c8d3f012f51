#!/usr/bin/env bash
# proprio's one entry point.
#   ./proprio.sh test     install missing Debian packages, build Release into build/, run the suite
#   ./proprio.sh demo     the same build, then simulate rigid and soft logs, run every estimator,
#                         print the comparison table and write figures to out/demo/
#   ./proprio.sh bench    build and run the benchmarks (speed targets)
#   ./proprio.sh sweep    every scenario of both engines x every estimator: one table (300 s logs;
#                         about an hour; PROPRIO_SWEEP_DURATION shortens them; apps/scenario_sweep.sh)
#   ./proprio.sh study [SPEC]  a `proprio sweep` study (default: the contact-threshold trade-off,
#                         apps/sweep/studies/threshold.yaml) into out/study/<name>/ (docs/sweep.md)
#   ./proprio.sh seed-sweep  accuracy of every estimator over seeds, trot in place (300 s logs; minutes)
#   ./proprio.sh memory   peak memory and time of `proprio run` on 60 s .. 1 h logs (minutes; ~4 GB of data)
#   ./proprio.sh tsan     ThreadSanitizer build in build-tsan/, then the tests of the threaded parts
#   ./proprio.sh asan [all]  AddressSanitizer + UBSan build in build-asan/, then the fast tests of
#                         the input readers (all: of everything)
#   ./proprio.sh fuzz [SECONDS]  libFuzzer build (clang) in build-fuzz/: the regression corpora,
#                         then each harness for SECONDS (default 30; tests/fuzz/README.md)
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
  python3-rosbag python3-genpy python3-std-msgs python3-sensor-msgs python3-geometry-msgs python3-nav-msgs
  clang-14 libfuzzer-14-dev
  slurm-wlm munge)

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

# Configures a Release build folder DIR with the extra cmake arguments (once; later calls only set
# PROPRIO_WERROR: on under CI, off otherwise).
configure() {
  local dir="$1"
  shift
  local werror=OFF
  [ "${CI:-}" = "true" ] && werror=ON
  if [ ! -f "$dir/CMakeCache.txt" ]; then
    cmake -S "$here" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" -DPROPRIO_WERROR="$werror" >/dev/null
  else
    cmake "$dir" -DPROPRIO_WERROR="$werror" >/dev/null
  fi
}

build() {
  install_deps
  configure "$BUILD_DIR"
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
  configure "$TSAN_DIR" -DPROPRIO_SANITIZE=thread -DPROPRIO_BUILD_BENCH=OFF
  log "building the ThreadSanitizer targets ($JOBS jobs) into $TSAN_DIR"
  cmake --build "$TSAN_DIR" -j "$JOBS" --target proprio test_datasets test_cli
  cd "$TSAN_DIR"
  # tests/tsan.supp: OpenMP's libgomp (inside SuiteSparse) is not instrumented, see there.
  TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1 second_deadlock_stack=1 suppressions=$here/tests/tsan.supp}" \
    ctest --output-on-failure -j "$JOBS" -R "$TSAN_TESTS"
}

# Memory errors and undefined behaviour: PROPRIO_SANITIZE=address,undefined (a UBSan report is
# fatal) into build-asan/, then the fast tests (no `slow` label, no 300 s comparison) of the
# libraries that read input (core, legged, datasets, bag: ASAN_TARGETS, ASAN_TESTS), to keep CI
# within its time on two cores. `./proprio.sh asan all` builds everything and runs every fast
# test. A report fails its test; leaks are reported at exit.
ASAN_DIR="${PROPRIO_ASAN_DIR:-$here/build-asan}"
ASAN_TARGETS=(test_core test_legged test_datasets test_bag)
ASAN_TESTS='^(AtomicOutput|FastPaths|Hyq|Imu|InputErrorFormat|LegDynamics|RobotConfig|RobotModel|RobotModelErrors|ShippedRobots|So3|UrdfLoader|Compliance|Contact|ImuFrontEnd|InitialState|LegOdometry|Rolling|SoftContact|StanceTracker|TerrainMap|Csv|Dataset|Malformed|OutputWriter|Outputs|Playback|Stream|Summary|BagErrors|BagReader|MessageDecode|MessageSchema)\.'
asan() {
  install_deps
  configure "$ASAN_DIR" -DPROPRIO_SANITIZE=address,undefined -DPROPRIO_BUILD_BENCH=OFF
  local targets=(--target "${ASAN_TARGETS[@]}") tests=(-R "$ASAN_TESTS")
  [ "${1:-}" = "all" ] && targets=() tests=()
  log "building with AddressSanitizer + UBSan ($JOBS jobs) into $ASAN_DIR"
  cmake --build "$ASAN_DIR" -j "$JOBS" "${targets[@]}"
  cd "$ASAN_DIR"
  ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1 abort_on_error=1 strict_string_checks=1 detect_stack_use_after_return=1 check_initialization_order=1}" \
  UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1 halt_on_error=1}" \
    ctest --output-on-failure -j "$JOBS" -LE slow -E 300s "${tests[@]}"
}

# libFuzzer harnesses (tests/fuzz, clang-14 with -fsanitize=fuzzer,address,undefined) in
# build-fuzz/: first the seed and regression corpora replayed once (ctest), then each harness
# for SECONDS over a scratch copy of its seed corpus (the repository's corpus does not grow).
# Any crash, sanitizer report, timeout (> 10 s for one input) or out-of-memory (> 2 GB) fails;
# the input is left in build-fuzz/findings/<harness>/ (add it to tests/fuzz/regressions/).
FUZZ_DIR="${PROPRIO_FUZZ_DIR:-$here/build-fuzz}"
FUZZERS=(csv meta_yaml robot_yaml urdf bag)
fuzz() {
  local seconds="${1:-30}"
  install_deps
  if [ ! -f "$FUZZ_DIR/CMakeCache.txt" ]; then
    # -O1 -g with assertions on: readable reports, and an assert is a finding too.
    cmake -S "$here" -B "$FUZZ_DIR" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DPROPRIO_FUZZ=ON -DPROPRIO_BUILD_TESTS=OFF -DPROPRIO_BUILD_BENCH=OFF >/dev/null
  else
    cmake "$FUZZ_DIR" >/dev/null
  fi
  # tests/fuzz/lsan.supp: a leak inside urdfdom that proprio cannot free (see there).
  export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$here/tests/fuzz/lsan.supp}"
  log "building the fuzz harnesses ($JOBS jobs) into $FUZZ_DIR"
  cmake --build "$FUZZ_DIR" -j "$JOBS" --target "${FUZZERS[@]/#/fuzz_}"
  (cd "$FUZZ_DIR" && ctest --output-on-failure -j "$JOBS" -L fuzz)
  local failed=()
  for h in "${FUZZERS[@]}"; do
    local work="$FUZZ_DIR/work/$h" findings="$FUZZ_DIR/findings/$h"
    rm -rf "$work"
    mkdir -p "$work" "$findings"
    cp "$here/tests/fuzz/corpus/$h/"* "$work/"
    log "fuzzing $h for $seconds s"
    if ! (cd "$findings" && "$FUZZ_DIR/tests/fuzz/fuzz_$h" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
          -print_final_stats=1 -artifact_prefix="$findings/" "$work" >"$FUZZ_DIR/fuzz_$h.log" 2>&1); then
      tail -n 60 "$FUZZ_DIR/fuzz_$h.log" >&2
      log "fuzz_$h FAILED: the input is in $findings/"
      failed+=("$h")
    else
      grep -E '^stat::number_of_executed_units|^#[0-9]+.*DONE' "$FUZZ_DIR/fuzz_$h.log" | tail -n 2 >&2 || true
    fi
  done
  if [ ${#failed[@]} -ne 0 ]; then
    log "fuzzers that failed: ${failed[*]}"
    return 1
  fi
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
  asan)
    shift
    asan "$@" ;;
  fuzz)
    shift
    fuzz "$@" ;;
  sweep)
    build
    shift
    exec "$here/apps/scenario_sweep.sh" "$BUILD_DIR" "$@" ;;
  seed-sweep)
    build
    shift
    exec "$here/apps/seed_sweep.sh" "$BUILD_DIR" "$@" ;;
  study)
    build
    shift
    spec="${1:-$here/apps/sweep/studies/threshold.yaml}"
    [ $# -gt 0 ] && shift
    exec "$BUILD_DIR/apps/proprio" sweep --spec "$spec" --out "${PROPRIO_STUDY_OUT:-$here/out/study/$(basename "$spec" .yaml)}" "$@" ;;
  help|-h|--help)
    sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//' ;;
  *)
    [ -x "$BUILD_DIR/apps/proprio" ] || build
    cli "$@" ;;
esac

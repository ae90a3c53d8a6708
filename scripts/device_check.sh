#!/usr/bin/env bash
# GPU check of the core in two calls of a lent device machine, each under 8 minutes on a 16-core H100 by estimate:
# build against the machine's own LibTorch, then run the CUDA tests and the CUDA benchmarks at small sizes.
#
#   scripts/device_check.sh --prepare            here, once: copies GoogleTest's sources and Eigen's headers into
#                                                .device_deps/ (ignored by git), which the GPU machine lacks
#   scripts/device_check.sh build [DIR]          there, call 1 (carry [".device_deps"]): GoogleTest, configure the
#                                                core (-DFSLAM_CORE_ONLY=ON), build only what `run` runs: the test
#                                                binaries that hold CUDA tests and the four benchmark programs
#                                                (86 compilations of 97 in the core: ~4 min on 16 cores)
#   scripts/device_check.sh run [--device cuda|cpu] [DIR]
#                                                there, call 2 at once (a machine stays warm for 30 s after a call,
#                                                and keeps DIR): the CUDA tests, then the benchmarks, each table
#                                                printed as soon as it is measured, so a run cut off at its limit
#                                                still returns the first rows (~3 min)
#
# DIR: the fslam build directory, default build-device/ in the checkout (ignored by git, so it stays on the machine
# between the two calls). `run --device cpu DIR` smoke-tests the run on a machine without a GPU (DIR: any build of
# these targets, e.g. build/): the CUDA tests skip, the benchmarks run on the CPU at their smallest sizes.
# With $OUT set, results are written there too: build.log (call 1), cuda_tests.log, results.md and bench.log (the
# benchmarks' progress and errors) (call 2).
# Exit status: nonzero when the configuration or a target fails (build), or when a CUDA test fails or skips on CUDA
# (a skip there means the device was not seen: that must not pass silently) or a benchmark fails (run).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
DEPS=${FSLAM_DEVICE_DEPS:-$ROOT/.device_deps}
PYTHON=${FSLAM_PYTHON:-python3}
TEST_TARGETS=(fslam_corr_tests fslam_ba_tests fslam_net_prior_tests)
BENCH_TARGETS=(fslam_corr_bench fslam_ba_bench fslam_net_bench fslam_slam_bench)

usage() {
  sed -n '5,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
  exit 2
}

prepare() {
  rm -rf "$DEPS"
  mkdir -p "$DEPS/eigen/include" "$DEPS/eigen/share"
  cp -r /usr/src/googletest "$DEPS/googletest"
  cp -r /usr/include/eigen3 "$DEPS/eigen/include/"
  cp -r /usr/share/eigen3 "$DEPS/eigen/share/"  # Eigen3Config.cmake finds the headers relative to itself
  local exclude
  exclude="$(git -C "$ROOT" rev-parse --git-common-dir)/info/exclude"
  grep -qx '/.device_deps/' "$exclude" 2>/dev/null || echo '/.device_deps/' >>"$exclude"
  du -sh "$DEPS"
}

machine() {
  echo "== machine"
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader 2>/dev/null || echo "no nvidia-smi"
  echo "$(getconf _NPROCESSORS_ONLN) CPU cores"
}

build() {
  local dir=$1 log=$2 jobs
  jobs=$(getconf _NPROCESSORS_ONLN)
  machine
  nvcc --version | tail -1
  "$PYTHON" -c 'import torch; print("torch", torch.__version__, "cuda", torch.version.cuda, "device", torch.cuda.is_available())'
  local prefixes
  prefixes=$("$PYTHON" -c 'import torch; print(torch.utils.cmake_prefix_path)')
  if [ -d "$DEPS/googletest" ]; then
    echo "== GoogleTest from $DEPS/googletest"
    cmake -S "$DEPS/googletest" -B "$dir/_gtest/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_INSTALL_PREFIX="$dir/_gtest/install" -DBUILD_GMOCK=OFF -DINSTALL_GTEST=ON >>"$log"
    cmake --build "$dir/_gtest/build" -j "$jobs" >>"$log"
    cmake --install "$dir/_gtest/build" >>"$log"
    prefixes="$prefixes;$dir/_gtest/install"
  fi
  [ -d "$DEPS/eigen" ] && prefixes="$prefixes;$DEPS/eigen"

  echo "== configure (core only)"
  if ! cmake -S "$ROOT" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFSLAM_CORE_ONLY=ON \
    -DCMAKE_PREFIX_PATH="$prefixes" >>"$log" 2>&1; then
    tail -40 "$log"
    return 1
  fi
  grep "fslam:" "$log"
  grep -q "CUDA kernels linked ON" "$log" || { echo "error: CUDA kernels not linked"; return 1; }

  echo "== build: ${TEST_TARGETS[*]} ${BENCH_TARGETS[*]}"
  local start=$SECONDS
  # -k 0: every target that can be built is, so that `run` runs what there is and names what is missing.
  if ! cmake --build "$dir" -j "$jobs" --target "${TEST_TARGETS[@]}" "${BENCH_TARGETS[@]}" -- -k 0 >>"$log" 2>&1; then
    grep -E "error|FAILED" "$log" | head -40
    echo "error: some targets did not build ($((SECONDS - start)) s)"
    return 1
  fi
  echo "built in $((SECONDS - start)) s"
}

# The run's steps append here: the terminal (as it is measured) and results.md; the benchmarks' progress and errors
# go to bench.log.
RESULTS=""
BENCH_LOG=""
status=0

section() {
  printf '\n### %s\n\n' "$1" | tee -a "$RESULTS"
}

# bench TITLE SECONDS COMMAND...: one benchmark call; its table is printed when it ends. A call past its time is
# stopped (its figures lost, the others kept).
bench() {
  local title=$1 limit=$2 start=$SECONDS
  shift 2
  section "$title"
  if [ ! -x "$1" ]; then
    echo "not built: $1" | tee -a "$RESULTS"
    status=1
    return
  fi
  echo "== $*" >>"$BENCH_LOG"
  if ! timeout "$limit" "$@" 2>>"$BENCH_LOG" | tee -a "$RESULTS"; then
    tail -5 "$BENCH_LOG"
    echo "FAILED or past ${limit} s: $*" | tee -a "$RESULTS"
    status=1
  fi
  echo "($((SECONDS - start)) s)" | tee -a "$RESULTS"
}

run() {
  local dir=$1 device=$2 out_dir=$3
  RESULTS="$out_dir/results.md"
  BENCH_LOG="$out_dir/bench.log"
  local tests_log="$out_dir/cuda_tests.log"
  : >"$RESULTS"
  : >"$BENCH_LOG"
  : >"$tests_log"
  machine | tee -a "$RESULTS"

  section "CUDA tests (--device $device)"
  local target binary
  for target in "${TEST_TARGETS[@]}"; do
    binary=$(find "$dir/tests" -name "$target" -type f -perm -u+x 2>/dev/null | head -1)
    if [ -z "$binary" ]; then
      echo "not built: $target" | tee -a "$RESULTS"
      status=1
      continue
    fi
    local before
    before=$(wc -l <"$tests_log")
    # 77: every selected test skipped (the tests' main says so to CTest).
    local rc=0
    "$binary" --gtest_filter='*Cuda*:*CUDA*' >>"$tests_log" 2>&1 || rc=$?
    [ $rc = 0 ] || [ $rc = 77 ] || status=1
    # Each test's own line ends with its time; the summary lists failures and skips again without one.
    local part passed failed skipped
    part=$(tail -n +"$((before + 1))" "$tests_log")
    passed=$(grep -c "^\[       OK \] .* ms)$" <<<"$part" || true)
    failed=$(grep -c "^\[  FAILED  \] .* ms)$" <<<"$part" || true)
    skipped=$(grep -c "^\[  SKIPPED \] .* ms)$" <<<"$part" || true)
    echo "$target: $passed passed, $failed failed, $skipped skipped" | tee -a "$RESULTS"
    grep "^\[  FAILED  \] .* ms)$" <<<"$part" | tee -a "$RESULTS" || true
    if [ "$device" = cuda ] && [ "$skipped" != 0 ]; then
      echo "error: CUDA tests skipped on the GPU machine" | tee -a "$RESULTS"
      status=1
    fi
  done

  local corr="$dir/csrc/corr/fslam_corr_bench" ba="$dir/csrc/ba/fslam_ba_bench"
  local net="$dir/csrc/net/fslam_net_bench" slam="$dir/csrc/slam/fslam_slam_bench"
  if [ "$device" = cuda ]; then
    # Sizes: the paper's SLAM grid and resolution (48×64, 384×512), few repeats and frames: each call well below a
    # minute on an H100, the longest (the SLAM driver with the prior) included.
    bench "Correlation, CUDA float32, 18 edges" 120 "$corr" --device cuda --edges 18 --repeats 10
    bench "Correlation, CUDA bfloat16, 18 edges" 120 "$corr" --device cuda --dtype bfloat16 --edges 18 --repeats 10 \
      --no-composite
    bench "Correlation, CUDA float16, 18 edges" 120 "$corr" --device cuda --dtype float16 --edges 18 --repeats 10 \
      --no-composite
    bench "Bundle adjustment, CUDA, 8 and 32 keyframes (torch ops vs our fused kernels)" 150 \
      "$ba" --device cuda --keyframes 8,32 --repeats 5
    bench "Bundle adjustment, fused, this machine's CPU, 8 and 32 keyframes" 120 \
      "$ba" --device cpu --implementations fused --keyframes 8,32 --repeats 3
    bench "Network, CUDA, prior in float32" 150 "$net" --device cuda --dtypes float32 --repeats 5
    bench "Network, CUDA, prior in bfloat16" 150 "$net" --device cuda --dtypes bfloat16 --repeats 5
    bench "SLAM driver, CUDA, prior in bf16, 384x512, 40 frames (target: >= 30 FPS on an H100)" 240 \
      "$slam" --device cuda --height 384 --width 512 --frames 40 --warmup-frames 8 --prior foundationstereo \
      --prior-dtype bf16
    bench "SLAM driver, CUDA, prior in fp32, 384x512, 40 frames" 240 \
      "$slam" --device cuda --height 384 --width 512 --frames 40 --warmup-frames 8 --prior foundationstereo \
      --prior-dtype fp32
  else
    # The smallest sizes each program takes, one thread: this checks the script, not the CPU's speed.
    bench "Correlation, CPU float32, 2 edges" 300 "$corr" --device cpu --edges 2 --repeats 1 --threads 1
    bench "Bundle adjustment, CPU, 4 keyframes" 300 "$ba" --device cpu --keyframes 4 --repeats 1 --threads 1
    bench "Network, CPU, 64x64" 300 "$net" --device cpu --dtypes float32 --height 64 --width 64 --frames 3 \
      --repeats 1 --threads 1
    bench "SLAM driver, CPU, 64x64, 6 frames" 300 "$slam" --device cpu --height 64 --width 64 --frames 6 \
      --warmup-frames 0 --prior none --threads 1
  fi
  section "Overall"
  echo "$([ $status = 0 ] && echo ok || echo FAILED)" | tee -a "$RESULTS"
}

step=${1:-}
[ -n "$step" ] || usage
shift
case "$step" in
  --prepare)
    prepare
    ;;
  build)
    dir=${1:-$ROOT/build-device}
    out_dir=${OUT:-$dir/device_check}
    mkdir -p "$dir" "$out_dir"
    : >"$out_dir/build.log"
    build "$dir" "$out_dir/build.log"
    ;;
  run)
    device=cuda
    if [ "${1:-}" = "--device" ]; then
      device=${2:-}
      shift 2
    fi
    [ "$device" = cuda ] || [ "$device" = cpu ] || usage
    dir=${1:-$ROOT/build-device}
    out_dir=${OUT:-$dir/device_check}
    mkdir -p "$out_dir"
    run "$dir" "$device" "$out_dir"
    exit $status
    ;;
  *)
    usage
    ;;
esac

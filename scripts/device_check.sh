#!/usr/bin/env bash
# GPU check of the core: build against the GPU machine's own LibTorch, run the CUDA tests and the CUDA benchmark.
#
#   scripts/device_check.sh --prepare     on the development machine, once: copies GoogleTest's sources and Eigen's
#                                         headers into .device_deps/ (ignored by git), which the GPU machine lacks
#   scripts/device_check.sh [BUILD_DIR]   on the GPU machine (it has PyTorch + CUDA, CMake, ninja, nvcc, and only
#                                         what is carried): configure -DFSLAM_CORE_ONLY=ON, build, test, benchmark
#
# With the `device` tool: run `scripts/device_check.sh` with carry [".device_deps"]. Results are printed and, when
# $OUT is set, written there (corr_cuda_tests.log (every CUDA test), corr_bench_cuda*.md, net_bench_cuda.md,
# ba_bench_cuda.md, ba_bench_cpu.md, slam_bench_cuda_{float32,bfloat16}.md, summary.md).
# Exit status: nonzero when the build fails (the corr, ba, net or slam-driver targets), a CUDA test fails, a
# benchmark fails, or a CUDA test skips (on a GPU machine a skip means the device was not seen: that must not pass
# silently).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
DEPS=${FSLAM_DEVICE_DEPS:-$ROOT/.device_deps}

if [ "${1:-}" = "--prepare" ]; then
  rm -rf "$DEPS"
  mkdir -p "$DEPS/eigen/include" "$DEPS/eigen/share"
  cp -r /usr/src/googletest "$DEPS/googletest"
  cp -r /usr/include/eigen3 "$DEPS/eigen/include/"
  cp -r /usr/share/eigen3 "$DEPS/eigen/share/"  # Eigen3Config.cmake finds the headers relative to itself
  exclude="$(git -C "$ROOT" rev-parse --git-common-dir)/info/exclude"
  grep -qx '/.device_deps/' "$exclude" 2>/dev/null || echo '/.device_deps/' >>"$exclude"
  du -sh "$DEPS"
  exit 0
fi

BUILD_DIR=${1:-/tmp/fslam_device_build}
RESULTS=${OUT:-$BUILD_DIR/results}
mkdir -p "$BUILD_DIR" "$RESULTS"
JOBS=$(nproc)
PYTHON=${FSLAM_PYTHON:-python3}

echo "== machine"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader || true
nvcc --version | tail -1
TORCH_PREFIX=$("$PYTHON" -c 'import torch; print(torch.utils.cmake_prefix_path)')
"$PYTHON" -c 'import torch; print("torch", torch.__version__, "cuda", torch.version.cuda, "device", torch.cuda.is_available())'

PREFIXES="$TORCH_PREFIX"
if [ -d "$DEPS/googletest" ]; then
  echo "== GoogleTest from $DEPS/googletest"
  cmake -S "$DEPS/googletest" -B "$BUILD_DIR/gtest-build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_INSTALL_PREFIX="$BUILD_DIR/gtest-install" -DBUILD_GMOCK=OFF -DINSTALL_GTEST=ON >/dev/null
  cmake --build "$BUILD_DIR/gtest-build" -j "$JOBS" >/dev/null
  cmake --install "$BUILD_DIR/gtest-build" >/dev/null
  PREFIXES="$PREFIXES;$BUILD_DIR/gtest-install"
fi
[ -d "$DEPS/eigen" ] && PREFIXES="$PREFIXES;$DEPS/eigen"

echo "== configure (core only)"
if ! cmake -S "$ROOT" -B "$BUILD_DIR/fslam" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFSLAM_CORE_ONLY=ON \
  -DCMAKE_PREFIX_PATH="$PREFIXES" >"$RESULTS/configure.log" 2>&1; then
  cat "$RESULTS/configure.log"
  exit 1
fi
grep "fslam:" "$RESULTS/configure.log"
grep -q "CUDA kernels linked ON" "$RESULTS/configure.log" || { echo "error: CUDA kernels not linked"; exit 1; }

echo "== build"
# The correlation layer's targets must build; the other core tests are built as far as they go.
cmake --build "$BUILD_DIR/fslam" -j "$JOBS" --target fslam_corr_tests fslam_corr_bench
# The BA layer's (its CUDA tests: the fused kernels against the CPU kernels and the torch implementation).
ba_built=1
cmake --build "$BUILD_DIR/fslam" -j "$JOBS" --target fslam_ba_tests fslam_ba_bench || ba_built=0
# The network's (its CUDA test: the prior in float16/bfloat16 against float32): a failure is reported, not fatal.
net_built=1
cmake --build "$BUILD_DIR/fslam" -j "$JOBS" --target fslam_net_prior_tests fslam_net_bench || net_built=0
# The SLAM driver's benchmark (the driver's core part builds with FSLAM_CORE_ONLY).
slam_built=1
cmake --build "$BUILD_DIR/fslam" -j "$JOBS" --target fslam_slam_bench || slam_built=0
cmake --build "$BUILD_DIR/fslam" -j "$JOBS" -- -k 0 || echo "warning: some other core targets did not build"

echo "== CUDA tests"
status=0
[ $net_built = 1 ] || { echo "error: the net targets did not build"; status=1; }
[ $ba_built = 1 ] || { echo "error: the ba targets did not build"; status=1; }
[ $slam_built = 1 ] || { echo "error: fslam_slam_bench did not build"; status=1; }
: >"$RESULTS/corr_cuda_tests.log"
for binary in "$BUILD_DIR"/fslam/tests/*/fslam_*_tests; do
  [ -x "$binary" ] || continue
  "$binary" --gtest_filter='*Cuda*:*CUDA*' 2>&1 | tee -a "$RESULTS/corr_cuda_tests.log" || status=1
done
if grep -q "SKIPPED \]" "$RESULTS/corr_cuda_tests.log"; then
  echo "error: CUDA tests skipped on the GPU machine"
  status=1
fi
passed=$(grep -c "^\[       OK \]" "$RESULTS/corr_cuda_tests.log" || true)
failed=$(grep -c "^\[  FAILED  \] [A-Za-z]" "$RESULTS/corr_cuda_tests.log" || true)
skipped=$(grep -c "^\[  SKIPPED \] [A-Za-z]" "$RESULTS/corr_cuda_tests.log" || true)

echo "== benchmark (CUDA)"
bench="$BUILD_DIR/fslam/csrc/corr/fslam_corr_bench"
"$bench" --device cuda --edges 18,48 --repeats 10 | tee "$RESULTS/corr_bench_cuda.md" || status=1
for dtype in float16 bfloat16; do
  "$bench" --device cuda --dtype "$dtype" --edges 18,48 --repeats 10 --no-composite \
    | tee "$RESULTS/corr_bench_cuda_$dtype.md" || status=1
done

echo "== benchmark (net, CUDA)"
: >"$RESULTS/net_bench_cuda.md"
if [ $net_built = 1 ]; then
  "$BUILD_DIR/fslam/csrc/net/fslam_net_bench" --device cuda --dtypes float32,float16,bfloat16 --repeats 10 \
    | tee "$RESULTS/net_bench_cuda.md" || status=1
fi

echo "== benchmark (BA, CUDA and this machine's CPU)"
: >"$RESULTS/ba_bench_cuda.md"
: >"$RESULTS/ba_bench_cpu.md"
if [ $ba_built = 1 ]; then
  ba_bench="$BUILD_DIR/fslam/csrc/ba/fslam_ba_bench"
  "$ba_bench" --device cuda --keyframes 8,16,32,64,128 --repeats 5 | tee "$RESULTS/ba_bench_cuda.md" || status=1
  "$ba_bench" --device cpu --implementations fused --keyframes 8,32,128 --repeats 3 \
    | tee "$RESULTS/ba_bench_cpu.md" || status=1
fi

echo "== benchmark (SLAM driver, CUDA: prior in float32 and bfloat16, 384x512)"
for dtype in float32 bfloat16; do
  : >"$RESULTS/slam_bench_cuda_$dtype.md"
  if [ $slam_built = 1 ]; then
    "$BUILD_DIR/fslam/csrc/slam/fslam_slam_bench" --device cuda --height 384 --width 512 --frames 100 \
      --warmup-frames 16 --prior foundationstereo --prior-dtype "$dtype" | tee "$RESULTS/slam_bench_cuda_$dtype.md" \
      || status=1
  fi
done

{
  echo "## Device check"
  echo
  echo "| check | result |"
  echo "|---|---|"
  echo "| GPU | $(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1) |"
  echo "| CUDA tests passed / failed / skipped | $passed / $failed / $skipped |"
  echo "| overall | $([ $status = 0 ] && echo ok || echo FAILED) |"
  echo
  echo "### Correlation, CUDA float32"
  cat "$RESULTS/corr_bench_cuda.md"
  for dtype in float16 bfloat16; do
    echo
    echo "### Correlation, CUDA $dtype"
    cat "$RESULTS/corr_bench_cuda_$dtype.md"
  done
  echo
  echo "### Network, CUDA (prior in float32 / float16 / bfloat16)"
  cat "$RESULTS/net_bench_cuda.md"
  echo
  echo "### Bundle adjustment, CUDA (torch ops vs our fused kernels)"
  cat "$RESULTS/ba_bench_cuda.md"
  echo
  echo "### Bundle adjustment, fused, this machine's CPU"
  cat "$RESULTS/ba_bench_cpu.md"
  for dtype in float32 bfloat16; do
    echo
    echo "### SLAM driver, CUDA, prior in $dtype (target: >= 30 FPS end to end with bfloat16 on an H100)"
    cat "$RESULTS/slam_bench_cuda_$dtype.md"
  done
} | tee "$RESULTS/summary.md"
exit $status

#!/usr/bin/env bash
# The suite under the sanitizers, CPU paths only (FSLAM_CUDA=OFF):
#   scripts/sanitize.sh [--all | --thread] [BUILD_DIR]
# Default (BUILD_DIR build-asan): AddressSanitizer + UndefinedBehaviorSanitizer (FSLAM_SANITIZE=address) over the
# test programs CI can afford (SANITIZED_TESTS: the torch-free foundation and evaluation layers, whose readers take
# outside files, and corr, whose CPU kernels do their own index arithmetic). --all: every non-CUDA test program and
# the fslam program's end-to-end checks. --thread (BUILD_DIR build-tsan): ThreadSanitizer (FSLAM_SANITIZE=thread)
# over the tests that start threads (THREADED_ENTRIES). What is left out by default and why: docs/development.md,
# "Sanitizers". Any sanitizer report fails the run.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
MODE=default
case "${1:-}" in
  --all) MODE=all; shift ;;
  --thread) MODE=thread; shift ;;
esac
if [ "$MODE" = thread ]; then BUILD_DIR=${1:-$ROOT/build-tsan}; else BUILD_DIR=${1:-$ROOT/build-asan}; fi

SANITIZED_TESTS=(fslam_base_tests fslam_eval_tests fslam_corr_tests)
# The CTest entries whose code starts threads of ours, and the programs that hold them: the clip loader's workers
# and the frame graph's parallel build (TartanAirDatasetTest), the live stream reader (LiveStream: OpenCV's decoder
# threads beside ours), the CPU block cache under concurrent allocation (CpuBlockCacheTest), `fslam train --nproc 2`
# (two Gloo ranks, each with its loader threads, and the supervisor that stops them), and the signal handlers of
# fslam slam and train. Left out for time: TrainingRun and DataParallel (the Gloo ranks inside the test program) did
# not finish within 15 minutes each under ThreadSanitizer.
THREADED_PROGRAMS=(fslam fslam_data_tests fslam_io_tests)
THREADED_ENTRIES='^(TartanAirDatasetTest|LiveStream|CpuBlockCacheTest|cli\.train_nproc|cli\.train_worker_killed|cli\.slam_live_and_signal)$'

start=$(date +%s)
case $MODE in
  default) targets="${SANITIZED_TESTS[*]}" sanitizer=address ;;
  all) targets="" sanitizer=address ;;
  thread) targets="${THREADED_PROGRAMS[*]}" sanitizer=thread ;;
esac
# -O1 as the sanitizers' documentation advises (and half the compile time of -O3). NDEBUG as LibTorch's own build:
# its headers' debug-only assertions read members that only its debug builds have (RecordFunction::inputs_valid_,
# a padding byte in a release LibTorch), so a tree without NDEBUG fails there on garbage (docs/development.md).
FSLAM_TARGETS=$targets bash "$ROOT/scripts/build.sh" "$BUILD_DIR" -DFSLAM_SANITIZE=$sanitizer -DFSLAM_CUDA=OFF \
  -DFSLAM_PYTHON_BINDINGS=OFF -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG"
echo "[sanitize] build took $(( $(date +%s) - start )) s"

# halt_on_error: the first report fails the test that triggered it, with its stack.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$ROOT/tests/fuzz/lsan.supp:print_suppressions=0}
# OpenCV's search for a video backend tries gphoto2, whose USB camera probe (libgphoto2 → libusb) leaks ~45 KB per
# failed open from a plugin it unloads, so no suppression can name it (docs/development.md, "Sanitizers").
export OPENCV_VIDEOIO_PRIORITY_GPHOTO2=${OPENCV_VIDEOIO_PRIORITY_GPHOTO2:-0}
# ThreadSanitizer: the first report fails the test; tsan.supp names what is suppressed and why. OpenMP's teams run
# one thread (OMP_THREAD_LIMIT=1): libgomp is not instrumented, so the ordering its team start and barriers give
# at::parallel_for's chunks is invisible, and every kernel would be reported racing with its own caller; our threads
# (std::thread) are all still there.
if [ "$MODE" = thread ]; then
  export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$ROOT/tests/support/tsan.supp}
  export OMP_THREAD_LIMIT=1
fi
cd "$BUILD_DIR"
# Test programs not built (default set) register a failing `<target>_NOT_BUILT` entry; the script-driven checks
# run the fslam program, which the default set does not build.
skip='_NOT_BUILT$'
[ "$MODE" = default ] && skip="$skip|^(cli|eval_cli|package|python|fuzz)\\."
only=()
[ "$MODE" = thread ] && only=(-R "$THREADED_ENTRIES")
start=$(date +%s)
ctest -j "${FSLAM_JOBS:-$(nproc)}" --output-on-failure --timeout 900 -LE long -E "$skip" "${only[@]}"
echo "[sanitize] tests took $(( $(date +%s) - start )) s"

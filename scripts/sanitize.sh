#!/usr/bin/env bash
# The suite under AddressSanitizer + UndefinedBehaviorSanitizer (FSLAM_SANITIZE=ON, CPU paths only):
#   scripts/sanitize.sh [--all] [BUILD_DIR]     default BUILD_DIR: build-asan
# Without --all it builds and runs the test programs that CI can afford under the sanitizers (SANITIZED_TESTS:
# the torch-free foundation and evaluation layers, whose readers take outside files, and corr, whose CPU kernels do their own index
# arithmetic); --all builds and runs every non-CUDA test program. What is left out by default and why:
# docs/development.md, "Sanitizers". Any sanitizer report fails the run.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ALL=0
if [ "${1:-}" = --all ]; then ALL=1; shift; fi
BUILD_DIR=${1:-$ROOT/build-asan}

SANITIZED_TESTS=(fslam_base_tests fslam_eval_tests fslam_corr_tests)

start=$(date +%s)
targets=""
[ "$ALL" = 0 ] && targets="${SANITIZED_TESTS[*]}"
# -O1 as the sanitizers' documentation advises (and half the compile time of -O3); assertions stay on (no NDEBUG):
# Eigen's index checks too.
FSLAM_TARGETS=$targets bash "$ROOT/scripts/build.sh" "$BUILD_DIR" -DFSLAM_SANITIZE=ON -DFSLAM_CUDA=OFF \
  -DFSLAM_PYTHON_BINDINGS=OFF -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1
echo "[sanitize] build took $(( $(date +%s) - start )) s"

# halt_on_error: the first report fails the test that triggered it, with its stack.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$ROOT/tests/fuzz/lsan.supp:print_suppressions=0}
# OpenCV's search for a video backend tries gphoto2, whose USB camera probe (libgphoto2 → libusb) leaks ~45 KB per
# failed open from a plugin it unloads, so no suppression can name it (docs/development.md, "Sanitizers").
export OPENCV_VIDEOIO_PRIORITY_GPHOTO2=${OPENCV_VIDEOIO_PRIORITY_GPHOTO2:-0}
cd "$BUILD_DIR"
# Test programs not built (default set) register a failing `<target>_NOT_BUILT` entry; the script-driven checks
# run the fslam program, which the default set does not build.
skip='_NOT_BUILT$'
[ "$ALL" = 0 ] && skip="$skip|^(cli|eval_cli|package|python|fuzz)\\."
start=$(date +%s)
ctest -j "${FSLAM_JOBS:-$(nproc)}" --output-on-failure --timeout 900 -LE long -E "$skip"
echo "[sanitize] tests took $(( $(date +%s) - start )) s"

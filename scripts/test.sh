#!/usr/bin/env bash
# Setup, build, then the whole test suite: scripts/test.sh [BUILD_DIR]
# CTest labels: `unit` (default suite), `long` (only when FSLAM_TEST_LONG=1). CUDA tests skip without a device.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD_DIR=${1:-$ROOT/build}

bash "$ROOT/scripts/setup.sh"
bash "$ROOT/scripts/check_format.sh"  # before the build: a formatting slip fails in seconds, not after it
python3 "$ROOT/scripts/check_layers.py" "$ROOT"  # likewise an include across a layer the link lists forbid
start=$(date +%s)
bash "$ROOT/scripts/build.sh" "$BUILD_DIR"
echo "[test] build took $(( $(date +%s) - start )) s"

LABEL_ARGS=(-LE long)
[ "${FSLAM_TEST_LONG:-0}" = 1 ] && LABEL_ARGS=()
cd "$BUILD_DIR"
ctest -j "${FSLAM_JOBS:-$(nproc)}" --output-on-failure --timeout 600 "${LABEL_ARGS[@]}"

#!/usr/bin/env bash
# Configure and build fslam: scripts/build.sh [BUILD_DIR] [extra cmake args...]
# Builds the program first and says when it is ready, then the rest (tests, benchmarks, the Python module).
# FSLAM_TARGETS="a b": build only these targets (FSLAM_TARGETS=fslam: the program alone).
# Finds LibTorch in the virtual environment made by scripts/setup.sh (FSLAM_VENV), or in Debian's libtorch-dev.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD_DIR=${1:-$ROOT/build}
shift || true
FSLAM_VENV=${FSLAM_VENV:-$HOME/.cache/fslam/venv}
JOBS=${FSLAM_JOBS:-$(nproc)}

if [ -z "${Torch_DIR:-}" ] && [ -x "$FSLAM_VENV/bin/python" ]; then
  TORCH_PREFIX=$("$FSLAM_VENV/bin/python" -c 'import torch; print(torch.utils.cmake_prefix_path)')
else
  TORCH_PREFIX=${Torch_DIR:-}
fi

export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/fslam/ccache}
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$ROOT}
export CCACHE_MAXSIZE=${CCACHE_MAXSIZE:-5G}
# ccache must not miss on the PCH: see docs/development.md.
export CCACHE_SLOPPINESS=${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}

if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja ${TORCH_PREFIX:+-DCMAKE_PREFIX_PATH="$TORCH_PREFIX"} \
    -DFSLAM_PYTHON="$FSLAM_VENV/bin/python" "$@"
elif [ $# -gt 0 ]; then
  cmake "$BUILD_DIR" "$@"
fi
start=$(date +%s)
if [ -n "${FSLAM_TARGETS:-}" ]; then
  # shellcheck disable=SC2086 # a list of targets
  cmake --build "$BUILD_DIR" -j "$JOBS" --target $FSLAM_TARGETS
else
  cmake --build "$BUILD_DIR" -j "$JOBS" --target fslam
  echo "[build] fslam is ready after $(( $(date +%s) - start )) s: $BUILD_DIR/csrc/cli/fslam (the tests build next;" \
    "FSLAM_TARGETS=fslam builds the program alone)"
  cmake --build "$BUILD_DIR" -j "$JOBS"
fi
echo "[build] done in $(( $(date +%s) - start )) s"

# `import fslam` in the venv imports the default build's module (python/CMakeLists.txt): a .pth file in its
# site-packages names the package's directory. Other build directories: PYTHONPATH=BUILD_DIR/python (docs/python.md).
BUILD_ABS=$(cd "$BUILD_DIR" && pwd)
if [ "$BUILD_ABS" = "$ROOT/build" ] && [ -f "$BUILD_ABS/python/fslam/__init__.py" ] && [ -x "$FSLAM_VENV/bin/python" ]
then
  SITE=$("$FSLAM_VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
  echo "$BUILD_ABS/python" >"$SITE/fslam-build.pth"
fi

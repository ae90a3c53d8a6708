#!/usr/bin/env bash
# Idempotent install of every dependency of fslam on Debian 12 (apt + pip).
#
# LibTorch comes from PyPI's `torch` wheel, installed into a virtual environment outside the clone
# (FSLAM_VENV, default ~/.cache/fslam/venv) that later runs on the same machine reuse.
# Fallback (documented in docs/development.md): Debian's libtorch-dev 1.13 with FSLAM_TORCH=debian.
set -euo pipefail

FSLAM_VENV=${FSLAM_VENV:-$HOME/.cache/fslam/venv}
FSLAM_TORCH=${FSLAM_TORCH:-pypi}
STAMP_DIR=$(dirname "$FSLAM_VENV")
mkdir -p "$STAMP_DIR"

APT_PACKAGES=(cmake g++ ninja-build ccache pkg-config libeigen3-dev libopencv-core-dev libopencv-imgproc-dev
  libopencv-imgcodecs-dev libopencv-videoio-dev libopencv-video-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev googletest
  libgtest-dev python3-venv python3-dev libgloo-dev clang-format-14)
[ "$FSLAM_TORCH" = debian ] && APT_PACKAGES+=(libtorch-dev)
# Headless Chromium (with its own ANGLE and SwiftShader: software WebGL) for the viewer page's browser test.
APT_PACKAGES+=(chromium)

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] apt: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "[setup] apt: all packages present"
fi

PY=${FSLAM_PYTHON:-python3}
if [ ! -x "$FSLAM_VENV/bin/python" ]; then
  echo "[setup] creating virtual environment $FSLAM_VENV"
  "$PY" -m venv "$FSLAM_VENV"
fi
VPY="$FSLAM_VENV/bin/python"
# Pinned: LibTorch's C++ headers move between releases (2.16 moved ProcessGroupNCCL into c10d::nccl2), so an
# unpinned wheel can break a clean build overnight; numpy and evo are pinned to the versions the suite (evo's
# reference numbers, the .npy tests) was last verified with. FSLAM_{TORCH,NUMPY,EVO}_VERSION override the pins
# (docs/development.md says what to re-verify).
FSLAM_TORCH_VERSION=${FSLAM_TORCH_VERSION:-2.15.0}
FSLAM_NUMPY_VERSION=${FSLAM_NUMPY_VERSION:-2.4.6}
FSLAM_EVO_VERSION=${FSLAM_EVO_VERSION:-1.38.1}
FSLAM_PYTEST_VERSION=${FSLAM_PYTEST_VERSION:-9.2.0}  # runs the Python module's tests (python/tests)
FSLAM_RUFF_VERSION=${FSLAM_RUFF_VERSION:-0.17.5}  # scripts/check_format.sh: formatters of other versions disagree
PIP_PACKAGES=("numpy==$FSLAM_NUMPY_VERSION" "evo==$FSLAM_EVO_VERSION" "pytest==$FSLAM_PYTEST_VERSION"
  "ruff==$FSLAM_RUFF_VERSION")
[ "$FSLAM_TORCH" = pypi ] && PIP_PACKAGES=("torch==$FSLAM_TORCH_VERSION" "${PIP_PACKAGES[@]}")
if ! "$VPY" - "$FSLAM_TORCH" "$FSLAM_TORCH_VERSION" "$FSLAM_NUMPY_VERSION" "$FSLAM_EVO_VERSION" \
    "$FSLAM_PYTEST_VERSION" "$FSLAM_RUFF_VERSION" 2>/dev/null <<'PY'
import subprocess, sys
kind, torch_version, numpy_version, evo_version, pytest_version, ruff_version = sys.argv[1:7]
import numpy, evo, pytest
ok = numpy.__version__ == numpy_version and evo.__version__.lstrip("v") == evo_version
ok = ok and pytest.__version__ == pytest_version
ruff = subprocess.run([sys.executable, "-m", "ruff", "--version"], capture_output=True, text=True).stdout.split()
ok = ok and ruff[-1:] == [ruff_version]
if kind == "pypi":
    import torch
    ok = ok and torch.__version__.split("+")[0] == torch_version
sys.exit(0 if ok else 1)
PY
then
  echo "[setup] pip: installing ${PIP_PACKAGES[*]} (torch is a few GB on a fresh machine)"
  "$VPY" -m pip install -q --upgrade pip
  "$VPY" -m pip install -q "${PIP_PACKAGES[@]}"
else
  echo "[setup] pip: torch $FSLAM_TORCH_VERSION, numpy $FSLAM_NUMPY_VERSION, evo $FSLAM_EVO_VERSION," \
    "pytest $FSLAM_PYTEST_VERSION, ruff $FSLAM_RUFF_VERSION present in $FSLAM_VENV"
fi
# The versions installed, recorded beside the environment (a configured build also prints them: fslam version).
"$VPY" - "$FSLAM_VENV/fslam-toolchain.txt" <<'PY'
import platform, sys
import numpy, evo
lines = [f"python {platform.python_version()}", f"numpy {numpy.__version__}", f"evo {evo.__version__.lstrip('v')}"]
try:
    import torch
    lines.insert(0, f"torch {torch.__version__} (CUDA {torch.version.cuda})")
except ImportError:
    lines.insert(0, "torch none (FSLAM_TORCH=debian)")
open(sys.argv[1], "w").write("\n".join(lines) + "\n")
print("[setup] " + ", ".join(lines) + f" -> {sys.argv[1]}")
PY

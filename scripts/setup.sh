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
  libopencv-imgcodecs-dev libopencv-videoio-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev googletest
  libgtest-dev python3-venv libgloo-dev)
[ "$FSLAM_TORCH" = debian ] && APT_PACKAGES+=(libtorch-dev)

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
# unpinned wheel can break a clean build overnight. FSLAM_TORCH_VERSION overrides the pin (docs/development.md).
FSLAM_TORCH_VERSION=${FSLAM_TORCH_VERSION:-2.15.0}
PIP_PACKAGES=(numpy evo)
[ "$FSLAM_TORCH" = pypi ] && PIP_PACKAGES=("torch==$FSLAM_TORCH_VERSION" "${PIP_PACKAGES[@]}")
if ! "$VPY" - "$FSLAM_TORCH" "$FSLAM_TORCH_VERSION" 2>/dev/null <<'PY'
import importlib, sys
kind, version = sys.argv[1], sys.argv[2]
for name in ("numpy", "evo"):
    importlib.import_module(name)
if kind == "pypi":
    import torch
    sys.exit(0 if torch.__version__.split("+")[0] == version else 1)
PY
then
  echo "[setup] pip: installing ${PIP_PACKAGES[*]} (torch is a few GB on a fresh machine)"
  "$VPY" -m pip install -q --upgrade pip
  "$VPY" -m pip install -q "${PIP_PACKAGES[@]}"
else
  echo "[setup] pip: torch $FSLAM_TORCH_VERSION, numpy, evo present in $FSLAM_VENV"
fi
"$VPY" - <<'PY'
import torch, numpy
print(f"[setup] torch {torch.__version__} (CUDA {torch.version.cuda}), numpy {numpy.__version__}")
PY

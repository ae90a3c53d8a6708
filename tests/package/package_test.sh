#!/usr/bin/env bash
# package_test.sh BUILD_DIR SOURCE_DIR: install the build into a temporary prefix, build examples/ against it, run
# both examples (the ATE of a shared trajectory pair against evo's reference numbers; SLAM with the oracle on a
# generated sequence, the installed `fslam synth` making it).
set -euo pipefail
BUILD=$1
SOURCE=$2
SHARED=${FSLAM_SHARED_DIR:-$SOURCE/../shared}
# Outside the source tree, at a name fixed per build directory (not a fresh temporary one), so that ccache
# recognises the examples' compile lines on the next run.
TMP=${TMPDIR:-/tmp}/fslam_package_$(printf '%s' "$(cd "$BUILD" && pwd)" | md5sum | cut -c1-12)
rm -rf "$TMP"
mkdir -p "$TMP"
trap 'rm -rf "$TMP"' EXIT
export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/fslam/ccache}

cmake --install "$BUILD" --prefix "$TMP/prefix" >"$TMP/install.log" || { cat "$TMP/install.log"; exit 1; }
for f in bin/fslam lib/cmake/fslam/fslamConfig.cmake include/fslam/slam/slam_run.h share/fslam/configs/slam/tum.yaml \
         share/fslam/tools/convert_foundationstereo.py; do
  [ -e "$TMP/prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
cmp -s "$SOURCE/models/synth_cpu/model.fslam" "$TMP/prefix/share/fslam/models/synth_cpu/model.fslam" ||
  { echo "the shipped model is not installed as share/fslam/models/synth_cpu/model.fslam"; exit 1; }
"$TMP/prefix/bin/fslam" version | grep -q "^fslam " || { echo "the installed fslam does not run"; exit 1; }

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$SOURCE/examples" -B "$TMP/examples" -G Ninja -DCMAKE_PREFIX_PATH="$TMP/prefix" "${launcher[@]}" \
  >"$TMP/configure.log" 2>&1 || { cat "$TMP/configure.log"; exit 1; }
cmake --build "$TMP/examples" -j 2 >"$TMP/build.log" 2>&1 || { tail -50 "$TMP/build.log"; exit 1; }

# evaluate_pair: ../shared/data/README.md's evo numbers for the fr1/xyz ORB keyframes (32 pairs).
pairs=$SHARED/data/trajectories
if [ -d "$pairs" ]; then
  out=$("$TMP/examples/evaluate_pair" "$pairs/freiburg1_xyz-groundtruth.txt" "$pairs/freiburg1_xyz-ORB_kf_mono.txt")
  grep -q "^pairs 32$" <<<"$out" && grep -q "^rmse 0.009754581" <<<"$out" || { echo "sim3: $out"; exit 1; }
  out=$("$TMP/examples/evaluate_pair" "$pairs/freiburg1_xyz-groundtruth.txt" "$pairs/freiburg1_xyz-ORB_kf_mono.txt" se3)
  grep -q "^rmse 0.02430163" <<<"$out" || { echo "se3: $out"; exit 1; }
else
  echo "skipping evaluate_pair's reference check: no $pairs"
fi
if "$TMP/examples/evaluate_pair" "$TMP/missing.txt" "$TMP/missing.txt" 2>"$TMP/err.txt"; then
  echo "a missing file passed"; exit 1
fi
grep -q "missing.txt" "$TMP/err.txt" || { cat "$TMP/err.txt"; exit 1; }

# slam_sequence with the oracle on a small generated sequence: every frame posed, a small ATE.
"$TMP/prefix/bin/fslam" synth --output "$TMP/data" --scenes 1 --frames 40 --width 128 --height 96 --seed 5 >/dev/null
sequence=$(dirname "$(find "$TMP/data" -name pose_left.txt | head -n 1)")
out=$("$TMP/examples/slam_sequence" "$sequence" "$TMP/run")
grep -q "^frames 40$" <<<"$out" || { echo "slam_sequence: $out"; exit 1; }
[ "$(grep -vc '^#' "$TMP/run/trajectory.txt")" -eq 40 ] || { echo "trajectory.txt lacks frames"; exit 1; }
ate=$(sed -n 's/^ate_rmse //p' <<<"$out")
awk -v a="$ate" 'BEGIN { exit !(a != "" && a < 0.01) }' || { echo "slam_sequence ATE '$ate' m: $out"; exit 1; }
echo "ok: installed, examples built; slam_sequence ATE $ate m over 40 frames"

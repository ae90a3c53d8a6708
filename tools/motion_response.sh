#!/usr/bin/env bash
# The motion filter's response to the motion (docs/training.md, "The motion filter's first update"): a minute's check
# of a model before any SLAM run. On frames 1–7 of held-out `fslam synth` seed 41 and on 20 copies of its first
# frame, every frame is measured against frame 0 (`slam.motion_thresh=100`: no keyframe after it) and the motion
# column of tracking.csv — one update at the identity, mean grid flow — is printed for the model and for the oracle
# (the true mean grid flow). A model that reads the correlation follows the oracle's row and reads ~0 on the copies.
#
#   tools/motion_response.sh MODEL [OUT_DIR]       default OUT_DIR /tmp/fslam_motion_response
#
# Environment: FSLAM_BIN (default build/csrc/cli/fslam), CONFIG (default configs/slam/synth_cpu.yaml), WIDTH x
# HEIGHT (the rendered size, default 128x96).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
FSLAM=${FSLAM_BIN:-$ROOT/build/csrc/cli/fslam}
CONFIG=${CONFIG:-$ROOT/configs/slam/synth_cpu.yaml}
WIDTH=${WIDTH:-128}
HEIGHT=${HEIGHT:-96}
[ $# -ge 1 ] || { sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
MODEL=$1
OUT=${2:-/tmp/fslam_motion_response}
[ -x "$FSLAM" ] || { echo "motion_response.sh: $FSLAM not found: build first or set FSLAM_BIN" >&2; exit 1; }
[ -f "$MODEL" ] || { echo "motion_response.sh: model '$MODEL' does not exist" >&2; exit 1; }
mkdir -p "$OUT"

moving=$OUT/seed41_${WIDTH}x$HEIGHT/synth_000/Easy/P000
if [ ! -f "$moving/pose_left.txt" ]; then
  rm -rf "$OUT/seed41_${WIDTH}x$HEIGHT"
  "$FSLAM" synth --output "$OUT/seed41_${WIDTH}x$HEIGHT" --scenes 1 --frames 100 --width "$WIDTH" --height "$HEIGHT" \
    --seed 41 >"$OUT/synth.log"
fi
still=$OUT/still_${WIDTH}x$HEIGHT/synth_000/Easy/P000
if [ ! -f "$still/pose_left.txt" ]; then
  mkdir -p "$still/image_left" "$still/depth_left"
  for k in $(seq 0 19); do
    name=$(printf %06d "$k")
    cp "$moving/image_left/000000_left.png" "$still/image_left/${name}_left.png"
    cp "$moving/depth_left/000000_left_depth.npy" "$still/depth_left/${name}_left_depth.npy"
    head -n 1 "$moving/pose_left.txt" >>"$still/pose_left.txt"
  done
fi

# The motion column of frames 1.. of a run's tracking.csv.
motions() { awk -F, 'NR > 2 { printf "%s%.2f", (NR > 3 ? " " : ""), $2 } END { print "" }' "$1/tracking.csv"; }

for sequence in moving still; do
  input=$moving frames=8
  [ $sequence = still ] && input=$still frames=20
  for source in oracle network; do
    flow=(--flow-source "$source")
    [ $source = network ] && flow+=(--weights "$MODEL")
    run=$OUT/${sequence}_$source
    "$FSLAM" slam --config "$CONFIG" --dataset tartanair --input "$input" "${flow[@]}" --output "$run" \
      runtime.threads=1 input.max_frames=$frames slam.motion_thresh=100 >"$run.log" 2>&1 ||
      { echo "motion_response.sh: the $source run on $sequence failed: see $run.log" >&2; exit 1; }
    printf '%-7s %-8s %s\n' "$sequence" "$source" "$(motions "$run")"
  done
done

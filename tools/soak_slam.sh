#!/usr/bin/env bash
# Soak run of `fslam slam` (not a test): renders one long synthetic sequence, runs the oracle SLAM over it and samples
# the process's resident memory while it runs, to show that memory stays bounded over a long input and what happens
# when the keyframe buffer fills (the run stops there, finishes and writes its outputs, exit status 1: docs/slam.md).
#
#   tools/soak_slam.sh [FRAMES] [BUFFER] [OUT_DIR] [key=value ...]   defaults: 5000 frames, slam.buffer 512,
#                                                                     /tmp/fslam_soak; the rest: config overrides
#
# Writes OUT_DIR/rss.csv (seconds, frames tracked, RSS MiB; one sample a second) and prints a summary: RSS after the
# first 100 frames, at the middle and at the end, the peak, and how the run ended.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
FSLAM=${FSLAM:-$ROOT/build/csrc/cli/fslam}
FRAMES=${1:-5000}
BUFFER=${2:-512}
OUT=${3:-/tmp/fslam_soak}
OVERRIDES=("${@:4}")
source "$ROOT/tools/soak_support.sh"
prepare_output "$OUT"

echo "== rendering $FRAMES frames at 128x96"
start=$(date +%s)
"$FSLAM" synth --output "$OUT/data" --scenes 1 --frames "$FRAMES" --width 128 --height 96 --seed 11 >"$OUT/synth.log"
echo "   $(( $(date +%s) - start )) s"
sequence=$(dirname "$(find "$OUT/data" -name pose_left.txt | head -n 1)")

echo "== fslam slam (oracle, slam.buffer $BUFFER), RSS sampled every second"
"$FSLAM" slam --config "$ROOT/configs/slam/demo.yaml" --dataset tartanair --input "$sequence" --flow-source oracle \
  --output "$OUT/run" input.height=96 input.width=128 slam.motion_thresh=0.6 slam.keyframe_thresh=1.0 \
  slam.buffer="$BUFFER" runtime.threads=1 ${OVERRIDES[@]+"${OVERRIDES[@]}"} >"$OUT/slam.log" 2>&1 &
pid=$!
last_frame() { grep -o 'frame [0-9]*/' "$OUT/slam.log" | tail -n 1; }
status=0
sample_rss "$pid" "$OUT/rss.csv" frames last_frame || status=$?

echo "== result (exit status $status)"
grep -E "slam: [0-9]+ frames|keyframe buffer full|error" "$OUT/slam.log" | tail -n 3 || true
awk -F, -v total="$FRAMES" 'NR > 1 {
    n++; f[n] = $2; r[n] = $3; if ($3 > peak) peak = $3
    if (!first && $2 >= 100) first = $3
  }
  END {
    mid = int((n + 1) / 2)
    printf "samples %d; RSS MiB after 100 frames %d, at frame %d %d, at the end (frame %d) %d, peak %d\n",
           n, first, f[mid], r[mid], f[n], r[n], peak
  }' "$OUT/rss.csv"
poses=$(grep -vc '^#' "$OUT/run/trajectory.txt" 2>/dev/null || echo 0)
echo "trajectory.txt: $poses poses; outputs in $OUT/run"

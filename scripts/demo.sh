#!/usr/bin/env bash
# End-to-end demo: render a synthetic sequence with exact ground truth (`fslam synth`), run online SLAM on it
# (`fslam slam`), evaluate the trajectory the way the benchmark tables do (`fslam evaluate`), print the ATE and where
# the outputs are.
#
#   scripts/demo.sh [--network | --weights MODEL | --classical] [--output DIR] [--frames N] [--width W --height H]
#                   [--seed S] [-- key=value ...]
#
# Arguments after `--` are config overrides for `fslam slam` (e.g. slam.motion_thresh=0.6 at a small resolution:
# the thresholds of configs/slam/demo.yaml are in 1/8-grid pixels at 384x512).
#
# With --network the shipped model (models/synth_cpu/model.fslam, trained by `fslam train` on rendered rooms; its
# card is models/synth_cpu/README.md) gives the flow, with configs/slam/synth_cpu_256.yaml at the 192x256 it was
# trained at (rendered at 320x240, 100 frames, unless --width/--height/--frames say otherwise).
# With --weights (a training checkpoint such as the `configs/train/synthetic_small.yaml` run's, or an exported
# model.fslam) the trained network gives the flow; without it the ground-truth oracle does, which exercises the SLAM
# machinery (motion filter, keyframe graph, local and global BA, trajectory filler) on its own. With --classical,
# OpenCV's DIS optical flow does, with configs/slam/classical.yaml (240x320 unless --width/--height say otherwise).
# Environment: FSLAM_BIN (default build/csrc/cli/fslam).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
FSLAM=${FSLAM_BIN:-$ROOT/build/csrc/cli/fslam}
OUTPUT=runs/demo
FRAMES=""
WIDTH=""
HEIGHT=""
SEED=7
WEIGHTS=""
CLASSICAL=0
NETWORK=0
OVERRIDES=()

usage() { sed -n '2,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --network) NETWORK=1; WEIGHTS=$ROOT/models/synth_cpu/model.fslam; shift ;;
    --weights) WEIGHTS=$2; shift 2 ;;
    --classical) CLASSICAL=1; shift ;;
    --output) OUTPUT=$2; shift 2 ;;
    --frames) FRAMES=$2; shift 2 ;;
    --width) WIDTH=$2; shift 2 ;;
    --height) HEIGHT=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --) shift; OVERRIDES=("$@"); break ;;
    -h|--help) usage; exit 0 ;;
    *) echo "demo.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
# Defaults after the arguments, so that the order of the flags does not matter.
if [ "$NETWORK" = 1 ] || [ "$CLASSICAL" = 1 ]; then
  WIDTH=${WIDTH:-320}; HEIGHT=${HEIGHT:-240}
else
  WIDTH=${WIDTH:-512}; HEIGHT=${HEIGHT:-384}
fi
if [ "$NETWORK" = 1 ]; then FRAMES=${FRAMES:-100}; else FRAMES=${FRAMES:-150}; fi
[ -x "$FSLAM" ] || { echo "demo.sh: $FSLAM not found: build first (bash scripts/build.sh) or set FSLAM_BIN" >&2; exit 1; }
[ -z "$WEIGHTS" ] || [ -f "$WEIGHTS" ] || { echo "demo.sh: weights '$WEIGHTS' do not exist" >&2; exit 1; }

DATA=$OUTPUT/data
RESULTS=$OUTPUT/results
echo "== 1/3 fslam synth: one scene, $FRAMES frames at ${WIDTH}x${HEIGHT} -> $DATA"
rm -rf "$DATA" "$RESULTS"
"$FSLAM" synth --output "$DATA" --scenes 1 --frames "$FRAMES" --width "$WIDTH" --height "$HEIGHT" --seed "$SEED"
SEQUENCE_DIR=$(dirname "$(find "$DATA" -name pose_left.txt | head -n 1)")
SEQUENCE=${SEQUENCE_DIR#"$DATA"/}

CONFIG=$ROOT/configs/slam/demo.yaml
# The working size: the rendered one, except for the shipped model, which runs at the size of its config.
INPUT_SIZE=(input.height="$HEIGHT" input.width="$WIDTH")
if [ "$NETWORK" = 1 ]; then
  FLOW=(--flow-source network --weights "$WEIGHTS")
  CONFIG=$ROOT/configs/slam/synth_cpu_256.yaml
  INPUT_SIZE=()
elif [ -n "$WEIGHTS" ]; then
  FLOW=(--flow-source network --weights "$WEIGHTS")
elif [ "$CLASSICAL" = 1 ]; then
  FLOW=(--flow-source classical)
  CONFIG=$ROOT/configs/slam/classical.yaml
else
  FLOW=(--flow-source oracle)
fi
echo "== 2/3 fslam slam (${FLOW[*]}) on $SEQUENCE -> $RESULTS/$SEQUENCE"
"$FSLAM" slam --config "$CONFIG" --dataset tartanair --input "$SEQUENCE_DIR" "${FLOW[@]}" \
  --output "$RESULTS/$SEQUENCE" --plot ${INPUT_SIZE[@]+"${INPUT_SIZE[@]}"} ${OVERRIDES[@]+"${OVERRIDES[@]}"}

echo "== 3/3 fslam evaluate (Sim(3) ATE, as the monocular tables)"
"$FSLAM" evaluate --dataset tartanair --root "$DATA" --results "$RESULTS"
echo "full precision (CSV):"
cat "$RESULTS/ate_tartanair.csv"

echo
echo "outputs: $RESULTS/$SEQUENCE/{trajectory.txt,keyframes.txt,cloud.ply,depth/,stats.json,trajectory.png}"
echo "tables:  $RESULTS/ate_tartanair.md, $RESULTS/ate_tartanair.csv"

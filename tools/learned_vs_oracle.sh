#!/usr/bin/env bash
# The learned-versus-oracle accuracy table of docs/slam.md (not a test): renders held-out `fslam synth` sequences
# (seeds no training config uses: 41, 42, 43 at the default motion and 44 at --step 0.12, 0.12 m per frame), runs
# `fslam slam` on each with the trained network and with the ground-truth oracle, and prints one Markdown row per
# run: frames posed, path length, Sim(3) ATE rmse (and as a percentage of the path), keyframes, FPS, peak RSS.
#
#   tools/learned_vs_oracle.sh MODEL [OUT_DIR] [-- key=value ...]   defaults: OUT_DIR /tmp/fslam_learned_vs_oracle
#
# MODEL is an exported model (fslam export) or a training checkpoint. The runs use CONFIG (default
# configs/slam/synth_cpu.yaml: the working resolution the model was trained at, 96x128) with one thread; the
# overrides after `--` go to every run. Environment: FSLAM_BIN (default build/csrc/cli/fslam), FRAMES (default 200),
# SEEDS (default "41 42 43 44f": an f marks a fast sequence), CONFIG, WIDTH x HEIGHT (the rendered size, default
# 128x96; the SLAM config's input size decides the working one), SOURCES (default "network oracle"; add classical
# for the DIS flow source under the same config).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
FSLAM=${FSLAM_BIN:-$ROOT/build/csrc/cli/fslam}
FRAMES=${FRAMES:-200}
CONFIG=${CONFIG:-$ROOT/configs/slam/synth_cpu.yaml}
WIDTH=${WIDTH:-128}
HEIGHT=${HEIGHT:-96}
SEEDS=${SEEDS:-"41 42 43 44f"}
SOURCES=${SOURCES:-"network oracle"}
[ $# -ge 1 ] || { sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
MODEL=$1; shift
OUT=/tmp/fslam_learned_vs_oracle
if [ $# -ge 1 ] && [ "$1" != "--" ]; then OUT=$1; shift; fi
[ $# -ge 1 ] && [ "$1" = "--" ] && shift
OVERRIDES=("$@")
[ -x "$FSLAM" ] || { echo "learned_vs_oracle.sh: $FSLAM not found: build first or set FSLAM_BIN" >&2; exit 1; }
[ -f "$MODEL" ] || { echo "learned_vs_oracle.sh: model '$MODEL' does not exist" >&2; exit 1; }
mkdir -p "$OUT"

# Length of a TartanAir pose_left.txt path (tx ty tz per line): the sum of the distances between consecutive frames.
path_length() {
  awk 'NR > 1 { d += sqrt(($1 - x) ^ 2 + ($2 - y) ^ 2 + ($3 - z) ^ 2) } { x = $1; y = $2; z = $3 } END { printf "%.2f", d }' "$1"
}

echo "| sequence | flow source | frames | path | Sim(3) ATE rmse (% of path) | keyframes (removed) | FPS | peak RSS |"
echo "|---|---|---|---|---|---|---|---|"
for entry in $SEEDS; do
  seed=${entry%f}
  step=0.04
  label="\`fslam synth\` seed $seed"
  if [ "$entry" != "$seed" ]; then step=0.12; label="$label, \`--step 0.12\`"; fi
  data=$OUT/data_$entry
  rm -rf "$data"
  "$FSLAM" synth --output "$data" --scenes 1 --frames "$FRAMES" --width "$WIDTH" --height "$HEIGHT" --seed "$seed" \
    --step "$step" >"$OUT/synth_$entry.log"
  sequence=$(dirname "$(find "$data" -name pose_left.txt | head -n 1)")
  path=$(path_length "$sequence/pose_left.txt")
  for source in $SOURCES; do
    run=$OUT/${source}_$entry
    flow=(--flow-source "$source")
    [ "$source" = network ] && flow+=(--weights "$MODEL")
    if ! "$FSLAM" slam --config "$CONFIG" --dataset tartanair --input "$sequence" \
        "${flow[@]}" --output "$run" --plot runtime.threads=1 ${OVERRIDES[@]+"${OVERRIDES[@]}"} >"$run.log" 2>&1; then
      echo "| $label | $source | failed: see $run.log |||||"
      continue
    fi
    summary=$(grep -o 'slam: [0-9]* frames, [0-9]* keyframes ([0-9]* removed), [0-9.]* FPS' "$run.log")
    read -r frames keyframes removed fps <<<"$(sed -E 's/slam: ([0-9]+) frames, ([0-9]+) keyframes \(([0-9]+) removed\), ([0-9.]+) FPS/\1 \2 \3 \4/' <<<"$summary")"
    ate=$(grep -o 'ATE rmse [0-9.e+-]* m' "$run.log" | awk '{print $3}')
    rss=$(grep -o 'peak RSS [0-9]* MiB' "$run.log" | awk '{print $3}')
    percent=$(awk -v a="$ate" -v p="$path" 'BEGIN { printf "%.3g", 100 * a / p }')
    echo "| $label | $source | $frames | $path m | $(printf '%.3g' "$ate") m ($percent %) | $keyframes ($removed) | $fps | $rss MiB |"
  done
done

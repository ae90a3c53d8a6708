#!/usr/bin/env bash
# The classical flow source's accuracy table of docs/slam.md (not a test): renders the eleven sequences of the table
# once (`fslam synth`, seeds no test uses), runs `fslam slam --flow-source classical` on each with one thread,
# JOBS runs at a time, and prints one Markdown row per sequence (Sim(3) ATE rmse as a percentage of the path,
# keyframes, FPS, peak RSS), then the mean percentage and how many rows are within 2 %.
#
#   tools/classical_table.sh [OUT_DIR] [-- key=value ...]   default OUT_DIR /tmp/fslam_classical_table
#
# The overrides after `--` go to every run (e.g. `classical.robust=true`). Rendered data is kept in OUT_DIR/data and
# reused; the runs go to OUT_DIR/runs (replaced). Environment: FSLAM_BIN (default build/csrc/cli/fslam), JOBS
# (default 2), ROWS (default all: "41 42 43 44 44f 48f 49f 50f tum45 euroc46 euroc47s"; an f marks --step 0.12,
# euroc47s is --step 0.02).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
FSLAM=${FSLAM_BIN:-$ROOT/build/csrc/cli/fslam}
JOBS=${JOBS:-2}
ROWS=${ROWS:-"41 42 43 44 44f 48f 49f 50f tum45 euroc46 euroc47s"}
OUT=/tmp/fslam_classical_table
if [ $# -ge 1 ] && [ "$1" != "--" ]; then OUT=$1; shift; fi
[ $# -ge 1 ] && [ "$1" = "--" ] && shift
OVERRIDES=("$@")
[ -x "$FSLAM" ] || { echo "classical_table.sh: $FSLAM not found: build first or set FSLAM_BIN" >&2; exit 1; }
mkdir -p "$OUT/data"
rm -rf "$OUT/runs"
mkdir -p "$OUT/runs"

# Per row: the rendering's options, then the SLAM run's dataset reader and config.
row_setup() {
  local row=$1 seed=${1//[!0-9]/}
  case $row in
    tum*) synth=(--layout tum --frames 400 --seed "$seed"); dataset=tum; config=tum.yaml ;;
    euroc*s) synth=(--layout euroc --frames 400 --seed "$seed" --step 0.02); dataset=euroc; config=euroc.yaml ;;
    euroc*) synth=(--layout euroc --frames 400 --seed "$seed"); dataset=euroc; config=euroc.yaml ;;
    *f) synth=(--frames 200 --width 320 --height 240 --seed "$seed" --step 0.12); dataset=tartanair; config=classical.yaml ;;
    *) synth=(--frames 200 --width 320 --height 240 --seed "$seed"); dataset=tartanair; config=classical.yaml ;;
  esac
}

# The ground-truth path length (m) of a rendered sequence: the sum of the distances between consecutive positions.
path_length() {
  local dir=$1 file
  if file=$(find "$dir" -name pose_left.txt | head -n 1) && [ -n "$file" ]; then
    awk 'NR > 1 { d += sqrt(($1 - x) ^ 2 + ($2 - y) ^ 2 + ($3 - z) ^ 2) } { x = $1; y = $2; z = $3 } END { printf "%.2f", d }' "$file"
  elif file=$(find "$dir" -name groundtruth.txt | head -n 1) && [ -n "$file" ]; then
    awk '!/^#/ { if (n++) d += sqrt(($2 - x) ^ 2 + ($3 - y) ^ 2 + ($4 - z) ^ 2); x = $2; y = $3; z = $4 } END { printf "%.2f", d }' "$file"
  else
    file=$(find "$dir" -path '*state_groundtruth_estimate0/data.csv' | head -n 1)
    awk -F, '!/^#/ { if (n++) d += sqrt(($2 - x) ^ 2 + ($3 - y) ^ 2 + ($4 - z) ^ 2); x = $2; y = $3; z = $4 } END { printf "%.2f", d }' "$file"
  fi
}

run_row() {
  local row=$1 data=$OUT/data/$1 run=$OUT/runs/$1 input
  row_setup "$row"
  if [ ! -f "$data/complete" ]; then
    rm -rf "$data"
    "$FSLAM" synth --output "$data" --scenes 1 "${synth[@]}" >"$OUT/runs/synth_$row.log" 2>&1
    touch "$data/complete"
  fi
  case $dataset in
    tartanair) input=$(dirname "$(find "$data" -name pose_left.txt | head -n 1)") ;;
    *) input=$(find "$data" -mindepth 1 -maxdepth 1 -type d | head -n 1) ;;
  esac
  "$FSLAM" slam --config "$ROOT/configs/slam/$config" --dataset "$dataset" --input "$input" --flow-source classical \
    --output "$run" --plot runtime.threads=1 ${OVERRIDES[@]+"${OVERRIDES[@]}"} >"$run.log" 2>&1 || true
  path_length "$data" >"$run.path"
}

# The overrides reach the parallel runs as one line each of OVERRIDE_LINES.
OVERRIDE_LINES=$(printf '%s\n' ${OVERRIDES[@]+"${OVERRIDES[@]}"})
export -f row_setup path_length run_row
export FSLAM OUT ROOT OVERRIDE_LINES
printf '%s\n' $ROWS | xargs -P "$JOBS" -I{} bash -c 'mapfile -t OVERRIDES < <(printf "%s" "$OVERRIDE_LINES" | sed "/^$/d"); run_row {}'

echo "| sequence | frames | path | Sim(3) ATE rmse (% of path) | keyframes (removed) | FPS | peak RSS |"
echo "|---|---|---|---|---|---|---|"
for row in $ROWS; do
  run=$OUT/runs/$row
  path=$(cat "$run.path")
  summary=$(grep -o 'slam: [0-9]* frames, [0-9]* keyframes ([0-9]* removed), [0-9.]* FPS' "$run.log" || true)
  ate=$(grep -o 'ATE rmse [0-9.e+-]* m' "$run.log" | awk '{print $3}' || true)
  if [ -z "$summary" ] || [ -z "$ate" ]; then
    echo "| $row | failed: see $run.log ||||||"
    continue
  fi
  read -r frames keyframes removed fps <<<"$(sed -E 's/slam: ([0-9]+) frames, ([0-9]+) keyframes \(([0-9]+) removed\), ([0-9.]+) FPS/\1 \2 \3 \4/' <<<"$summary")"
  rss=$(grep -o 'peak RSS [0-9]* MiB' "$run.log" | awk '{print $3}')
  percent=$(awk -v a="$ate" -v p="$path" 'BEGIN { printf "%.2f", 100 * a / p }')
  echo "$percent" >>"$OUT/runs/percentages"
  echo "| $row | $frames | $path m | $(printf '%.3g' "$ate") m ($percent %) | $keyframes ($removed) | $fps | $rss MiB |"
done
awk '{ s += $1; n++; if ($1 <= 2) k++ } END { if (n) printf "\nmean %.2f %% of the path over %d rows; %d within 2 %%\n", s / n, n, k }' \
  "$OUT/runs/percentages"

#!/usr/bin/env bash
# Soak run of `fslam train` (not a test): trains configs/train/synth_demo.yaml's settings for STEPS steps on freshly
# rendered synthetic data and samples the process's resident memory while it runs, to show that memory does not
# grow once the first steps have warmed the caches up (a leak of a tensor per step would add MiBs every step).
#
#   tools/soak_train.sh [STEPS] [OUT_DIR] [key=value ...]   defaults: 1000 steps, /tmp/fslam_soak_train; the rest:
#                                                           config overrides (e.g. runtime.cpu_cache_mb=0)
#
# Writes OUT_DIR/rss.csv (seconds, steps done, RSS MiB; one sample a second) and prints RSS every 50 steps, then a
# summary: RSS at step 50 (after warm-up), at the middle and at the end, the peak, and the slope after warm-up.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
FSLAM=${FSLAM:-$ROOT/build/csrc/cli/fslam}
STEPS=${1:-1000}
OUT=${2:-/tmp/fslam_soak_train}
OVERRIDES=("${@:3}")
source "$ROOT/tools/soak_support.sh"
prepare_output "$OUT"

echo "== rendering the synth_demo data (2 scenes x 60 frames at 320x240)"
"$FSLAM" synth --output "$OUT/data" --scenes 2 --frames 60 --width 320 --height 240 >"$OUT/synth.log"

echo "== fslam train (synth_demo settings, $STEPS steps), RSS sampled every second"
"$FSLAM" train --config "$ROOT/configs/train/synth_demo.yaml" train.data_root="$OUT/data" train.output="$OUT/run" \
  train.steps="$STEPS" train.checkpoint_every=100 train.log_every=1 ${OVERRIDES[@]+"${OVERRIDES[@]}"} \
  >"$OUT/train.log" 2>&1 &
pid=$!
last_step() { tail -n 1 "$OUT/run/log.csv" | cut -d, -f1; }
t0=$(date +%s)
status=0
sample_rss "$pid" "$OUT/rss.csv" steps last_step || status=$?

echo "== result (exit status $status, $(( $(date +%s) - t0 )) s)"
tail -n 2 "$OUT/train.log" || true
# The first sample at or after every 50th step; the slope is a least-squares fit of RSS over the steps after 50.
awk -F, 'NR > 1 {
    n++; s[n] = $2; r[n] = $3; if ($3 > peak) peak = $3
    if ($2 >= next_report && $2 > 0) { printf "step %5d  RSS %5d MiB\n", $2, $3; next_report = (int($2 / 50) + 1) * 50 }
    if ($2 >= 50) { m++; sx += $2; sy += $3; sxx += $2 * $2; sxy += $2 * $3; if (!warm) warm = $3 }
  }
  BEGIN { next_report = 50 }
  END {
    mid = int((n + 1) / 2)
    slope = (m > 1 && m * sxx - sx * sx > 0) ? (m * sxy - sx * sy) / (m * sxx - sx * sx) : 0
    printf "samples %d; RSS MiB at step 50 %d, at step %d %d, at the end (step %d) %d, peak %d; " \
           "slope after step 50 %.3f MiB per 100 steps\n", n, warm, s[mid], r[mid], s[n], r[n], peak, 100 * slope
  }' "$OUT/rss.csv"
exit "$status"

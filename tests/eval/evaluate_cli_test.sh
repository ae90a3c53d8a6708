#!/usr/bin/env bash
# End-to-end checks of `fslam evaluate-traj` and `fslam evaluate`: evaluate_cli_test.sh FSLAM DATA_DIR CASE
set -uo pipefail
FSLAM=$1
DATA=$2/trajectories
if [ -n "${FSLAM_SHARED_DIR:-}" ]; then DATA=$FSLAM_SHARED_DIR/data/trajectories; fi
CASE=$3
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; echo "--- output:"; cat "$TMP/out" 2>/dev/null; exit 1; }
expect() { grep -qF -- "$1" "$TMP/out" || fail "missing '$1'"; }

case $CASE in
  traj_sim3)
    "$FSLAM" evaluate-traj "$DATA/freiburg1_xyz-groundtruth.txt" "$DATA/freiburg1_xyz-ORB_kf_mono.txt" >"$TMP/out" 2>&1 \
      || fail "exit status $?"
    expect "pairs 32"; expect "scale 1.10562236"; expect "rmse 0.00975458"; expect "std 0.0052540"
    expect "median 0.0079090"; expect "sse "
    ;;
  traj_se3_tum_rule)
    "$FSLAM" evaluate-traj "$DATA/fr2_desk_groundtruth.txt" "$DATA/fr2_desk_ORB.txt" --align se3 --assoc tum \
      >"$TMP/out" 2>&1 || fail "exit status $?"
    expect "pairs 2223"; expect "alignment se3"
    grep -q "^scale" "$TMP/out" && fail "no scale line expected for se3"
    ;;
  traj_euroc_kitti)
    "$FSLAM" evaluate-traj "$DATA/V102_groundtruth.csv" "$DATA/V102.txt" >"$TMP/out" 2>&1 || fail "euroc $?"
    expect "pairs 798"; expect "rmse 0.083841388"
    "$FSLAM" evaluate-traj "$DATA/KITTI_00_gt.txt" "$DATA/KITTI_00_ORB.txt" --align se3 >"$TMP/out" 2>&1 || fail "kitti $?"
    expect "pairs 4541"; expect "rmse 1.30344971"; expect "association index"
    ;;
  traj_json_plot_rpe)
    "$FSLAM" evaluate-traj "$DATA/freiburg1_xyz-groundtruth.txt" "$DATA/freiburg1_xyz-rgbdslam.txt" --json \
      --plot "$TMP/ate.png" >"$TMP/out" 2>&1 || fail "exit status $?"
    expect '"pairs": 785'; expect '"rmse": 0.0133893849'
    [ "$(head -c 4 "$TMP/ate.png" | od -An -tx1 | tr -d ' ')" = "89504e47" ] || fail "no PNG written"
    "$FSLAM" evaluate-traj "$DATA/freiburg1_xyz-groundtruth.txt" "$DATA/freiburg1_xyz-rgbdslam.txt" \
      --rpe-delta 1 >"$TMP/out" 2>&1 || fail "rpe exit status $?"
    expect "rpe_trans_rmse "; expect "rpe_rot_deg_max "
    ;;
  traj_errors)
    "$FSLAM" evaluate-traj "$DATA/nope.txt" "$DATA/V102.txt" >"$TMP/out" 2>&1 && fail "missing file accepted"
    expect "nope.txt"
    "$FSLAM" evaluate-traj "$DATA/V102.txt" "$DATA/V102.txt" --align affine >"$TMP/out" 2>&1 && fail "bad align accepted"
    expect "affine"
    printf '1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n' >"$TMP/bad.txt"
    "$FSLAM" evaluate-traj "$TMP/bad.txt" "$DATA/V102.txt" --format tum >"$TMP/out" 2>&1 && fail "bad file accepted"
    expect "bad.txt:2:"
    "$FSLAM" evaluate-traj "$DATA/freiburg1_xyz-groundtruth.txt" "$DATA/V102.txt" >"$TMP/out" 2>&1 \
      && fail "disjoint stamps accepted"
    expect "no matching time stamps"
    ;;
  dataset_tum)
    mkdir -p "$TMP/root/rgbd_dataset_freiburg1_xyz" "$TMP/results"
    cp "$DATA/freiburg1_xyz-groundtruth.txt" "$TMP/root/rgbd_dataset_freiburg1_xyz/groundtruth.txt"
    cp "$DATA/freiburg1_xyz-ORB_kf_mono.txt" "$TMP/results/xyz.txt"
    "$FSLAM" evaluate --dataset tum --root "$TMP/root" --results "$TMP/results" >"$TMP/out" 2>&1 \
      || fail "exit status $?"
    expect "| xyz | 32 | 0.010 | 1.106 |"; expect "| desk | - | - | - |"; expect "| avg (1/9) |"
    grep -q "^xyz,32,0.00975458" "$TMP/results/ate_tum.csv" || fail "csv row"
    [ -s "$TMP/results/ate_tum.md" ] || fail "no markdown table written"
    ;;
  benchmark_protocols)
    # configs/slam/{tum,euroc}.yaml on sequences in the benchmarks' own layouts (fslam synth --layout) with the exact
    # oracle flow: TUM tracked and evaluated at [::2] (test_tum.py); EuRoC tracked at [::2], every frame filled and
    # evaluated (test_euroc.py), its ground truth in the body frame by default and in cam0 with --gt-frame cam0.
    configs=$(cd "$(dirname "$0")/../../configs/slam" && pwd)
    "$FSLAM" synth --output "$TMP/tum" --layout tum --frames 32 --seed 7 --step 0.03 >"$TMP/out" 2>&1 \
      || fail "synth tum: exit status $?"
    "$FSLAM" slam --config "$configs/tum.yaml" --dataset tum --input "$TMP/tum/rgbd_dataset_freiburg1_360" \
      --flow-source oracle --output "$TMP/results_tum/360" >"$TMP/out" 2>&1 || fail "slam tum: exit status $?"
    expect "(16 frames, 320x240)"
    "$FSLAM" evaluate --dataset tum --root "$TMP/tum" --results "$TMP/results_tum" --sequences 360 >"$TMP/out" 2>&1 \
      || fail "evaluate tum: exit status $?"
    awk -F, '$1 == "360" { found = 1; if ($2 != 16 || $3 >= 1e-5) exit 1 } END { exit !found }' \
      "$TMP/results_tum/ate_tum.csv" || fail "tum: expected 16 pairs and an ATE below 1e-5 m: $(cat "$TMP/results_tum/ate_tum.csv")"
    "$FSLAM" synth --output "$TMP/euroc" --layout euroc --frames 32 --seed 7 --step 0.03 --width 752 --height 480 \
      >"$TMP/out" 2>&1 || fail "synth euroc: exit status $?"
    # No depth in EuRoC: the oracle's constant depth makes the flow of the true poses with that depth (exact again).
    "$FSLAM" slam --config "$configs/euroc.yaml" --dataset euroc --input "$TMP/euroc/MH_01_easy" --flow-source oracle \
      --output "$TMP/results_euroc/MH01" oracle.fallback_depth=2.0 >"$TMP/out" 2>&1 || fail "slam euroc: exit status $?"
    expect "(32 frames, 512x320)"
    [ "$(grep -vc '^#' "$TMP/results_euroc/MH01/trajectory.txt")" = 32 ] || fail "euroc: not every frame posed"
    for frame in body cam0; do
      "$FSLAM" evaluate --dataset euroc --root "$TMP/euroc" --results "$TMP/results_euroc" --sequences MH01 \
        --gt-frame $frame >"$TMP/out" 2>&1 || fail "evaluate euroc --gt-frame $frame: exit status $?"
      cp "$TMP/results_euroc/ate_euroc.csv" "$TMP/ate_$frame.csv"
    done
    # cam0: exact; body: off by the rotating lever arm of T_BS (6.6 cm), which no Sim(3) alignment removes.
    awk -F, '$1 == "MH01" { found = 1; if ($2 != 32 || $3 >= 1e-5) exit 1 } END { exit !found }' "$TMP/ate_cam0.csv" \
      || fail "euroc cam0: expected 32 pairs and an ATE below 1e-5 m: $(cat "$TMP/ate_cam0.csv")"
    awk -F, '$1 == "MH01" { found = 1; if ($2 != 32 || $3 <= 1e-3) exit 1 } END { exit !found }' "$TMP/ate_body.csv" \
      || fail "euroc body: expected 32 pairs and the lever arm's ATE above 1 mm: $(cat "$TMP/ate_body.csv")"
    ;;
  dataset_keyframes_map)
    # The results layout of a SLAM run: <sequence>/keyframes.txt, cloud.ply, stats.json; no alignment so that the
    # cloud stays where it is written: 0.1 m above the reference grid.
    grid() {  # grid FILE Z: a 3x3 grid of points, spacing 0.2 m, at height Z
      { printf 'ply\nformat ascii 1.0\nelement vertex 9\nproperty float x\nproperty float y\nproperty float z\nend_header\n'
        for i in 0 1 2; do for j in 0 1 2; do echo "0.$((2 * i)) 0.$((2 * j)) $2"; done; done; } >"$1"
    }
    mkdir -p "$TMP/root/rgbd_dataset_freiburg1_xyz" "$TMP/results/xyz"
    cp "$DATA/freiburg1_xyz-groundtruth.txt" "$TMP/root/rgbd_dataset_freiburg1_xyz/groundtruth.txt"
    grid "$TMP/root/rgbd_dataset_freiburg1_xyz/gt_cloud.ply" 0
    cp "$DATA/freiburg1_xyz-ORB_kf_mono.txt" "$TMP/results/xyz/keyframes.txt"
    grid "$TMP/results/xyz/cloud.ply" 0.1
    printf '{"frames": 798, "keyframes": 32, "fps": 18.5}\n' >"$TMP/results/xyz/stats.json"
    "$FSLAM" evaluate --dataset tum --root "$TMP/root" --results "$TMP/results" --sequences xyz >"$TMP/out" 2>&1 \
      || fail "exit status $?"
    expect "| xyz | - | - | - | - | - | - | 18.5 |"; expect "- xyz: no trajectory.txt for xyz"
    "$FSLAM" evaluate --dataset tum --root "$TMP/root" --results "$TMP/results" --sequences xyz --keyframes \
      --align none >"$TMP/out" 2>&1 || fail "exit status $?"
    expect "keyframes only"; expect "| sequence | pairs | ATE RMSE [m] | scale | Acc. | Comp. | Cf. | FPS |"
    expect "| xyz | 32 | 2.025 | 1.000 | 0.100 | 0.100 | 0.100 | 18.5 |"; expect "| avg (1/1) |"
    grep -q "^xyz,32,.*,ok,0.1" "$TMP/results/ate_tum_keyframes.csv" || fail "csv row"
    grep -q ",798,32,18.5$" "$TMP/results/ate_tum_keyframes.csv" || fail "csv stats columns"
    ;;
  map)
    ply() {  # ply FILE Z: a 3x3 grid of points, spacing 0.2 m, at height Z
      { printf 'ply\nformat ascii 1.0\nelement vertex 9\nproperty float x\nproperty float y\nproperty float z\nend_header\n'
        for i in 0 1 2; do for j in 0 1 2; do echo "0.$((2 * i)) 0.$((2 * j)) $2"; done; done; } >"$1"
    }
    ply "$TMP/est.ply" 0.1; ply "$TMP/gt.ply" 0; ply "$TMP/far.ply" 0.9
    "$FSLAM" evaluate-map "$TMP/est.ply" "$TMP/gt.ply" >"$TMP/out" 2>&1 || fail "exit status $?"
    expect "accuracy 0.1"; expect "completion 0.1"; expect "chamfer 0.1"
    "$FSLAM" evaluate-map "$TMP/far.ply" "$TMP/gt.ply" --json >"$TMP/out" 2>&1 || fail "json exit status $?"
    expect '"accuracy": 0.5,'
    "$FSLAM" evaluate-map "$TMP/est.ply" "$TMP/gt.ply" --traj-ref "$DATA/V102.txt" >"$TMP/out" 2>&1 \
      && fail "one trajectory accepted"
    expect "--traj-est"
    ;;
  *) echo "unknown case $CASE"; exit 2 ;;
esac
echo "ok $CASE"

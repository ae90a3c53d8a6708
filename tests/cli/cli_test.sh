#!/usr/bin/env bash
# Command-line behaviour of `fslam` that users rely on: exit codes and error messages that name the problem.
# Usage: cli_test.sh FSLAM_BINARY CASE
set -u
FSLAM=$1
CASE=$2
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# expect_failure "needle" cmd...: the command must exit nonzero and print the needle.
expect_failure() {
  local needle=$1
  shift
  local out
  out=$("$@" 2>&1)
  local rc=$?
  if [ $rc -eq 0 ]; then echo "expected a nonzero exit from: $*"; echo "$out"; exit 1; fi
  if ! grep -qF -- "$needle" <<<"$out"; then echo "expected '$needle' in the output of: $*"; echo "$out"; exit 1; fi
  echo "ok: $* -> exit $rc, names '$needle'"
}

case "$CASE" in
  help)
    "$FSLAM" --help | grep -q "Subcommands:" || exit 1
    ;;
  unknown_subcommand)
    # A mistyped subcommand fails and is named, with or without --help (CLI11 printed the root help, exit 0).
    expect_failure "unknown subcommand 'no-such-command'" "$FSLAM" no-such-command --help
    expect_failure "unknown subcommand 'no-such-command'" "$FSLAM" --log-level warn no-such-command
    "$FSLAM" --log-level warn version --help | grep -q "Usage: fslam version" || exit 1
    ;;
  view_and_export_map)
    # An oracle run of a small synthetic scene, its viewer page and its exports: the exported camera centres are the
    # keyframes' (COLMAP: c = -R(q)^T t of images.txt; nerfstudio: the translation column of transform_matrix).
    "$FSLAM" --log-level warn synth --output "$TMP/data" --scenes 1 --frames 40 --width 128 --height 96 --seed 7 || exit 1
    seq=$(dirname "$(find "$TMP/data" -name pose_left.txt | head -n 1)")
    "$FSLAM" --log-level warn slam --config "$(dirname "$0")/../../configs/slam/demo.yaml" --dataset tartanair \
      --input "$seq" --flow-source oracle --output "$TMP/run" --view input.height=96 input.width=128 \
      slam.motion_thresh=0.6 slam.keyframe_thresh=1.0 || exit 1
    grep -q 'id="viewer_data"' "$TMP/run/viewer.html" || { echo "no viewer.html from slam --view"; exit 1; }
    out=$("$FSLAM" view "$TMP/run" --max-points 100 --ground-truth "$seq/pose_left.txt" --output "$TMP/v.html" 2>&1)
    grep -q "100 of [0-9]* points.*ground truth Sim(3)-aligned" <<<"$out" || { echo "$out"; exit 1; }
    keyframes=$(wc -l <"$TMP/run/keyframes.txt")
    [ "$keyframes" -ge 3 ] || { echo "only $keyframes keyframes"; exit 1; }
    "$FSLAM" --log-level warn export-map "$TMP/run" --format colmap --output "$TMP/colmap" || exit 1
    "$FSLAM" --log-level warn export-map "$TMP/run" --format nerfstudio --output "$TMP/ns" || exit 1
    [ "$(ls "$TMP/colmap/images" | wc -l)" -eq "$keyframes" ] || { ls "$TMP/colmap/images"; exit 1; }
    grep -q "^1 PINHOLE 128 96 " "$TMP/colmap/sparse/0/cameras.txt" || { cat "$TMP/colmap/sparse/0/cameras.txt"; exit 1; }
    python3 - "$TMP" "$seq/pose_left.txt" <<'PY' || exit 1
import json, sys
tmp = sys.argv[1]
stamps = [line.split()[0] for line in open(tmp + "/run/keyframes.txt")]
def quaternion_matrix(w, x, y, z):
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
lines = [l for l in open(tmp + "/colmap/sparse/0/images.txt") if l.strip() and not l.startswith("#")]
with open(tmp + "/colmap.tum", "w") as out:
    for stamp, line in zip(stamps, lines):
        f = [float(v) for v in line.split()[1:8]]
        r, t = quaternion_matrix(*f[:4]), f[4:7]
        centre = [-sum(r[k][i] * t[k] for k in range(3)) for i in range(3)]
        out.write("%s %.17g %.17g %.17g 0 0 0 1\n" % (stamp, *centre))
frames = json.load(open(tmp + "/ns/transforms.json"))["frames"]
with open(tmp + "/ns.tum", "w") as out:
    for stamp, frame in zip(stamps, frames):
        out.write("%s %.17g %.17g %.17g 0 0 0 1\n" % (stamp, *[frame["transform_matrix"][i][3] for i in range(3)]))
assert len(lines) == len(frames) == len(stamps), (len(lines), len(frames), len(stamps))
# The ground truth of the keyframes (NED axes: a rotation, which the Sim(3) alignment absorbs).
truth = [l.split()[:3] for l in open(sys.argv[2])]
with open(tmp + "/truth.tum", "w") as out:
    for stamp, line in zip(stamps, lines):
        out.write("%s %s 0 0 0 1\n" % (stamp, " ".join(truth[int(line.split()[9].split(".")[0])])))
PY
    for exported in colmap ns; do
      rmse=$("$FSLAM" evaluate-traj "$TMP/run/keyframes.txt" "$TMP/$exported.tum" --align none | sed -n 's/^rmse //p')
      python3 -c "import sys; sys.exit(0 if float('$rmse') < 1e-6 else 1)" || { echo "$exported: rmse $rmse"; exit 1; }
      echo "ok: $exported camera centres = keyframes (rmse $rmse m, $keyframes keyframes)"
    done
    # The Checks of issue 19: the exported poses hold the ground truth to the oracle's accuracy after Sim(3).
    rmse=$("$FSLAM" evaluate-traj "$TMP/truth.tum" "$TMP/colmap.tum" --align sim3 | sed -n 's/^rmse //p')
    python3 -c "import sys; sys.exit(0 if float('$rmse') < 1e-3 else 1)" || { echo "colmap vs truth: rmse $rmse"; exit 1; }
    echo "ok: exported keyframes vs ground truth, Sim(3) ATE rmse $rmse m"
    expect_failure "unknown --format 'gltf'" "$FSLAM" export-map "$TMP/run" --format gltf --output "$TMP/x"
    expect_failure "is not a directory" "$FSLAM" view "$TMP/none"
    rm "$TMP/run/keyframes/cameras.txt"
    expect_failure "cameras.txt" "$FSLAM" export-map "$TMP/run" --format colmap --output "$TMP/x"
    ;;
  version)
    out=$("$FSLAM" version) || exit 1
    for field in "fslam " "LibTorch " "LibTorch at run time: " "numpy " "evo " "CUDA kernels compiled in:" \
                 "CUDA device present:" "intra-op threads:"; do
      grep -qF "$field" <<<"$out" || { echo "missing '$field' in: $out"; exit 1; }
    done
    # The wheel's LibTorch: the one at run time is the one compiled against (setup.sh's pin).
    compiled=$(sed -n 's/^LibTorch \([0-9.]*\) (compiled against)$/\1/p' <<<"$out")
    [ -n "$compiled" ] || { echo "no compiled-against LibTorch version in: $out"; exit 1; }
    grep -q "^LibTorch at run time: $compiled" <<<"$out" || grep -q "^LibTorch at run time: unknown" <<<"$out" \
      || { echo "run-time LibTorch differs from $compiled: $out"; exit 1; }
    ;;
  config_unknown_key)
    printf 'runtime:\n  thread: 2\n' >"$TMP/bad.yaml"
    expect_failure "runtime.thread" "$FSLAM" config --config "$TMP/bad.yaml"
    expect_failure "bad.yaml" "$FSLAM" config --config "$TMP/bad.yaml"
    expect_failure "runtime.colour" "$FSLAM" config runtime.colour=1
    ;;
  config_malformed)
    printf 'runtime:\n  threads: [1, 2\n' >"$TMP/broken.yaml"
    expect_failure "broken.yaml" "$FSLAM" config --config "$TMP/broken.yaml"
    expect_failure "line" "$FSLAM" config --config "$TMP/broken.yaml"
    ;;
  config_missing_file)
    expect_failure "$TMP/none.yaml" "$FSLAM" config --config "$TMP/none.yaml"
    ;;
  config_resolved)
    "$FSLAM" config runtime.threads=1 runtime.seed=7 --output "$TMP/resolved.yaml" || exit 1
    grep -q "seed: 7" "$TMP/resolved.yaml" || { cat "$TMP/resolved.yaml"; exit 1; }
    # The resolved file is itself a valid config.
    "$FSLAM" config --config "$TMP/resolved.yaml" | grep -q "seed: 7" || exit 1
    ;;
  config_of_every_command)
    # `fslam config` validates a command's config against that command's schema, chosen by the sections it sets.
    root="$(dirname "$0")/../.."
    for f in "$root"/configs/train/*.yaml "$root"/configs/slam/*.yaml; do
      # Valid, and holds what differs from the defaults, nothing else (--redundant resolves and validates it first).
      "$FSLAM" config --config "$f" --redundant || { echo "fslam config rejected $f, or it repeats defaults"; exit 1; }
    done
    printf 'slam:\n  buffer: 512\n  warmup: 9\n  motion_thresh: 2.40\n' >"$TMP/redundant.yaml"
    expect_failure "2 key(s) repeat their default (slam.buffer, ...)" "$FSLAM" config --config "$TMP/redundant.yaml" --redundant
    listed=$("$FSLAM" config --config "$TMP/redundant.yaml" --redundant 2>&1 | grep -v "\[error\]")
    [ "$listed" = "$(printf 'slam.buffer: 512\nslam.motion_thresh: 2.40')" ] || { echo "listed: $listed"; exit 1; }
    "$FSLAM" config --config "$root/configs/train/synth_demo.yaml" | grep -q "checkpoint_every: 10" || exit 1
    "$FSLAM" config --for slam slam.buffer=64 | grep -q "buffer: 64" || exit 1
    expect_failure "train.stepz" "$FSLAM" config --config "$root/configs/train/synth_demo.yaml" train.stepz=3
    expect_failure "frontend.nonsense" "$FSLAM" config --config "$root/configs/slam/demo.yaml" frontend.nonsense=1
    expect_failure "--for 'evaluate'" "$FSLAM" config --for evaluate
    # Every value is checked against its constraint, and keys of earlier versions name their replacement.
    expect_failure "train.batch must be >= 1, got 0" "$FSLAM" config --for train train.batch=0
    expect_failure "frontend.ba.steps must be >= 1, got 0" "$FSLAM" config --for slam frontend.ba.steps=0
    expect_failure "is now frontend.proximity.thresh" "$FSLAM" config --for slam frontend.thresh=12
    # --describe: every key with its type, default, constraint and doc.
    described=$("$FSLAM" config --for train --describe) || exit 1
    echo "$described" | grep -qF '| `train.steps` | integer | `300000` | > 1 |' || { echo "$described"; exit 1; }
    echo "$described" | grep -qF '| `model.ba.steps` | integer | `2` | >= 1 |' || { echo "$described"; exit 1; }
    echo "$described" | grep -qF '| `runtime.threads` |' || { echo "$described"; exit 1; }
    described=$("$FSLAM" config --for slam --describe) || exit 1
    echo "$described" | grep -qF '| `frontend.proximity.thresh` | number | `16.0` |' || { echo "$described"; exit 1; }
    echo "$described" | grep -qF '| `input.resize` | cover \| stretch \| area |' || { echo "$described"; exit 1; }
    expect_failure "unknown config key 'bogus'" "$FSLAM" config bogus.key=1
    ;;
  train_bad_config)
    expect_failure "train.stepz" "$FSLAM" train train.stepz=3
    expect_failure "data_root" "$FSLAM" train
    expect_failure "'model.prior' must be none | foundationstereo, got 'midas'" "$FSLAM" train train.data_root=/nonexistent model.prior=midas
    expect_failure "runtime.device 'tpu'" "$FSLAM" train train.data_root="$TMP" runtime.device=tpu
    if "$FSLAM" version | grep -q "CUDA device present: no"; then
      # Fails at once, before any data is read.
      expect_failure "no CUDA device is present" "$FSLAM" train train.data_root=/nonexistent runtime.device=cuda
      expect_failure "runtime.device is cuda:1" "$FSLAM" train train.data_root=/nonexistent runtime.device=cuda:1
      # `--nproc` alone counts GPUs; on the CPU the worker count must be given.
      expect_failure "one worker per GPU" "$FSLAM" train train.data_root="$TMP" --nproc
    fi
    # Mixed precision is CUDA autocast: refused on the CPU at once, naming the key.
    expect_failure "train.amp 'bf16'" "$FSLAM" train train.data_root="$TMP" runtime.device=cpu train.amp=bf16
    expect_failure "'train.amp' must be none | bf16 | fp16, got 'fp8'" "$FSLAM" train train.data_root="$TMP" train.amp=fp8
    expect_failure "--nproc must be a number" "$FSLAM" train train.data_root="$TMP" runtime.device=cpu --nproc two
    # The paper's recipe needs the converted FoundationStereo weights: unset or missing, the error names the key and
    # the converter.
    recipe="$(dirname "$0")/../../configs/train/tartanair.yaml"
    expect_failure "model.prior_weights" "$FSLAM" train --config "$recipe" train.data_root="$TMP"
    expect_failure "tools/convert_foundationstereo.py" "$FSLAM" train --config "$recipe" train.data_root="$TMP"
    expect_failure "$TMP/none.pt" "$FSLAM" train --config "$recipe" train.data_root="$TMP" model.prior_weights="$TMP/none.pt"
    # The ablation config resolves and needs no weights: it gets as far as the (empty) data root.
    expect_failure "no TartanAir sequence" "$FSLAM" train --config "$(dirname "$0")/../../configs/train/tartanair_no_prior.yaml" \
      train.data_root="$TMP"
    ;;
  train_nproc)
    # Two Gloo workers on this machine: both train, only rank 0 writes the log and checkpoints; a failing worker
    # stops the run with a message naming it.
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 16 --width 128 --height 96 >/dev/null || exit 1
    tiny=(train.data_root="$TMP/data" train.output="$TMP/run" train.steps=3 train.iterations=1 train.pct_start=0.5
      train.log_every=1 train.restart_probability=0 data.frames=3 data.height=64 data.width=64 data.min_flow=0.5
      data.max_flow=40 data.workers=1 runtime.threads=1)
    out=$("$FSLAM" train --nproc 2 "${tiny[@]}" 2>&1) || { echo "$out"; exit 1; }
    grep -qF "rank 1 of 2 (gloo)" <<<"$out" || { echo "$out"; exit 1; }
    [ "$(wc -l <"$TMP/run/log.csv")" -eq 4 ] || { cat "$TMP/run/log.csv"; exit 1; }
    [ -f "$TMP/run/checkpoints/step_00000003.pt" ] || { echo "no final checkpoint"; exit 1; }
    expect_failure "of 2 exited with status 1" "$FSLAM" train --nproc 2 "${tiny[@]}" train.data_root="$TMP/none"
    ;;
  train_worker_killed)
    # A worker killed in the middle of a data-parallel run (rank 0 then waits in a collective for it) stops the run
    # within the launcher's grace period, with a message naming the worker and the signal.
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 16 --width 128 --height 96 >/dev/null || exit 1
    "$FSLAM" train --nproc 2 train.data_root="$TMP/data" train.output="$TMP/run" train.steps=100000 \
      train.iterations=1 train.log_every=1 train.restart_probability=0 data.frames=3 data.height=64 data.width=64 \
      data.min_flow=0.5 data.max_flow=40 data.workers=1 runtime.threads=1 >"$TMP/out.txt" 2>&1 &
    launcher=$!
    for _ in $(seq 600); do [ -f "$TMP/run/log.csv" ] && break; sleep 0.1; done
    [ -f "$TMP/run/log.csv" ] || { echo "the workers did not start training"; cat "$TMP/out.txt"; exit 1; }
    victim="" survivor=""
    for pid in $(cat /proc/"$launcher"/task/*/children); do
      tr '\0' '\n' <"/proc/$pid/environ" | grep -qx "RANK=1" && victim=$pid || survivor=$pid
    done
    [ -n "$victim" ] && [ -n "$survivor" ] || { echo "no rank-0 and rank-1 workers among the launcher's children"; exit 1; }
    start=$SECONDS
    kill -9 "$victim"
    wait "$launcher"
    rc=$?
    [ $rc -ne 0 ] || { echo "the run succeeded although a worker was killed"; exit 1; }
    [ $((SECONDS - start)) -lt 60 ] || { echo "the launcher took $((SECONDS - start)) s to stop"; exit 1; }
    grep -qF "worker rank 1 of 2 was killed by signal" "$TMP/out.txt" || { cat "$TMP/out.txt"; exit 1; }
    ! kill -0 "$survivor" 2>/dev/null || { echo "rank 0 survived the launcher"; exit 1; }
    ;;
  train_sigkill_resume)
    # A run killed with SIGKILL after a checkpoint and resumed with --resume logs the same losses at every step as an
    # uninterrupted run (the loss of step k+1 is a function of the parameters after step k).
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 16 --width 128 --height 96 >/dev/null || exit 1
    tiny=(train.data_root="$TMP/data" train.steps=6 train.iterations=1 train.pct_start=0.5 train.log_every=1
      train.checkpoint_every=1 data.frames=3 data.height=64 data.width=64 data.min_flow=0.5 data.max_flow=40
      data.workers=1 runtime.threads=1)
    "$FSLAM" train "${tiny[@]}" train.output="$TMP/whole" >/dev/null 2>&1 || { echo "uninterrupted run failed"; exit 1; }
    "$FSLAM" train "${tiny[@]}" train.output="$TMP/killed" >/dev/null 2>&1 &
    pid=$!
    for _ in $(seq 600); do [ -f "$TMP/killed/checkpoints/step_00000002.pt" ] && break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
    [ -f "$TMP/killed/checkpoints/step_00000002.pt" ] || { echo "no checkpoint before the kill"; exit 1; }
    [ ! -f "$TMP/killed/checkpoints/step_00000006.pt" ] || { echo "the run ended before SIGKILL reached it"; exit 1; }
    "$FSLAM" train "${tiny[@]}" train.output="$TMP/killed" --resume >/dev/null 2>&1 || { echo "resume failed"; exit 1; }
    # Per step, the last logged row (a resumed run logs again the steps after its checkpoint), without steps/s.
    rows() {
      awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "steps_per_second") rate = i; next }
               { $rate = ""; row[$1] = $0 } END { for (s in row) print row[s] }' OFS=, "$1" | sort -n
    }
    diff <(rows "$TMP/whole/log.csv") <(rows "$TMP/killed/log.csv") || { echo "losses differ after the resume"; exit 1; }
    [ "$(rows "$TMP/killed/log.csv" | wc -l)" -eq 6 ] || { cat "$TMP/killed/log.csv"; exit 1; }
    ;;
  export_errors)
    expect_failure "$TMP/none.pt" "$FSLAM" export --weights "$TMP/none.pt" --output "$TMP/model.fslam"
    head -c 2048 /dev/urandom >"$TMP/noise.pt"
    expect_failure "not a torch archive" "$FSLAM" export --weights "$TMP/noise.pt" --output "$TMP/model.fslam"
    [ ! -e "$TMP/model.fslam" ] || { echo "a failed export left $TMP/model.fslam"; exit 1; }
    expect_failure "--output" "$FSLAM" export --weights "$TMP/noise.pt"
    ;;
  slam_live_and_signal)
    # A live source that cannot be opened is named; Ctrl-C (SIGINT) ends a run: it finishes with the frames so far,
    # writes its outputs and exits 0.
    expect_failure "camera:97: cannot open camera 97" "$FSLAM" slam --input camera:97 --flow-source network \
      --weights "$TMP/none.pt" --output "$TMP/live"
    expect_failure "needs ground truth" "$FSLAM" slam --input camera:97 --flow-source oracle --output "$TMP/live"
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 400 --width 128 --height 96 --seed 3 >/dev/null || exit 1
    sequence=$(dirname "$(find "$TMP/data" -name pose_left.txt | head -n 1)")
    root=$(cd "$(dirname "$0")/../.." && pwd)
    "$FSLAM" slam --config "$root/configs/slam/demo.yaml" --dataset tartanair --input "$sequence" \
      --flow-source oracle --output "$TMP/run" input.height=96 input.width=128 slam.motion_thresh=0.6 \
      >"$TMP/run.log" 2>&1 &
    pid=$!
    for _ in $(seq 600); do grep -q "frame [0-9]*/400" "$TMP/run.log" && break; sleep 0.1; done
    kill -INT "$pid"
    wait "$pid" || { echo "the interrupted run exited nonzero"; cat "$TMP/run.log"; exit 1; }
    grep -q "stopped by a signal" "$TMP/run.log" || { cat "$TMP/run.log"; exit 1; }
    poses=$(grep -vc '^#' "$TMP/run/trajectory.txt")
    [ "$poses" -gt 0 ] && [ "$poses" -lt 400 ] || { echo "trajectory.txt has $poses poses"; exit 1; }
    echo "ok: interrupted after $poses of 400 frames, outputs written"
    ;;
  write_fails_when_the_disk_is_full)
    # A result write that runs out of space (here the file-size limit, ulimit -f 8 KiB, with SIGXFSZ ignored so that
    # the write returns EFBIG as it would ENOSPC) is an error naming the file; the previous file stays and no
    # temporary is left. The ATE plot is a PNG of tens of KiB.
    root=$(cd "$(dirname "$0")/../.." && pwd)
    pairs=${FSLAM_SHARED_DIR:-$root/../shared}/data/trajectories
    [ -d "$pairs" ] || { echo "no shared trajectories in $pairs"; exit 1; }
    echo "old plot" >"$TMP/ate.png"
    out=$( (trap '' XFSZ; ulimit -f 8; "$FSLAM" evaluate-traj "$pairs/freiburg1_xyz-groundtruth.txt" \
      "$pairs/freiburg1_xyz-ORB_kf_mono.txt" --plot "$TMP/ate.png") 2>&1) && { echo "plot past the limit: $out"; exit 1; }
    grep -q "ate.png" <<<"$out" && grep -qi "file too large\|no space" <<<"$out" || { echo "unclear: $out"; exit 1; }
    [ "$(cat "$TMP/ate.png")" = "old plot" ] || { echo "the previous plot changed: $out"; exit 1; }
    [ "$(find "$TMP" -name '.ate.png.tmp.*' | wc -l)" -eq 0 ] || { echo "a temporary file was left"; exit 1; }
    "$FSLAM" evaluate-traj "$pairs/freiburg1_xyz-groundtruth.txt" "$pairs/freiburg1_xyz-ORB_kf_mono.txt" \
      --plot "$TMP/ate.png" >/dev/null && [ "$(head -c 4 "$TMP/ate.png" | tail -c 3)" = "PNG" ] || exit 1
    echo "ok: $(tail -n 1 <<<"$out")"
    ;;
  output_not_writable)
    # An output that cannot be written fails at once with a message naming the path: below a regular file (which
    # stops root too), and in a read-only directory where chmod binds (not as root: skipped visibly).
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 16 --width 128 --height 96 >/dev/null || exit 1
    seq=$(dirname "$(find "$TMP/data" -name pose_left.txt | head -n 1)")
    root=$(cd "$(dirname "$0")/../.." && pwd)
    tiny=(train.data_root="$TMP/data" train.steps=3 train.iterations=1 train.pct_start=0.5 data.frames=3 data.height=64 data.width=64
      data.min_flow=0.5 data.max_flow=40 data.workers=1 runtime.threads=1)
    slam=(slam --config "$root/configs/slam/demo.yaml" --dataset tartanair --input "$seq" --flow-source oracle
      input.height=96 input.width=128)
    "$FSLAM" train "${tiny[@]}" train.output="$TMP/run" >/dev/null 2>&1 || { echo "the tiny run failed"; exit 1; }
    checkpoint="$TMP/run/checkpoints/step_00000003.pt"
    echo "a regular file" >"$TMP/file"
    expect_failure "$TMP/file/run/checkpoints" "$FSLAM" train "${tiny[@]}" train.output="$TMP/file/run"
    expect_failure "$TMP/file/run" "$FSLAM" "${slam[@]}" --output "$TMP/file/run"
    expect_failure "$TMP/file/model.fslam" "$FSLAM" export --weights "$checkpoint" --output "$TMP/file/model.fslam"
    mkdir "$TMP/readonly" && chmod 555 "$TMP/readonly"
    if touch "$TMP/readonly/probe" 2>/dev/null; then
      echo "skip: chmod 555 does not stop $(id -un) from writing; the read-only directory was not tested"
    else
      expect_failure "$TMP/readonly/run" "$FSLAM" train "${tiny[@]}" train.output="$TMP/readonly/run"
      expect_failure "$TMP/readonly/config.yaml" "$FSLAM" "${slam[@]}" --output "$TMP/readonly"
      expect_failure "$TMP/readonly/model.fslam" "$FSLAM" export --weights "$checkpoint" --output "$TMP/readonly/model.fslam"
    fi
    chmod 755 "$TMP/readonly"
    ;;
  missing_inputs_named)
    # A missing dataset root, or a missing ../shared checkout that a command line points into, is named.
    expect_failure "$TMP/none" "$FSLAM" train train.data_root="$TMP/none" train.output="$TMP/run" runtime.threads=1
    shared="$TMP/shared"
    for dataset in "" tum; do
      expect_failure "$shared/data/sequences/tum_fr1_xyz_lists" "$FSLAM" slam ${dataset:+--dataset $dataset} \
        --input "$shared/data/sequences/tum_fr1_xyz_lists" --flow-source oracle --output "$TMP/run"
    done
    expect_failure "$shared/data/trajectories/freiburg1_xyz-groundtruth.txt" "$FSLAM" evaluate-traj \
      "$shared/data/trajectories/freiburg1_xyz-groundtruth.txt" "$shared/data/trajectories/freiburg1_xyz-ORB_kf_mono.txt"
    # The tests that read the shared files say where they looked.
    expect_failure "no shared trajectories in $shared" env FSLAM_SHARED_DIR="$shared" bash "$0" "$FSLAM" \
      write_fails_when_the_disk_is_full
    ;;
  nan_intrinsics)
    # Non-finite intrinsics are refused before any frame is read, naming the file and line or the key.
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 4 --width 128 --height 96 >/dev/null || exit 1
    mkdir "$TMP/folder" && cp "$(dirname "$(find "$TMP/data" -name pose_left.txt | head -n 1)")"/image_left/*.png "$TMP/folder"
    folder=(slam --dataset folder --input "$TMP/folder" --flow-source network --weights "$TMP/none.pt"
      --output "$TMP/run" input.height=96 input.width=128)
    for bad in "nan 100 64 48" "100 inf 64 48" "100 100 nan 48"; do
      echo "$bad" >"$TMP/folder/calibration.txt"
      expect_failure "$TMP/folder/calibration.txt:1" "$FSLAM" "${folder[@]}"
    done
    echo "100 100 64 48" >"$TMP/folder/calibration.txt"
    for bad in "[.nan, 100, 64, 48]" "[100, .inf, 64, 48]" "[100, 100, 64, .nan]"; do
      expect_failure "undistort_to" "$FSLAM" "${folder[@]}" "input.undistort_to=$bad"
    done
    ;;
  disk_full_keeps_previous_outputs)
    # A full disk (the file-size limit, as in write_fails_when_the_disk_is_full) while `fslam train` writes a
    # checkpoint or `fslam slam` its outputs is an error naming the file, no temporary file is left, and the previous
    # slam outputs stay as they were, loadable.
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 100 --width 128 --height 96 --seed 5 >/dev/null || exit 1
    # 8 MiB: config.yaml and log.csv fit, a checkpoint (48 MB) does not.
    out=$( (trap '' XFSZ; ulimit -f 8192; "$FSLAM" train train.data_root="$TMP/data" train.output="$TMP/train" \
      train.steps=3 train.iterations=1 train.pct_start=0.5 train.checkpoint_every=1 data.frames=3 data.height=64 \
      data.width=64 data.min_flow=0.5 data.max_flow=40 data.workers=1 runtime.threads=1) 2>&1) \
      && { echo "train past the limit: $out"; exit 1; }
    grep -q "step_00000001.pt" <<<"$out" && grep -qi "file too large\|no space" <<<"$out" || { echo "unclear: $out"; exit 1; }
    [ ! -e "$TMP/train/checkpoints/step_00000001.pt" ] || { echo "a checkpoint past the limit"; exit 1; }
    echo "ok: train: $(tail -n 1 <<<"$out")"
    seq=$(dirname "$(find "$TMP/data" -name pose_left.txt | head -n 1)")
    root=$(cd "$(dirname "$0")/../.." && pwd)
    slam=(slam --config "$root/configs/slam/demo.yaml" --dataset tartanair --input "$seq" --flow-source oracle
      --output "$TMP/run" input.height=96 input.width=128 slam.motion_thresh=0.6)
    "$FSLAM" "${slam[@]}" >/dev/null 2>&1 || { echo "the slam run failed"; exit 1; }
    cp -r "$TMP/run" "$TMP/run_before"
    # 8 KiB: config.yaml fits, trajectory.txt (100 poses) does not.
    out=$( (trap '' XFSZ; ulimit -f 8; "$FSLAM" "${slam[@]}") 2>&1) && { echo "slam past the limit: $out"; exit 1; }
    grep -q "trajectory.txt" <<<"$out" && grep -qi "file too large\|no space" <<<"$out" || { echo "unclear: $out"; exit 1; }
    diff -r "$TMP/run" "$TMP/run_before" || { echo "the previous slam outputs changed"; exit 1; }
    "$FSLAM" view "$TMP/run" --output "$TMP/view.html" >/dev/null || { echo "the previous outputs do not load"; exit 1; }
    [ "$(find "$TMP" -name '.*.tmp.*' | wc -l)" -eq 0 ] || { find "$TMP" -name '.*.tmp.*'; exit 1; }
    echo "ok: slam: $(tail -n 1 <<<"$out")"
    ;;
  export_disk_full_keeps_previous_model)
    # The same for `fslam export` over a previous model.fslam: an error naming it, the previous file unchanged and
    # loadable, no temporary file left.
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 16 --width 128 --height 96 >/dev/null || exit 1
    "$FSLAM" train train.data_root="$TMP/data" train.output="$TMP/train" train.steps=3 train.iterations=1 \
      train.pct_start=0.5 data.frames=3 data.height=64 data.width=64 data.min_flow=0.5 data.max_flow=40 \
      data.workers=1 runtime.threads=1 >/dev/null 2>&1 || { echo "the tiny run failed"; exit 1; }
    checkpoint="$TMP/train/checkpoints/step_00000003.pt"
    "$FSLAM" export --weights "$checkpoint" --output "$TMP/model.fslam" >/dev/null || exit 1
    cp "$TMP/model.fslam" "$TMP/before.fslam"
    limit=$(($(stat -c %s "$TMP/model.fslam") / 2048))  # KiB: half the model file
    out=$( (trap '' XFSZ; ulimit -f "$limit"; "$FSLAM" export --weights "$checkpoint" --output "$TMP/model.fslam") 2>&1) \
      && { echo "export past the limit: $out"; exit 1; }
    grep -q "model.fslam" <<<"$out" && grep -qi "file too large\|no space" <<<"$out" || { echo "unclear: $out"; exit 1; }
    cmp -s "$TMP/model.fslam" "$TMP/before.fslam" || { echo "the previous model.fslam changed"; exit 1; }
    "$FSLAM" export --weights "$TMP/model.fslam" --output "$TMP/reloaded.fslam" >/dev/null || exit 1
    [ "$(find "$TMP" -name '.*.tmp.*' | wc -l)" -eq 0 ] || { find "$TMP" -name '.*.tmp.*'; exit 1; }
    echo "ok: export: $(tail -n 1 <<<"$out")"
    ;;
  reruns_clear_abandoned_temporaries)
    # The temporary files that killed writers left (their process gone) are removed by the next run over the same
    # output: slam in its output folders, export only those of its output file; a live writer's stay.
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 16 --width 128 --height 96 >/dev/null || exit 1
    (exit 0) &
    dead=$!
    wait "$dead"
    mkdir -p "$TMP/run/depth" "$TMP/out"
    touch "$TMP/run/.cloud.ply.tmp.$dead" "$TMP/run/depth/.000003.npy.tmp.$dead" "$TMP/run/.stats.json.tmp.$$" \
      "$TMP/out/.model.fslam.tmp.$dead" "$TMP/out/.notes.txt.tmp.$dead"
    seq=$(dirname "$(find "$TMP/data" -name pose_left.txt | head -n 1)")
    "$FSLAM" slam --config "$(dirname "$0")/../../configs/slam/demo.yaml" --dataset tartanair --input "$seq" \
      --flow-source oracle --output "$TMP/run" input.height=96 input.width=128 >/dev/null 2>&1 || exit 1
    [ "$(find "$TMP/run" -name '.*.tmp.*')" = "$TMP/run/.stats.json.tmp.$$" ] || { find "$TMP/run" -name '.*.tmp.*'; exit 1; }
    "$FSLAM" train train.data_root="$TMP/data" train.output="$TMP/train" train.steps=3 train.iterations=1 \
      train.pct_start=0.5 data.frames=3 data.height=64 data.width=64 data.min_flow=0.5 data.max_flow=40 \
      data.workers=1 runtime.threads=1 >/dev/null 2>&1 || { echo "the tiny run failed"; exit 1; }
    out=$("$FSLAM" export --weights "$TMP/train/checkpoints/step_00000003.pt" --output "$TMP/out/model.fslam" 2>&1) \
      || { echo "$out"; exit 1; }
    grep -qF "removed 1 temporary file(s) of a killed export" <<<"$out" || { echo "$out"; exit 1; }
    [ "$(find "$TMP/out" -name '.*.tmp.*')" = "$TMP/out/.notes.txt.tmp.$dead" ] || { find "$TMP/out" -name '.*.tmp.*'; exit 1; }
    ;;
  train_kill_inside_checkpoint_write)
    # SIGKILL while a checkpoint is half written (the test hook FSLAM_TEST_SLOW_WRITE_MS pauses every write with its
    # temporary file on disk): the partial file is no checkpoint, the previous one loads, and --resume continues
    # from it, removes the partial file and finishes.
    "$FSLAM" synth --output "$TMP/data" --scenes 1 --frames 16 --width 128 --height 96 >/dev/null || exit 1
    tiny=(train.data_root="$TMP/data" train.output="$TMP/run" train.steps=3 train.iterations=1 train.pct_start=0.5
      train.log_every=1 train.checkpoint_every=1 data.frames=3 data.height=64 data.width=64 data.min_flow=0.5
      data.max_flow=40 data.workers=1 runtime.threads=1)
    FSLAM_TEST_SLOW_WRITE_MS=2000 "$FSLAM" train "${tiny[@]}" >"$TMP/killed.log" 2>&1 &
    pid=$!
    partial="$TMP/run/checkpoints/.step_00000002.pt.tmp.$pid"
    for _ in $(seq 1200); do [ -f "$partial" ] && break; sleep 0.05; done
    kill -9 "$pid"
    wait "$pid" 2>/dev/null
    [ -f "$partial" ] || { echo "the kill missed the write of step 2"; cat "$TMP/killed.log"; exit 1; }
    [ ! -e "$TMP/run/checkpoints/step_00000002.pt" ] || { echo "step 2 was renamed before the kill"; exit 1; }
    [ "$(stat -c %s "$partial")" -lt "$(stat -c %s "$TMP/run/checkpoints/step_00000001.pt")" ] \
      || { echo "the temporary file is not partial"; exit 1; }
    expect_failure "$partial" "$FSLAM" export --weights "$partial" --output "$TMP/partial.fslam"
    "$FSLAM" export --weights "$TMP/run/checkpoints/step_00000001.pt" --output "$TMP/model.fslam" >/dev/null || exit 1
    out=$("$FSLAM" train "${tiny[@]}" --resume 2>&1) || { echo "resume failed: $out"; exit 1; }
    grep -qF "steps 1 → 3" <<<"$out" || { echo "did not resume from step 1: $out"; exit 1; }
    grep -qF "removed 1 temporary file(s)" <<<"$out" || { echo "the partial checkpoint was not removed: $out"; exit 1; }
    [ ! -e "$partial" ] && [ -f "$TMP/run/checkpoints/step_00000003.pt" ] || { ls -a "$TMP/run/checkpoints"; exit 1; }
    [ "$(awk -F, 'NR > 1 { print $1 }' "$TMP/run/log.csv" | sort -un | tr '\n' ' ')" = "1 2 3 " ] \
      || { cat "$TMP/run/log.csv"; exit 1; }
    echo "ok: killed inside the write of step 2, resumed from step 1 and finished"
    ;;
  bad_log_level)
    expect_failure "loud" "$FSLAM" --log-level loud version
    ;;
  bench_slam)
    # The whole driver at a tiny size without the prior: a table with every section, the frames and the keyframes
    # of the interval rule (1 + (12 - 1) / 3 = 4).
    out=$("$FSLAM" bench slam --height 64 --width 64 --frames 12 --warmup-frames 0 --keyframe-interval 3 \
      --prior none --threads 1 --output "$TMP/bench.md" 2>&1) || { echo "$out"; exit 1; }
    grep -qF "| 12 | 4 |" <<<"$out" || { echo "expected 12 frames and 4 keyframes made in: $out"; exit 1; }
    # 8 frames are not keyframes, each with exactly two reads (the motion filter's flow: the update operator's
    # source frames and the mean flow; docs/slam_gpu.md).
    for section in "end-to-end FPS" "Driver stages" "Network stages" "Host syncs" \
      "| not a keyframe | 8 | 2.00 | 2 |"; do
      grep -qF "$section" <<<"$out" || { echo "missing '$section' in: $out"; exit 1; }
    done
    cmp -s <(grep -F "end-to-end FPS" "$TMP/bench.md") <(grep -F "end-to-end FPS" <<<"$out") || exit 1
    echo "ok: bench slam at 64x64"
    out=$("$FSLAM" bench slam --flow-source classical --dis-preset fast --height 96 --width 128 --frames 9 \
      --warmup-frames 0 --keyframe-interval 3 --threads 1 2>&1) || { echo "$out"; exit 1; }
    for section in "classical flow source) at 96x128" "| 9 | 3 |" "Classical flow source" "| pairs computed |" \
      "| BA of the updates |"; do
      grep -qF "$section" <<<"$out" || { echo "missing '$section' in: $out"; exit 1; }
    done
    if grep -qF "Network stages" <<<"$out"; then echo "network stages without a network: $out"; exit 1; fi
    echo "ok: bench slam --flow-source classical at 96x128"
    ;;
  shipped_model_tracks)
    # The shipped model (models/synth_cpu) through the README's demo: network SLAM on the first frames of a rendered
    # room no training run saw (seed 7), every frame posed and finite, Sim(3) ATE within the bound that
    # models/synth_cpu/README.md states for it (a percentage of the path length).
    root=$(cd "$(dirname "$0")/../.." && pwd)
    SHIPPED_FRAMES=60
    SHIPPED_BOUND_PERCENT=5  # measured: 3.0 % (models/synth_cpu/README.md)
    out=$(FSLAM_BIN=$FSLAM bash "$root/scripts/demo.sh" --network --frames "$SHIPPED_FRAMES" --output "$TMP/demo" \
      2>&1) || { echo "$out"; exit 1; }
    seq=$(dirname "$(find "$TMP/demo/data" -name pose_left.txt | head -n 1)")
    run=$(find "$TMP/demo/results" -name trajectory.txt | head -n 1)
    [ "$(wc -l <"$run")" -eq "$SHIPPED_FRAMES" ] || { echo "not every frame posed: $(wc -l <"$run")"; exit 1; }
    if grep -qiE "nan|inf" "$run"; then echo "non-finite poses in $run"; exit 1; fi
    python3 - "$seq/pose_left.txt" "$TMP/demo/results/ate_tartanair.csv" "$SHIPPED_BOUND_PERCENT" <<'PY' || exit 1
import csv, math, sys
path = [[float(v) for v in line.split()[:3]] for line in open(sys.argv[1]) if line.strip()]
length = sum(math.dist(a, b) for a, b in zip(path, path[1:]))
rows = list(csv.DictReader(open(sys.argv[2])))
ate = float(rows[0]["ate_rmse_m"])
percent = 100 * ate / length
print(f"shipped model: Sim(3) ATE {ate:.4f} m over a {length:.2f} m path ({percent:.2f} %), bound {sys.argv[3]} %")
sys.exit(0 if rows[0]["status"] == "ok" and percent <= float(sys.argv[3]) else 1)
PY
    ;;
  bench_slam_bad_options)
    expect_failure "multiples of 64 with the prior" "$FSLAM" bench slam --height 100
    expect_failure "keyframe interval must be >= 1" "$FSLAM" bench slam --keyframe-interval 0 --prior none
    expect_failure "device must be cpu, cuda or cuda:N" "$FSLAM" bench slam --device tpu
    expect_failure "--prior must be foundationstereo or none" "$FSLAM" bench slam --prior midas
    expect_failure "--frames" "$FSLAM" bench slam --frames many
    expect_failure "--flow-source must be network or classical" "$FSLAM" bench slam --flow-source dpvo
    expect_failure "--dis-preset is an option of --flow-source classical" "$FSLAM" bench slam --dis-preset fast
    expect_failure "--dis-preset must be ultrafast, fast or medium" "$FSLAM" bench slam --flow-source classical \
      --dis-preset slow
    expect_failure "classical flow source runs on the CPU" "$FSLAM" bench slam --flow-source classical --device cuda
    # Reduced precision is CUDA autocast: refused on the CPU at once, naming the option.
    expect_failure "prior dtype bf16 needs a CUDA device" "$FSLAM" bench slam --device cpu --prior-dtype bf16
    expect_failure "float8" "$FSLAM" bench slam --network-dtype float8
    if "$FSLAM" version | grep -q "CUDA device present: no"; then
      expect_failure "no CUDA device is present" "$FSLAM" bench slam --device cuda
    fi
    ;;
  *)
    echo "unknown case $CASE"; exit 2
    ;;
esac

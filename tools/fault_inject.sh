#!/usr/bin/env bash
# Fault injection (issue 17, docs/fault_injection.md): SIGKILL of `fslam train`, `fslam slam` and `fslam export` at
# KILLS random points each, a share of them inside a write (the test hook FSLAM_TEST_SLOW_WRITE_MS of
# include/fslam/base/atomic_file.h pauses every atomic write while its temporary file exists). After each kill:
#   train:  runs in chains over one directory (a fresh run, then --resume after each kill): every new checkpoint
#           loads (`fslam export --weights`, the real loader), log.csv holds whole rows, the next --resume continues
#           at the step after the newest checkpoint, and a chain at its last step is finished by one more --resume
#           (its summary names the step it started from) that leaves no temporary file;
#   slam:   every output file that exists is complete and parses (trajectories through `fslam evaluate-traj`, the
#           whole set through `fslam view`, PLY / .npy / PNG / JSON checked here; the directory held a previous
#           run's outputs in half the trials); every RERUN_EVERY-th trial the run over it must then finish;
#   export: model.fslam loads (digest checked) and is the old file or the new one (the training step it reports).
# Not a default test (minutes). Usage: tools/fault_inject.sh [KILLS]   (default 50)
# Environment: FSLAM (the binary, default build/csrc/cli/fslam), SEED (default 17), SLOW_MS (the hook's pause,
# default 300), RERUN_EVERY (slam and export are run again to the end after every N-th kill, default 5; train resumes
# after every kill), KEEP=1 keeps the work directory.
set -u
KILLS=${1:-50}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
FSLAM=${FSLAM:-$ROOT/build/csrc/cli/fslam}
SLOW_MS=${SLOW_MS:-300}
RERUN_EVERY=${RERUN_EVERY:-5}
RANDOM=${SEED:-17}
WORK=$(mktemp -d /tmp/fslam-faults.XXXXXX)
[ "${KEEP:-0}" = 1 ] && echo "work directory: $WORK" || trap 'rm -rf "$WORK"' EXIT
[ -x "$FSLAM" ] || { echo "no fslam binary at $FSLAM (set FSLAM)"; exit 2; }

now_ms() { date +%s%3N; }
# sleep_ms N: sleeps N milliseconds.
sleep_ms() { sleep "$(($1 / 1000)).$(printf %03d $(($1 % 1000)))"; }
# random_ms N: a random whole number in [0, N).
random_ms() { echo $(((RANDOM * 32768 + RANDOM) % ($1 > 0 ? $1 : 1))); }
# kill_now PID: SIGKILL and reap; returns 1 if the process had already ended (the kill missed; its exit status is
# then in ENDED_STATUS).
kill_now() {
  local missed=0
  kill -0 "$1" 2>/dev/null || missed=1
  kill -9 "$1" 2>/dev/null
  wait "$1" 2>/dev/null
  ENDED_STATUS=$?
  return $missed
}
# temporaries DIR PID: the temporary files of process PID under DIR (a write it was inside when killed).
temporaries() { find "$1" -name ".*.tmp.$2" 2>/dev/null | wc -l; }
fail() { echo "FAIL: $*"; }

"$FSLAM" --log-level warn synth --output "$WORK/data" --scenes 1 --frames 60 --width 128 --height 96 --seed 17 \
  >/dev/null || exit 1
SEQUENCE=$(dirname "$(find "$WORK/data" -name pose_left.txt | head -n 1)")
STEPS=6
TRAIN=(train train.data_root="$WORK/data" train.steps="$STEPS" train.iterations=1 train.pct_start=0.5 train.log_every=1
  train.checkpoint_every=1 data.frames=3 data.height=64 data.width=64 data.min_flow=0.5 data.max_flow=40
  data.workers=1 runtime.threads=1)
SLAM=(slam --config "$ROOT/configs/slam/demo.yaml" --dataset tartanair --input "$SEQUENCE" --flow-source oracle
  input.height=96 input.width=128 slam.motion_thresh=0.6 runtime.threads=1)

# A slam output directory: each file that exists must be complete (the formats' own sizes) and parse.
cat >"$WORK/check_slam.py" <<'PY'
import json, os, struct, sys
root = sys.argv[1]
bad = []
checked = 0
def ply(path):
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().split("\n")
    count = next(int(l.split()[2]) for l in header if l.startswith("element vertex"))
    stride = sum({"float": 4, "uchar": 1}[l.split()[1]] for l in header if l.startswith("property"))
    assert "binary_little_endian" in header[1], header[1]
    assert len(data) - end == count * stride, (len(data) - end, count * stride)
def npy(path):
    data = open(path, "rb").read()
    assert data[:6] == b"\x93NUMPY", "magic"
    size = struct.unpack("<H", data[8:10])[0]
    header = eval(data[10:10 + size].decode())
    count = 1
    for n in header["shape"]:
        count *= n
    assert len(data) - 10 - size == count * int(header["descr"][2:]), "size"
def png(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[-8:-4] == b"IEND", "not a complete PNG"
def tum(path):
    for line in open(path):
        if line.strip() and not line.startswith("#"):
            assert len(line.split()) == 8 and line.endswith("\n"), line
            [float(v) for v in line.split()]
def cameras(path):
    for line in open(path):
        assert len(line.split()) == 7 and line.endswith("\n"), line
checks = {".ply": ply, ".npy": npy, ".png": png, ".json": lambda p: json.load(open(p)), ".yaml": lambda p: None}
for folder, _, files in os.walk(root):
    for name in files:
        path = os.path.join(folder, name)
        if name.startswith("."):
            continue  # a temporary file: never an output
        check = cameras if name == "cameras.txt" else tum if name.endswith(".txt") else checks.get(os.path.splitext(name)[1])
        if check is None:
            bad.append(path + ": unexpected file")
            continue
        checked += 1
        try:
            check(path)
        except Exception as error:
            bad.append("%s: %r" % (path, error))
print(checked)
for b in bad:
    print(b, file=sys.stderr)
sys.exit(1 if bad else 0)
PY
# check_slam DIR: prints the files checked; nonzero if one is incomplete or does not parse.
check_slam() {
  local dir=$1 checked
  checked=$(python3 "$WORK/check_slam.py" "$dir") || { echo "${checked:-0}"; return 1; }
  for trajectory in "$dir/trajectory.txt" "$dir/keyframes.txt"; do
    if [ -s "$trajectory" ]; then
      "$FSLAM" evaluate-traj "$trajectory" "$trajectory" --align none >/dev/null 2>&1 \
        || { echo "$checked"; echo "evaluate-traj cannot read $trajectory" >&2; return 1; }
    fi
  done
  if [ -f "$dir/stats.json" ]; then  # the last output: the whole set is there
    "$FSLAM" view "$dir" --output "$WORK/view.html" >/dev/null 2>&1 \
      || { echo "$checked"; echo "fslam view cannot read $dir" >&2; return 1; }
  fi
  echo "$checked"
}

# Reference runs: their durations set the range of the random kill times.
start=$(now_ms)
"$FSLAM" "${TRAIN[@]}" train.output="$WORK/train_reference" >/dev/null 2>&1 || { echo "the reference train run failed"; exit 1; }
TRAIN_MS=$(($(now_ms) - start))
start=$(now_ms)
"$FSLAM" "${SLAM[@]}" --output "$WORK/slam_reference" >/dev/null 2>&1 || { echo "the reference slam run failed"; exit 1; }
SLAM_MS=$(($(now_ms) - start))
OLD_CHECKPOINT="$WORK/train_reference/checkpoints/step_00000003.pt"
NEW_CHECKPOINT="$WORK/train_reference/checkpoints/step_0000000$STEPS.pt"
"$FSLAM" export --weights "$OLD_CHECKPOINT" --output "$WORK/old.fslam" >/dev/null || exit 1
start=$(now_ms)
"$FSLAM" export --weights "$NEW_CHECKPOINT" --output "$WORK/check.fslam" >/dev/null || exit 1
EXPORT_MS=$(($(now_ms) - start))
echo "reference runs: train $TRAIN_MS ms ($STEPS steps), slam $SLAM_MS ms, export $EXPORT_MS ms; $KILLS kills each," \
  "every other one inside a write (hook pause $SLOW_MS ms)"

declare -A KILLED INSIDE MISSED CHECKED CORRUPT RESUMED RESUME_FAILED LEFT_OVER
for command in train slam export; do
  KILLED[$command]=0 INSIDE[$command]=0 MISSED[$command]=0 CHECKED[$command]=0 CORRUPT[$command]=0
  RESUMED[$command]=0 RESUME_FAILED[$command]=0 LEFT_OVER[$command]=0
done

# inject NAME SLOW MAX_DELAY_MS WATCH_DIR PATTERN cmd...: runs cmd and SIGKILLs it after a random delay below
# MAX_DELAY_MS; with SLOW=1 under the hook, the delay counted from the moment the temporary file PATTERN.tmp.PID
# appears under WATCH_DIR (the kill then lands inside that write or a later one). Counts the kill (a miss if cmd
# had ended) and whether a temporary file of the killed process remained (the kill landed inside a write).
inject() {
  local name=$1 slow=$2 max_delay=$3 watch_dir=$4 pattern=$5
  shift 5
  if [ "$slow" = 1 ]; then
    FSLAM_TEST_SLOW_WRITE_MS=$SLOW_MS "$@" >"$WORK/killed.log" 2>&1 &
  else
    "$@" >"$WORK/killed.log" 2>&1 &
  fi
  KILLED_PID=$!
  if [ "$slow" = 1 ]; then
    for _ in $(seq 3000); do
      [ -n "$(find "$watch_dir" -name "$pattern.tmp.$KILLED_PID" 2>/dev/null | head -n 1)" ] && break
      kill -0 "$KILLED_PID" 2>/dev/null || break
      sleep 0.01
    done
    sleep_ms "$(random_ms "$max_delay")"
  else
    sleep_ms "$(random_ms "$max_delay")"
  fi
  KILL_MISSED=0
  if kill_now "$KILLED_PID"; then
    KILLED[$name]=$((KILLED[$name] + 1))
  else
    KILL_MISSED=1
    MISSED[$name]=$((MISSED[$name] + 1))
  fi
  [ "$(temporaries "$watch_dir" "$KILLED_PID")" -gt 0 ] && INSIDE[$name]=$((INSIDE[$name] + 1))
}

# newest_step DIR: the step of the newest checkpoint in DIR/checkpoints, 0 if none.
newest_step() {
  local newest
  newest=$(find "$1/checkpoints" -name 'step_*.pt' 2>/dev/null | sort | tail -n 1)
  [ -n "$newest" ] && echo $((10#$(basename "$newest" .pt | sed 's/step_//'))) || echo 0
}
declare -A VERIFIED  # checkpoints already loaded
CHAINS=0 FINISHED=0
# finish_chain DIR: --resume until the end; it must continue from the newest checkpoint and leave no temporary file.
finish_chain() {
  local dir=$1 from out
  from=$(newest_step "$dir")
  RESUMED[train]=$((RESUMED[train] + 1))
  out=$("$FSLAM" "${TRAIN[@]}" train.output="$dir" --resume 2>&1)
  if [ $? -ne 0 ] || ! grep -qF "steps $from → $STEPS" <<<"$out" || [ ! -f "$dir/checkpoints/step_0000000$STEPS.pt" ]; then
    RESUME_FAILED[train]=$((RESUME_FAILED[train] + 1))
    fail "train: --resume from step $from did not finish: $(tail -n 3 <<<"$out")"
  fi
  FINISHED=$((FINISHED + 1))
  LEFT_OVER[train]=$((LEFT_OVER[train] + $(find "$dir" -name '.*.tmp.*' | wc -l)))
}

for ((trial = 1; trial <= KILLS; ++trial)); do
  # train: a chain of runs over one output directory, each started with --resume after the previous one's kill,
  # killed anywhere or (every other trial) inside the write of a random checkpoint still to come; a chain that
  # reached the last step is finished (one more --resume) and a new one started.
  dir="$WORK/train"
  slow=$((trial % 2))
  from=$(newest_step "$dir")
  rows_before=$( (cat "$dir/log.csv" 2>/dev/null || true) | wc -l)
  resume=()
  if [ "$from" -gt 0 ]; then resume=(--resume); RESUMED[train]=$((RESUMED[train] + 1)); else CHAINS=$((CHAINS + 1)); fi
  if [ $slow = 1 ]; then
    target=$((from + 1 + $(random_ms $((STEPS - from)))))
    inject train 1 "$SLOW_MS" "$dir/checkpoints" ".step_0000000$target.pt" \
      "$FSLAM" "${TRAIN[@]}" train.output="$dir" "${resume[@]}"
  else
    inject train 0 "$TRAIN_MS" "$dir" ".*" "$FSLAM" "${TRAIN[@]}" train.output="$dir" "${resume[@]}"
  fi
  if [ "$KILL_MISSED" = 1 ] && [ "$ENDED_STATUS" -ne 0 ]; then
    [ ${#resume[@]} -gt 0 ] && RESUME_FAILED[train]=$((RESUME_FAILED[train] + 1))
    fail "train trial $trial: the run ended with status $ENDED_STATUS: $(tail -n 3 "$WORK/killed.log")"
  fi
  for checkpoint in "$dir"/checkpoints/step_*.pt; do
    [ -f "$checkpoint" ] && [ -z "${VERIFIED[$checkpoint]:-}" ] || continue
    CHECKED[train]=$((CHECKED[train] + 1))
    out=$("$FSLAM" export --weights "$checkpoint" --output "$WORK/check.fslam" 2>&1) \
      || { CORRUPT[train]=$((CORRUPT[train] + 1)); fail "train trial $trial: $checkpoint: $out"; }
    VERIFIED[$checkpoint]=1
  done
  # The killed run logged whole rows, and a resumed one continued at the step after the newest checkpoint.
  if [ -f "$dir/log.csv" ]; then
    awk -F, 'NR == 1 { fields = NF } NF != fields { exit 1 }' "$dir/log.csv" \
      || { CORRUPT[train]=$((CORRUPT[train] + 1)); fail "train trial $trial: a partial row in log.csv"; }
    first=$(sed -n "$((rows_before + 1))p" "$dir/log.csv" | cut -d, -f1)
    [ "$rows_before" -eq 0 ] && first=$(sed -n 2p "$dir/log.csv" | cut -d, -f1)
    if [ -n "$first" ] && [ "$first" != $((from + 1)) ]; then
      [ ${#resume[@]} -gt 0 ] && RESUME_FAILED[train]=$((RESUME_FAILED[train] + 1))
      fail "train trial $trial: the run from step $from logged step $first first"
    fi
  fi
  if [ "$(newest_step "$dir")" -eq "$STEPS" ]; then
    finish_chain "$dir"
    rm -rf "$dir"
    VERIFIED=()
  fi

  # slam: the output directory holds a previous run's outputs in every other trial; killed anywhere in the run, or
  # (odd trials) while it writes its outputs.
  dir="$WORK/slam/$trial"
  mkdir -p "$WORK/slam"
  [ $((trial % 4)) -lt 2 ] && cp -r "$WORK/slam_reference" "$dir"
  if [ $slow = 1 ]; then
    files=$(find "$WORK/slam_reference" -type f | wc -l)
    inject slam 1 $((files * SLOW_MS)) "$dir" ".trajectory.txt" "$FSLAM" "${SLAM[@]}" --output "$dir"
  else
    inject slam 0 "$SLAM_MS" "$dir" ".*" "$FSLAM" "${SLAM[@]}" --output "$dir"
  fi
  if [ -d "$dir" ]; then
    checked=$(check_slam "$dir" 2>"$WORK/check.err") \
      || { CORRUPT[slam]=$((CORRUPT[slam] + 1)); fail "slam trial $trial: $(cat "$WORK/check.err")"; }
    CHECKED[slam]=$((CHECKED[slam] + ${checked:-0}))
  fi
  if [ $((trial % RERUN_EVERY)) -eq 0 ]; then
    RESUMED[slam]=$((RESUMED[slam] + 1))
    out=$("$FSLAM" "${SLAM[@]}" --output "$dir" 2>&1) && check_slam "$dir" >/dev/null 2>"$WORK/check.err" \
      && cmp -s "$dir/trajectory.txt" "$WORK/slam_reference/trajectory.txt" \
      || { RESUME_FAILED[slam]=$((RESUME_FAILED[slam] + 1)); fail "slam trial $trial: the rerun: $(tail -n 2 <<<"$out") $(cat "$WORK/check.err")"; }
    LEFT_OVER[slam]=$((LEFT_OVER[slam] + $(find "$dir" -name '.*.tmp.*' | wc -l)))
  fi
  rm -rf "$dir"

  # export: over a previous model.fslam (of another checkpoint), killed anywhere or inside the write.
  dir="$WORK/export"
  mkdir -p "$dir"
  cp "$WORK/old.fslam" "$dir/model.fslam"
  if [ $slow = 1 ]; then
    inject export 1 "$SLOW_MS" "$dir" ".model.fslam" "$FSLAM" export --weights "$NEW_CHECKPOINT" --output "$dir/model.fslam"
  else
    inject export 0 "$EXPORT_MS" "$dir" ".*" "$FSLAM" export --weights "$NEW_CHECKPOINT" --output "$dir/model.fslam"
  fi
  CHECKED[export]=$((CHECKED[export] + 1))
  out=$("$FSLAM" export --weights "$dir/model.fslam" --output "$WORK/reloaded.fslam" 2>&1)
  if [ $? -ne 0 ] || ! grep -qE "training step (3|$STEPS)," <<<"$out"; then
    CORRUPT[export]=$((CORRUPT[export] + 1))
    fail "export trial $trial: model.fslam is neither the old (step 3) nor the new file (step $STEPS) or does not load: $out"
  fi
  if [ $((trial % RERUN_EVERY)) -eq 0 ]; then
    RESUMED[export]=$((RESUMED[export] + 1))
    "$FSLAM" export --weights "$NEW_CHECKPOINT" --output "$dir/model.fslam" >/dev/null 2>&1 \
      && "$FSLAM" export --weights "$dir/model.fslam" --output "$WORK/reloaded.fslam" | grep -qF "training step $STEPS," \
      || { RESUME_FAILED[export]=$((RESUME_FAILED[export] + 1)); fail "export trial $trial: the rerun"; }
    LEFT_OVER[export]=$((LEFT_OVER[export] + $(find "$dir" -name '.*.tmp.*' | wc -l)))
  fi
  rm -rf "$dir"
  printf '\rtrial %d/%d' "$trial" "$KILLS" >&2
done
echo >&2
[ "$(newest_step "$WORK/train")" -gt 0 ] && finish_chain "$WORK/train"

echo
echo "| command | kills | kills that missed (run ended) | inside a write | files checked | corrupted | runs after the kill | failed | temporaries left after them |"
echo "|---|---|---|---|---|---|---|---|---|"
for command in train slam export; do
  echo "| $command | ${KILLED[$command]} | ${MISSED[$command]} | ${INSIDE[$command]} | ${CHECKED[$command]} |" \
    "${CORRUPT[$command]} | ${RESUMED[$command]} | ${RESUME_FAILED[$command]} | ${LEFT_OVER[$command]} |"
done
echo
echo "train: $CHAINS chains of runs (a fresh run, then --resume after each kill), $FINISHED finished by a last --resume"
total_bad=0
for command in train slam export; do total_bad=$((total_bad + CORRUPT[$command] + RESUME_FAILED[$command])); done
exit $((total_bad > 0))

#!/usr/bin/env bash
# Runs every libFuzzer target of tests/fuzz for SECONDS each (docs/fuzzing.md):
#   scripts/fuzz.sh [SECONDS]     default 60; FUZZ_TARGETS="npy ply" picks targets, BUILD_DIR the tree
# Installs clang-14 and libFuzzer when missing, configures and builds the fuzz tree (build-fuzz: FSLAM_FUZZ=ON,
# clang, ASan + UBSan), then runs the targets one at a time and prints a table. Each target grows a working corpus
# in BUILD_DIR/fuzz-corpus/<target> (seeded from tests/fuzz/corpus and tests/fuzz/regressions); crash, leak and
# timeout inputs go to BUILD_DIR/fuzz-artifacts/<target>/ (copy the ones you fix to tests/fuzz/regressions/<target>/).
# Exits 1 when a target found something.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SECONDS_PER_TARGET=${1:-60}
BUILD_DIR=${BUILD_DIR:-$ROOT/build-fuzz}
FUZZ_DIR=$ROOT/tests/fuzz
FSLAM_VENV=${FSLAM_VENV:-$HOME/.cache/fslam/venv}
ALL_TARGETS=(npy ply tum_trajectory euroc_trajectory kitti_trajectory tartanair_trajectory pose_matrix calibration
  tum_sequence euroc_sequence seven_scenes_sequence config model_file prior_weights)
read -r -a TARGETS <<<"${FUZZ_TARGETS:-${ALL_TARGETS[*]}}"

fuzzer_runtime() { ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; }
if ! command -v clang++-14 >/dev/null || ! fuzzer_runtime; then
  echo "[fuzz] installing clang-14, libfuzzer-14-dev, libclang-rt-14-dev"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq clang-14 libfuzzer-14-dev libclang-rt-14-dev >/dev/null
fi

export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/fslam/ccache} CCACHE_BASEDIR=${CCACHE_BASEDIR:-$ROOT}
export CCACHE_SLOPPINESS=${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}
if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  TORCH_PREFIX=${Torch_DIR:-$("$FSLAM_VENV/bin/python" -c 'import torch; print(torch.utils.cmake_prefix_path)')}
  CC=clang-14 CXX=clang++-14 cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_PREFIX_PATH="$TORCH_PREFIX" -DFSLAM_FUZZ=ON -DFSLAM_BUILD_TESTS=OFF -DFSLAM_PYTHON_BINDINGS=OFF \
    -DFSLAM_CUDA=OFF >/dev/null
fi
# Other builds share the machine: one at a time (the lock), never while a fuzzer runs. FUZZ_BUILD=0 skips it
# (the targets are built already and another build holds the lock).
if [ "${FUZZ_BUILD:-1}" != 0 ]; then
  flock /tmp/fslam-build.lock cmake --build "$BUILD_DIR" -j "${FSLAM_JOBS:-$(nproc)}" \
    --target "${TARGETS[@]/%/_fuzz}"
fi

# A size limit that fits each format's seeds and lets the mutations grow them a little.
max_len() {
  case $1 in
    model_file | prior_weights) echo 16384 ;;
    ply | tum_sequence | euroc_sequence | config) echo 8192 ;;
    *) echo 4096 ;;
  esac
}
dictionary() {
  if [ -f "$FUZZ_DIR/$1.dict" ]; then
    echo "$FUZZ_DIR/$1.dict"
  elif [[ $1 == *_trajectory || $1 == pose_matrix || $1 == calibration ]]; then
    echo "$FUZZ_DIR/numeric_text.dict"
  fi
}
# LibTorch's targets start with ~1 GB resident (its libraries, ASan's shadow); the text readers need far less.
rss_limit() {
  case $1 in
    npy | calibration | *_sequence | config | model_file | prior_weights) echo 6144 ;;
    *) echo 2048 ;;
  esac
}

ARTIFACTS=$BUILD_DIR/fuzz-artifacts
SCRATCH=$(mktemp -d "${FSLAM_FUZZ_SCRATCH_ROOT:-/dev/shm}/fslam-fuzz-run.XXXXXX")
trap 'rm -rf "$SCRATCH"' EXIT
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_stack_use_after_return=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$FUZZ_DIR/lsan.supp:print_suppressions=0}
export FSLAM_FUZZ_TMP=$SCRATCH
found=0
rows=()
for target in "${TARGETS[@]}"; do
  corpus=$BUILD_DIR/fuzz-corpus/$target
  artifacts=$ARTIFACTS/$target
  mkdir -p "$corpus" "$artifacts"
  before=$(find "$artifacts" -type f | wc -l)
  dict=$(dictionary "$target")
  log=$BUILD_DIR/fuzz-logs/$target.log
  mkdir -p "$(dirname "$log")"
  start=$(date +%s.%N)
  seeds=()  # new inputs go to the first directory, the working corpus; the committed ones are read only
  for dir in "$FUZZ_DIR/corpus/$target" "$FUZZ_DIR/regressions/$target"; do [ -d "$dir" ] && seeds+=("$dir"); done
  status=0
  (cd "$SCRATCH" && "$BUILD_DIR/tests/fuzz/${target}_fuzz" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 \
    -rss_limit_mb="$(rss_limit "$target")" -max_len="$(max_len "$target")" -print_final_stats=1 \
    -artifact_prefix="$artifacts/" ${dict:+-dict="$dict"} "$corpus" "${seeds[@]}") >"$log" 2>&1 || status=$?
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  new=$(( $(find "$artifacts" -type f | wc -l) - before ))
  if [ "$status" -ne 0 ] && [ "$new" -eq 0 ]; then new="exit $status"; fi
  [ "$new" != 0 ] && found=1
  size=$(find "$corpus" -type f | wc -l)
  bytes=$(du -sk --apparent-size "$corpus" | cut -f1)
  rows+=("$(printf '%-22s %12s %9s %8.0f %12s %8s %8s' "$target" "${execs:-?}" "${rate:-?}" "$wall" "$new" \
    "$size" "${bytes}K")")
  echo "[fuzz] $target: ${execs:-?} executions, ${rate:-?}/s, new crashes: $new (log $log)"
done

printf '\n%-22s %12s %9s %8s %12s %8s %8s\n' target executions exec/s wall_s new_crashes corpus size
printf '%s\n' "${rows[@]}"
echo "[fuzz] crash, leak and timeout inputs: $ARTIFACTS/<target>/; logs: $BUILD_DIR/fuzz-logs/"
exit "$found"

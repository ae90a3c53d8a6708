#!/usr/bin/env bash
# The default test suite under CPU load: scripts/stress_test.sh [ROUNDS] [BUILD_DIR]
#
# Runs the suite (CTest label `unit`, as scripts/test.sh) ROUNDS times (default 3) in a built tree (default build/,
# built first if needed) while as many busy processes as the machine has cores compete for the CPU, then prints every
# test that failed in any round and in how many rounds. Exit status 1 when any test failed. The busy processes are
# stopped when the script ends, also on Ctrl-C.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ROUNDS=${1:-3}
BUILD_DIR=${2:-$ROOT/build}
[[ "$ROUNDS" =~ ^[1-9][0-9]*$ ]] || { echo "stress_test: ROUNDS must be a positive integer, got '$ROUNDS'" >&2; exit 2; }

bash "$ROOT/scripts/build.sh" "$BUILD_DIR" >/dev/null
cores=$(nproc)
jobs=${FSLAM_JOBS:-$cores}

busy=()
stop_load() { [ ${#busy[@]} -gt 0 ] && kill "${busy[@]}" 2>/dev/null; wait "${busy[@]}" 2>/dev/null || true; busy=(); }
trap stop_load EXIT
trap 'exit 130' INT TERM
for _ in $(seq "$cores"); do
  yes >/dev/null &
  busy+=($!)
done
echo "[stress] $ROUNDS round(s) of the default suite, ctest -j $jobs, beside $cores busy process(es)"

declare -A failures=()
total=0
for round in $(seq "$ROUNDS"); do
  start=$(date +%s)
  log="$BUILD_DIR/Testing/stress_round_$round.log"
  mkdir -p "$(dirname "$log")"
  # A failing round is reported below, not fatal: the remaining rounds still run.
  (cd "$BUILD_DIR" && ctest -j "$jobs" --timeout 900 -LE long --output-on-failure >"$log" 2>&1) || true
  ran=$(sed -n 's/.*tests passed, [0-9]* tests failed out of \([0-9]*\).*/\1/p' "$log" | tail -1)
  [ -n "$ran" ] || { echo "[stress] round $round: ctest did not finish, see $log" >&2; exit 1; }
  total=$((total + ran))
  failed_now=()
  if [ -f "$BUILD_DIR/Testing/Temporary/LastTestsFailed.log" ] && grep -q "tests failed out of" "$log" &&
     ! grep -q " 0 tests failed out of" "$log"; then
    while IFS= read -r line; do
      name=${line#*:}
      failures[$name]=$(( ${failures[$name]:-0} + 1 ))
      failed_now+=("$name")
    done <"$BUILD_DIR/Testing/Temporary/LastTestsFailed.log"
  fi
  echo "[stress] round $round/$ROUNDS: $ran tests, ${#failed_now[@]} failed, $(( $(date +%s) - start )) s (log: $log)"
  for name in "${failed_now[@]}"; do echo "    FAILED $name"; done
done

echo "[stress] $ROUNDS round(s) x $((total / ROUNDS)) tests under load: ${#failures[@]} distinct test(s) failed"
for name in "${!failures[@]}"; do echo "  $name: failed in ${failures[$name]} of $ROUNDS round(s)"; done | sort
[ ${#failures[@]} -eq 0 ]

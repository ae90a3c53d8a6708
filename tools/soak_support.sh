# Sourced by the soak scripts (tools/soak_slam.sh, tools/soak_train.sh).

# prepare_output DIR: an empty output directory (a previous soak's is removed).
prepare_output() {
  rm -rf "$1"
  mkdir -p "$1"
}

# sample_rss PID CSV COLUMN PROGRESS_COMMAND...: until PID exits, once a second, appends "seconds,progress,rss_mib"
# to CSV (header "seconds,COLUMN,rss_mib"); PROGRESS_COMMAND prints the progress so far (frames, steps) or nothing.
# Returns PID's exit status.
sample_rss() {
  local pid=$1 csv=$2 column=$3
  shift 3
  echo "seconds,$column,rss_mib" >"$csv"
  local t0 rss_kb progress status=0
  t0=$(date +%s)
  while kill -0 "$pid" 2>/dev/null; do
    rss_kb=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
    progress=$("$@" 2>/dev/null | tr -dc '0-9' || true)
    [ -n "$rss_kb" ] && echo "$(( $(date +%s) - t0 )),${progress:-0},$(( rss_kb / 1024 ))" >>"$csv"
    sleep 1
  done
  wait "$pid" || status=$?
  return "$status"
}

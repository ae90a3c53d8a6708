#!/usr/bin/env bash
# scripts/check_layers.py on a made-up tree: lower (no deps), upper (DEPS lower, PRIVATE_DEPS secret), secret, and
# a header-only util/. Each rule is broken once; the checker must name each file:line, and pass the clean tree.
#   check_layers_test.sh PYTHON CHECK_LAYERS_PY
set -euo pipefail
PYTHON=$1
CHECK=$2
tree=$(mktemp -d)
trap 'rm -rf "$tree"' EXIT
mkdir -p "$tree"/csrc/{lower,upper,secret} "$tree"/include/fslam/{lower,upper,secret,util}
cat >"$tree/csrc/CMakeLists.txt" <<'CMAKE'
fslam_add_header_library(NAME fslam_shared DIRECTORY secret HEADERS shared.h)
CMAKE
echo 'fslam_add_library(NAME fslam_lower SOURCES a.cpp)' >"$tree/csrc/lower/CMakeLists.txt"
echo 'fslam_add_library(NAME fslam_secret SOURCES s.cpp)' >"$tree/csrc/secret/CMakeLists.txt"
cat >"$tree/csrc/upper/CMakeLists.txt" <<'CMAKE'
# a comment naming fslam_add_library(NAME fslam_fake SOURCES z.cpp) is no declaration
fslam_add_library(NAME fslam_upper
  SOURCES b.cpp
  HEADERS types.h
  DEPS fslam_lower fslam_shared
  PRIVATE_DEPS fslam_secret)
CMAKE
touch "$tree"/include/fslam/lower/a.h "$tree"/include/fslam/secret/s.h "$tree"/include/fslam/secret/shared.h \
  "$tree"/include/fslam/util/check.h "$tree"/include/fslam/upper/types.h
printf '#include "fslam/lower/a.h"\n' >"$tree/csrc/lower/a.cpp"
printf '#include "fslam/secret/s.h"\n' >"$tree/csrc/secret/s.cpp"
printf '#include "fslam/upper/b.h"\n#include "fslam/secret/s.h"\n#include "fslam/util/check.h"\n' >"$tree/csrc/upper/b.cpp"
printf '#include "fslam/lower/a.h"\n#include "fslam/upper/types.h"\n#include "fslam/secret/shared.h"\n' \
  >"$tree/include/fslam/upper/b.h"

if ! "$PYTHON" "$CHECK" "$tree" >"$tree/out" 2>&1; then
  cat "$tree/out"
  echo "FAIL: the clean tree has violations" >&2
  exit 1
fi

expect() {  # expect FILE:LINE TEXT: the checker fails and names it
  if "$PYTHON" "$CHECK" "$tree" >"$tree/out" 2>&1; then
    echo "FAIL: $1 ($2) passed the check" >&2
    exit 1
  fi
  grep -qF "$1: $2" "$tree/out" || { cat "$tree/out"; echo "FAIL: no line '$1: $2'" >&2; exit 1; }
}
# A lower layer including an upper one.
printf '#include "fslam/lower/a.h"\n#include "fslam/upper/b.h"\n' >"$tree/csrc/lower/a.cpp"
expect csrc/lower/a.cpp:2 "fslam_lower includes fslam/upper/b.h of fslam_upper, which fslam_lower does not link"
printf '#include "fslam/lower/a.h"\n' >"$tree/csrc/lower/a.cpp"
# A public header naming a private dependency.
printf '#include "fslam/secret/s.h"\n' >>"$tree/include/fslam/upper/b.h"
expect include/fslam/upper/b.h:4 "fslam_upper includes fslam/secret/s.h of fslam_secret, which fslam_upper does not link publicly"
sed -i '4d' "$tree/include/fslam/upper/b.h"
# A header no library owns, and util/ including a layer.
printf '#include "fslam/nowhere/x.h"\n' >>"$tree/csrc/upper/b.cpp"
expect csrc/upper/b.cpp:4 "includes fslam/nowhere/x.h, which no library owns"
sed -i '4d' "$tree/csrc/upper/b.cpp"
printf '#include "fslam/lower/a.h"\n' >"$tree/include/fslam/util/check.h"
expect include/fslam/util/check.h:1 "util/ includes fslam/lower/a.h: util/ may include only util/"
: >"$tree/include/fslam/util/check.h"
# A source added by target_sources is checked as the target's own.
echo 'target_sources(fslam_lower PRIVATE extra.cpp)' >>"$tree/csrc/lower/CMakeLists.txt"
printf '#include "fslam/secret/s.h"\n' >"$tree/csrc/lower/extra.cpp"
expect csrc/lower/extra.cpp:1 "fslam_lower includes fslam/secret/s.h of fslam_secret, which fslam_lower does not link"
rm "$tree/csrc/lower/extra.cpp"
sed -i '/target_sources/d' "$tree/csrc/lower/CMakeLists.txt"
# A source listed but missing.
rm "$tree/csrc/secret/s.cpp"
expect csrc/secret/s.cpp "listed in fslam_secret's sources but missing"
echo "check_layers_test: every violation found"

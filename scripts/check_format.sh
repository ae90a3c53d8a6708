#!/usr/bin/env bash
# Fails when a tracked source differs from its formatter: C++/CUDA from .clang-format (clang-format-14, the version
# Debian 12 ships: formatters of other versions disagree on some lines), Python from ruff.toml (ruff format, pinned in
# scripts/setup.sh). scripts/check_format.sh --fix formats in place instead.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
CLANG_FORMAT=${FSLAM_CLANG_FORMAT:-clang-format-14}
RUFF=${FSLAM_RUFF:-${FSLAM_VENV:-$HOME/.cache/fslam/venv}/bin/ruff}
FIX=0
[ "${1:-}" = --fix ] && FIX=1

if git -C "$ROOT" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t cpp < <(git ls-files -- '*.cpp' '*.h' '*.cu' '*.cuh')
  mapfile -t py < <(git ls-files -- '*.py')
else  # an exported tree without .git
  mapfile -t cpp < <(find csrc include tests python tools examples -type f \
    \( -name '*.cpp' -o -name '*.h' -o -name '*.cu' -o -name '*.cuh' \) 2>/dev/null | sort)
  mapfile -t py < <(find python tools tests -type f -name '*.py' 2>/dev/null | sort)
fi

for tool in "$CLANG_FORMAT" "$RUFF"; do
  command -v "$tool" >/dev/null || { echo "[format] $tool not found: run scripts/setup.sh" >&2; exit 2; }
done

if [ "$FIX" = 1 ]; then
  "$CLANG_FORMAT" -i "${cpp[@]}"
  "$RUFF" format --quiet "${py[@]}"
  echo "[format] formatted ${#cpp[@]} C++ and ${#py[@]} Python files"
  exit 0
fi

# One process for all files; each difference is reported as "FILE:LINE:COL: error: code should be clang-formatted".
mapfile -t differ < <("$CLANG_FORMAT" --dry-run -Werror "${cpp[@]}" 2>&1 |
  sed -n 's/^\(.*\):[0-9]*:[0-9]*: error: code should be clang-formatted.*/\1/p' | sort -u)
if ! "$RUFF" format --check --quiet "${py[@]}" >/dev/null 2>&1; then
  mapfile -t -O "${#differ[@]}" differ < <("$RUFF" format --check "${py[@]}" 2>/dev/null | sed -n 's/^Would reformat: //p')
fi
if [ ${#differ[@]} -gt 0 ]; then
  echo "[format] ${#differ[@]} file(s) differ from .clang-format / ruff.toml (fix: scripts/check_format.sh --fix):" >&2
  printf '  %s\n' "${differ[@]}" >&2
  exit 1
fi
echo "[format] ${#cpp[@]} C++ and ${#py[@]} Python files formatted"

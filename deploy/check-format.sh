#!/usr/bin/env bash
# Checks that every C and C++ source in the tree is as clang-format writes it (Debian 12's
# clang-format 14 with the root .clang-format). Lists the files that are not and exits 1;
#   bash deploy/check-format.sh --fix
# formats them in place instead. Run by .ci/run. Build trees and generated code are not checked
# (they are not in git).
set -euo pipefail
cd "$(dirname "$0")/.."
CLANG_FORMAT=${CLANG_FORMAT:-clang-format}

if ! version=$("$CLANG_FORMAT" --version 2>/dev/null); then
  echo "check-format: $CLANG_FORMAT not found (deploy/install-deps.sh installs clang-format)" >&2
  exit 2
fi
if [[ $version != *"version 14."* ]]; then
  echo "check-format: the tree is formatted with clang-format 14 (Debian 12); this is: $version" >&2
  exit 2
fi

if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files -- '*.c' '*.cc' '*.cpp' '*.h' '*.hpp')
else
  mapfile -t files < <(find . -path ./build -prune -o -path './build-*' -prune -o -type f \
    \( -name '*.c' -o -name '*.cc' -o -name '*.cpp' -o -name '*.h' -o -name '*.hpp' \) -print)
fi

if [[ ${1:-} == --fix ]]; then
  "$CLANG_FORMAT" -i "${files[@]}"
  echo "check-format: formatted ${#files[@]} files"
  exit 0
fi

# One clang-format run over every file; each violation names its file first.
report=$("$CLANG_FORMAT" --dry-run --Werror "${files[@]}" 2>&1 || true)
mapfile -t bad < <(grep -oE '^[^:]+:[0-9]+:[0-9]+: error' <<<"$report" | cut -d: -f1 | sort -u)
if ((${#bad[@]} > 0)); then
  echo "check-format: ${#bad[@]} of ${#files[@]} files are not clang-formatted:" >&2
  printf '  %s\n' "${bad[@]}" >&2
  echo "fix with: bash deploy/check-format.sh --fix" >&2
  exit 1
fi
echo "check-format: all ${#files[@]} C/C++ files are clang-formatted"

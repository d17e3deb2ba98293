#!/usr/bin/env bash
# check_no_numerics.sh [--expect-found] FILE...
# Fails (exit 1) when one of the executables or libraries holds a symbol of Eigen, CHOLMOD /
# SuiteSparse or Ipopt (defined or referenced, in the symbol table or the dynamic one), or an
# executable or shared object depends on such a library (DT_NEEDED). Exit 0 when none does; 2 when
# a file cannot be read. --expect-found turns the verdict round: the check of the check, run on a
# library that does hold numerics (exit 0 only when it finds them).
set -uo pipefail

expect_found=0
if [[ ${1:-} == --expect-found ]]; then
  expect_found=1
  shift
fi
if (($# == 0)); then
  echo "usage: $0 [--expect-found] FILE..." >&2
  exit 2
fi

symbol_pattern='Eigen::|cholmod_|SuiteSparse_|Ipopt::'
library_pattern='cholmod|suitesparse|ipopt'
found=0
for file in "$@"; do
  if [[ ! -r $file ]]; then
    echo "cannot read $file" >&2
    exit 2
  fi
  if ! symbols=$(nm -C "$file" 2>/dev/null); then
    echo "nm cannot read $file" >&2
    exit 2
  fi
  dynamic=$(nm -C -D "$file" 2>/dev/null || true)  # none for a static library
  hits=$(printf '%s\n%s\n' "$symbols" "$dynamic" | grep -E "$symbol_pattern" | sort -u)
  needed=$(readelf -d "$file" 2>/dev/null | grep NEEDED | grep -Ei "$library_pattern" || true)
  count=$(grep -c . <<<"$hits" || true)
  if [[ -n $hits || -n $needed ]]; then
    found=1
    echo "$file: $count numeric symbols${needed:+, and it needs:}"
    [[ -n $needed ]] && echo "$needed"
    head -n 5 <<<"$hits"
  else
    echo "$file: no Eigen, CHOLMOD or Ipopt symbol ($(grep -c . <<<"$symbols") symbols read)"
  fi
done

if ((expect_found)); then
  ((found)) && exit 0
  echo "expected numeric symbols, found none: the check sees nothing" >&2
  exit 1
fi
exit $found

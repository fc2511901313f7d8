#!/usr/bin/env bash
# The longest functions of the library and the kernels, by lines from the line that names the
# function to its closing brace (universal ctags' `end` field; lambdas count as part of the function
# that holds them). Usage: scripts/longest-functions.sh [N] [FOLDER...]  (default: 5, lib kernels)
set -euo pipefail
# Run from the repository root (or any tree with these folders).
n="${1:-5}"
shift || true
folders=("${@:-lib kernels}")
for folder in ${folders[@]}; do
  echo "$folder:"
  ctags -R -x --languages=C,C++ --langmap=C:+.cl --kinds-C=f --kinds-C++=f --fields=+ne \
      --_xformat='%n %e %F %N' "$folder" |
    awk '$2 != "" && $2 >= $1 { printf "%6d  %s:%d  %s\n", $2 - $1 + 1, $3, $1, $4 }' | sort -rn | head -n "$n"
done

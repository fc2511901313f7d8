#!/usr/bin/env bash
# Runs each libFuzzer harness of tests/fuzz for a bounded time under ASan + UBSan, starting from its
# seed corpus in tests/fuzz/corpus/<harness>; inputs it finds go to build-asan/corpus/<harness>, the
# seeds stay as they are. Prints each harness's executions; exits non-zero when a harness crashed
# (the input is saved as build-asan/crash-<harness>-*). The harnesses live in scripts/sanitize.sh's
# clang build, build-asan, whose library carries the fuzzer's coverage for the C API harness.
#
#   scripts/fuzz.sh [seconds per harness, default 60]      HARNESSES="obj" scripts/fuzz.sh 30
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
EACH=${1:-60}
HARNESSES=${HARNESSES:-scene_json obj c_api vdb}
[[ -f build-asan/CMakeCache.txt ]] || SANITIZE_BUILD_ONLY=1 bash scripts/sanitize.sh
targets=()
for h in $HARNESSES; do targets+=("vrc_fuzz_$h"); done
cmake --build build-asan --target "${targets[@]}" -j"${JOBS:-2}"
# PoCL's LLVM leak at exit is the one suppression (as in scripts/sanitize.sh); kernels are cached.
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0"
export VRC_CACHE_DIR="$PWD/build-asan/kernel-cache"
status=0
for h in $HARNESSES; do
  mkdir -p "build-asan/corpus/$h"
  found=""
  # The .vdb seeds are whole files of up to 40 KB; the text formats' inputs stay small.
  max_len=8192
  [[ $h == vdb ]] && max_len=65536
  if ! "build-asan/tests/fuzz/vrc_fuzz_$h" -max_total_time="$EACH" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
       -print_final_stats=1 -artifact_prefix="build-asan/crash-$h-" "build-asan/corpus/$h" "tests/fuzz/corpus/$h" \
       2>"build-asan/fuzz-$h.log"; then
    status=1
    found=", FOUND A CRASH (build-asan/fuzz-$h.log)"
  fi
  execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "build-asan/fuzz-$h.log" | grep -oE '[0-9]+$' || echo "?")
  echo "fuzz $h: $execs executions in $EACH s$found"
done
exit $status

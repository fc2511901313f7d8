#!/usr/bin/env bash
# Runs each libFuzzer harness of tests/fuzz for a bounded time under ASan + UBSan (clang, built in
# build-fuzz), starting from its seed corpus in tests/fuzz/corpus/<harness>; inputs it finds go to
# build-fuzz/corpus/<harness>, the seeds stay as they are. Prints each harness's executions; exits
# non-zero when a harness crashed (the input is saved as build-fuzz/crash-<harness>-*).
#
#   scripts/fuzz.sh [seconds per harness, default 60]      HARNESSES="obj" scripts/fuzz.sh 30
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
EACH=${1:-60}
HARNESSES=${HARNESSES:-scene_json obj c_api}
# The library itself carries the fuzzer's coverage (fuzzer-no-link) for the C API harness.
cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DVRC_FUZZ=ON -DVRC_SANITIZE=fuzzer-no-link,address,undefined -DVRC_BUILD_TESTS=OFF -DVRC_BUILD_EXAMPLES=OFF \
      -DVRC_BUILD_BENCH=OFF >/dev/null
targets=()
for h in $HARNESSES; do targets+=("vrc_fuzz_$h"); done
cmake --build build-fuzz --target "${targets[@]}" -j"${JOBS:-2}"
# PoCL's LLVM leak at exit is the one suppression (as in scripts/sanitize.sh); kernels are cached.
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0"
export VRC_CACHE_DIR="$PWD/build-fuzz/kernel-cache"
status=0
for h in $HARNESSES; do
  mkdir -p "build-fuzz/corpus/$h"
  found=""
  if ! "build-fuzz/tests/fuzz/vrc_fuzz_$h" -max_total_time="$EACH" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
       -print_final_stats=1 -artifact_prefix="build-fuzz/crash-$h-" "build-fuzz/corpus/$h" "tests/fuzz/corpus/$h" \
       2>"build-fuzz/fuzz-$h.log"; then
    status=1
    found=", FOUND A CRASH (build-fuzz/fuzz-$h.log)"
  fi
  execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "build-fuzz/fuzz-$h.log" | grep -oE '[0-9]+$' || echo "?")
  echo "fuzz $h: $execs executions in $EACH s$found"
done
exit $status

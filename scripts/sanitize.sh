#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer. One clang build,
# build-asan, serves this script and scripts/fuzz.sh: the libFuzzer harness of the C API needs the
# library built with the fuzzer's coverage, so every target is built with
# -fsanitize=fuzzer-no-link,address,undefined (the coverage hooks cost the tests little: without a
# fuzzer linked they are ASan's empty defaults). One thing is left out, for a reason outside vrc:
# the install test, whose consumer is a separate project built without ASan (it cannot load an
# ASan libvrc). The leaks of PoCL's LLVM-based kernel compiler are suppressed
# (tests/sanitizers/lsan.supp); no ASan, LSan or UBSan report of vrc code is.
#
#   scripts/sanitize.sh [extra ctest arguments, e.g. -L hard]      SANITIZE_BUILD_ONLY=1: build only
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
JOBS=${JOBS:-2}
start=$(date +%s)
# -O1 and line tables only: half the compile time of -O2 -g, and every report still names its lines.
cmake -S . -B build-asan -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
      -DVRC_SANITIZE=fuzzer-no-link,address,undefined -DVRC_FUZZ=ON -DVRC_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j"$JOBS"
echo "sanitize.sh: build-asan built in $(( $(date +%s) - start )) s"
[[ -n "${SANITIZE_BUILD_ONLY:-}" ]] && exit 0
export ASAN_OPTIONS="detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# The Python tests load the ASan libvrc into a Python that is not: its runtime has to come first.
export VRC_ASAN_RUNTIME="$(clang -print-file-name=libclang_rt.asan-x86_64.so)"
cd build-asan
start=$(date +%s)
status=0
ctest -j"$JOBS" --output-on-failure -E '^install\.consumer$' "$@" || status=$?
if (( status != 0 )) && [[ -s Testing/Temporary/LastTestsFailed.log ]]; then
  # LeakSanitizer's stop-the-world tracer can itself crash at a process's exit ("LeakSanitizer has
  # encountered a fatal error": a sanitizer failure, not a report; google/sanitizers#1353). A test
  # whose only failure is that, with no ASan, LSan or UBSan report in its output, runs once more;
  # any other failure stands.
  only_tracer=1
  while IFS=: read -r _ name; do
    out=$(awk -v t="$name" 'substr($0, index($0, " Testing: ") + 10) == t {on = 1} on {print}
                            on && index($0, "\"" t "\" end time") == 1 {exit}' Testing/Temporary/LastTest.log)
    if ! grep -q 'LeakSanitizer has encountered a fatal error' <<<"$out" ||
       grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer): |runtime error: |\[  FAILED  \]' <<<"$out"; then
      only_tracer=0
    fi
  done < Testing/Temporary/LastTestsFailed.log
  if (( only_tracer )); then
    echo "sanitize.sh: every failure above was LeakSanitizer's tracer crashing at exit; running them again"
    status=0
    ctest --output-on-failure --rerun-failed || status=$?
  fi
fi
echo "sanitize.sh: the suite ran $(( $(date +%s) - start )) s under ASan + UBSan"
exit "$status"

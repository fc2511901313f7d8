#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer: builds in build-asan
# (cmake -DVRC_SANITIZE=address,undefined) and runs ctest there. Two things are left out, each
# for a reason outside vrc: the leaks of PoCL's LLVM-based kernel compiler (tests/sanitizers/lsan.supp) and the install
# test, whose consumer is a separate project built without ASan (it cannot load an ASan libvrc).
# No ASan or UBSan report of vrc code is suppressed.
#
#   scripts/sanitize.sh [extra ctest arguments, e.g. -L hard]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
JOBS=${JOBS:-2}
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVRC_SANITIZE=address,undefined \
      -DVRC_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j"$JOBS"
export ASAN_OPTIONS="detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
cd build-asan
start=$(date +%s)
ctest -j"$JOBS" --output-on-failure -E '^install\.consumer$' "$@"
echo "sanitize.sh: the suite ran $(( $(date +%s) - start )) s under ASan + UBSan"

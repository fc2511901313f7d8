#!/usr/bin/env bash
# Runs a test binary with Intel's OpenCL CPU runtime visible beside PoCL (the ctest label
# opencl-impls, docs/opencl-implementations.md):
#
#   tests/opencl_impls.sh VENV BINARY [ARGS...]
#
# VENV is where scripts/install-deps.sh put the runtime (pip's intel-opencl-rt). Its lib folder also
# holds Khronos' ICD loader (libOpenCL.so.1), which loads OCL_ICD_FILENAMES and then
# /etc/OpenCL/vendors, so one process sees Intel's platform and PoCL's. VRC_TEST_PLATFORM=Intel makes
# Intel's device the tests' shared device. Without the runtime the binary still runs: every test
# skips with the reason (tests/test_environment.cpp), which ctest reports as skipped.
set -euo pipefail
venv="$1"
shift
lib="$(find "$venv" -maxdepth 4 -name libintelocl.so 2>/dev/null | head -n 1 || true)"
if [[ -n "$lib" ]]; then
  export OCL_ICD_FILENAMES="$lib"
  export LD_LIBRARY_PATH="$(dirname "$lib")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
else
  echo "opencl_impls.sh: no libintelocl.so under $venv (scripts/install-deps.sh installs it)"
fi
export VRC_TEST_PLATFORM="${VRC_TEST_PLATFORM:-Intel}"
exec "$@"

#!/usr/bin/env bash
# The kernel tests and benchmarks on a GPU machine that has an NVIDIA driver but none of vrc's
# Debian packages (docs/opencl-implementations.md):
#
#   scripts/gpu-check.sh pack [TARBALL]   here: build/'s binaries, the shared libraries they load
#                                         (but the C library and the driver) and the test data,
#                                         into TARBALL (default build/vrc-gpu-check.tar.xz, <= 64 MiB)
#   tar xf vrc-gpu-check.tar.xz && vrc-gpu-check/gpu-check.sh run [DEVICE]
#                                         there: finds libnvidia-opencl.so.1, writes an ICD file for
#                                         it if the system has none, runs the kernel tests and the
#                                         benchmarks on DEVICE (default "gpu"), at most 10 minutes
#
# `run` works on any OpenCL device: `gpu-check.sh run cpu` checks a tarball against PoCL.
set -euo pipefail

pack() {
  cd "$(dirname "${BASH_SOURCE[0]}")/.."
  local out="${1:-build/vrc-gpu-check.tar.xz}" stage
  stage="$(mktemp -d)"
  trap 'rm -rf "$stage"' RETURN
  local root="$stage/vrc-gpu-check"
  mkdir -p "$root/bin" "$root/lib" "$root/src/tests"
  local exes=(build/vrc-render build/tests/vrc_tests build/bench/vrc-bench-ss build/bench/vrc-bench-rc-vs-pt)
  for e in "${exes[@]}"; do
    [[ -x "$e" ]] || { echo "gpu-check.sh: $e is not built" >&2; return 1; }
    cp "$e" "$root/bin/"
  done
  # Every library the binaries load, but those of the C runtime (the target has its own, and a
  # mismatched libc breaks its loader) and any OpenCL driver (the target's own).
  ldd "${exes[@]}" | awk '/=> \// {print $3}' | sort -u | while read -r lib; do
    case "$(basename "$lib")" in
      libc.so.*|libm.so.*|libdl.so.*|librt.so.*|libpthread.so.*|ld-linux*|libpocl*|libnvidia*) ;;
      *) cp -L "$lib" "$root/lib/" ;;
    esac
  done
  # The tests read scenes and data from VRC_SOURCE_DIR (compiled in): the run makes a link there.
  cp -r tests/scenes tests/data "$root/src/tests/"
  cp scripts/gpu-check.sh "$root/gpu-check.sh"
  echo "$(cd build && pwd)/.." > "$root/source-dir"  # where VRC_SOURCE_DIR pointed at build time
  tar -C "$stage" -cJf "$out" vrc-gpu-check
  local bytes
  bytes=$(stat -c %s "$out")
  echo "gpu-check.sh: $out, $((bytes / 1048576)) MiB"
  [[ $bytes -le $((64 * 1048576)) ]] || { echo "gpu-check.sh: the tarball exceeds 64 MiB" >&2; return 1; }
}

run() {
  local here device="${1:-gpu}"
  here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
  export LD_LIBRARY_PATH="$here/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  # The packed ICD loader reads OCL_ICD_VENDORS; without a system ICD file for NVIDIA, write one.
  if [[ "$device" == gpu ]] && ! grep -qs nvidia /etc/OpenCL/vendors/*.icd; then
    local nv=""
    for dir in /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/lib /usr/local/nvidia/lib64 /usr/local/cuda/lib64; do
      [[ -e "$dir/libnvidia-opencl.so.1" ]] && { nv="$dir/libnvidia-opencl.so.1"; break; }
    done
    [[ -n "$nv" ]] || nv="$(ldconfig -p 2>/dev/null | awk '/libnvidia-opencl.so.1/ {print $NF; exit}')"
    [[ -n "$nv" ]] || { echo "gpu-check.sh: no libnvidia-opencl.so.1 on this machine" >&2; return 1; }
    mkdir -p "$here/vendors"
    echo "$nv" > "$here/vendors/nvidia.icd"
    export OCL_ICD_VENDORS="$here/vendors"
    echo "gpu-check.sh: wrote $here/vendors/nvidia.icd -> $nv"
  fi
  # The tests find tests/scenes and tests/data under the source folder they were built in.
  local src
  src="$(cat "$here/source-dir")"
  if [[ ! -d "$src/tests/scenes" ]]; then
    mkdir -p "$src" 2>/dev/null && ln -sfn "$here/src/tests" "$src/tests" ||
      { echo "gpu-check.sh: cannot create $src/tests for the tests' data" >&2; return 1; }
  fi
  export VRC_DEVICE="$device" VRC_CACHE_DIR="$here/kernel-cache"
  "$here/bin/vrc-render" --list-devices
  local deadline=$((SECONDS + 600)) status=0
  timeout 420 "$here/bin/vrc_tests" --gtest_brief=1 \
    --gtest_filter='Device.*:NanoVdbLayout.*:SingleScatter*:DeviceBVH.*:GridMedium.*:SphericalHarmonics.*:ShRecords.*:MultipleScatter.*:SurfaceScatter.*:PathTracerAnalytic.*:TinyKernelRuns.*' ||
    status=1
  # The single-scattering throughput (65536 points, 16 samples, 3 repeats) and rc against pt.
  local left=$((deadline - SECONDS))
  timeout "$left" "$here/bin/vrc-bench-ss" || status=1
  left=$((deadline - SECONDS))
  [[ $left -gt 10 ]] && { timeout "$left" "$here/bin/vrc-bench-rc-vs-pt" || status=1; } ||
    { echo "gpu-check.sh: no time left for vrc-bench-rc-vs-pt"; status=1; }
  return $status
}

case "${1:-}" in
  pack) shift; pack "$@" ;;
  run) shift; run "$@" ;;
  *) echo "usage: gpu-check.sh pack [TARBALL] | run [DEVICE]" >&2; exit 2 ;;
esac

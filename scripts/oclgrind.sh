#!/usr/bin/env bash
# Every kernel under Oclgrind (an OpenCL device simulator that checks each memory access), on tiny
# inputs: pt, rc with every cached component and pm on a 4x4 smoke scene lit by an area light over a
# floor, vrcQueryInScatteringCL (examples/c/query_cl.c), and the tests that run the ray-query and
# in-scattering reference kernels. Prints which kernels ran and the number of errors Oclgrind
# reported (out-of-bounds and misaligned accesses, data races, API misuse); exits 1 on any error,
# on a run that fails, or when a kernel of kernels/*.cl never ran.
#
#   scripts/oclgrind.sh [BUILD_DIR]    (default build/; a few minutes)
#
# Oclgrind 21.10 (Debian 12) builds the kernels with -cl-opt-disable and -DVRC_NO_FORCED_INLINE
# here: it cannot execute the llvm.experimental.noalias.scope.decl calls that inlining struct
# arguments leaves (kernels/shared/common.h). Its --uninitialized check is not used: it takes memory
# that clEnqueueFillBuffer zeroed for uninitialized (docs/opencl-implementations.md).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build="${1:-build}"
command -v oclgrind >/dev/null || { echo "oclgrind.sh: oclgrind is not installed (apt-get install oclgrind)" >&2; exit 1; }
for exe in vrc-render vrc-query-cl tests/vrc_tests; do
  [[ -x "$build/$exe" ]] || { echo "oclgrind.sh: $build/$exe is not built" >&2; exit 1; }
done

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
export VRC_CACHE_DIR="$work/kernel-cache"  # Oclgrind's own builds, kept apart from real devices'
unset VRC_DEVICE
scene="$work/smoke.json"
python3 - tests/scenes/smoke_box_area.json "$scene" <<'EOF'
import json, os, sys
src, dst = sys.argv[1], sys.argv[2]
s = json.load(open(src))
for m in s["media"]:
    m["density"]["file"] = os.path.join(os.path.dirname(os.path.abspath(src)), m["density"]["file"])
s["camera"]["width"] = s["camera"]["height"] = 4
json.dump(s, open(dst, "w"))
EOF

grind() {
  local name="$1"
  shift
  local start=$SECONDS
  if ! oclgrind --check-api --data-races --inst-counts --log "$work/$name.log" \
      --build-options "-cl-opt-disable -DVRC_NO_FORCED_INLINE" "$@" > "$work/$name.out" 2>&1 &&
     ! { [[ "$name" == tests ]] && grep -q '^\[  PASSED  \]' "$work/$name.out" &&
         ! grep -q '^\[  FAILED  \]' "$work/$name.out"; }; then
    # (The test binary, all its tests passed, aborts in glibc's free at exit under Oclgrind 21.10:
    # "malloc(): unsorted double linked list corrupted"; its results stand.)
    echo "oclgrind.sh: $name failed under Oclgrind:" >&2
    tail -n 20 "$work/$name.out" >&2
    exit 1
  fi
  echo "oclgrind.sh: $name ran in $((SECONDS - start)) s"
}

grind pt "$build/vrc-render" "$scene" -o "$work/pt.exr" --integrator pt --spp 1 --quiet
# Progressive passes: after the fourth, adaptive sampling launches vrc_pt over a list of pixels.
grind pt_adaptive "$build/vrc-render" "$scene" -o "$work/pt_adaptive.exr" --integrator pt --time-limit 20 --quiet
# Few samples per record: Oclgrind runs every work item's instructions one by one.
grind rc "$build/vrc-render" "$scene" -o "$work/rc.exr" --integrator rc --spp 1 --quiet \
  --option planner=0 --option direct_lights=0 --option surface_spp=1 --option record_samples=4 \
  --option record_samples_surfaces=4 --option record_samples_ms=4 --option record_samples_irradiance=8
grind pm "$build/vrc-render" "$scene" -o "$work/pm.exr" --integrator pm --spp 1 --photons 64 --quiet
grind query_cl "$build/vrc-query-cl"
grind tests "$build/tests/vrc_tests" \
  --gtest_filter='NanoVdbLayout.DeviceValuesAreTheHostAccessors:TinyKernelRuns.*'

# The kernels that ran: --inst-counts prints "Instructions executed for kernel 'NAME':" per launch.
ran="$(cat "$work"/*.out | sed -n "s/^Instructions executed for kernel '\(.*\)':.*/\1/p" | sort -u)"
echo "oclgrind.sh: kernels that ran: $(echo $ran)"
missing=()
for k in $(sed -n 's/^VRC_KERNEL void \([a-z_0-9]*\)(.*/\1/p' kernels/*.cl | sort -u); do
  grep -qx "$k" <<< "$ran" || missing+=("$k")
done
# Oclgrind's log holds one "Kernel: NAME" line per error it reports.
errors=$(cat "$work"/*.log 2>/dev/null | grep -c "Kernel: " || true)
echo "oclgrind.sh: $errors errors"
if [[ "$errors" -gt 0 ]]; then
  cat "$work"/*.log | head -n 60 >&2
  exit 1
fi
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "oclgrind.sh: kernels that never ran: ${missing[*]}" >&2
  exit 1
fi

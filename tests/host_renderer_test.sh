#!/usr/bin/env bash
# examples/c/host_renderer (its own ray marching, vrc's batched in-scatter query, the scene through
# the typed calls) against vrc-render's path-traced image of the same scene, examples/scenes/host_fog.json:
# their 4x4-block means must agree within 5 % (relative L1; at 1024 spp the reference's own noise
# is about 1 %, the example's about 2 %).
#
#   tests/host_renderer_test.sh VRC_RENDER HOST_RENDERER SOURCE_DIR
set -euo pipefail
VRC_RENDER=$1
HOST_RENDERER=$2
SRC=$3
WORK=$(mktemp -d "${TMPDIR:-/tmp}/vrc-host-renderer.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
"$VRC_RENDER" "$SRC/examples/scenes/host_fog.json" -o "$WORK/reference.exr" --integrator pt --spp 1024 -q
"$HOST_RENDERER" "$WORK/host.exr" "$WORK/reference.exr" 0.05

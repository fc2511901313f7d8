#!/usr/bin/env bash
# Proves the install: `cmake --install` the build into a fresh prefix, configure and build the
# standalone examples/c/consumer project against it with find_package(vrc), run it, run the
# installed vrc-render (kernels are embedded, so no source tree is needed at run time), and compare
# the consumer's host_renderer (typed scene calls, batched in-scatter query) with its image.
#
#   tests/install_test.sh BUILD_DIR SOURCE_DIR [C_COMPILER]
set -euo pipefail

if [[ $# -lt 2 ]]; then
  echo "usage: $0 BUILD_DIR SOURCE_DIR [C_COMPILER]" >&2
  exit 2
fi
BUILD=$1
SRC=$2
CC_ARG=()
if [[ $# -ge 3 && -n "$3" ]]; then CC_ARG=(-DCMAKE_C_COMPILER="$3"); fi

WORK=$(mktemp -d "${TMPDIR:-/tmp}/vrc-install-test.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
PREFIX="$WORK/prefix"

echo "== cmake --install $BUILD --prefix $PREFIX"
cmake --install "$BUILD" --prefix "$PREFIX" >"$WORK/install.log" || { cat "$WORK/install.log"; exit 1; }
for f in include/vrc.h; do
  [[ -f "$PREFIX/$f" ]] || { echo "not installed: $f" >&2; exit 1; }
done
config=$(find "$PREFIX" -name vrcConfig.cmake -print -quit)
[[ -n "$config" ]] || { echo "vrcConfig.cmake not installed" >&2; exit 1; }

echo "== configure examples/c/consumer against the prefix"
# Run from a copy outside the source tree, as a user project would be.
mkdir -p "$WORK/src/consumer"
cp "$SRC/examples/c/consumer/CMakeLists.txt" "$WORK/src/consumer/"
cp "$SRC/examples/c/minimal.c" "$SRC/examples/c/host_renderer.c" "$SRC/examples/c/query_cl.c" "$WORK/src/"
cmake -S "$WORK/src/consumer" -B "$WORK/consumer-build" -DCMAKE_PREFIX_PATH="$PREFIX" \
  -DCMAKE_BUILD_TYPE=Release "${CC_ARG[@]}" >"$WORK/configure.log" || { cat "$WORK/configure.log"; exit 1; }
echo "== build"
cmake --build "$WORK/consumer-build" >"$WORK/build.log" || { cat "$WORK/build.log"; exit 1; }

echo "== run the consumer"
"$WORK/consumer-build/minimal" "$WORK/minimal.exr"
[[ -s "$WORK/minimal.exr" ]] || { echo "minimal.exr not written" >&2; exit 1; }
echo "== run query_cl (in-scatter query on the program's own OpenCL buffers)"
"$WORK/consumer-build/query_cl"

echo "== run the installed vrc-render"
if [[ -x "$PREFIX/bin/vrc-render" ]]; then
  "$PREFIX/bin/vrc-render" "$SRC/tests/scenes/cli_tiny.json" -o "$WORK/tiny.exr" --spp 1
  [[ -s "$WORK/tiny.exr" && -s "$WORK/tiny.png" ]] || { echo "installed vrc-render wrote no images" >&2; exit 1; }
  echo "== the consumer's host_renderer against the installed vrc-render"
  bash "$SRC/tests/host_renderer_test.sh" "$PREFIX/bin/vrc-render" "$WORK/consumer-build/host_renderer" "$SRC"
else
  echo "vrc-render not installed (VRC_BUILD_EXAMPLES=OFF): skipped"
fi
echo "install test passed"

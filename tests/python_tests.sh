#!/usr/bin/env bash
# Runs the Python bindings' pytest suite (bindings/python/tests) and the Python example against this
# build's libvrc, with the first python3 that has numpy and pytest (scripts/install-deps.sh installs
# Debian's python3-numpy, python3-pytest, python3-pyopencl, python3-matplotlib and python3-distributed).
#   tests/python_tests.sh SOURCE_DIR LIBVRC VRC_RENDER
set -euo pipefail
src="$1" lib="$2" render="$3"
py=""
for candidate in /usr/bin/python3 python3; do
  if command -v "$candidate" >/dev/null 2>&1 && "$candidate" -c "import numpy, pytest" 2>/dev/null; then
    py="$candidate"; break
  fi
done
if [[ -z "$py" ]]; then
  echo "python_tests: no python3 with numpy and pytest (bash scripts/install-deps.sh installs them)" >&2
  exit 1
fi
# Under scripts/sanitize.sh libvrc is built with ASan, and Python is not: ASan's runtime has to be
# loaded first, and the interpreter's own allocations, kept until exit by design, are not leaks.
# vrc-render carries its own (static) ASan runtime, so it runs without the preload.
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
if [[ -n "${VRC_ASAN_RUNTIME:-}" ]]; then
  export LD_PRELOAD="$VRC_ASAN_RUNTIME${LD_PRELOAD:+:$LD_PRELOAD}" ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
  printf '#!/bin/sh\nunset LD_PRELOAD\nexec "%s" "$@"\n' "$render" >"$tmp/vrc-render"
  chmod +x "$tmp/vrc-render"
  render="$tmp/vrc-render"
fi
export VRC_LIBRARY="$lib" VRC_RENDER="$render" PYTHONPATH="$src/bindings/python${PYTHONPATH:+:$PYTHONPATH}"
"$py" -m pytest -q -p no:cacheprovider "$src/bindings/python/tests"
out="$tmp/out"; mkdir -p "$out"
"$py" "$src/examples/python/render.py" "$src/tests/scenes/cli_tiny.json" "$out/tiny.png" rc 1
test -s "$out/tiny.png"
"$py" "$src/examples/python/error_vs_tolerance.py" "$src/tests/scenes/cli_tiny.json" "$out/error.png" 256
test -s "$out/error.png"
"$py" "$src/examples/python/smoke_frames.py" "$out/smoke" 3 16 rc 1
test -s "$out/smoke/smoke_0002.png"

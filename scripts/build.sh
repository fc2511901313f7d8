#!/usr/bin/env bash
# Installs the dependencies (if missing), configures build/ as Release and builds everything.
# Extra arguments go to the CMake configure step (e.g. -DVRC_BUILD_TESTS=OFF).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build build -j"$(nproc)"

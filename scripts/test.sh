#!/usr/bin/env bash
# Builds (scripts/build.sh) and runs the whole test suite with ctest. Extra arguments go to ctest
# (e.g. -R cli, -j2).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

bash scripts/build.sh
ctest --test-dir build --output-on-failure "$@"

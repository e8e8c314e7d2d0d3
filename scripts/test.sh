#!/usr/bin/env bash
# Runs the whole test suite: installs and builds as needed, then CTest (unit tests, CLI end-to-end and regression
# tests, the Python reader check).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh"
jobs=$(nproc 2>/dev/null || echo 2)
cd "$root/build"
ctest --output-on-failure -j "$jobs" "$@"

#!/usr/bin/env bash
# Runs the whole test suite: installs and builds as needed, then CTest (unit tests, CLI end-to-end and regression
# tests, the bad-input matrix, the Python reader check), then the sanitizer and fuzzing job (scripts/sanitize.sh:
# the unit tests, the bad-input matrix and the fuzz harnesses under AddressSanitizer + UBSan, in build-asan/).
# Arguments go to CTest and select tests: with arguments, or P4D_SANITIZE=0, the sanitizer job is skipped.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh"
jobs=$(nproc 2>/dev/null || echo 2)
(cd "$root/build" && ctest --output-on-failure -j "$jobs" "$@")
if [ $# -eq 0 ] && [ "${P4D_SANITIZE:-1}" != 0 ]; then
  "$root/scripts/sanitize.sh"
fi

#!/usr/bin/env bash
# Checks an install: installs and builds as needed, then the CTest suite (unit tests, CLI end-to-end and
# regression tests, the bad-input matrix, the Python reader check) without the entries labelled "long" — about 6
# minutes on 2 cores after the build, up to 10 when this virtual machine runs slow (554 entries; 2026-12-24).
# Arguments go to CTest and select tests (scripts/test.sh -R bad_input). The long entries (scripts/test_long.sh),
# the sanitizer and fuzzing job (scripts/sanitize.sh, about 15 minutes) and the ThreadSanitizer job
# (scripts/tsan.sh) are commands of their own; CI (.ci/run) runs them all.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh"
jobs=$(nproc 2>/dev/null || echo 2)
(cd "$root/build" && ctest --output-on-failure -j "$jobs" -LE long "$@")

#!/usr/bin/env bash
# Checks an install: installs and builds as needed, then the whole CTest suite (unit tests, CLI end-to-end and
# regression tests, the bad-input matrix, the Python reader check) — about 7 minutes on 2 cores after the build
# (549 entries in 377-388 s, 2026-12-24).
# Arguments go to CTest and select tests (scripts/test.sh -R bad_input). The sanitizer and fuzzing job is its own
# command (scripts/sanitize.sh, about 15 minutes); CI (.ci/run) runs both.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh"
jobs=$(nproc 2>/dev/null || echo 2)
(cd "$root/build" && ctest --output-on-failure -j "$jobs" "$@")

#!/usr/bin/env bash
# The CTest entries labelled "long" (tests/CMakeLists.txt: checks longer than trusting an install needs — whether
# the default training's 600 steps learn, the head experiment's script end to end; about 1.5 minutes on 2 cores),
# after building as needed.
# CI (.ci/run) runs them after scripts/test.sh. Arguments go to CTest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh"
jobs=$(nproc 2>/dev/null || echo 2)
(cd "$root/build" && ctest --output-on-failure -j "$jobs" -L long "$@")

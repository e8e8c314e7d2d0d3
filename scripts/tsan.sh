#!/usr/bin/env bash
# The threaded parts under ThreadSanitizer (clang): the frame cache and the read-ahead that decodes into it while a
# pass reads (geometry_test), the overlay videos' encoder threads (export_test). A build of its own in build-tsan/,
# of those tests and what they link only. Reports inside libraries that are not instrumented (OpenCV's reference
# counts, FFmpeg's threads, GDAL's start-up) are suppressed by scripts/tsan_suppressions.txt; any other report fails
# the job. CI runs it after scripts/sanitize.sh (.ci/run); about 10 minutes on 2 cores from a clean clone.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-tsan
"$root/scripts/setup.sh"
jobs=$(nproc 2>/dev/null || echo 2)
if [ ! -f "$build/build.ninja" ]; then
  flags="-fsanitize=thread"
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
    -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags" >/dev/null
fi
cmake --build "$build" -j "$jobs" --target geometry_test export_test
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$root/scripts/tsan_suppressions.txt"
"$build/geometry/geometry_test" --gtest_brief=1
"$build/export/export_test" --gtest_brief=1
echo "tsan: no reports"

#!/usr/bin/env bash
# The sanitizer and fuzzing job (docs/reliability.md): builds P4D with clang, AddressSanitizer and
# UndefinedBehaviorSanitizer in build-asan/ (its own folder; ccache), runs the unit tests, the bad-input matrix and
# every fuzz harness over its corpus under them, then fuzzes each reader for P4D_FUZZ_SECONDS (default 60) from
# its corpus plus seeds made from the samples. Any sanitizer report, crash or failed test fails the job; a crash
# input is kept under build-asan/fuzz/crashes/ (add it to fuzz/corpus/NAME/ once fixed: a regression input).
# Usage: scripts/sanitize.sh            P4D_FUZZ_SECONDS=0 skips the timed fuzzing.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-asan
"$root/scripts/setup.sh"
jobs=$(nproc 2>/dev/null || echo 2)
seconds=${P4D_FUZZ_SECONDS:-60}
if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
    -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DP4D_FUZZ=ON >/dev/null
fi
cmake --build "$build" -j "$jobs"

# Reports fail the process (halt_on_error, UBSan without recovery); leaks of the system's GL / OpenMP libraries
# are suppressed (scripts/lsan_suppressions.txt).
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$root/scripts/lsan_suppressions.txt:print_suppressions=0"

# Unit tests (gtest binaries beside the code), the bad-input matrix, and each harness over its corpus. The
# renderer's tests (Sim*) run without LeakSanitizer: Mesa's EGL driver is unloaded at exit, leaving allocations of
# an unknown module that no suppression can name.
selection='^(fuzz\.|bad_input\.)|^[A-Z]'
(cd "$build" && ctest --output-on-failure -j "$jobs" -R "$selection" -E '^Sim[A-Z]')
(cd "$build" && ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0" ctest --output-on-failure -j "$jobs" -R '^Sim[A-Z]')

if [ "$seconds" -gt 0 ]; then
  work=$build/fuzz
  rm -rf "$work/corpus" "$work/logs" "$work/crashes" "$work/tmp"
  mkdir -p "$work/corpus" "$work/logs" "$work/crashes" "$work/tmp"
  export TMPDIR=$work/tmp  # the harnesses' work folders (fuzz_util.h)
  # Seeds made from the samples, beside the kept corpus (read-only in the source tree): rigs, masks files, a JPEG.
  for name in $(cd "$root/fuzz/corpus" && ls); do cp -r "$root/fuzz/corpus/$name" "$work/corpus/$name"; done
  for sample in "$root"/samples/*/; do
    base=$(basename "$sample")
    [ -f "$sample/rig.yaml" ] && cp "$sample/rig.yaml" "$work/corpus/rig_yaml/sample_$base.yaml"
    [ -f "$sample/masks.yaml" ] && cp "$sample/masks.yaml" "$work/corpus/masks_yaml/sample_$base.yaml"
  done
  jpeg=$(ls -S "$root"/samples/tabletop_pick/front/rgb/*.jpg | tail -1)
  { printf '\0'; cat "$jpeg"; } >"$work/corpus/image/sample_colour.jpg.bin"
  { printf '\3'; cat "$jpeg"; } >"$work/corpus/image/sample_grey.jpg.bin"
  fuzz_one() {  # fuzz_one NAME: libFuzzer for $seconds seconds (seeded), its log and final statistics kept
    local name=$1
    (cd "$work/crashes" && "$build/fuzz/${name}_fuzz" "$work/corpus/$name" -seed=18 -max_total_time="$seconds" \
      -timeout=20 -rss_limit_mb=3072 -max_len=8192 -print_final_stats=1 -artifact_prefix="$work/crashes/${name}-" \
      >"$work/logs/$name.log" 2>&1)
  }
  export -f fuzz_one
  export build work seconds
  status=0
  ls "$root/fuzz/corpus" | xargs -P "$jobs" -I{} bash -c 'fuzz_one {} || { echo "fuzz: {} FAILED (log: $work/logs/{}.log)"; exit 1; }' ||
    status=1
  for log in "$work"/logs/*.log; do
    name=$(basename "$log" .log)
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    echo "fuzz: $name: ${runs:-0} executions in ${seconds} s"
  done
  if [ "$status" -ne 0 ]; then
    for input in "$work"/crashes/*; do  # each finding: its name, bytes (base64, to add to the corpus) and report
      [ -f "$input" ] || continue
      name=$(basename "$input"); name=${name%%-*}
      echo "fuzz finding $(basename "$input") ($(stat -c %s "$input") bytes, base64):" >&2
      base64 -w 100 "$input" | head -c 20000 >&2
      echo "report (the end of $work/logs/$name.log):" >&2
      grep -v -E '^#[0-9]+' "$work/logs/$name.log" | tail -n 60 >&2
    done
    exit 1
  fi
fi
echo "sanitize: no reports"

# Shared helpers of the end-to-end test scripts, and their preamble: a script starts with
#   source "$(dirname "$0")/lib.sh" "$@"
# which sets $p4d (the program given as the first argument, an absolute path), $root (the repository), $tmp (a fresh
# folder removed at exit) and $python (Debian's, with numpy, h5py, yaml and OpenCV). Sourced without arguments (a
# script with its own set-up, e.g. slurm_test.sh) it only defines the helpers.
if [ $# -ge 1 ]; then
  p4d=$(realpath "$1")
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  python=/usr/bin/python3
fi
# Each check prints "ok NAME", "FAIL NAME" or "SKIP NAME: reason". P4D_ONLY=REGEX runs only the checks whose names
# match (the commands that prepare them still run), e.g. P4D_ONLY='regenerates' bash tests/cli_test.sh build/annotate/p4d.
passed=0
failed=0
skipped=0
# section NAME: what follows belongs to section NAME. P4D_SECTION=REGEX runs only the sections whose names match it
# whole (tests/CMakeLists.txt registers one CTest entry per section, with the sections it needs): the commands and
# checks of the other sections are skipped.
current_section=""
section() { current_section=$1; }
# (Bash's own regex match, not grep: the bad-input matrix asks ~300 times per entry, and a fork each took a second.)
in_section() { [[ -z ${P4D_SECTION:-} || $current_section =~ ^(${P4D_SECTION})$ ]]; }
exec 3>&1  # the test's own stdout, for messages of commands whose output is discarded

ok() { passed=$((passed + 1)); echo "ok   $1" >&3; }
fail() { failed=$((failed + 1)); echo "FAIL $1" >&3; }
selected() { in_section && [[ -z ${P4D_ONLY:-} || $1 =~ $P4D_ONLY ]]; }
check() {  # check NAME COMMAND...: passes when the command succeeds
  local name=$1
  shift
  selected "$name" || return 0
  if "$@"; then ok "$name"; else fail "$name"; fi
}
# must COMMAND...: a command that prepares later checks; its failure is a failure of the script (so that no later
# check passes on a missing or stale output).
must() {
  in_section || return 0
  "$@"
  local rc=$?
  if [ "$rc" -ne 0 ]; then fail "command failed (exit $rc): $*"; fi
  return "$rc"
}
# skip NAME REASON: a check that cannot run here. Skipping a check that needs ../shared/data is a failure when
# ../shared/data is present (CI has it: a skip there means the test lost its data).
skip() {
  in_section || return 0
  if [ -d ../shared/data ]; then
    fail "$1 (skipped although ../shared/data is present: $2)"
  else
    skipped=$((skipped + 1))
    echo "SKIP $1: $2" >&3
  fi
}
# skip_unavailable NAME REASON: a check that this machine cannot make (a small file system, say), whatever data is
# present: skipped, never a failure.
skip_unavailable() {
  in_section || return 0
  skipped=$((skipped + 1))
  echo "SKIP $1: $2" >&3
}

# same_pixels A.png B.png: the two images decode to the same pixels (mode, size and every value), whatever the PNG
# compression level each was written at. Exported: `bash -c` checks call it too.
same_pixels() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import sys
import numpy as np
from PIL import Image
a, b = (Image.open(p) for p in sys.argv[1:3])
assert a.mode == b.mode and a.size == b.size, (sys.argv[1:3], a.mode, a.size, b.mode, b.size)
assert np.array_equal(np.asarray(a), np.asarray(b)), (sys.argv[1:3], "pixels differ")
PY
}
export -f same_pixels

# without_masks EPISODE OUT [FILE...]: OUT becomes EPISODE without its masks — links to every camera's rgb/ and
# depth/, and copies of the named top-level files (rig.yaml, proprio.csv, ...; each must exist). Nothing outside
# the selected sections (as must).
without_masks() {
  in_section || return 0
  local from to
  from=$(cd "$1" && pwd)
  to=$2
  shift 2
  mkdir -p "$to"
  for file in "$@"; do cp "$from/$file" "$to/"; done
  for camera in $(cd "$from" && ls -d */rgb | cut -d/ -f1); do
    mkdir -p "$to/$camera"
    ln -s "$from/$camera/rgb" "$from/$camera/depth" "$to/$camera/"
  done
}

# error_line_problems STDERR_FILE FRAGMENT...: prints what is wrong with a failed command's stderr (nothing when it
# is right): it must hold one line besides the progress lines "[phase] ..." of phases finished before the error (no
# library printed anything), "p4d: error: ..." with every fragment.
error_line_problems() {
  local file=$1 message
  shift
  message=$(grep -v '^\[' "$file")
  if [ -z "$message" ] || [ "$(printf '%s\n' "$message" | wc -l)" -ne 1 ]; then
    echo "expected one error line, found: $(cat "$file")"
  elif [[ $message != "p4d: error: "* ]]; then
    echo "expected 'p4d: error: ...', found: $message"
  else
    local fragment
    for fragment in "$@"; do
      grep -qF -- "$fragment" <<<"$message" || echo "message lacks '$fragment': $message"
    done
  fi
}
# folder_state DIR: a digest of every path below DIR and every file's content.
folder_state() { (cd "$1" && find . -print0 | sort -z | xargs -0 md5sum 2>/dev/null; find . | sort) | md5sum; }

# expect_bad_input [--in DIR] NAME EXPECTED_FRAGMENT [OUTPUT_PATH] -- p4d ARGS...: p4d ARGS exits 2 with one error
# line (error_line_problems) holding the fragment, and leaves no output file (nor temporary file: nothing named
# OUTPUT_PATH*) behind. With --in DIR the command runs in DIR, and nothing in DIR may be created, changed or removed.
# Its stderr stays in $tmp/err. One check, whose failure names everything that was wrong.
expect_bad_input() {
  local folder=""
  if [ "$1" = --in ]; then folder=$2; shift 2; fi
  local name=$1 fragment=$2 output=""
  shift 2
  if [ "$1" != -- ]; then output=$1; shift; fi
  shift  # --
  selected "$name" || return 0
  local before="" rc problems=()
  [ -z "$folder" ] || before=$(folder_state "$folder")
  (if [ -n "$folder" ]; then cd "$folder" || exit 97; fi; exec "$p4d" "$@") >/dev/null 2>"$tmp/err"
  rc=$?
  [ "$rc" -eq 2 ] || problems+=("exit $rc, expected 2")
  local stderr_problems
  stderr_problems=$(error_line_problems "$tmp/err" "$fragment")
  [ -z "$stderr_problems" ] || problems+=("$stderr_problems")
  if [ -n "$output" ] && (cd "${folder:-.}" && compgen -G "$output*" >/dev/null); then
    problems+=("left $(cd "${folder:-.}" && ls -d "$output"*)")
  fi
  if [ -n "$folder" ] && [ "$(folder_state "$folder")" != "$before" ]; then
    problems+=("$folder: files created, changed or removed")
  fi
  if [ ${#problems[@]} -eq 0 ]; then
    ok "$name"
  else
    local joined
    joined=$(printf '%s; ' "${problems[@]}")
    fail "$name (${joined%; })"
  fi
}

finish() {
  echo "$passed passed, $failed failed, $skipped skipped"
  if [ $((passed + failed + skipped)) -eq 0 ]; then
    echo "FAIL no check ran (P4D_SECTION='${P4D_SECTION:-}', P4D_ONLY='${P4D_ONLY:-}')"
    return 1
  fi
  [ "$failed" -eq 0 ]
}

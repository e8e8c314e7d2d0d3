#!/usr/bin/env bash
# Interruption (issue 18): each long command is killed with SIGKILL at chosen points — by fault injection exactly
# between a temporary file's completion and its rename (P4D_KILL_AT_COMMIT=N, core/atomic_file.cc) and right after
# a rename (P4D_KILL_AFTER_COMMIT=N) — then run again with the same arguments. The outputs must equal those of an
# uninterrupted run: the same files (no temporary file or other leftover), byte-identical except the JSON fields
# docs/reliability.md lists as timing. One section per command. Usage: tests/interrupt_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
cd "$root"

# same_outputs REFERENCE FOLDER [RELATIVE_TOLERANCE]: the same file list, every file byte-identical, JSON files equal
# once the timing fields (docs/reliability.md) are dropped. With a tolerance, YAML and JSON numbers may differ by that
# much relative (calibrate: OpenCV's initialisation rounds differently in its last bits with the heap's layout,
# docs/reliability.md).
same_outputs() {
  "$python" - "$1" "$2" "${3:-0}" <<'PY'
import json, os, sys
import yaml
tolerance = float(sys.argv[3])
# Timing, and fields that describe the run rather than its outputs (what this run wrote, where it started).
TIMING = {"seconds", "wall_s", "elapsed_s", "peak_memory_mb", "frames_per_second", "steps_per_second",
          "train_seconds", "seconds_per_step", "ms_per_step", "ms_per_render", "files_written", "frames_rendered",
          "start_step", "frame_cache"}
# libtorch writes its optimizer archive with bytes that differ between two uninterrupted runs too: compared by
# the training it resumes (losses.csv, model.pt, policy.pt), not byte for byte.
# A batch's logs/KEY.log is the worker's own account of its run (a resumed entry logs fewer stages).
UNSTABLE = {"checkpoint/optimizer.pt", "logs/ep_a.log", "logs/ep_b.log"}
def files(root):
    out = {}
    for folder, _, names in os.walk(root):
        for name in names:
            path = os.path.join(folder, name)
            out[os.path.relpath(path, root)] = path
    return out
def strip(value):
    if isinstance(value, dict):
        return {k: strip(v) for k, v in value.items() if k not in TIMING}
    if isinstance(value, list):
        return [strip(v) for v in value]
    return value
def first_difference(x, y, path):  # where two JSON values first differ, with both values; None when equal
    if isinstance(x, dict) and isinstance(y, dict) and sorted(x) == sorted(y):
        return next((d for d in (first_difference(x[k], y[k], path + "." + k) for k in sorted(x)) if d), None)
    if isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
        return next((d for d in (first_difference(u, v, "%s[%d]" % (path, i)) for i, (u, v) in enumerate(zip(x, y))) if d), None)
    if isinstance(x, float) and isinstance(y, (int, float)) and abs(x - y) <= tolerance * max(abs(x), abs(y)):
        return None
    return None if x == y else "%s: %r in the reference, %r after the kill" % (path or "top", x, y)
a, b = files(sys.argv[1]), files(sys.argv[2])
if sorted(a) != sorted(b):
    sys.exit("file lists differ: only in the reference %s, only after the kill %s"
             % (sorted(set(a) - set(b)), sorted(set(b) - set(a))))
for name in sorted(a):
    x, y = open(a[name], "rb").read(), open(b[name], "rb").read()
    if x == y or name in UNSTABLE:
        continue
    if name.endswith(".json") or (tolerance > 0 and name.endswith(".yaml")):
        load = json.loads if name.endswith(".json") else yaml.safe_load
        where = first_difference(strip(load(x)), strip(load(y)), "")
        if where is None:
            continue
        sys.exit("%s differs at %s" % (name, where))
    sys.exit("%s differs" % name)
PY
}

# interrupted NAME OUTPUT POINTS [RELATIVE_TOLERANCE] -- ARGS...: the command p4d ARGS (@OUT@ standing for OUTPUT, a folder) run
# uninterrupted (then moved to OUTPUT.ref), then for each point ("at:N" or "after:N") killed there and run again; OUTPUT must then equal the
# reference. Every point must come before the command's last commit: the run must be killed there (the first
# check says so), then the rerun must finish the job.
interrupted() {
  local name=$1 output=$2 points=$3 tolerance=0
  if [ "$4" != -- ]; then tolerance=$4; shift; fi
  shift 4
  in_section || return 0
  local args=("${@//@OUT@/$output}")
  # The reference at the same path (outputs record their command line), then moved aside.
  rm -rf "$output" "$output.ref"
  case " ${args[*]} " in *" $output/"*) mkdir -p "$output" ;; esac
  must "$p4d" "${args[@]}" >/dev/null 2>&1
  mv "$output" "$output.ref"
  local point variable count rc
  for point in $points; do
    variable=P4D_KILL_AT_COMMIT
    [ "${point%%:*}" = after ] && variable=P4D_KILL_AFTER_COMMIT
    count=${point#*:}
    rm -rf "$output"
    case " ${args[*]} " in *" $output/"*) mkdir -p "$output" ;; esac  # a file inside OUTPUT: the folder exists
    env "$variable=$count" "$p4d" "${args[@]}" >/dev/null 2>&1
    rc=$?
    # Killed: exit 137 (SIGKILL). Only batch may also end with exit 3 (some entries failed): its workers inherit the
    # variable, and a commit counted in a worker kills the worker, not the batch.
    if [ "${args[0]}" = batch ]; then
      check "$name: killed at $point (exit 137, or 3: a worker killed)" test "$rc" -eq 137 -o "$rc" -eq 3
    else
      check "$name: killed at $point (exit 137)" test "$rc" -eq 137
    fi
    must "$p4d" "${args[@]}" >/dev/null 2>&1
    check "$name: killed at $point, run again: the outputs of an uninterrupted run" same_outputs "$output.ref" "$output" \
      "$tolerance"
  done
}

section annotate
interrupted "annotate" "$tmp/annotate" "at:1 after:1 at:3 at:8 at:11" -- \
  annotate samples/synthetic_tabletop -o @OUT@ --num-points 64 --overlay-num-stills 1 --overlay-codec mjpeg

section segment
# Killed before its masks are moved into place (its last step; existing masks are never overwritten).
interrupted "segment" "$tmp/segment" "at:1 at:7 at:20" -- segment samples/synthetic_tabletop -o @OUT@

section track
# One tracks file and its summary, in the output folder.
interrupted "track" "$tmp/track" "at:1 after:1 at:2" -- \
  track samples/synthetic_tabletop -o @OUT@/tracks.h5 --num-points 64

section render
if in_section; then head -n 7 samples/tabletop_pick/states.csv >"$tmp/states.csv"; fi
interrupted "simulate render" "$tmp/render" "at:1 after:1 at:4 at:12" -- \
  simulate render samples/scenes/tabletop_pick.xml "$tmp/states.csv" -o @OUT@ --image-format jpg --width 160 \
  --height 120

section synth
interrupted "synth" "$tmp/synth" "at:1 after:1 at:9" -- synth @OUT@ --width 64 --height 48 --num-frames 4

section calibrate
# The board sample's every fourth frame (16 views per camera: a quarter of the time; calibrate.board measures the
# whole sample's accuracy).
if in_section; then
  mkdir -p "$tmp/board16"
  cp samples/apriltag_board/rig.yaml "$tmp/board16/"
  for camera in cam_centre cam_left cam_right; do
    mkdir -p "$tmp/board16/$camera/rgb"
    for image in $(ls samples/apriltag_board/$camera/rgb | awk 'NR % 4 == 1'); do
      ln -s "$root/samples/apriltag_board/$camera/rgb/$image" "$tmp/board16/$camera/rgb/$image"
    done
  done
fi
interrupted "calibrate" "$tmp/calibrate" "at:1 after:1" 1e-9 -- \
  calibrate "$tmp/board16" --target samples/scenes/apriltag_board.yaml --world-camera cam_left \
  -o @OUT@/rig.yaml --report-views 1

section demos
interrupted "simulate demos" "$tmp/demos" "at:1 after:1 at:7 after:12" -- \
  simulate demos samples/scenes/tabletop_pick.xml samples/scenes/tabletop_pick_task.yaml --count 2 --width 48 \
  --height 36 --num-points 32 -o @OUT@

section train
interrupted "train" "$tmp/train" "at:1 at:3 after:4 at:6" -- \
  train samples/tabletop_pick --tracks-file gt_tracks.h5 --hidden-dim 32 --window-num-points 64 --batch-size 4 \
  --seed 3 -o @OUT@ --steps 6 --checkpoint-every 2

section batch
if in_section; then
  mkdir -p "$tmp/data"
  for name in ep_a ep_b; do cp -r samples/synthetic_tabletop "$tmp/data/$name"; done
  printf '[annotate]\noverlay-num-stills = 0\nnum-points = 64\noverlay-codec = mjpeg\nno-view = true\n' >"$tmp/a.ini"
fi
interrupted "batch" "$tmp/batch" "at:1 after:2 at:5 at:9" -- batch "$tmp/data" -o @OUT@ --annotate-options "$tmp/a.ini"

finish

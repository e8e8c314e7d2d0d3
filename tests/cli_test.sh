#!/usr/bin/env bash
# End-to-end tests of the p4d command line on the bundled sample: outputs, regression numbers, bad input (exit 2,
# one line naming the file, nothing written), resuming. Usage: tests/cli_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
sample="$root/samples/synthetic_tabletop"

copy_sample() {  # copy_sample NAME: a writable copy of the sample episode
  rm -rf "$tmp/$1"
  cp -r "$sample" "$tmp/$1"
  chmod -R u+w "$tmp/$1"
  echo "$tmp/$1"
}

# ---- help ----
section help
must "$p4d" --help >"$tmp/help" 2>&1
check "help lists the subcommands" grep -q "lift" "$tmp/help"
must "$p4d" lift --help >"$tmp/lift_help" 2>&1
check "lift help shows units and defaults" grep -q -- "--min-depth-m FLOAT=0.1" "$tmp/lift_help"

# ---- the torch commands: p4d-train's, p4d hands them over (annotate/commands.h) ----
section torch_program
must "$p4d" train --help >"$tmp/train_help" 2>&1
check "p4d train --help prints train's flags (p4d-train's help, through p4d)" \
  grep -q -- "--window-num-points" "$tmp/train_help"
must "$p4d" --help >"$tmp/top_help" 2>&1
check "p4d --help lists train, windows and rollout" \
  bash -c 'grep -q "^  train  " "$1" && grep -q "^  windows  " "$1" && grep -q "^  rollout  " "$1"' _ "$tmp/top_help"
check "p4d does not link libtorch; p4d-train does" bash -c '! ldd "$1" | grep -q libtorch && ldd "$2" | grep -q libtorch' \
  _ "$p4d" "$(dirname "$p4d")/p4d-train"
mkdir -p "$tmp/alone" && cp "$p4d" "$tmp/alone/p4d"
"$tmp/alone/p4d" train "$sample" -o "$tmp/alone/out" >/dev/null 2>"$tmp/alone_err"
rc=$?
check "p4d without p4d-train beside it: train is an internal error (exit 1) naming p4d-train, nothing written" \
  bash -c '[ "$1" -eq 1 ] && grep -q "p4d-train: cannot run the training program" "$2" && [ ! -e "$3" ]' \
  _ "$rc" "$tmp/alone_err" "$tmp/alone/out"
must "$p4d" bench startup --repetitions 1 --json "$tmp/startup.json" >/dev/null 2>&1
check "p4d bench startup: both programs started 10 times, against the floor of /bin/true" \
  "$python" - "$tmp/startup.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"p4d {s['p4d_ms']:.0f} ms, p4d-train {s['p4d_train_ms']:.0f} ms, floor {s['floor_ms']:.1f} ms")
assert s["starts"] == 10 and 0 < s["floor_ms"] < s["p4d_ms"] and s["floor_ms"] < s["p4d_train_ms"], s
assert abs(s["p4d_ratio"] - s["p4d_ms"] / s["floor_ms"]) < 1e-9, s
PY

# ---- info ----
section info
must "$p4d" info "$sample" --json "$tmp/info.json" >"$tmp/info" 2>/dev/null
check "info shows cameras and frames" grep -q "cameras  2" "$tmp/info"
check "info shows depth statistics" grep -q "depth valid" "$tmp/info"
check "info JSON has 12 frames" /usr/bin/python3 -c "
import json, sys
info = json.load(open('$tmp/info.json'))
assert info['frames'] == 12, info['frames']
assert [c['name'] for c in info['cameras']] == ['cam0', 'cam1']
assert abs(info['cameras'][0]['depth_median_m'] - 0.6) < 0.15, info['cameras'][0]['depth_median_m']
"

# ---- lift: regression numbers on the sample ----
section lift
must "$p4d" lift "$sample" --frame 0 -o "$tmp/cloud.ply" >/dev/null 2>"$tmp/lift_log"
check "lift's summary counts the PLY's points: lifted per camera add up to its vertices, every pixel accounted for" \
  "$python" - "$tmp/cloud.summary.json" "$tmp/cloud.ply" <<'PY'
import json, re, sys
s = json.load(open(sys.argv[1]))
vertices = int(re.search(rb"element vertex (\d+)", open(sys.argv[2], "rb").read(400)).group(1))
assert s["points"] == vertices == sum(c["lifted"] for c in s["per_camera"].values()), (s["points"], vertices)
for name, c in s["per_camera"].items():
    lost = c["cropped"] + c["flying"] + c["no_depth"] + c["no_ray"] + c["out_of_range"]
    assert c["lifted"] + lost == c["pixels"], (name, c)
PY
check "lift regression: counts match tests/regression/sample_lift_frame0.json" /usr/bin/python3 -c "
import json
got = json.load(open('$tmp/cloud.summary.json'))
ref = json.load(open('$root/tests/regression/sample_lift_frame0.json'))
assert got['points'] == ref['points'], (got['points'], ref['points'])
assert got['per_camera'] == ref['per_camera'], (got['per_camera'], ref['per_camera'])
"
check "lift PLY header has the summary's point count" /usr/bin/python3 -c "
import json
n = json.load(open('$tmp/cloud.summary.json'))['points']
head = open('$tmp/cloud.ply', 'rb').read(400)
assert b'element vertex %d\n' % n in head and b'property ushort label' in head, head
"
must "$p4d" lift "$sample" --all --voxel-size-m 0.01 --crop-min-m -0.3 -0.3 -0.01 --crop-max-m 0.3 0.3 0.3 \
  -o "$tmp/all.ply" --summary "$tmp/all.json" >/dev/null 2>&1
check "lift --all with voxel grid and crop box" /usr/bin/python3 -c "
import json
s = json.load(open('$tmp/all.json'))
assert s['frames'] == 12 and 0 < s['points'] < s['points_before_downsampling'] / 10, s
assert all(c['cropped'] > 0 for c in s['per_camera'].values()), s
"

# ---- export, intrinsics ----
section export
must "$p4d" export "$sample/gt_tracks.h5" -o "$tmp/tracks.ply" >"$tmp/export_out" 2>&1
check "export tracks PLY: 256 x 12 vertices, 256 x 11 edges" grep -q "3072 vertices, 2816 edges" "$tmp/export_out"
must "$p4d" intrinsics "$sample" --camera cam1 --format ros -o "$tmp/cam1_info.yaml" >/dev/null 2>&1
must "$p4d" intrinsics "$sample" --camera cam1 --format opencv -o "$tmp/cam1_opencv.yml" >/dev/null 2>&1
check "intrinsics: ROS camera_info written" grep -q "distortion_model: plumb_bob" "$tmp/cam1_info.yaml"
check "intrinsics: OpenCV FileStorage written" grep -q "%YAML:1.0" "$tmp/cam1_opencv.yml"
ep=$(copy_sample intrinsics_file)
/usr/bin/python3 - "$ep/rig.yaml" "$tmp/cam1_opencv.yml" <<'PY'
import re, sys
rig, intrinsics = sys.argv[1], sys.argv[2]
text = open(rig).read()
head, cam1 = text.split("  - name: cam1\n")
cam1 = re.sub(r"    (width|height|fx|fy|cx|cy|distortion_model|distortion): .*\n", "", cam1)
open(rig, "w").write(head + "  - name: cam1\n    intrinsics_file: " + intrinsics + "\n" + cam1)
PY
must "$p4d" lift "$ep" --frame 0 -o "$tmp/cloud_from_intrinsics_file.ply" --summary "$tmp/intrinsics_file.json" >/dev/null 2>&1
check "rig with intrinsics_file lifts the same points" /usr/bin/python3 -c "
import json
a = json.load(open('$tmp/cloud.summary.json'))['per_camera']
b = json.load(open('$tmp/intrinsics_file.json'))['per_camera']
assert a == b, (a, b)
"

# ---- tracks file readable by h5py ----
section h5py
check "tracks file reads with h5py" /usr/bin/python3 "$root/tests/check_tracks_h5.py" "$sample/gt_tracks.h5"

# A tracks file rewritten by h5py with Python strings (variable-length UTF-8 attributes, h5py's default) still reads.
/usr/bin/python3 - "$sample/gt_tracks.h5" "$tmp/utf8.h5" <<'PY'
import shutil, sys, h5py
shutil.copy(sys.argv[1], sys.argv[2])
with h5py.File(sys.argv[2], "r+") as f:
    for key in ("tool_version", "command_line"):
        value = f.attrs[key]
        del f.attrs[key]
        f.attrs[key] = value.decode() if isinstance(value, bytes) else str(value)
    d = f["visible_per_camera"]
    names = [n.decode() if isinstance(n, bytes) else str(n) for n in d.attrs["camera_names"]]
    del d.attrs["camera_names"]
    d.attrs["camera_names"] = names
PY
must "$p4d" eval --gt "$tmp/utf8.h5" --baseline static --summary "$tmp/utf8_eval.json" --rig "$sample/rig.yaml" \
  >/dev/null 2>&1
must "$p4d" eval --gt "$sample/gt_tracks.h5" --baseline static --summary "$tmp/plain_eval.json" --rig "$sample/rig.yaml" \
  >/dev/null 2>&1
check "a tracks file with h5py's UTF-8 string attributes reads: eval scores it as the original (static 3D-AJ 27.7)" \
  "$python" - "$tmp/utf8_eval.json" "$tmp/plain_eval.json" <<'PY'
import json, sys
a, b = (json.load(open(p))["camera_mean"] for p in sys.argv[1:3])
assert a == b and abs(a["average_jaccard"] - 0.2767) < 5e-4, (a, b)
PY
# ---- the sample regenerates byte-identically (at --png-compression 9, as samples/regenerate.sh writes it) ----
section regenerate
mkdir -p "$tmp/regenerated"
must "$p4d" synth "$tmp/regenerated/synthetic_tabletop" --width 320 --height 240 --num-frames 12 --num-cameras 2 \
  --num-track-points 256 --seed 0 --png-compression 9 >/dev/null 2>&1
check "synth regenerates the bundled sample byte-identically" diff -r "$sample" "$tmp/regenerated/synthetic_tabletop"
must "$p4d" synth "$tmp/fast/synthetic_tabletop" --width 320 --height 240 --num-frames 12 --num-cameras 2 \
  --num-track-points 256 --seed 0 >/dev/null 2>&1
check "synth at the default PNG level (1): other bytes, the sample's pixels in every PNG; the other files alike" \
  bash -c '
  n=0; for f in $(cd "$0" && ls */*/*.png); do
    cmp -s "$0/$f" "$1/$f" && { echo "same bytes: $f"; exit 1; }
    same_pixels "$0/$f" "$1/$f" || exit 1; n=$((n + 1)); done
  test "$n" -eq 72 && diff -r -x "*.png" "$0" "$1"' "$sample" "$tmp/fast/synthetic_tabletop"
expect_bad_input "synth --png-compression out of [0, 9]" "PngOptions.png_compression = 11 (must be in [0, 9])" \
  "$tmp/regenerated/bad" -- synth "$tmp/regenerated/bad" --png-compression 11

# ---- resuming an interrupted synth finishes the job without redoing finished frames ----
section resume
must "$p4d" synth "$tmp/resume" --num-frames 4 --width 64 --height 48 >/dev/null 2>&1
rm "$tmp/resume/cam1/depth/000003.png" "$tmp/resume/gt_tracks.h5" "$tmp/resume/rig.yaml"
touch -d '2000-01-01' "$tmp/resume/cam0/rgb/000000.png"
must "$p4d" synth "$tmp/resume" --num-frames 4 --width 64 --height 48 >/dev/null 2>&1
must "$p4d" synth "$tmp/fresh" --num-frames 4 --width 64 --height 48 >/dev/null 2>&1
check "resumed synth equals a fresh run" diff -r -x synth_options.json -x gt_tracks.h5 "$tmp/resume" "$tmp/fresh"
check "resumed synth kept finished frames" test "$(stat -c %Y "$tmp/resume/cam0/rgb/000000.png")" -lt 1000000000
expect_bad_input "synth refuses a folder made with other options" "synth_options.json: options" "" -- \
  synth "$tmp/resume" --num-frames 5 --width 64 --height 48

# ---- bad input: exit 2, one line naming the file and field, nothing written ----
section bad_input
out="$tmp/bad.ply"
ep=$(copy_sample no_rig); rm "$ep/rig.yaml"
expect_bad_input "missing rig file" "rig.yaml: rig file: expected an existing rig.yaml" "$out" -- lift "$ep" --frame 0 -o "$out"
ep=$(copy_sample missing_field); sed -i '0,/    fy: .*/{/    fy: .*/d}' "$ep/rig.yaml"
expect_bad_input "rig field missing" "cameras[0].fy: expected a value, found nothing (field missing)" "$out" -- lift "$ep" --frame 0 -o "$out"
ep=$(copy_sample wrong_type); sed -i '0,/    width: 320/s//    width: wide/' "$ep/rig.yaml"
expect_bad_input "rig field wrongly typed" "cameras[0].width: expected an integer number of pixels, found 'wide'" "$out" -- lift "$ep" --frame 0 -o "$out"
ep=$(copy_sample non_rigid); sed -i '0,/      - \[0, 0, 0, 1\]/s//      - [0, 0, 0.5, 1]/' "$ep/rig.yaml"
expect_bad_input "non-rigid world_from_camera" "world_from_camera: expected a rigid 4x4 transform, found last row" "$out" -- lift "$ep" --frame 0 -o "$out"
ep=$(copy_sample negative_focal); sed -i '0,/    fx: /s//    fx: -/' "$ep/rig.yaml"
expect_bad_input "negative focal length" "fx: expected a focal length of at least 1 pixel, found -" "$out" -- lift "$ep" --frame 0 -o "$out"
must "$p4d" synth "$tmp/small" --width 32 --height 24 --num-frames 1 >/dev/null 2>&1
ep=$(copy_sample depth_size); cp "$tmp/small/cam0/depth/000000.png" "$ep/cam0/depth/000000.png"
expect_bad_input "depth of another size than RGB" "cam0/depth/000000.png: depth image size: expected 320x240" "$out" -- lift "$ep" --frame 0 -o "$out"
ep=$(copy_sample depth_8bit); cp "$ep/cam0/mask/000000.png" "$ep/cam0/depth/000000.png"
expect_bad_input "8-bit depth" "depth image: expected 16-bit single-channel PNG, found 8-bit 1-channel" "$out" -- lift "$ep" --frame 0 -o "$out"
ep=$(copy_sample truncated); head -c 3000 "$sample/cam1/rgb/000000.png" >"$ep/cam1/rgb/000000.png"
expect_bad_input "truncated PNG" "cam1/rgb/000000.png: image: expected a decodable PNG or JPEG, found a truncated file" "$out" -- lift "$ep" --frame 0 -o "$out"
ep=$(copy_sample missing_frame); rm "$ep/cam1/rgb/000007.png"
expect_bad_input "frame missing in one camera" "cam1/rgb: frame 7: expected an image for every frame" "$out" -- lift "$ep" --all -o "$out"
ep=$(copy_sample empty); rm "$ep"/cam*/*/*.png
expect_bad_input "empty episode" "frames: expected at least one RGB-D frame, found an empty episode" "$out" -- lift "$ep" --all -o "$out"
expect_bad_input "unknown frame number" "--frame: expected a frame number in 0..11, found 40" "$out" -- lift "$sample" --frame 40 -o "$out"
expect_bad_input "option out of range" "LiftOptions.max_depth_m = 0.05 (must be > min_depth_m)" "$out" -- lift "$sample" --frame 0 --max-depth-m 0.05 -o "$out"
expect_bad_input "gt static: a query frame outside the episode" \
  "StaticGroundTruthOptions.query_frame = 99 (the episode has 12 frames)" "$out" -- gt static "$sample" --query-frame 99 -o "$out"
expect_bad_input "gt static: queries of another episode" "frames: expected 12 frames like the episode, found 60" "$out" -- \
  gt static "$sample" --queries samples/tabletop_pick/gt_tracks.h5 -o "$out"
expect_bad_input "neither --frame nor --all" "expected exactly one of them, found neither" "$out" -- lift "$sample" -o "$out"
expect_bad_input "missing episode folder" "expected an episode folder, found no such folder" "$out" -- info "$tmp/nowhere"
expect_bad_input "tracks file that is not HDF5" "expected an HDF5 tracks file, found not an HDF5 file" "$tmp/t.ply" -- export "$sample/rig.yaml" -o "$tmp/t.ply"
expect_bad_input "unparsable option value" "--voxel-size-m" "$out" -- lift "$sample" --frame 0 --voxel-size-m lots -o "$out"
expect_bad_input "enum option refuses an unknown name" "--scaling: expected none|median, found 'mean'" "$tmp/e.json" -- \
  eval --gt "$sample/gt_tracks.h5" --baseline static --scaling mean --summary "$tmp/e.json"

# ---- a real TUM RGB-D sequence (../shared/data): its published intrinsics, interpolated poses ----
section real_tum
tum=../shared/data/tum_fr3_teddy_part
if [ -d "$tum" ]; then
  must "$p4d" info "$tum" --json "$tmp/tum_info.json" >/dev/null 2>&1
  check "info on the real fr3 sequence: 123 frames, freiburg3's published intrinsics (535.4, 539.2, 320.1, 247.6)" \
    /usr/bin/python3 -c "
import json, sys
i = json.load(open(sys.argv[1]))
assert i['frames'] == 123 and i['missing_files'] == 0, i
assert i['intrinsics_source'] == 'TUM freiburg3 (published calibration)', i['intrinsics_source']
k = i['cameras'][0]
assert (k['fx'], k['fy'], k['cx'], k['cy']) == (535.4, 539.2, 320.1, 247.6), k
" "$tmp/tum_info.json"
  # An excerpt with a frame's image missing (a partial download): that frame is skipped and counted.
  mkdir -p "$tmp/tum_excerpt"
  cp "$tum"/*.txt "$tmp/tum_excerpt/"
  ln -s "$(realpath "$tum/depth")" "$tmp/tum_excerpt/depth"
  mkdir -p "$tmp/tum_excerpt/rgb"
  for f in "$tum"/rgb/*.png; do ln -s "$(realpath "$f")" "$tmp/tum_excerpt/rgb/"; done
  rm "$tmp/tum_excerpt/rgb/$(ls "$tum/rgb" | sed -n 10p)"
  must "$p4d" info "$tmp/tum_excerpt" --json "$tmp/tum_excerpt.json" >/dev/null 2>&1
  check "info on an excerpt with one image missing: 122 frames, 1 missing file counted" /usr/bin/python3 -c "
import json, sys
i = json.load(open(sys.argv[1]))
assert i['frames'] == 122 and i['missing_files'] == 1, (i['frames'], i['missing_files'])
" "$tmp/tum_excerpt.json"
  # Tracks of a TUM episode (no rig.yaml anywhere): export and eval find the rig through the episode the file names.
  must "$p4d" track "$tum" --num-points 32 -o "$tmp/tum.h5" >/dev/null 2>&1
  must "$p4d" export "$tmp/tum.h5" --camera rgb -o "$tmp/tum.npz" >/dev/null 2>&1
  check "export --camera rgb on tracks of a TUM episode writes the npz" test -s "$tmp/tum.npz"
  must "$p4d" eval --gt "$tmp/tum.h5" --pred "$tmp/tum.npz" --pred-camera rgb --summary "$tmp/tum_eval.json" \
    >/dev/null 2>&1
  check "eval of a TUM episode's tracks against their own npz: 3D-AJ 100" /usr/bin/python3 -c "
import json, sys
m = json.load(open(sys.argv[1]))['camera_mean']
assert abs(m['average_jaccard'] - 1) < 1e-9, m
" "$tmp/tum_eval.json"
  # Regression numbers on the real sequence (issue 13): the static scene's ground truth from the mocap poses and the
  # query frame's depth; the tracker with every point held still (the static prior: only visibility is tracked),
  # the naive flow baseline and the static baseline scored against it.
  must "$p4d" gt static "$tum" -o "$tmp/tum_gt.h5" >/dev/null 2>&1
  must "$p4d" track "$tum" --queries "$tmp/tum_gt.h5" -o "$tmp/tum_held.h5" >/dev/null 2>&1
  must "$p4d" eval --gt "$tmp/tum_gt.h5" --pred "$tmp/tum_held.h5" --summary "$tmp/tum_held.json" >/dev/null 2>&1
  must "$p4d" track "$tum" --queries "$tmp/tum_gt.h5" --no-static-background -o "$tmp/tum_off.h5" >/dev/null 2>&1
  must "$p4d" eval --gt "$tmp/tum_gt.h5" --pred "$tmp/tum_off.h5" --summary "$tmp/tum_off.json" >/dev/null 2>&1
  must "$p4d" eval --gt "$tmp/tum_gt.h5" --baseline flow --summary "$tmp/tum_flow.json" >/dev/null 2>&1
  must "$p4d" eval --gt "$tmp/tum_gt.h5" --baseline static --summary "$tmp/tum_static.json" >/dev/null 2>&1
  check "real fr3 sequence: held still 3D-AJ 85.0 / OA 92.3 (noise estimated 2.5 mm at 1 m + 2.0 mm floor), naive flow 22.1 / 77.6, static 46.1 (gt 46.1 % visible)" \
    /usr/bin/python3 -c "
import json, sys
held, flow, static = (json.load(open(p))['camera_mean'] for p in sys.argv[1:4])
gt = json.load(open(sys.argv[4]))
track = json.load(open(sys.argv[5]))
assert 0.44 < gt['visible_fraction'] < 0.48, gt['visible_fraction']
h = gt['hidden']
assert h['outside_image'] + h['no_depth'] + h['nearer'] + h['farther'] == round(123 * 256 * (1 - gt['visible_fraction'])), h
assert abs(track['depth_noise_at_1m_m'] - 0.0025) < 0.0003 and abs(track['depth_noise_floor_m'] - 0.002) < 0.0003, track
assert held['average_jaccard'] > 0.845 and held['occlusion_accuracy'] > 0.92, held
assert flow['average_jaccard'] > 0.21 and held['average_jaccard'] > flow['average_jaccard'] + 0.3, flow
assert held['average_jaccard'] > static['average_jaccard'] + 0.1, static
" "$tmp/tum_held.json" "$tmp/tum_flow.json" "$tmp/tum_static.json" "$tmp/tum_gt.summary.json" \
    "$tmp/tum_held.summary.json"
  # The static prior off (every point followed by flow and depth; the episode has no masks, so points follow the
  # image, follow.h): issue 13's goal 3D-AJ >= naive flow + 20; 43.1 / 87.1 before points followed the image.
  check "real fr3 sequence, static prior off (--no-static-background): 3D-AJ 51.4 / OA 91.0, naive flow + 29" \
    /usr/bin/python3 -c "
import json, sys
off, flow = (json.load(open(p))['camera_mean'] for p in sys.argv[1:3])
assert abs(off['average_jaccard'] - 0.514) < 0.005 and off['average_jaccard'] > flow['average_jaccard'] + 0.2, (off, flow)
assert abs(off['occlusion_accuracy'] - 0.910) < 0.005, off
" "$tmp/tum_off.json" "$tmp/tum_flow.json"
  # Segmentation of the real sequence (issue 13, item 5): a static scene, so nothing should be foreground; the moving
  # camera's depth background reprojected from its reference frames, instances seen in under 3 frames dropped.
  must "$p4d" segment "$tum" -o "$tmp/tum_seg" >/dev/null 2>&1
  check "segment the real fr3 sequence (static scene): at most 3 instances (1: a speck beside the teddy's foot), foreground < 0.01 %" \
    /usr/bin/python3 -c "
import json, sys
s = json.load(open(sys.argv[1]))
assert s['foreground_method'] == ['moving depth'], s['foreground_method']
assert len(s['values']) <= 3 and s['foreground_fraction'][0] < 1e-4, (s['values'], s['foreground_fraction'])
assert s['dropped_short_instances'] > 0 and 0.002 < s['depth_noise_at_1m_m'][0] < 0.005, s
" "$tmp/tum_seg/segment_summary.json"
  # The sensor (issue 13, item 6): a Kinect v1 quantises disparity, 1/8 px at f 580 px and a 7.5 cm baseline, a depth
  # step of 2.87 mm x z^2; measured 2.98 from the depth values the sequence holds (0.8 to 6.3 m).
  must "$p4d" sensor "$tum" --summary "$tmp/tum_sensor.json" >/dev/null 2>&1
  check "p4d sensor on the real Kinect sequence: disparity quantisation 2.98 mm x z^2, noise 1.6 mm x z^2 + 1.9 mm, holes 22 %" \
    /usr/bin/python3 -c "
import json, sys
c = json.load(open(sys.argv[1]))['cameras'][0]
assert abs(c['quantisation_at_1m_m'] - 0.00298) < 0.0002, c['quantisation_at_1m_m']
assert 0.001 < c['depth_noise_at_1m_m'] < 0.002 and 0.0015 < c['depth_noise_floor_m'] < 0.0025, c
assert 0.2 < c['holes'] < 0.25 and abs(c['holes'] - c['edge_holes'] - c['dark_holes'] - c['other_holes']) < 1e-9, c
" "$tmp/tum_sensor.json"
  # No library prints: 6 frames through OctoMap (whose instances' ICP had PCL report "Not enough correspondences").
  mkdir -p "$tmp/tum12"
  head -9 "$tum/rgb.txt" >"$tmp/tum12/rgb.txt"
  cp "$tum/depth.txt" "$tum/groundtruth.txt" "$tmp/tum12/"
  ln -s "$(realpath "$tum/rgb")" "$(realpath "$tum/depth")" "$tmp/tum12/"
  must "$p4d" segment "$tmp/tum12" --foreground octomap -o "$tmp/tum12_seg" >"$tmp/tum12_seg.out" 2>&1
  check "segment prints only its own lines (PCL's console silenced)" \
    /usr/bin/python3 -c "
import sys
lines = [l for l in open(sys.argv[1]).read().splitlines() if l.strip()]
foreign = [l for l in lines if not l.startswith(('p4d segment:', '[segment]', 'summary:', 'wrote'))]
assert lines and not foreign, foreign[:5]
" "$tmp/tum12_seg.out"
else
  skip "info on the real fr3 sequence" "$tum is absent"
fi

finish

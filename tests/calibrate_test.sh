#!/usr/bin/env bash
# End-to-end tests of `p4d calibrate`: the rendered AprilTag board sample (exact answer in its rig.yaml), OpenCV's
# chessboard sample from ../shared/data (skipped when absent), the report, and bad input.
# Usage: tests/calibrate_test.sh PATH_TO_P4D
set -uo pipefail
p4d=$1
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
python=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$root/tests/lib.sh"

# rig_matches_truth REPORT POSITION_M ROTATION_DEG FOCAL_FRACTION RMS_PX MIN_VIEWS: a calibration of the board
# sample's three cameras (samples/apriltag_board/rig.yaml holds the exact rig) whose every camera, relative to
# cam_left, is within the position, rotation and fx tolerances, with at least MIN_VIEWS views, the RMS below RMS_PX.
rig_matches_truth() {
  "$python" - "$@" "$root/samples/apriltag_board/rig.yaml" <<'PY'
import json, sys
import numpy as np
import yaml
report = json.load(open(sys.argv[1]))
position_m, rotation_deg, focal, rms_px, min_views = map(float, sys.argv[2:7])
truth = {c["name"]: c for c in yaml.safe_load(open(sys.argv[7]))["cameras"]}
assert len(report["cameras"]) == 3 and report["rms_px"] < rms_px, report["rms_px"]
left = np.array(truth["cam_left"]["world_from_camera"])
for camera in report["cameras"]:
    expected = np.linalg.inv(left) @ np.array(truth[camera["name"]]["world_from_camera"])
    estimated = np.array(camera["world_from_camera"])
    dt = np.linalg.norm(estimated[:3, 3] - expected[:3, 3])
    dr = np.degrees(np.arccos(np.clip((np.trace(estimated[:3, :3].T @ expected[:3, :3]) - 1) / 2, -1, 1)))
    df = abs(camera["intrinsics"]["fx"] / truth[camera["name"]]["fx"] - 1)
    assert dt < position_m and dr < rotation_deg and df < focal and camera["views_used"] >= min_views, \
        (camera["name"], dt, dr, df, camera["views_used"])
PY
}

# same_rig A B: two rig files with the same cameras and numbers equal to 1e-9 relative — OpenCV's initialisation
# rounds differently in its last bits with the heap's layout (docs/reliability.md), so two runs with different
# command lines need not agree bit for bit.
same_rig() {
  "$python" - "$1" "$2" <<'PY'
import sys
import numpy as np
import yaml
a, b = (yaml.safe_load(open(p)) for p in sys.argv[1:3])
def flat(value):
    if isinstance(value, dict):
        return [x for k in sorted(value) for x in [k] + flat(value[k])]
    if isinstance(value, list):
        return [x for v in value for x in flat(v)]
    return [value]
x, y = flat(a), flat(b)
assert len(x) == len(y) > 20, (len(x), len(y))
for u, v in zip(x, y):
    if isinstance(u, float) or isinstance(v, float):
        assert abs(u - v) <= 1e-9 * max(abs(u), 1), (u, v)
    else:
        assert u == v, (u, v)
PY
}

# ---- the rendered board: compare with the exact rig ----
section board
must "$p4d" calibrate samples/apriltag_board --target samples/scenes/apriltag_board.yaml --world-camera cam_left \
  -o "$tmp/board/rig.yaml" >/dev/null 2>&1
check "calibrate the board sample exits 0 and writes the rig" test -f "$tmp/board/rig.yaml"
# 1 px corner noise (per axis): the robust outlier threshold (median + 5 x 1.4826 x MAD of the error norms, at least
# 2 px) keeps the good corners and reports the real RMS (~1.41 px); the fixed 2 px alone cuts 600+ per camera and
# reports 1.15.
must "$p4d" calibrate samples/apriltag_board --target samples/scenes/apriltag_board.yaml --world-camera cam_left \
  --corner-noise-px 1 --noise-seed 1 --report-views 0 -o "$tmp/noisy/rig.yaml" >/dev/null 2>&1
check "calibrate with 1 px corner noise: robust outlier thresholds 4.4-4.7 px, no good corner dropped, RMS 1.38-1.43 px" \
  "$python" - "$tmp/noisy/rig_report/report.json" <<'PY'
import json, sys
for c in json.load(open(sys.argv[1]))["cameras"]:
    assert 4.4 < c["outlier_threshold_px"] < 4.7 and c["outliers"] == 0, (c["name"], c["outlier_threshold_px"], c["outliers"])
    assert 1.38 < c["rms_px"] < 1.43, (c["name"], c["rms_px"])
PY
check "report: JSON, summary.png, per camera 4 views with their own corners, an error histogram and a coverage map" \
  "$python" - "$tmp/board/rig_report" <<'PY'
import json, os, sys
folder = sys.argv[1]
report = json.load(open(folder + "/report.json"))
assert report["summary_image"] == "summary.png" and os.path.getsize(folder + "/summary.png") > 10000
for c in report["cameras"]:
    files = c["view_images"] + [c["histogram_image"], c["coverage_image"]]
    assert len(c["view_images"]) == 4 and all(os.path.getsize(os.path.join(folder, f)) > 1000 for f in files), c["name"]
    worst = max(c["views"], key=lambda v: v["rms_px"])["frame"]
    assert c["view_images"][0] == f"{c['name']}_view_{worst}.png", (c["view_images"], worst)  # the worst view first
    assert 0.2 < c["coverage_fraction"] < 0.9, c["coverage_fraction"]
PY
# Views used only when the board moved 20 px since the camera's last view used: fewer views, the same focal lengths.
must "$p4d" calibrate samples/apriltag_board --target samples/scenes/apriltag_board.yaml --world-camera cam_left \
  --min-board-motion-px 20 --report-views 0 -o "$tmp/moved/rig.yaml" >/dev/null 2>&1
check "--min-board-motion-px 20: 25 / 14 / 26 views of a board that moved less dropped and counted, fx within 0.1 %" \
  "$python" - "$tmp/moved/rig_report/report.json" <<'PY'
import json, sys
report = json.load(open(sys.argv[1]))
assert [d["views_still"] for d in report["detection"]] == [25, 14, 26], report["detection"]
truth = {"cam_left": 514.6816609222941, "cam_centre": 579.41125496954282, "cam_right": 461.03571047307986}
for d, c in zip(report["detection"], report["cameras"]):
    assert c["views_used"] == d["images_with_target"] - d["views_still"], (c["views_used"], d)
    assert abs(c["intrinsics"]["fx"] / truth[c["name"]] - 1) < 0.001 and c["rms_px"] < 0.15, c["name"]
PY
must "$p4d" info samples/apriltag_board >/dev/null 2>&1
check "rig matches the rendered truth (1 mm, 0.05 deg, 0.1 % focal) and the report's numbers" "$python" - \
  "$tmp/board/rig_report/report.json" samples/apriltag_board/rig.yaml <<'PY'
import json, re, sys
import numpy as np
report = json.load(open(sys.argv[1]))
assert len(report["cameras"]) == 3 and report["rms_px"] < 0.15, report["rms_px"]
# rig.yaml of the sample: fx and world_from_camera rows per camera (written by P4D, one value per line).
text = open(sys.argv[2]).read()
truth = {}
for block in text.split("- name: ")[1:]:
    name = block.split("\n")[0].strip()
    fx = float(re.search(r"fx: ([-\d.e+]+)", block).group(1))
    rows = re.search(r"world_from_camera:\s*\n((?:\s*- \[.*\]\n){4})", block).group(1)
    matrix = np.array([[float(v) for v in r.strip()[3:-1].split(",")] for r in rows.strip().split("\n")])
    truth[name] = (fx, matrix)
left = truth["cam_left"][1]
for camera in report["cameras"]:
    fx, pose = truth[camera["name"]]
    expected = np.linalg.inv(left) @ pose
    estimated = np.array(camera["world_from_camera"])
    dt = np.linalg.norm(estimated[:3, 3] - expected[:3, 3])
    dr = np.degrees(np.arccos(np.clip((np.trace(estimated[:3, :3].T @ expected[:3, :3]) - 1) / 2, -1, 1)))
    df = abs(camera["intrinsics"]["fx"] / fx - 1)
    assert dt < 0.001 and dr < 0.05 and df < 0.001, (camera["name"], dt, dr, df)
    assert camera["intrinsics_std"]["fx"] > 0 and camera["outliers"] == 0
    # The report's pose relative to the world camera: the true baseline and rotation angle, with deviations.
    relative = camera["relative_to_world_camera"]
    true_angle = np.degrees(np.arccos(np.clip((np.trace(expected[:3, :3]) - 1) / 2, -1, 1)))
    assert relative["to"] == "cam_left" and abs(relative["baseline_m"] - np.linalg.norm(expected[:3, 3])) < 0.001, relative
    assert abs(relative["rotation_deg"] - true_angle) < 0.05, (relative, true_angle)
    assert camera["name"] == "cam_left" or 0 < relative["baseline_std_m"] < 0.001 and 0 < relative["rotation_std_deg"] < 0.1, relative
PY

# ---- OpenCV's chessboard sample (real images) ----
section chessboard
if [ -d ../shared/data/opencv_chessboard_left ]; then
  printf 'format_version: 1\ntype: chessboard\nrows: 6\ncols: 9\nsquare_size_m: 1.0\n' >"$tmp/chessboard.yaml"
  must "$p4d" calibrate --camera left=../shared/data/opencv_chessboard_left --target "$tmp/chessboard.yaml" \
    -o "$tmp/left/rig.yaml" >/dev/null 2>&1
  check "chessboard: RMS within 0.01 px of OpenCV's 0.1963, fx within 0.3 %" "$python" - \
    "$tmp/left/rig_report/report.json" <<'PY'
import json, sys
camera = json.load(open(sys.argv[1]))["cameras"][0]
assert abs(camera["rms_px"] - 0.196334638) < 0.01, camera["rms_px"]
assert abs(camera["intrinsics"]["fx"] / 532.80992189 - 1) < 0.003, camera["intrinsics"]["fx"]
assert abs(camera["intrinsics"]["fy"] / 532.93346422 - 1) < 0.003, camera["intrinsics"]["fy"]
assert camera["views_used"] == 13
PY
  # The same board as Kalibr's own target file describes it: the same calibration.
  printf "target_type: 'checkerboard'\ntargetCols: 9\ntargetRows: 6\nrowSpacingMeters: 1.0\ncolSpacingMeters: 1.0\n" \
    >"$tmp/kalibr_checkerboard.yaml"
  must "$p4d" calibrate --camera left=../shared/data/opencv_chessboard_left --target "$tmp/kalibr_checkerboard.yaml" \
    -o "$tmp/kalibr_left/rig.yaml" >/dev/null 2>&1
  check "chessboard: Kalibr's checkerboard target file gives the same rig" same_rig "$tmp/left/rig.yaml" \
    "$tmp/kalibr_left/rig.yaml"
  # A target file one column short of the board: OpenCV finds the 6 x 8 sub-pattern, the corners would be matched
  # to the wrong board points (a rig 0.12 deg off, no warning) — refused, naming both sizes.
  sed 's/cols: 9/cols: 8/' "$tmp/chessboard.yaml" >"$tmp/chessboard8.yaml"
  expect_bad_input "chessboard: a 6 x 8 target file for the 6 x 9 board" \
    "expected a board of the target's 6 x 8 inner corners (rows x cols), found a board of at least 6 x 9 in 11 of 11 views" \
    "$tmp/c8" -- calibrate --camera left=../shared/data/opencv_chessboard_left --target "$tmp/chessboard8.yaml" \
    -o "$tmp/c8/rig.yaml"
  # 13 copies of one view with --min-view-angle-deg 0: still refused while intrinsics are estimated.
  mkdir -p "$tmp/copies"
  for k in $(seq 10 22); do cp ../shared/data/opencv_chessboard_left/left01.jpg "$tmp/copies/left$k.jpg"; done
  expect_bad_input "chessboard: 13 copies of one image, --min-view-angle-deg 0" "the views are nearly the same" \
    "$tmp/cc" -- calibrate --camera left="$tmp/copies" --target "$tmp/chessboard.yaml" --min-view-angle-deg 0 \
    -o "$tmp/cc/rig.yaml"
else
  skip "chessboard: RMS within 0.01 px of OpenCV's 0.1963" "../shared/data/opencv_chessboard_left is absent"
fi

# ---- a Kalibr AprilGrid from Kalibr's own target file, rendered in the board sample's place ----
section aprilgrid
if in_section; then
  printf "target_type: 'aprilgrid' #gridtype\ntagCols: 5\ntagRows: 4\ntagSize: 0.04\ntagSpacing: 0.3\n" \
    >"$tmp/aprilgrid.yaml"
  mkdir -p "$tmp/grid_scene"
  must "$p4d" target "$tmp/aprilgrid.yaml" -o "$tmp/grid_scene/aprilgrid.png" >/dev/null 2>&1
fi
check "aprilgrid: p4d target draws Kalibr's grid (1184 x 976 px at 4000 px/m: tags 160 px, 16 px per bit, corner squares of 48 px, 48 px of white around)" \
  "$python" - "$tmp/grid_scene/aprilgrid.png" <<'PY'
import sys
import numpy as np
from PIL import Image
g = np.asarray(Image.open(sys.argv[1]).convert("L")).astype(int)
assert g.shape == (976, 1184), g.shape
assert (g[:48] == 255).all() and (g[:, :48] == 255).all()  # the white margin
assert (g[48:96, 48:96] == 0).all() and (g[48:96, 96:256] == 255).all()  # a corner square, then the white gap
assert (g[96:128, 96:256] == 0).all()  # tag 15's top border: two bits (32 px) black
# tag 0 (bottom left): libapriltag's data bits of id 0 inside the 2-bit border, first data row ..#.#. (# black)
row = g[720 + 32 + 8, [96 + 32 + 16 * k + 8 for k in range(6)]]
assert list(row) == [255, 255, 0, 255, 0, 255], list(row)
PY
if in_section; then
  # The board sample's scene with the grid as the board's texture on a mesh of the drawing's size.
  sed -e 's/apriltag_board.png/aprilgrid.png/' -e 's/-0\.02 -0\.02/-0.024 -0.024/g' -e 's/0\.268 -0\.02/0.272 -0.024/g' \
    -e 's/0\.268 0\.216/0.272 0.22/g' -e 's/-0\.02 0\.216/-0.024 0.22/g' samples/scenes/apriltag_board.xml \
    >"$tmp/grid_scene/aprilgrid.xml"
  must "$p4d" simulate render "$tmp/grid_scene/aprilgrid.xml" samples/apriltag_board/states.csv -o "$tmp/grid_ep" \
    --width 640 --height 480 >/dev/null 2>&1
  must "$p4d" calibrate "$tmp/grid_ep" --target "$tmp/aprilgrid.yaml" --world-camera cam_left --report-views 0 \
    -o "$tmp/grid/rig.yaml" >/dev/null 2>&1
fi
check "aprilgrid: the rig of the rendered Kalibr grid matches the truth (1 mm, 0.05 deg, 0.1 % focal), RMS < 0.1 px" \
  rig_matches_truth "$tmp/grid/rig_report/report.json" 0.001 0.05 0.001 0.1 50
if in_section; then
  printf "target_type: 'circlegrid'\ntargetCols: 6\n" >"$tmp/circlegrid.yaml"
  sed 's/tagSpacing: 0.3/tagSpacing: 0/' "$tmp/aprilgrid.yaml" >"$tmp/aprilgrid_touching.yaml"
fi
expect_bad_input "aprilgrid: Kalibr's circle grid (a target type P4D does not read)" \
  "target_type: expected aprilgrid or checkerboard (Kalibr's target types P4D reads), found 'circlegrid'" \
  "$tmp/g0" -- calibrate "$tmp/grid_ep" --target "$tmp/circlegrid.yaml" -o "$tmp/g0/rig.yaml"
expect_bad_input "aprilgrid: tagSpacing 0" "tagSpacing: expected a fraction of tagSize in (0, 1], found 0" "$tmp/g1" -- \
  calibrate "$tmp/grid_ep" --target "$tmp/aprilgrid_touching.yaml" -o "$tmp/g1/rig.yaml"

# ---- a camera mounted a quarter turn and a webcam-like lens, without hints ----
section rotated
if in_section; then
  # The board sample with cam_right's images turned a quarter turn clockwise (480 x 640) and given barrel
  # distortion like a webcam's (k1 -0.25, k2 0.08, OpenCV's model, in the turned image's own intrinsics).
  must "$python" - samples/apriltag_board "$tmp/rotated" <<'PY'
import os, shutil, sys
import cv2
import numpy as np
source, out = sys.argv[1:3]
for camera in ("cam_left", "cam_centre"):
    shutil.copytree(os.path.join(source, camera, "rgb"), os.path.join(out, camera, "rgb"))
fx, cx, cy = 461.03571047307986, 319.5, 239.5  # cam_right (the sample's rig.yaml)
k_turned = np.array([[fx, 0, 479 - cy], [0, fx, cx], [0, 0, 1]])
distortion = np.array([-0.25, 0.08, 0, 0, 0])
# For each pixel of the distorted, turned image: its undistorted pixel in the turned image, then in the original.
grid = np.stack(np.meshgrid(np.arange(480.0), np.arange(640.0)), -1).reshape(-1, 1, 2)
undistorted = cv2.undistortPointsIter(grid, k_turned, distortion, None, k_turned,
                                      (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-9)).reshape(640, 480, 2)
# Turned clockwise: u' = 479 - v, v' = u, so the original pixel is (u, v) = (v', 479 - u').
map_u = undistorted[..., 1].astype(np.float32)
map_v = (479 - undistorted[..., 0]).astype(np.float32)
os.makedirs(os.path.join(out, "cam_right", "rgb"))
folder = os.path.join(source, "cam_right", "rgb")
for name in sorted(os.listdir(folder)):
    image = cv2.imread(os.path.join(folder, name))
    turned = cv2.remap(image, map_u, map_v, cv2.INTER_LINEAR, borderValue=(0, 0, 0))
    cv2.imwrite(os.path.join(out, "cam_right", "rgb", name), turned)
PY
  must "$p4d" calibrate "$tmp/rotated" --target samples/scenes/apriltag_board.yaml --world-camera cam_left \
    --report-views 0 -o "$tmp/rotated_rig/rig.yaml" >/dev/null 2>&1
fi
# Measured: 0.49 mm, 0.11 deg, principal point 0.23 / 0.63 px off (the rotation and the principal point trade
# against each other), rays projected within 0.72 px, RMS 0.116 px (without the lens: 0.41 mm, 0.05 deg, 0.30 px).
# The lens model's coefficients trade against each other too (k2, k3) where the board does not reach, so the lens
# is compared as the pixels it projects rays to, over the middle of the image that the board crosses.
check "rotated: a camera turned a quarter turn with a webcam-like lens: its pose (1 mm, 0.2 deg), principal point (1 px) and projection over the board's part of the image (1 px) recovered, RMS < 0.15 px" \
  "$python" - "$tmp/rotated_rig/rig_report/report.json" samples/apriltag_board/rig.yaml <<'PY'
import json, re, sys
import cv2
import numpy as np
report = json.load(open(sys.argv[1]))
truth = {}
for block in open(sys.argv[2]).read().split("- name: ")[1:]:
    name = block.split("\n")[0].strip()
    rows = re.search(r"world_from_camera:\s*\n((?:\s*- \[.*\]\n){4})", block).group(1)
    truth[name] = np.array([[float(v) for v in r.strip()[3:-1].split(",")] for r in rows.strip().split("\n")])
camera = next(c for c in report["cameras"] if c["name"] == "cam_right")
# The turned camera: x' = -y, y' = x, z' = z in the original camera's axes.
original_from_turned = np.array([[0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], float)
expected = np.linalg.inv(truth["cam_left"]) @ truth["cam_right"] @ original_from_turned
estimated = np.array(camera["world_from_camera"])
dt = np.linalg.norm(estimated[:3, 3] - expected[:3, 3])
dr = np.degrees(np.arccos(np.clip((np.trace(estimated[:3, :3].T @ expected[:3, :3]) - 1) / 2, -1, 1)))
assert dt < 0.001 and dr < 0.2 and camera["rms_px"] < 0.15, (dt, dr, camera["rms_px"])
k = camera["intrinsics"]
assert camera["views_used"] >= 55 and abs(k["cx"] - 239.5) < 1 and abs(k["cy"] - 319.5) < 1, k
# Rays through the middle of the turned image (its normalised coordinates within +-0.25: the part the board crosses)
# projected with the true and the estimated lens.
fx = 461.03571047307986
rays = np.stack(np.meshgrid(np.linspace(-0.25, 0.25, 11), np.linspace(-0.25, 0.25, 11)), -1).reshape(-1, 2)
rays = np.hstack([rays, np.ones((len(rays), 1))])
true_px, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), np.array([[fx, 0, 239.5], [0, fx, 319.5], [0, 0, 1]]),
                               np.array([-0.25, 0.08, 0, 0, 0]))
ours_px, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3),
                               np.array([[k["fx"], 0, k["cx"]], [0, k["fy"], k["cy"]], [0, 0, 1]]),
                               np.array(k["distortion_k1_k2_p1_p2_k3"]))
worst_px = np.abs(true_px - ours_px).reshape(-1, 2).max()
assert worst_px < 1.0, worst_px
PY

# ---- bad input ----
section bad_input
sed 's/tag_size_m: 0.04/tag_size_m: 40/' samples/scenes/apriltag_board.yaml >"$tmp/mm.yaml"
expect_bad_input "target in millimetres" "millimetres by mistake" "$tmp/x.yaml" -- \
  calibrate samples/apriltag_board --target "$tmp/mm.yaml" -o "$tmp/x.yaml"
# A target file one column or row short (or long) of the rendered 4 x 5 grid: the tags' ids would be placed at the
# wrong board positions (or the last row's tags ignored) — refused, naming both layouts.
sed 's/^cols: 5/cols: 4/' samples/scenes/apriltag_board.yaml >"$tmp/grid4x4.yaml"
sed 's/^cols: 5/cols: 6/' samples/scenes/apriltag_board.yaml >"$tmp/grid4x6.yaml"
sed 's/^rows: 4/rows: 3/' samples/scenes/apriltag_board.yaml >"$tmp/grid3x5.yaml"
for layout in 4x4 4x6 3x5; do
  expect_bad_input "AprilTag grid: a ${layout/x/ x } target file for the 4 x 5 board" \
    "expected tags laid out as the target's ${layout/x/ x } grid (rows x cols, ids 0..$(( ${layout%x*} * ${layout#*x} - 1 ))), found tags laid out as a 4 x 5 grid in 61 of 61 views" \
    "$tmp/g$layout" -- calibrate samples/apriltag_board --target "$tmp/grid$layout.yaml" -o "$tmp/g$layout/rig.yaml"
done
# A failed calibration writes no rig; an earlier run's rig at -o is kept (byte for byte) and the message says so.
if in_section; then
  mkdir -p "$tmp/kept" && cp samples/apriltag_board/rig.yaml "$tmp/kept/rig.yaml"
fi
expect_bad_input "failed calibration over an earlier rig: kept, and the message says so" \
  "($tmp/kept/rig.yaml is left as it was: an earlier run's rig)" "" -- \
  calibrate samples/apriltag_board --target "$tmp/grid4x4.yaml" -o "$tmp/kept/rig.yaml"
check "failed calibration over an earlier rig: the rig is unchanged, no report written" \
  bash -c "cmp -s samples/apriltag_board/rig.yaml '$tmp/kept/rig.yaml' && [ ! -e '$tmp/kept/rig_report' ]"
mkdir -p "$tmp/sizes/a" "$tmp/sizes/b"
cp samples/apriltag_board/cam_left/rgb/00000[0-5].png "$tmp/sizes/a/"
cp samples/apriltag_board/cam_left/rgb/00000[0-5].png "$tmp/sizes/b/"
cp samples/tabletop_pick/front/rgb/000003.jpg "$tmp/sizes/a/000006.jpg"
expect_bad_input "images of different sizes in one camera" "image size: expected 640x480" "$tmp/x.yaml" -- \
  calibrate "$tmp/sizes" --target samples/scenes/apriltag_board.yaml -o "$tmp/x.yaml"
rm "$tmp/sizes/a/000006.jpg"
head -c 3000 samples/apriltag_board/cam_left/rgb/000007.png >"$tmp/sizes/a/000007.png"
expect_bad_input "unreadable image" "000007.png: image: expected a decodable PNG or JPEG, found a truncated file" \
  "$tmp/x.yaml" -- calibrate "$tmp/sizes" --target samples/scenes/apriltag_board.yaml -o "$tmp/x.yaml"
rm "$tmp/sizes/a/000007.png"
for f in "$tmp"/sizes/b/*.png; do mv "$f" "$(dirname "$f")/1$(basename "$f")"; done
expect_bad_input "cameras without frames in common" "camera 'b' is not connected to camera 'a'" "$tmp/x.yaml" -- \
  calibrate "$tmp/sizes" --target samples/scenes/apriltag_board.yaml --min-views 3 -o "$tmp/x.yaml"
expect_bad_input "too few views" "camera 'a': expected at least 10 views with the target, found 6" "$tmp/x.yaml" -- \
  calibrate "$tmp/sizes" --target samples/scenes/apriltag_board.yaml --min-views 10 -o "$tmp/x.yaml"

expect_bad_input "option out of range, before any detection" \
  "CalibrationOptions.min_points_per_view = 3 (must be >= 4)" "$tmp/x.yaml" -- \
  calibrate samples/apriltag_board --target samples/scenes/apriltag_board.yaml --min-points-per-view 3 -o "$tmp/x.yaml"
expect_bad_input "unknown world frame" "--world: expected camera|board|given|tag, found 'table'" "$tmp/x.yaml" -- \
  calibrate samples/apriltag_board --target samples/scenes/apriltag_board.yaml --world table -o "$tmp/x.yaml"

expect_bad_input "world tag never seen" "the world tag was not seen by any camera" "$tmp/x.yaml" -- \
  calibrate samples/apriltag_board --target samples/scenes/apriltag_board.yaml --world tag --world-tag-id 100 \
  --world-tag-size-m 0.04 -o "$tmp/x.yaml"
expect_bad_input "world tag on the moving board" "is a tag of the moving target" "$tmp/x.yaml" -- \
  calibrate samples/apriltag_board --target samples/scenes/apriltag_board.yaml --world tag --world-tag-id 3 \
  --world-tag-size-m 0.04 -o "$tmp/x.yaml"


# ---- ChArUco targets and calibration videos: drawing and bad input (no data needed) ----
section charuco_video
printf '%s\n' 'format_version: 1' 'type: charuco' 'rows: 5' 'cols: 4' 'square_size_m: 0.054' 'marker_size_m: 0.0405' \
  'dictionary: DICT_4X4_1000' 'inverted: true' >"$tmp/charuco.yaml"
must "$p4d" target "$tmp/charuco.yaml" -o "$tmp/charuco.png" >/dev/null 2>&1
check "charuco: p4d target draws the 4 x 5 board, 216 px squares, inverted (black corner pixel)" "$python" - \
  "$tmp/charuco.png" <<'PY'
import sys
import numpy as np
from PIL import Image
image = np.asarray(Image.open(sys.argv[1]).convert("L"))
assert image.shape == (1080, 864), image.shape
assert image[0, 0] == 255 and image[0, 300] == 0, (image[0, 0], image[0, 300])  # inverted: the black square is white
PY
sed 's/DICT_4X4_1000/DICT_4X4_1001/' "$tmp/charuco.yaml" >"$tmp/charuco_dict.yaml"
expect_bad_input "charuco: unknown dictionary" "dictionary: expected one of DICT_4X4_50" "$tmp/v/rig.yaml" -- \
  calibrate --camera a="$tmp/none.mp4" --target "$tmp/charuco_dict.yaml" -o "$tmp/v/rig.yaml"
if in_section; then
  printf 'not a video\n' >"$tmp/cam_0.mp4"
  printf 'not a video\n' >"$tmp/cam_1.mp4"
  printf 'sync_index,cam_id,frame_time\n0,0,0.0\n0,1,0.001\n0,2,0.002\n' >"$tmp/timestamps3.csv"
  printf 'sync_index,cam_id,frame_time\n0,0,0.0\n' >"$tmp/timestamps1.csv"
  printf 'frame,time_s\n0,0.0\n' >"$tmp/timestamps_other.csv"
fi
expect_bad_input "video: a file OpenCV cannot open" "cam_0.mp4: video: expected a video OpenCV's FFmpeg backend reads" \
  "$tmp/v/rig.yaml" -- calibrate --camera a="$tmp/cam_0.mp4" --target "$tmp/charuco.yaml" -o "$tmp/v/rig.yaml"
expect_bad_input "timestamps naming a camera not given" \
  "cam_id: expected cameras given with --camera, found rows of cam_id 2" "$tmp/v/rig.yaml" -- calibrate --camera a="$tmp/cam_0.mp4" --camera b="$tmp/cam_1.mp4" \
  --timestamps "$tmp/timestamps3.csv" --target "$tmp/charuco.yaml" -o "$tmp/v/rig.yaml"
expect_bad_input "timestamps without rows of a camera" "expected rows of camera 'b' (cam_id 1" "$tmp/v/rig.yaml" -- \
  calibrate --camera a="$tmp/cam_0.mp4" --camera b="$tmp/cam_1.mp4" --timestamps "$tmp/timestamps1.csv" \
  --target "$tmp/charuco.yaml" -o "$tmp/v/rig.yaml"
expect_bad_input "timestamps of another form" "line 1: header: expected sync_index,cam_id,frame_time" \
  "$tmp/v/rig.yaml" -- \
  calibrate --camera a="$tmp/cam_0.mp4" --timestamps "$tmp/timestamps_other.csv" --target "$tmp/charuco.yaml" \
  -o "$tmp/v/rig.yaml"
expect_bad_input "timestamps with a folder of images" "--timestamps pairs video frames; camera 'cam_left' is a folder" \
  "$tmp/v/rig.yaml" -- calibrate --camera cam_left=samples/apriltag_board/cam_left/rgb --timestamps \
  "$tmp/timestamps1.csv" --target "$tmp/charuco.yaml" -o "$tmp/v/rig.yaml"
# A ChArUco board rendered in the board sample's place, each camera's frames a lossless video (FFV1), frame times
# from the render (each camera's clock a few ms off): the rig of the time-paired views against the truth, with
# caliscope's one timestamps file and with plain per-camera files (the same rig).
if in_section; then
  printf '%s\n' 'format_version: 1' 'type: charuco' 'rows: 4' 'cols: 5' 'square_size_m: 0.048' \
    'marker_size_m: 0.036' 'dictionary: DICT_4X4_50' 'margin_m: 0.024' >"$tmp/charuco_board.yaml"
  mkdir -p "$tmp/charuco_scene"
  must "$p4d" target "$tmp/charuco_board.yaml" -o "$tmp/charuco_scene/charuco.png" >/dev/null 2>&1
  # The board body's frame is the ChArUco board frame (origin at its top-left outer corner): the mesh spans the
  # drawing, margins included.
  sed -e 's/apriltag_board.png/charuco.png/' -e 's/-0\.02 -0\.02/-0.024 -0.024/g' -e 's/0\.268 -0\.02/0.264 -0.024/g' \
    -e 's/0\.268 0\.216/0.264 0.216/g' -e 's/-0\.02 0\.216/-0.024 0.216/g' samples/scenes/apriltag_board.xml \
    >"$tmp/charuco_scene/charuco.xml"
  must "$p4d" simulate render "$tmp/charuco_scene/charuco.xml" samples/apriltag_board/states.csv \
    -o "$tmp/charuco_ep" --width 640 --height 480 >/dev/null 2>&1
  must "$python" - "$tmp/charuco_ep" "$tmp/charuco_videos" <<'PY'
import os, sys
import cv2
episode, out = sys.argv[1:3]
os.makedirs(out)
times = [float(l.split()[1]) for l in open(os.path.join(episode, "timestamps.txt")) if not l.startswith("#")]
caliscope = ["sync_index,cam_id,frame_time"]
for cam_id, (camera, offset_s) in enumerate((("cam_left", 0.0), ("cam_centre", 0.002), ("cam_right", -0.003))):
    folder = os.path.join(episode, camera, "rgb")
    names = sorted(os.listdir(folder))
    first = cv2.imread(os.path.join(folder, names[0]))
    writer = cv2.VideoWriter(os.path.join(out, f"cam_{cam_id}.avi"), cv2.VideoWriter_fourcc(*"FFV1"), 10,
                             (first.shape[1], first.shape[0]))
    for name in names:
        writer.write(cv2.imread(os.path.join(folder, name)))
    writer.release()
    plain = ["frame,time_s"] + [f"{i},{t + offset_s:.6f}" for i, t in enumerate(times)]
    open(os.path.join(out, f"{camera}_times.csv"), "w").write("\n".join(plain) + "\n")
    caliscope += [f"{i},{cam_id},{t + offset_s:.6f}" for i, t in enumerate(times)]
open(os.path.join(out, "timestamps.csv"), "w").write("\n".join(caliscope) + "\n")
PY
  videos=(--camera cam_left="$tmp/charuco_videos/cam_0.avi" --camera cam_centre="$tmp/charuco_videos/cam_1.avi"
          --camera cam_right="$tmp/charuco_videos/cam_2.avi")
  must "$p4d" calibrate "${videos[@]}" --timestamps "$tmp/charuco_videos/timestamps.csv" \
    --target "$tmp/charuco_board.yaml" --world-camera cam_left -o "$tmp/charuco_rig/rig.yaml" >/dev/null 2>&1
  must "$p4d" calibrate "${videos[@]}" --timestamps cam_left="$tmp/charuco_videos/cam_left_times.csv" \
    --timestamps cam_centre="$tmp/charuco_videos/cam_centre_times.csv" \
    --timestamps cam_right="$tmp/charuco_videos/cam_right_times.csv" --target "$tmp/charuco_board.yaml" \
    --world-camera cam_left -o "$tmp/charuco_plain/rig.yaml" >/dev/null 2>&1
fi
# Measured: positions within 0.92 mm, rotations within 0.25 deg, fx within 0.16 %, RMS 0.12 px (12 inner corners per
# view against the AprilTag board's 80: OpenCV's ChArUco corners are the limit).
check "charuco videos: the rig of the rendered ChArUco board matches the truth (2 mm, 0.4 deg, 0.25 % focal), RMS < 0.15 px" \
  rig_matches_truth "$tmp/charuco_rig/rig_report/report.json" 0.002 0.4 0.0025 0.15 50
check "charuco videos: plain per-camera frame,time_s files pair the frames as caliscope's file does (the same rig)" \
  same_rig "$tmp/charuco_rig/rig.yaml" "$tmp/charuco_plain/rig.yaml"
if in_section; then
  printf 'frame,time_s\n0,0.0\n2,0.2\n' >"$tmp/times_gap.csv"
fi
expect_bad_input "timestamps: a plain file skipping a frame" \
  "times_gap.csv: line 3: frame: expected 1 (one row per frame of the video, in order), found 2,0.2" "$tmp/v/rig.yaml" -- \
  calibrate --camera a="$tmp/cam_0.mp4" --timestamps a="$tmp/times_gap.csv" --target "$tmp/charuco.yaml" \
  -o "$tmp/v/rig.yaml"
expect_bad_input "timestamps: a plain file for a camera not given" \
  "--timestamps b=$tmp/times_gap.csv: expected a camera given with --camera, found no camera 'b'" "$tmp/v/rig.yaml" -- \
  calibrate --camera a="$tmp/cam_0.mp4" --timestamps a="$tmp/timestamps_other.csv" --timestamps b="$tmp/times_gap.csv" \
  --target "$tmp/charuco.yaml" -o "$tmp/v/rig.yaml"
expect_bad_input "video option out of range" "VideoSyncOptions.frame_step = 0 (must be >= 1)" "$tmp/v/rig.yaml" -- \
  calibrate --camera a="$tmp/cam_0.mp4" --frame-step 0 --target "$tmp/charuco.yaml" -o "$tmp/v/rig.yaml"

finish

#!/usr/bin/env bash
# p4d import rosbag (issue 17) on bags the test writes from the samples (tests/make_bag.py): both layouts, one camera
# and three, raw and compressed transports, depth in mm and in m, aligned depth and depth reprojected with known
# extrinsics. An import must lift to the same cloud as its source episode within the depth quantisation; bad bags
# are exit 2 naming the topic. Usage: tests/rosbag_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
cd "$root"
make_bag() { "$python" "$root/tests/make_bag.py" "$@"; }

# same_cloud SOURCE_EPISODE IMPORTED_EPISODE FRAME TOLERANCE_M: lift one frame of both; as many points (within 0.5 %)
# and 99 % of the imported points within TOLERANCE_M of a source point (a 3-D grid search, no SciPy here).
same_cloud() {
  "$p4d" lift "$1" --frame "$3" -o "$tmp/source.ply" >/dev/null 2>&1 &&
    "$p4d" lift "$2" --frame "$3" -o "$tmp/imported.ply" >/dev/null 2>&1 &&
    "$python" - "$tmp/source.ply" "$tmp/imported.ply" "$4" <<'PY'
import sys
import numpy as np
def read(path):
    data = open(path, "rb").read()
    header, body = data.split(b"end_header\n", 1)
    n = int([l for l in header.split(b"\n") if l.startswith(b"element vertex")][0].split()[-1])
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")]
    dtype = np.dtype(fields + ([("l", "<u2")] if b"property ushort label" in header else []))
    v = np.frombuffer(body, dtype, n)
    return np.stack([v["x"], v["y"], v["z"]], 1).astype(np.float64)
a, b, tol = read(sys.argv[1]), read(sys.argv[2]), float(sys.argv[3])
assert abs(len(a) - len(b)) <= 0.005 * len(a), (len(a), len(b))
cell = 4 * tol
keys = {}
for i, k in enumerate(map(tuple, np.floor(a / cell).astype(np.int64))):
    keys.setdefault(k, []).append(i)
near = 0
for p, k in zip(b, np.floor(b / cell).astype(np.int64)):
    best = np.inf
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                for i in keys.get((k[0] + dx, k[1] + dy, k[2] + dz), ()):
                    best = min(best, np.linalg.norm(a[i] - p))
    near += best <= tol
assert near >= 0.99 * len(b), (near, len(b))
PY
}
# same_rig SOURCE IMPORTED: the same cameras, intrinsics and poses (1e-9).
same_rig() {
  "$python" - "$1/rig.yaml" "$2/rig.yaml" <<'PY'
import sys, yaml, numpy as np
a, b = (yaml.safe_load(open(p))["cameras"] for p in sys.argv[1:3])
assert [c["name"] for c in a] == [c["name"] for c in b[:len(a)]] and len(a) == len(b), ([c["name"] for c in a], [c["name"] for c in b])
for x, y in zip(a, b):
    for key in ("width", "height", "fx", "fy", "cx", "cy"):
        assert abs(x[key] - y[key]) < 1e-9, (x["name"], key, x[key], y[key])
    assert np.allclose(x.get("distortion", [0] * 5), y.get("distortion", [0] * 5), atol=1e-12), x["name"]
    assert np.allclose(np.array(x["world_from_camera"]), np.array(y["world_from_camera"]), atol=1e-9), x["name"]
PY
}
field() {  # field JSON EXPRESSION: prints the Python expression over the summary `s`
  "$python" -c "import json, sys; s = json.load(open(sys.argv[1])); print($2)" "$1"
}

# ---- realsense-ros, two cameras, raw rgb8 and 16UC1 millimetres, aligned ----
section ros_aligned
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/a.bag"
  must "$p4d" import rosbag "$tmp/a.bag" -o "$tmp/a" >/dev/null 2>&1
fi
check "aligned mm: the rig equals the source's (intrinsics, distortion, poses from /tf_static)" \
  same_rig samples/synthetic_tabletop "$tmp/a"
check "aligned mm: frame 3 lifts to the source's cloud within 1 mm (mm quantisation of 0.1 mm depth)" \
  same_cloud samples/synthetic_tabletop "$tmp/a" 3 0.001
check "aligned mm: 12 frames, none dropped, timestamps of the header stamps" bash -c '
  test "$("$0" -c "import json; s = json.load(open(\"$1/import.summary.json\")); print(s[\"frames\"], s[\"reference_frames_dropped\"], s[\"layout\"], s[\"cameras\"][0][\"registration\"])")" = "12 0 realsense-ros aligned (/cam0/aligned_depth_to_color/image_raw)" &&
  "$0" - "$2/timestamps.txt" "$1/timestamps.txt" <<"PY"
import sys
rows = [[l.split() for l in open(p) if l.strip() and not l.startswith("#")] for p in sys.argv[1:]]
assert len(rows[0]) == len(rows[1]) == 12
for (f, t), (g, u) in zip(*rows):
    assert f == g and abs(float(u) - 1700000000 - float(t)) < 1e-6, (f, t, u)
PY' "$python" "$tmp/a" samples/synthetic_tabletop
check "aligned mm: the imported episode annotates (p4d info reads it, 2 cameras x 12 frames)" \
  bash -c '"$0" info "$1" | grep -q "12 frames"' "$p4d" "$tmp/a"

# ---- realsense-ros, three cameras, JPEG and compressedDepth 16UC1, joint states ----
section ros_compressed
if in_section; then
  make_bag samples/tabletop_pick "$tmp/c.bag" --colour jpeg --depth cd16
  must "$p4d" import rosbag "$tmp/c.bag" -o "$tmp/c" >/dev/null 2>&1
fi
check "3 cameras, jpeg + compressedDepth: the rig equals the source's" same_rig samples/tabletop_pick "$tmp/c"
check "3 cameras: frame 10 lifts to the source's cloud within 1 mm" same_cloud samples/tabletop_pick "$tmp/c" 10 0.001
check "3 cameras: JPEG frames are kept byte for byte (no re-encoding)" \
  cmp -s samples/tabletop_pick/left/rgb/000007.jpg "$tmp/c/left/rgb/000007.jpg"
check "3 cameras: compressedDepth 16UC1 PNGs are kept byte for byte (the bytes after the transport's header)" \
  "$python" - "$tmp/c.bag" "$tmp/c/left/depth/000000.png" <<'PY'
import sys
import rosbag
topic = "/left/aligned_depth_to_color/image_raw/compressedDepth"
message = next(m for _, m, _ in rosbag.Bag(sys.argv[1]).read_messages(topics=[topic]))
assert bytes(message.data[12:]) == open(sys.argv[2], "rb").read(), "the depth PNG was re-encoded"
PY
check "3 cameras: /joint_states became proprio.csv with the joint names, equal to the source's" \
  "$python" - samples/tabletop_pick/proprio.csv "$tmp/c/proprio.csv" <<'PY'
import sys
rows = [[[float(v) for v in l.split(",")] for l in open(p) if l.strip() and not l.startswith("#")] for p in sys.argv[1:]]
assert rows[0] == rows[1], "rows differ"
names = [l for l in open(sys.argv[2]) if l.startswith("# frame,")][0]
assert "base_yaw" in names and "finger_right" in names, names
PY

# ---- depth in metres (32FC1), raw and compressedDepth ----
section depth_metres
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/m.bag" --depth m --cameras 1
  must "$p4d" import rosbag "$tmp/m.bag" -o "$tmp/m" --depth-scale-m 0.0001 >/dev/null 2>&1
  make_bag samples/synthetic_tabletop "$tmp/q.bag" --depth cd32 --cameras 1 --colour png
  must "$p4d" import rosbag "$tmp/q.bag" -o "$tmp/q" >/dev/null 2>&1
fi
check "32FC1 metres written in --depth-scale-m 0.0001 units: the source's depth exactly" \
  same_pixels samples/synthetic_tabletop/cam0/depth/000005.png "$tmp/m/cam0/depth/000005.png"
check "32FC1 compressedDepth (inverse-depth quantised), mm units: frame 5 lifts within 1 mm" \
  same_cloud "$tmp/m" "$tmp/q" 5 0.001
check "32FC1: the rig says depth_scale_m 0.0001 and 0.001 as written" bash -c \
  'grep -q "depth_scale_m: 0.0001" "$0/rig.yaml" && grep -q "depth_scale_m: 0.001$" "$1/rig.yaml"' "$tmp/m" "$tmp/q"

# ---- depth not aligned: reprojected with /tf_static ----
section unaligned
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/u.bag" --unaligned 0.03 --depth mm
  must "$p4d" import rosbag "$tmp/u.bag" -o "$tmp/u" >/dev/null 2>&1
fi
check "unaligned (3 cm depth baseline): registration says it reprojected with /tf_static" bash -c \
  'grep -q "reprojected with cam0_color_optical_frame <- cam0_depth_optical_frame from /tf_static" "$0/import.summary.json"' "$tmp/u"
check "unaligned: reprojected depth equals the source within 2 mm on 93 % of its pixels (median < 0.5 mm)" \
  "$python" - samples/synthetic_tabletop "$tmp/u" <<'PY'
import sys, numpy as np
from PIL import Image
for camera in ("cam0", "cam1"):
    a = np.asarray(Image.open(f"{sys.argv[1]}/{camera}/depth/000004.png"), dtype=np.float64) * 1e-4
    b = np.asarray(Image.open(f"{sys.argv[2]}/{camera}/depth/000004.png"), dtype=np.float64) * 1e-3
    valid = a > 0
    good = valid & (b > 0) & (np.abs(a - b) < 0.002)
    # Pixels the depth camera does not see (3 cm to the side) or that two forward warps leave as holes: ~5 %.
    assert good.sum() >= 0.93 * valid.sum(), (camera, good.sum() / valid.sum())
    assert np.median(np.abs(a - b)[valid & (b > 0)]) < 0.0005, camera
PY

# ---- RealSense Viewer layout ----
section viewer
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/v.bag" --layout viewer --cameras 1 --unaligned 0.025 --depth units --colour bgr
  must "$p4d" import rosbag "$tmp/v.bag" -o "$tmp/v" >/dev/null 2>&1
fi
check "Viewer: one device camera, depth units from the Depth_Units option, reprojected with the streams' extrinsics" \
  bash -c 'test "$("$0" -c "import json, yaml; s = json.load(open(\"$1/import.summary.json\")); r = yaml.safe_load(open(\"$1/rig.yaml\")); print(s[\"layout\"], s[\"frames\"], r[\"cameras\"][0][\"name\"], r[\"cameras\"][0][\"depth_scale_m\"], s[\"cameras\"][0][\"registration\"].split(\" (\")[0])")" = "realsense-viewer 12 device_0 0.0001 reprojected with the streams'"'"' extrinsics"' \
  "$python" "$tmp/v"
check "Viewer: reprojected depth and bgr8 colour equal the source's (93 % of depth within 1 mm, colour exact)" \
  "$python" - samples/synthetic_tabletop "$tmp/v" <<'PY'
import sys, numpy as np
from PIL import Image
a = np.asarray(Image.open(f"{sys.argv[1]}/cam0/depth/000002.png"), dtype=np.float64)
b = np.asarray(Image.open(f"{sys.argv[2]}/device_0/depth/000002.png"), dtype=np.float64)
valid = a > 0
assert ((b > 0) & (np.abs(a - b) <= 10) & valid).sum() >= 0.93 * valid.sum()
assert np.median(np.abs(a - b)[valid & (b > 0)]) <= 1
ca = np.asarray(Image.open(f"{sys.argv[1]}/cam0/rgb/000002.png").convert("RGB"))
cb = np.asarray(Image.open(f"{sys.argv[2]}/device_0/rgb/000002.png").convert("RGB"))
assert (ca == cb).all()
PY

# ---- pairing: late depth, a dropped depth image ----
section sync
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/s.bag" --depth-offset-ms 8 --drop-depth 5
  must "$p4d" import rosbag "$tmp/s.bag" -o "$tmp/s" >/dev/null 2>&1
fi
check "sync: depth 8 ms late is paired (offset reported), the frame without depth dropped and counted" bash -c \
  'test "$("$0" -c "import json; s = json.load(open(\"$1/import.summary.json\")); c = s[\"cameras\"][0]; print(s[\"frames\"], s[\"reference_frames_dropped\"], c[\"color_unpaired\"], round(c[\"max_sync_offset_ms\"]))")" = "11 1 1 8"' \
  "$python" "$tmp/s"
expect_bad_input "sync: a tolerance below the depth's lateness leaves no frame" \
  "expected frames with every camera's colour and depth within 5 ms, found none (12 colour images without them)" \
  "$tmp/s5" -- import rosbag "$tmp/s.bag" -o "$tmp/s5" --sync-tolerance-ms 5
check "--max-frames 4: the first 4 frames" bash -c \
  '"$0" import rosbag "$1" -o "$2" --max-frames 4 >/dev/null 2>&1 && test "$(ls "$2/cam0/rgb" | wc -l)" -eq 4' \
  "$p4d" "$tmp/s.bag" "$tmp/s4"

# ---- interrupted import: the rerun keeps the written frames and ends byte-identical ----
section resume
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/r.bag" --cameras 1
  must "$p4d" import rosbag "$tmp/r.bag" -o "$tmp/r_ref" >/dev/null 2>&1
  P4D_KILL_AT_COMMIT=9 "$p4d" import rosbag "$tmp/r.bag" -o "$tmp/r" >/dev/null 2>&1
  killed_rc=$?
  must "$p4d" import rosbag "$tmp/r.bag" -o "$tmp/r" >/dev/null 2>&1
fi
check "resume: the kill at the 9th commit stopped the import (SIGKILL)" test "${killed_rc:-0}" -eq 137
check "resume: the rerun kept the finished frames and wrote the same files, byte for byte" bash -c '
  test "$("$0" -c "import json; print(json.load(open(\"$2/import.summary.json\"))[\"frames_kept\"])")" -ge 3 &&
  diff <(cd "$1" && find . -type f ! -name import.summary.json | sort | xargs md5sum) \
       <(cd "$2" && find . -type f ! -name import.summary.json | sort | xargs md5sum) >/dev/null' \
  "$python" "$tmp/r_ref" "$tmp/r"
expect_bad_input "resume: another import into the folder is refused" "holds an import of other bags, topics or options" \
  "" -- import rosbag "$tmp/r.bag" -o "$tmp/r" --max-frames 3

# ---- the PNG level (issue 25): fast by default, --png-compression 9 for the smallest files, the same pixels ----
section png_level
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/p.bag" --cameras 1 --depth m
  must "$p4d" import rosbag "$tmp/p.bag" -o "$tmp/p1" >/dev/null 2>&1
  must "$p4d" import rosbag "$tmp/p.bag" -o "$tmp/p1again" >/dev/null 2>&1
  must "$p4d" import rosbag "$tmp/p.bag" -o "$tmp/p9" --png-compression 9 >/dev/null 2>&1
fi
check "png level: a rerun writes the same files, byte for byte" bash -c '
  diff <(cd "$0" && find . -type f ! -name import.summary.json | sort | xargs md5sum) \
       <(cd "$1" && find . -type f ! -name import.summary.json | sort | xargs md5sum) >/dev/null' \
  "$tmp/p1" "$tmp/p1again"
check "png level: --png-compression 9 and the default (1) decode to the same pixels, every colour and depth frame" \
  bash -c 'n=0; for f in "$0"/cam0/*/*.png; do
    cmp -s "$f" "$1/${f#$0/}" && { echo "same bytes: $f"; exit 1; }
    same_pixels "$f" "$1/${f#$0/}" || exit 1; n=$((n + 1)); done; test "$n" -eq 24' "$tmp/p1" "$tmp/p9"
check "png level: level 9 files are smaller, and the summary says the level" bash -c '
  test "$(du -sb "$1/cam0" | cut -f1)" -lt "$(du -sb "$0/cam0" | cut -f1)" &&
  test "$("$2" -c "import json, sys; print(json.load(open(sys.argv[1]))[\"options\"][\"png_compression\"])" \
    "$1/import.summary.json")" = 9' "$tmp/p1" "$tmp/p9" "$python"
expect_bad_input "png level: --png-compression 10 is refused in one line" \
  "RosbagImportOptions.png_compression = 10 (must be in [0, 9])" "$tmp/pbad" -- \
  import rosbag samples/synthetic_tabletop/rig.yaml -o "$tmp/pbad" --png-compression 10
expect_bad_input "png level: --png-compression -1 is refused in one line" \
  "RosbagImportOptions.png_compression = -1 (must be in [0, 9])" "$tmp/pbad" -- \
  import rosbag samples/synthetic_tabletop/rig.yaml -o "$tmp/pbad" --png-compression -1

# ---- bags as episodes, read straight from the bag: annotate and batch ----
section direct
if in_section; then
  mkdir -p "$tmp/bags"
  make_bag samples/synthetic_tabletop "$tmp/bags/first.bag" --colour jpeg --depth cd16
  make_bag samples/synthetic_tabletop "$tmp/bags/second.bag" --cameras 1
  must "$p4d" import rosbag "$tmp/bags/first.bag" -o "$tmp/first" >/dev/null 2>&1
  must "$p4d" annotate "$tmp/bags/first.bag" -o "$tmp/ann_bag" >/dev/null 2>&1
  must "$p4d" annotate "$tmp/first" -o "$tmp/ann_ep" >/dev/null 2>&1
  must "$p4d" batch "$tmp/bags" -o "$tmp/batch" --jobs 2 >/dev/null 2>&1
  printf 'not a bag' >"$tmp/not_a.bag"
fi
check "a .bag as the episode: p4d info reads it (rosbag layout, 12 frames, 2 cameras)" bash -c \
  '"$0" info "$1" > "$2" && grep -q "(rosbag layout)" "$2" && grep -q "^frames   12" "$2" && grep -q "^cameras  2" "$2"' \
  "$p4d" "$tmp/bags/first.bag" "$tmp/info.txt"
check "annotate FILE.bag gives the tracks of annotate on its import, value for value" \
  "$python" - "$tmp/ann_bag/tracks.h5" "$tmp/ann_ep/tracks.h5" <<'PY'
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
for name in ("points", "visible", "visible_per_camera", "label", "query_frame", "frame_numbers", "timestamps_s"):
    assert np.array_equal(a[name][()], b[name][()]), name
PY
check "batch over a folder of bags: both entries done, tracks of 12 frames" \
  "$python" - "$tmp/batch/index.json" <<'PY'
import json, sys
index = json.load(open(sys.argv[1]))
entries = {e["key"]: e for e in index["entries"]}
assert set(entries) == {"first", "second"}, entries.keys()
assert all(e["status"] == "done" and e["frames"] == 12 for e in entries.values()), entries
PY
expect_bad_input "a text file as a .bag episode" "not_a.bag: bag: expected a complete ROS 1 bag (format 2.0)" "" -- \
  info "$tmp/not_a.bag"

# ---- bad bags: exit 2 naming the bag and topic, nothing written ----
section bad_bags
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/good.bag" --cameras 1
  head -c 3000000 "$tmp/good.bag" >"$tmp/truncated.bag"
  make_bag samples/synthetic_tabletop "$tmp/noinfo.bag" --cameras 1 --omit /cam0/color/camera_info
  make_bag samples/synthetic_tabletop "$tmp/enc.bag" --cameras 1 --depth-encoding 8UC3
  make_bag samples/synthetic_tabletop "$tmp/notf.bag" --cameras 1 --unaligned 0.03 --no-tf
  printf 'not a bag' >"$tmp/text.bag"
  make_bag samples/tabletop_pick "$tmp/jointsonly.bag" --cameras 1 --omit /front/color/image_raw
fi
expect_bad_input "a truncated bag" "truncated.bag: bag: expected a complete ROS 1 bag (format 2.0), found Error reading from file" "$tmp/out" -- \
  import rosbag "$tmp/truncated.bag" -o "$tmp/out"
expect_bad_input "a text file as bag" "text.bag: bag: expected a complete ROS 1 bag (format 2.0)" "$tmp/out" -- \
  import rosbag "$tmp/text.bag" -o "$tmp/out"
expect_bad_input "no colour camera_info" "noinfo.bag: /cam0/color/camera_info: expected a sensor_msgs/CameraInfo of /cam0/color/image_raw, found none" \
  "$tmp/out" -- import rosbag "$tmp/noinfo.bag" -o "$tmp/out"
expect_bad_input "an unknown depth encoding" "enc.bag: /cam0/aligned_depth_to_color/image_raw: encoding: expected a depth encoding (16UC1, mono16, 32FC1), found '8UC3'" \
  "$tmp/out" -- import rosbag "$tmp/enc.bag" -o "$tmp/out"
expect_bad_input "unaligned depth without /tf_static" \
  "notf.bag: /cam0/depth/image_rect_raw: expected depth aligned to colour, or a transform between 'cam0_color_optical_frame' and 'cam0_depth_optical_frame' in /tf_static" \
  "$tmp/out" -- import rosbag "$tmp/notf.bag" -o "$tmp/out"
expect_bad_input "--topics naming a depth topic the bag lacks" "good.bag: /cam0/depth: expected a topic of sensor_msgs/Image or CompressedImage, found no such topic in the bags" \
  "$tmp/out" -- import rosbag "$tmp/good.bag" -o "$tmp/out" --topics front=/cam0/color/image_raw,/cam0/depth
expect_bad_input "a bag of no known layout" "expected the realsense-ros or RealSense Viewer topics of a colour and a depth camera (or --topics)" \
  "$tmp/out" -- import rosbag "$tmp/jointsonly.bag" -o "$tmp/out"
check "30 corrupted bags (bytes changed or cut, seed 17): each imports (exit 0) or is refused (exit 2), none crashes" \
  "$python" - "$tmp/good.bag" "$p4d" "$tmp/mutated" <<'PY'
import random, subprocess, sys
data, p4d, work = open(sys.argv[1], "rb").read(), sys.argv[2], sys.argv[3]
rng = random.Random(17)
for i in range(30):
    b = bytearray(data)
    if i % 3 == 2:
        b = b[:rng.randrange(len(b))]
    else:
        for _ in range(rng.randint(1, 20)):
            b[rng.randrange(4096 if i % 3 == 1 else len(b))] = rng.randrange(256)
    open(work + ".bag", "wb").write(b)
    subprocess.run(["rm", "-rf", work])
    r = subprocess.run([p4d, "import", "rosbag", work + ".bag", "-o", work], capture_output=True, text=True, timeout=120)
    assert r.returncode in (0, 2), (i, r.returncode, r.stderr[-400:])
    if r.returncode == 2:
        assert r.stderr.count("p4d: error: ") == 1, (i, r.stderr[-400:])
PY
finish
